"""``bvverify fuzz SPEC --examples N --seed S [--property NAME] [--save DIR] [--database [DIR]] [--json]``.

Wired into :mod:`verifier.commands.main`.

The example database is off unless ``--database`` is given (alone: ``~/.cache/bvverify/hypothesis``,
or ``$XDG_CACHE_HOME/bvverify/hypothesis``); a database inside the spec's project tree is refused.
``--json`` omits wall-clock figures so that the same seed gives the same document; the text
summary shows examples per second.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

if TYPE_CHECKING:
    from verifier.fuzz.properties import Outcome
    from verifier.fuzz.runner import PropertyResult
    from verifier.fuzz.strategies import Limits
    from verifier.model import Expectation, Vehicle
    from verifier.commands.common import Subparsers

__all__ = ["add_fuzz_parser", "default_database", "run_fuzz"]


def default_database() -> Path:
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(cache) / "bvverify" / "hypothesis"


def add_fuzz_parser(subparsers: Subparsers) -> argparse.ArgumentParser:
    fuzz = subparsers.add_parser(
        "fuzz", help="property-based fuzzing of mate motions (closed-loop simulation; evidence, not proof)",
        description="Generate mate motions with Hypothesis, simulate the closed loop and check the properties: "
                    "perception and each contract of the spec's behaviour block (motions drawn inside each "
                    "contract's assumptions); shrink and save a failing motion.")
    fuzz.add_argument("spec")
    fuzz.add_argument("--examples", type=int, default=100, metavar="N", help="examples per property (default 100)")
    fuzz.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    fuzz.add_argument("--property", action="append", metavar="NAME",
                      help="check only this property (repeatable): perception, or a contract id of the spec")
    fuzz.add_argument("--save", default="fuzz-failures", metavar="DIR",
                      help="where a shrunk failing motion is written (default fuzz-failures/)")
    fuzz.add_argument("--database", nargs="?", const="", default=None, metavar="DIR",
                      help="keep Hypothesis's example database (default off; alone: ~/.cache/bvverify/hypothesis)")
    fuzz.add_argument("--scenario", action="append", metavar="ID",
                      help="perception: check only the class of this scenario (repeatable; default every scenario)")
    fuzz.add_argument("--json", action="store_true", help="print a machine-readable summary")
    fuzz.add_argument("--vehicle", metavar="FILE", help="the body (default models/vehicles/<vehicle name>.vehicle)")
    fuzz.add_argument("--mate-speed-factor", type=float, default=None, metavar="F",
                      help="mate max speed = F x the vehicle's max wheel speed (default 1; 0.01..100)")
    fuzz.add_argument("--max-turn-rate", type=float, default=None, metavar="DEG",
                      help="mate max turn rate on arcs, deg/s (default 60; 5..3600)")
    fuzz.add_argument("--max-segment-seconds", type=float, default=None, metavar="S",
                      help="longest line/arc/pause segment (default 8; 0.5..250)")
    from verifier.commands.common import add_models_option

    add_models_option(fuzz)
    return fuzz


OPTION_RANGES: dict[str, tuple[float, float, str]] = {
    "--mate-speed-factor": (0.01, 100.0, "x the vehicle's max wheel speed"),
    "--max-turn-rate": (5.0, 3600.0, "deg/s"),
    "--max-segment-seconds": (0.5, 250.0, "s"),
}
"""The accepted range of each motion option: a turn rate is drawn from 5 deg/s up, and within these a
drawn motion stays inside the mate file's limits (angles, lengths, speeds, duration), so that a value
out of range is an error naming the option, not one inside a generated motion."""


def _in_range(value: float | None, flag: str) -> None:
    from verifier.commands.common import UsageError

    if value is None:
        return
    low, high, unit = OPTION_RANGES[flag]
    if not (math.isfinite(value) and low <= value <= high):
        shown = f"{value:.6g}" if math.isfinite(value) else str(value)
        raise UsageError(f"bvverify fuzz: error: {flag} must be a number in {low:g}..{high:g} ({unit}), got {shown}")


def _outcome_json(outcome: Outcome) -> dict[str, object]:
    return {"exercised": outcome.exercised, "failed": outcome.failed, "figure": outcome.figure,
            "message": outcome.message, "details": outcome.details}


def replay_header(spec: str, name: str, seed_value: int, message: str, expect: str = "fails") -> str:
    return (f"# bvverify fuzz counterexample\n"
            f"# fuzz-spec: {spec}\n"
            f"# fuzz-property: {name}\n"
            f"# fuzz-seed: {seed_value}\n"
            f"# fuzz-expect: {expect}\n"
            f"# finding: {message}\n"
            f"# replay:  bvverify sim {spec} --mate THIS_FILE -o out/\n")


class _Progress:
    """The terminal progress line: one line per property, rewritten in place with ``\\r``.

    Each rewrite is padded over the longer text it replaces (no characters left behind), and a
    property's line is ended -- with its last count -- when the property finishes, also when it
    stops early (a failure found), or at :meth:`close`, so the results start on a line of their own.
    """

    def __init__(self, stream: TextIO):
        self.stream = stream
        self.width = 0
        self.current: tuple[str, int, int] | None = None

    def __call__(self, name: str, done: int, total: int) -> None:
        if self.current is not None and self.current[0] != name:
            self.close()
        self.current = (name, done, total)
        if done >= total:
            self.close()
        elif done % 10 == 0:
            self._show()

    def _show(self) -> None:
        assert self.current is not None
        name, done, total = self.current
        text = f"fuzzing {name}: {done}/{total} examples"
        self.stream.write("\r" + text.ljust(self.width))
        self.width = len(text)
        self.stream.flush()

    def close(self) -> None:
        """End the current line (if any) with the last count shown."""
        if self.current is None:
            return
        self._show()
        self.stream.write("\n")
        self.stream.flush()
        self.current, self.width = None, 0


def run_fuzz(args: argparse.Namespace, out: TextIO) -> int:
    """Run ``bvverify fuzz``: validate, fuzz every chosen property, save the shrunk failures, report."""
    from verifier.commands.common import cannot_write, writable_directory
    from verifier.fuzz.properties import Context
    from verifier.fuzz.runner import run_property
    from verifier.fuzz.strategies import DEFAULT_MAX_SEGMENT_SECONDS, DEFAULT_MAX_TURN_RATE, DEFAULT_SPEED_FACTOR, limits_for
    from verifier.lang.loader import load_spec
    from verifier.sim.behaviour import loaded_body
    from verifier.sim.vehicle import load_body

    _validate_numbers(args)
    vehicle = load_spec(args.spec, models=args.models)
    writable_directory("fuzz", args.save)
    database = _database(args)
    body = load_body(Path(args.vehicle)) if args.vehicle else loaded_body(vehicle)
    limits = limits_for(body, args.mate_speed_factor or DEFAULT_SPEED_FACTOR, args.max_turn_rate or DEFAULT_MAX_TURN_RATE,
                        args.max_segment_seconds or DEFAULT_MAX_SEGMENT_SECONDS)
    names = _chosen_properties(args, vehicle)
    context = Context(vehicle, body, scenarios=frozenset(args.scenario) if args.scenario else None)
    progress = _Progress(sys.stderr) if sys.stderr.isatty() and not args.json else None
    statistical = _statistical_names(vehicle)  # their failures refute nothing alone: every example is run
    results = [run_property(name, context, limits, args.examples, args.seed, database, progress,
                            keep_going=name in statistical) for name in names]
    if progress is not None:
        progress.close()
    failure = None
    try:
        saved = _save_failures(args, results)
    except OSError as error:  # raised after the summary, which says what was not saved
        saved, failure = {}, cannot_write("fuzz", args.save, error)
    if args.json:
        out.write(json.dumps(_json_document(args, vehicle, limits, results, saved), indent=2, sort_keys=True) + "\n")
    else:
        out.write(_text_summary(args, vehicle, limits, results, saved))
    if failure is not None:
        raise failure
    return _exit_code(vehicle, results)


def _expectation(vehicle: Vehicle, name: str) -> Expectation | None:
    """The expected finding the spec declares on property ``name`` (a contract), if fuzz judges it."""
    found = next((c.expectation for c in vehicle.contracts if c.id == name), None)
    return found if found is not None and found.judged_by("fuzz") else None


def _status(vehicle: Vehicle, result: PropertyResult) -> str:
    """``passed``, ``failed``, or with an expected finding ``expected`` (found again) or ``stale`` (not found);
    for a contract with a statistical guarantee, ``counterexample`` (a failure that refutes nothing alone)."""
    from verifier.results import fuzz_status

    if result.failure is None and result.exercised == 0:
        return "not exercised"  # no example exercised it: not a pass (check calls the same thing unknown)
    if result.property in _statistical_names(vehicle):
        return "counterexample" if result.failure is not None else "passed"
    return fuzz_status(_expectation(vehicle, result.property), result.failure is not None)


def _exit_code(vehicle: Vehicle, results: Sequence[PropertyResult]) -> int:
    """1 when a property failed unexpectedly or an expected finding was not found again; 3 when none did but
    some property was exercised by no example (never a pass); otherwise 0."""
    statuses = [_status(vehicle, r) for r in results]
    if any(s in ("failed", "stale") for s in statuses):
        return 1
    return 3 if "not exercised" in statuses else 0


STATISTICAL_NOTE = ("counterexample to a statistical guarantee: refutes nothing unless the estimate falls below P "
                    "(bvverify check decides statistical/{name} on its sampled motions)")
"""What ``fuzz`` says of a failure of a contract with a ``probability >= P`` line (it never makes fuzz exit 1)."""


def _statistical_names(vehicle: Vehicle) -> frozenset[str]:
    """The contracts whose guarantee is statistical: their fuzzed failures are shown apart."""
    return frozenset(c.id for c in vehicle.contracts if c.statistical is not None)


def _validate_numbers(args: argparse.Namespace) -> None:
    from verifier.commands.common import UsageError

    if args.examples < 1:
        raise UsageError("bvverify fuzz: error: --examples must be at least 1")
    if args.seed < 0:
        raise UsageError("bvverify fuzz: error: --seed must be >= 0")
    for value, flag in ((args.mate_speed_factor, "--mate-speed-factor"), (args.max_turn_rate, "--max-turn-rate"),
                        (args.max_segment_seconds, "--max-segment-seconds")):
        _in_range(value, flag)


def _database(args: argparse.Namespace) -> Path | None:
    """The example database asked for, refused when it lies inside the spec's tree."""
    from verifier.commands.common import UsageError
    from verifier.lang.loader import models_root

    if args.database is None:
        return None
    database = (Path(args.database) if args.database else default_database()).resolve()
    spec_dir = Path(args.spec).resolve().parent
    root = models_root(Path(args.spec).resolve(), args.models)
    for tree in [spec_dir] + ([root.parent] if root is not None else []):
        if database == tree or tree in database.parents:
            raise UsageError(f"bvverify fuzz: error: the example database {database} is inside the spec's tree "
                             f"{tree}; give a directory outside it (default {default_database()})")
    return database


def _chosen_properties(args: argparse.Namespace, vehicle: Vehicle) -> list[str]:
    """The properties to fuzz, in the spec's order; unknown names or scenarios are usage errors."""
    from verifier.commands.common import UsageError
    from verifier.fuzz.properties import properties_of

    if args.scenario:
        unknown = sorted(set(args.scenario) - {s.id for s in vehicle.scenarios})
        if unknown:
            raise UsageError(f"bvverify fuzz: error: {args.spec} has no scenario {', '.join(unknown)}")
    known = properties_of(vehicle)
    if not args.property:
        return list(known)
    unknown = sorted(set(args.property) - set(known))
    if unknown:
        raise UsageError(f"bvverify fuzz: error: no property {', '.join(unknown)} in {args.spec}; "
                         f"its properties: {', '.join(known)}")
    return [p for p in known if p in args.property]


def _save_failures(args: argparse.Namespace, results: Sequence[PropertyResult]) -> dict[str, str]:
    """Every shrunk failing motion as ``DIR/<property>-seed<S>.mate`` (all or none: the directory is swapped in)."""
    from verifier.lang.files import replaced_directory, write_atomically

    saved: dict[str, str] = {}
    if not any(result.failure is not None for result in results):
        return saved
    with replaced_directory(Path(args.save)) as staging:  # DIR's other files stay
        for result in results:
            if result.failure is None:
                continue
            text, outcome = result.failure
            path = Path(args.save) / f"{result.property}-seed{args.seed}.mate"
            header = replay_header(args.spec, result.property, args.seed, outcome.message)
            write_atomically(staging / path.name, header.replace("THIS_FILE", str(path)) + text)
            saved[result.property] = str(path)
    return saved


def _json_document(args: argparse.Namespace, vehicle: Vehicle, limits: Limits, results: Sequence[PropertyResult],
                   saved: dict[str, str]) -> dict[str, object]:
    """``fuzz --json``: no wall-clock figures, so the same seed gives the same document."""
    from verifier.fuzz.properties import requirements_of

    statistical = _statistical_names(vehicle)
    limits_json = {"mate_max_speed": limits.max_speed, "mate_min_speed": limits.min_speed,
                   "max_turn_rate_deg_s": limits.max_turn_rate, "max_segment_seconds": limits.max_segment_seconds,
                   "start_distance": [limits.min_start_distance, limits.max_start_distance], "tail_s": limits.tail}
    return {
        "spec": args.spec, "vehicle": vehicle.name, "seed": args.seed, "examples_per_property": args.examples,
        "limits": limits_json, "exit_code": _exit_code(vehicle, results),
        "properties": [{
            "property": r.property, "requirements": list(requirements_of(vehicle, r.property)),
            "status": _status(vehicle, r), "expectation": _expectation_json(vehicle, r),
            "statistical": r.property in statistical,
            "note": STATISTICAL_NOTE.format(name=r.property) if r.failure and r.property in statistical else None,
            "examples": r.examples, "exercised": r.exercised,
            "passed": r.passed, "failed": r.failed, "beyond_body": r.beyond_body,
            "inside_assumption": r.examples if r.property != "perception" else None,
            "weakly_tested": r.weakly_tested(),
            "first_failure_example": r.first_failure_example, "shrink_calls": r.shrink_calls,
            "closest": None if r.closest is None else {"figure": r.closest[0], "motion": r.closest[1],
                                                      **_outcome_json(r.closest[2])},
            "failure": None if r.failure is None else {"motion": r.failure[0], "saved": saved.get(r.property),
                                                      "shrunk": not r.kept_going, **_outcome_json(r.failure[1])},
        } for r in results],
    }


def _expectation_json(vehicle: Vehicle, result: PropertyResult) -> dict[str, object] | None:
    """The property's expected finding as ``check --json`` writes it, with fuzz's outcome (``holds``: found
    again; ``stale``: not found by this run)."""
    e = _expectation(vehicle, result.property)
    if e is None:
        return None
    return {"verdict": e.verdict, "reason": e.reason, "scopes": list(e.scopes),
            "location": str(e.span) if e.span else None, "outcome": "holds" if result.failure else "stale"}


def _expectation_lines(vehicle: Vehicle, result: PropertyResult, seed_value: int) -> list[str]:
    """What the summary says of an expected finding: found again, or not found (stale)."""
    e = _expectation(vehicle, result.property)
    if e is None:
        return []
    declared = f" (declared at {e.span})" if e.span else ""
    if result.failure is not None:
        return [f"      expected finding found again{declared}, not a failure: {e.reason}"]
    return [f"      stale expectation{declared}: the spec expects {result.property} violated ({e.reason}), but "
            f"fuzzing found no failure in {result.examples} examples with seed {seed_value}; fuzzing is a search, "
            "not a proof that the finding is gone: if the design changed, remove or update the expect line"]


def _text_summary(args: argparse.Namespace, vehicle: Vehicle, limits: Limits, results: Sequence[PropertyResult],
                  saved: dict[str, str]) -> str:
    """The terminal summary: one row per property, then each failure (shrunk and saved) or closest call."""
    from verifier.fuzz.properties import requirements_of
    from verifier.fuzz.runner import WEAKLY_TESTED

    total = sum(r.examples + r.shrink_calls for r in results)
    seconds = sum(r.seconds for r in results)
    lines = [f"fuzzed {vehicle.name} ({args.spec}) with seed {args.seed}: {sum(r.examples for r in results)} examples "
             f"(+{sum(r.shrink_calls for r in results)} shrink calls) in {seconds:.1f} s, "
             f"{total / seconds if seconds else 0:.0f} calls/s (examples + shrink calls)",
             f"  limits: mate speed {limits.min_speed:g}..{limits.max_speed:g} m/s, turn rate <= {limits.max_turn_rate:g} "
             f"deg/s, segments <= {limits.max_segment_seconds:g} s; contract motions are drawn inside each "
             f"contract's assumptions; a whole-run contract's are half adversaries aimed at the vehicle",
             f"  {'':<7} {'property':<14} {'examples':>8} {'exercised':>9} {'passed':>6} {'failed':>6} {'beyond body':>11}"]
    statistical = _statistical_names(vehicle)
    for r in results:
        status = {"failed": "FAILED", "expected": "expected", "stale": "STALE", "counterexample": "stat-cx",
                  "not exercised": "UNKNOWN"}.get(
            _status(vehicle, r), "weak" if r.weakly_tested() else "passed")
        lines.append(f"  {status:<7} {r.property:<14} {r.examples:>8} {r.exercised:>9} {r.passed:>6} "
                     f"{r.failed:>6} {r.beyond_body:>11}  (requirements "
                     f"{', '.join(requirements_of(vehicle, r.property))})")
        if r.failure and r.property in statistical:
            lines.append(f"      {STATISTICAL_NOTE.format(name=r.property)}")
        lines += _expectation_lines(vehicle, r, args.seed)
        if r.failure:
            lines.append(f"      first failure at example {r.first_failure_example}")
        if r.weakly_tested():
            lines.append(f"      weakly tested: exercised by {r.exercised} of {r.examples} examples "
                         f"(fewer than {WEAKLY_TESTED:.0%})")
        if r.failure:
            text, outcome = r.failure
            where = saved.get(r.property)
            lines += [f"      {'first (not shrunk)' if r.kept_going else 'shrunk'}: {outcome.message}",
                      f"      saved {where}" if where else f"      not saved: {args.save} could not be written"]
            lines += [f"        {line}" for line in text.splitlines() if not line.startswith("#")]
        elif r.closest is not None:
            figure, text, outcome = r.closest
            lines.append(f"      closest call (figure {figure:.4g}): {outcome.message}")
            lines += [f"        {line}" for line in text.splitlines() if not line.startswith("#")]
    return "\n".join(lines) + "\n"
