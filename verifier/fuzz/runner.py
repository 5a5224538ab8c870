"""Drive Hypothesis over one property: seeded, no database unless asked, shrink on failure.

Each property gets its own Hypothesis run of ``examples`` examples (``@seed(S)``,
``derandomize=False``, ``deadline=None``, every health check suppressed, phases explicit,
reuse, generate, target and shrink).  ``hypothesis.target`` steers toward near-failures
with the property's figure (smaller distance margin, worse speed margin).  Counting stops
at the first failure: the calls Hypothesis makes afterwards are shrinking (counted as
``shrink_calls``); the last example Hypothesis replays is the shrunk one.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, Phase, Verbosity, given, seed, settings, target
from hypothesis.database import DirectoryBasedExampleDatabase

from verifier.fuzz.properties import Context, Outcome, check_motion
from verifier.fuzz.strategies import Limits, property_motions
from verifier.sim.mate import parse_mate

__all__ = ["PropertyResult", "WEAKLY_TESTED", "run_property", "without_local_constants"]

WEAKLY_TESTED = 0.5
"""A property exercised by fewer than this share of its examples is flagged as weakly tested."""


@contextlib.contextmanager
def without_local_constants() -> Iterator[None]:
    """Hypothesis mixes literal constants found in local (non-site-packages) modules into what it
    draws, so editing any bvverify source -- even a comment-free refactoring that adds a number --
    would change which motions a seed produces.  While fuzzing, that pool is empty: the same seed
    gives the same motions across code edits that change no behaviour.  (A private hook of
    Hypothesis; if it moves, nothing is patched and only that guarantee is lost.)"""
    try:
        from hypothesis.internal.conjecture import providers
    except ImportError:  # pragma: no cover
        yield
        return
    original = getattr(providers, "_get_local_constants", None)
    if original is None:  # pragma: no cover
        yield
        return
    empty = providers.Constants()
    providers._get_local_constants = lambda: empty
    try:
        yield
    finally:
        providers._get_local_constants = original


class _Failed(Exception):
    pass


@dataclass
class PropertyResult:
    property: str
    examples: int = 0
    exercised: int = 0
    passed: int = 0
    beyond_body: int = 0
    """Examples the design fails but the flee witness fails too (:mod:`verifier.fuzz.properties`)."""
    shrink_calls: int = 0
    seconds: float = 0.0
    closest: tuple[float, str, Outcome] | None = None
    """(figure, motion text, outcome) of the passing example closest to failure."""
    failure: tuple[str, Outcome] | None = None
    """(shrunk motion text, its outcome)."""
    first_failure_example: int | None = None
    failed: int = 0
    """Exercised examples that failed: at most 1 (a failure ends the search), except with ``keep_going``."""
    kept_going: bool = False
    """True: failures did not end the search (a statistical guarantee's; :attr:`failure` is unshrunk)."""
    extra: dict[str, Any] = field(default_factory=dict)

    def weakly_tested(self) -> bool:
        """Exercised by fewer than :data:`WEAKLY_TESTED` of the examples (a failure ends counting early)."""
        return (self.failure is None or self.kept_going) and self.exercised < WEAKLY_TESTED * self.examples


def run_property(name: str, context: Context, limits: Limits, examples: int, seed_value: int,
                 database: Path | None = None, progress: Callable[[str, int, int], None] | None = None,
                 keep_going: bool = False) -> PropertyResult:
    """Search ``examples`` motions for one failing ``name``, shrinking the first failure found.

    ``keep_going`` (a contract with a statistical guarantee, whose failures refute nothing alone): a failure
    does not end the search; every example is run, failures are counted, and the first is kept unshrunk."""
    body, stimulus = context.body, context.controller.stimulus
    strategy = property_motions(name, body, stimulus, context.tick, limits, context.contracts.get(name),
                                context.vehicle)
    result = PropertyResult(name, kept_going=keep_going)
    state: dict[str, Any] = {"failed": False, "last": None}

    def body_of_test(text: str) -> None:
        state["last"] = text
        outcome = check_motion(name, context, parse_mate(text, f"<{name}>"), key=text)
        if state["failed"]:
            result.shrink_calls += 1
        else:
            result.examples += 1
            if outcome.exercised:
                result.exercised += 1
                result.passed += 0 if outcome.failed else 1
            elif outcome.details.get("beyond_body"):
                result.beyond_body += 1
            if progress is not None:
                progress(name, result.examples, examples)
        if outcome.figure is not None and name != "perception":
            target(-outcome.figure, label=f"{name} margin")
            if not outcome.failed and not state["failed"] and (result.closest is None or outcome.figure < result.closest[0]):
                result.closest = (outcome.figure, text, outcome)
        elif name == "perception" and outcome.figure is not None:
            target(outcome.figure, label="clear windows")
            if not outcome.failed and not state["failed"] and result.closest is None:
                result.closest = (outcome.figure, text, outcome)
        if outcome.failed and keep_going:
            result.failed += 1
            if result.failure is None:
                result.first_failure_example = result.examples
                result.failure = (text, outcome)
            return
        if outcome.failed:
            if not state["failed"]:
                result.first_failure_example = result.examples
                result.failed = 1
            state["failed"] = True
            raise _Failed(outcome.message)

    run = settings(max_examples=examples, database=DirectoryBasedExampleDatabase(str(database)) if database else None,
                   deadline=None, derandomize=False, suppress_health_check=list(HealthCheck),
                   phases=[Phase.explicit, Phase.reuse, Phase.generate, Phase.target,
                           *(() if keep_going else (Phase.shrink,))],
                   verbosity=Verbosity.quiet, report_multiple_bugs=False, print_blob=False)(
        seed(seed_value)(given(strategy)(body_of_test)))
    started = time.perf_counter()
    try:
        with without_local_constants():
            run()
    except _Failed:
        text = state["last"]
        result.failure = (text, check_motion(name, context, parse_mate(text, f"<{name}>"), key=text))
    result.seconds = time.perf_counter() - started
    return result
