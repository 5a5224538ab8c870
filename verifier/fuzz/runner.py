"""Drive Hypothesis over one property: seeded, no database unless asked, shrink on failure.

Each property gets its own Hypothesis run of ``examples`` examples (``@seed(S)``,
``derandomize=False``, ``deadline=None``, every health check suppressed, phases explicit,
reuse, generate, target and shrink).  ``hypothesis.target`` steers toward near-failures
with the property's figure (smaller distance margin, worse speed margin).  Counting stops
at the first failure: the calls Hypothesis makes afterwards are shrinking (counted as
``shrink_calls``); the last example Hypothesis replays is the shrunk one.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, Phase, Verbosity, given, seed, settings, target
from hypothesis.database import DirectoryBasedExampleDatabase

from verifier.fuzz.properties import Context, Outcome, check
from verifier.fuzz.strategies import Limits, mate_motions, perception_motions
from verifier.sim.mate import parse_mate

__all__ = ["PropertyResult", "run_property"]


class _Failed(Exception):
    pass


@dataclass
class PropertyResult:
    property: str
    examples: int = 0
    exercised: int = 0
    beyond_body: int = 0
    """Examples the design fails but the flee witness fails too (:mod:`verifier.fuzz.properties`)."""
    shrink_calls: int = 0
    seconds: float = 0.0
    closest: tuple[float, str, Outcome] | None = None
    """(figure, motion text, outcome) of the passing example closest to failure."""
    failure: tuple[str, Outcome] | None = None
    """(shrunk motion text, its outcome)."""
    first_failure_example: int | None = None
    extra: dict[str, Any] = field(default_factory=dict)


def run_property(name: str, context: Context, limits: Limits, examples: int, seed_value: int,
                 database: Path | None = None, progress: Callable[[str, int, int], None] | None = None) -> PropertyResult:
    body, stimulus = context.body, context.controller.stimulus
    strategy = (perception_motions(body, stimulus, context.dt, limits) if name == "perception"
                else mate_motions(body, limits))
    result = PropertyResult(name)
    state: dict[str, Any] = {"failed": False, "last": None}

    def body_of_test(text: str) -> None:
        state["last"] = text
        outcome = check(name, context, parse_mate(text, f"<{name}>"), key=text)
        if state["failed"]:
            result.shrink_calls += 1
        else:
            result.examples += 1
            if outcome.exercised:
                result.exercised += 1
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
        if outcome.failed:
            if not state["failed"]:
                result.first_failure_example = result.examples
            state["failed"] = True
            raise _Failed(outcome.message)

    run = settings(max_examples=examples, database=DirectoryBasedExampleDatabase(str(database)) if database else None,
                   deadline=None, derandomize=False, suppress_health_check=list(HealthCheck),
                   phases=[Phase.explicit, Phase.reuse, Phase.generate, Phase.target, Phase.shrink],
                   verbosity=Verbosity.quiet, report_multiple_bugs=False, print_blob=False)(
        seed(seed_value)(given(strategy)(body_of_test)))
    started = time.perf_counter()
    try:
        run()
    except _Failed:
        text = state["last"]
        result.failure = (text, check(name, context, parse_mate(text, f"<{name}>"), key=text))
    result.seconds = time.perf_counter() - started
    return result
