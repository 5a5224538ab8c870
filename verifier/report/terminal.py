"""Terminal renderings of check results and counterexamples."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from verifier.counterexamples import (Collisions, ContractFailure, Counterexample, DeadCases, Orphans, Replay,
                                      StaleExpectation, TableMismatch, Unclassified, run_of)
from verifier import model as m
from verifier.results import EVIDENCE_TEXT, CheckReport, Obligation, Status

LABEL = {Status.PROVED: "proved", Status.HOLDS: "holds", Status.EXPECTED: "expected", Status.VIOLATED: "VIOLATED",
         Status.UNKNOWN: "UNKNOWN"}


def render_behaviour_counterexample(cex: ContractFailure, indent: str = "") -> list[str]:
    """A failed closed-loop contract in words: the motion, the episode, each broken guarantee with its
    figures (:func:`verifier.sim.contracts.evaluate_contract`: speeds along the vehicle-mate line, said in words)."""
    lines = [f"{indent}contract {cex.contract} on the simulated motion {cex.motion}"]
    start, end = cex.number("from"), cex.number("to")
    if start is not None and end is not None:
        closest = cex.number("min_distance")
        lines.append(f"{indent}{cex.kind} episode {start:g}-{end:g} s "
                     f"({cex.episode.get('ticks', '?')} ticks; closest {closest if closest is not None else float('nan'):.3f} m)")
    for name, figures in zip(cex.guarantees, cex.figures):
        lines.append(f"{indent}broken: {name}: {figures}")
    return lines


def unknown_note(o: Obligation) -> str:
    """Why an ``unknown`` has no verdict, in a sentence for the reports (the message has the details).  A
    closed-loop contract is unknown either beyond the body (the flee witness fails too: ``beyond_body`` in
    its details, or in a motion's) or because no simulated motion exercised it."""
    if o.kind == "behaviour":
        if _beyond_the_body(o.details or {}):
            return ("No verdict: the reference controller fails on this motion too, so the body cannot meet the "
                    "claim here; this is not a pass.")
        return "No verdict: the simulated motions never exercised the claim; this is not a pass."
    if o.kind == "statistical":
        return ("No verdict: the confidence bounds on the success probability contain the claimed probability "
                "(too few runs, or a probability near it); this is not a pass.")
    return "No verdict (a solver limit was reached); this is not a pass."


def _beyond_the_body(details: Mapping[str, object]) -> bool:
    if details.get("beyond_body"):
        return True
    motions = details.get("motions")
    return isinstance(motions, list) and any(isinstance(x, dict) and x.get("beyond_body") for x in motions)


def render_counterexample(cex: Counterexample, indent: str = "      ") -> list[str]:
    """A step-by-step table of a run: mate, sensor inputs, spikes and potentials (a closed-loop failure in words)."""
    match cex:
        case ContractFailure():
            return render_behaviour_counterexample(cex, indent)
        case StaleExpectation():
            return [f"{indent}expected: {cex.expected} ({cex.reason})", f"{indent}found by {cex.decider}: {cex.found}: "
                    f"{cex.message}"]
        case Collisions(collisions=collisions, unreachable=unreachable):
            return ([f"{indent}{c.scenarios[0]} vs {c.scenarios[1]}: outputs {c.outputs}; phase to change: {c.phase}"
                     for c in collisions] + [f"{indent}{u.action}: {u.reason}" for u in unreachable])
        case Orphans() | DeadCases():
            return []
        case Unclassified(kinds=kinds):
            return [f"{indent}{k.kind}: {k.count if k.count is not None else 'some'} window(s), e.g. {k.example}"
                    for k in kinds]
    run = run_of(cex)
    if run is None:
        return []
    lines = render_run(run, indent)
    if isinstance(cex, TableMismatch):
        lines += [f"{indent}cell {x.column}: published {x.published}, computed {x.computed} ({x.at})"
                  for x in cex.mismatches]
    return lines


def render_run(run: Replay, indent: str = "      ") -> list[str]:
    """A replayed window as a table: per step the mate, the sensor inputs, each neuron's potential (``*``:
    it spikes); then the final potentials, the outputs and what the logic selects."""
    sensors, neurons = run.sensors, run.neurons
    lines = [f"{indent}{'t':>2}  {'mate':<6} " + " ".join(f"{s:>3}" for s in sensors) + "  | potential u (spike *)",
             f"{indent}{'':>2}  {'':<6} " + " ".join(" " * 3 for _ in sensors) + "  | " +
             " ".join(f"{n:>3}" for n in neurons)]
    for step in run.steps:
        where = f"{step.where[0]}@{step.where[1]}" if step.where else "-"
        cells = [f"{step.potentials[n]:>2}{'*' if n in step.spikes else ' '}" for n in neurons]
        lines.append(f"{indent}{step.t:>2}  {where:<6} " + " ".join(f"{step.inputs[s]:>3}" for s in sensors)
                     + "  | " + " ".join(cells))
    lines.append(f"{indent}final potentials: " + " ".join(f"{n}={v}" for n, v in run.final.items()))
    lines.append(f"{indent}outputs: " + " ".join(f"{n}={'1' if v else '0'}" for n, v in run.outputs.items())
                 + f"; guards holding: {', '.join(run.guards_holding) or 'none'}"
                 + f"; selected: {', '.join(run.selected) or 'nothing'}")
    return lines


def render_robustness(speeds: Sequence[str], rows: Sequence[tuple[m.Scenario, Sequence[str]]]) -> str:
    """``check --robustness``: per class (scenario) the action selected at each speed interval of the range;
    a cell other than the intended action is marked ``!``."""
    lines = ["robustness: the action each class's crossing selects, by mate speed (sectors per step; Table 1's "
             "sweep is 1; ! = not the intended action)"]
    width = max([len(s.id) for s, _ in rows] + [8])
    for k, speed in enumerate(speeds):
        lines.append(f"  speed {k + 1}: {speed}")
    lines.append("  " + "scenario".ljust(width) + " intended  " + " ".join(f"{k + 1:>10}" for k in range(len(speeds))))
    for scenario, cells in rows:
        marked = [("" if c == str(scenario.action) else "!") + c for c in cells]
        lines.append("  " + scenario.id.ljust(width) + f" {str(scenario.action):<9} " + " ".join(f"{c:>10}" for c in marked))
    return "\n".join(lines) + "\n"


def _list(value: object) -> list[object]:
    return value if isinstance(value, list) else []


def expectation_note(o: Obligation) -> str | None:
    """What a report says of the obligation's expected finding: still found (with its reason), or declared for
    another decider and not judged here; None without one (a stale one is its message)."""
    e = o.expectation
    if e is None:
        return None
    where = f" at {e.span}" if e.span is not None else ""
    if o.status is Status.EXPECTED:
        return f"expected finding, still as stated (declared{where}; its reason: summary)"
    if not e.judged_by("check"):
        return (f"expected violated on {e.scope_text()} (declared{where}): not judged by check's simulated motions; "
                f"its reason: summary")
    return None


def render_obligation(o: Obligation, verbose: bool) -> list[str]:
    lines = [f"  {LABEL[o.status]:<9} {o.id:<30} {o.message}"]
    note = expectation_note(o)
    if note is not None:
        lines.append(f"  {'':<9} {'':<30} {note}")
    if not o.status.passed and o.span is not None:
        lines.append(f"  {'':<9} {'':<30} at {o.span}")
        lines.extend(f"  {'':<9} {'':<30} note: {note}" for note in o.notes)
    if verbose and o.counterexample is not None and o.status in (Status.VIOLATED, Status.EXPECTED):
        lines.extend(render_counterexample(o.counterexample))
    return lines


def _expectation_summary(report: CheckReport) -> tuple[str, list[str]]:
    """The summary's tail (``, 2 expected findings, still as stated``) and one line per declared expectation."""
    if not report.declares_expectations():
        return "", []
    expected = report.expected()
    stale = [o for o in report.obligations if isinstance(o.counterexample, StaleExpectation)]
    unjudged = [o for o in report.obligations if o.expectation is not None and not o.expectation.judged_by("check")]
    tail = (f", {len(expected)} expected finding{'' if len(expected) == 1 else 's'}, still as stated"
            + (f", {len(stale)} stale expectation{'' if len(stale) == 1 else 's'}" if stale else ""))
    lines = [f"  {'expected':<10} {o.id}: {o.expectation.reason}" for o in expected if o.expectation is not None]
    lines += [f"  {'stale':<10} {o.id}: expected violated, now {o.counterexample.found}" for o in stale
              if isinstance(o.counterexample, StaleExpectation)]
    lines += [f"  {'on fuzz':<10} {o.id}: expected violated, judged by bvverify fuzz only ({o.status.value} on "
              f"check's simulated motions): {o.expectation.reason}" for o in unjudged if o.expectation is not None]
    return tail, lines


def render_report(report: CheckReport, verbose: bool = False) -> str:
    lines = [f"bvverify check {report.spec}: vehicle {report.vehicle}, {len(report.obligations)} obligations"]
    kind = None
    for o in report.obligations:
        if o.kind != kind:
            kind = o.kind
            lines.append(f"{kind}:")
        lines.extend(render_obligation(o, verbose))
    if report.causes:
        explained = sum(len(c.explains) for c in report.causes)
        lines.append(f"causes: {explained} of the {report.count(Status.VIOLATED)} violations have a cause found on "
                     f"one line (verifier/obligations/diagnose.py; a hint where to look, found by search):")
        for cause in report.causes:
            lines.append(f"  at {cause.span}: {cause.text()}")
            lines.append(f"    explains {', '.join(cause.explains)}")
    tail, expectation_lines = _expectation_summary(report)
    held = f"{report.count(Status.HOLDS)} hold{'s' if report.count(Status.HOLDS) == 1 else ''}, "
    lines.append(f"summary: {report.count(Status.PROVED)} proved, {held}{report.count(Status.VIOLATED)} violated, "
                 f"{report.count(Status.UNKNOWN)} unknown{tail}")
    lines.extend(expectation_lines)
    simulated = len({m["motion"] for o in report.obligations if o.kind == "behaviour"
                     for m in _list((o.details or {}).get("motions")) if isinstance(m, dict)})
    sampled = sum(int(runs) for o in report.obligations if o.kind == "statistical"
                  for runs in [(o.details or {}).get("runs")] if isinstance(runs, int))
    for evidence, counts in report.by_evidence().items():
        unbounded = sum(1 for o in report.obligations if o.kind == "headon" and o.status is Status.PROVED
                        and (o.details or {}).get("extent") == "unbounded")
        what = EVIDENCE_TEXT[evidence] + (f", {simulated} motion(s)" if evidence == "simulation" else
                                          f", {sampled} sampled run(s)" if evidence == "statistical" else
                                          f", {unbounded} of them unbounded" if evidence == "headon" and counts["proved"]
                                          else "")
        expected = f", {counts['expected']} expected" if counts["expected"] else ""
        passed = (f"{counts['holds']} hold{'s' if counts['holds'] == 1 else ''}" if evidence in ("simulation", "statistical")
                  else f"{counts['proved']} proved")
        lines.append(f"  {evidence:<10} {passed}, {counts['violated']} violated, "
                     f"{counts['unknown']} unknown{expected} -- {what}")
    if report.by_evidence().get("simulation"):
        lines.append("  fuzzing    not run by check -- bvverify fuzz SPEC searches mate motions beyond the simulated ones")
    if not verbose and any(o.counterexample for o in report.obligations if o.status is Status.VIOLATED):
        lines.append("(run with -v to see each counterexample step by step)")
    return "\n".join(lines) + "\n"
