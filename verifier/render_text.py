"""Terminal renderings of check results and counterexamples."""

from __future__ import annotations

from typing import Any

from verifier.results import EVIDENCE_TEXT, CheckReport, Obligation, Status

LABEL = {Status.PROVED: "proved", Status.VIOLATED: "VIOLATED", Status.UNKNOWN: "UNKNOWN"}


def render_behaviour_counterexample(cex: dict[str, Any], indent: str = "") -> list[str]:
    """A failed closed-loop contract in words: the motion, the episode, each broken guarantee with its
    figures (:func:`verifier.sim.contracts.evaluate`: speeds along the vehicle-mate line, said in words)."""
    lines = [f"{indent}contract {cex.get('contract', '?')} on the simulated motion {cex['motion']}"]
    if "from" in cex and "to" in cex:
        lines.append(f"{indent}{cex.get('kind', '')} episode {cex['from']:g}-{cex['to']:g} s "
                     f"({cex.get('ticks', '?')} ticks; closest {cex.get('min_distance', float('nan')):.3f} m)")
    for name, figures in zip(cex.get("guarantees", []), cex.get("figures", [])):
        lines.append(f"{indent}broken: {name}: {figures}")
    return lines


def unknown_note(o: Obligation) -> str:
    """Why an ``unknown`` has no verdict, in a sentence for the reports (the message has the details)."""
    if o.kind == "behaviour":
        if o.message.startswith("not exercised") or o.message.startswith("not shown on any simulated motion"):
            if "beyond the body" not in o.message:
                return "No verdict: the simulated motions never exercised the claim; this is not a pass."
        if "beyond the body" in o.message:
            return ("No verdict: the reference controller fails on this motion too, so the body cannot meet the "
                    "claim here; this is not a pass.")
        return "No verdict from the simulation; this is not a pass."
    return "No verdict (a solver limit was reached); this is not a pass."


def render_counterexample(cex: dict[str, Any], indent: str = "      ") -> list[str]:
    """A step-by-step table of a run: mate, sensor inputs, spikes and potentials (a closed-loop failure in words)."""
    lines: list[str] = []
    if "contract" in cex and "motion" in cex:
        return render_behaviour_counterexample(cex, indent)
    if "collisions" in cex:
        for c in cex["collisions"]:
            lines.append(f"{indent}{c['scenarios'][0]} vs {c['scenarios'][1]}: outputs {c['outputs']}; "
                         f"phase to change: {c['phase']}")
        for u in cex.get("unreachable", []):
            lines.append(f"{indent}{u['action']}: {u['reason']}")
        return lines
    if "orphans" in cex or "dead" in cex:
        return lines
    steps = cex.get("steps", [])
    if not steps:
        return lines
    sensors = list(steps[0]["inputs"])
    neurons = list(steps[0]["potentials"])
    header = f"{indent}{'t':>2}  {'mate':<6} " + " ".join(f"{s:>3}" for s in sensors) + "  | potential u (spike *)"
    lines.append(header)
    lines.append(f"{indent}{'':>2}  {'':<6} " + " ".join(" " * 3 for _ in sensors) + "  | " +
                 " ".join(f"{n:>3}" for n in neurons))
    for step in steps:
        mate = step.get("mate")
        where = f"{mate['sector']}@{mate['proximity']}" if mate else "-"
        cells = []
        for n in neurons:
            mark = "*" if n in step["spikes"] else " "
            cells.append(f"{step['potentials'][n]:>2}{mark}")
        lines.append(f"{indent}{step['t']:>2}  {where:<6} " + " ".join(f"{step['inputs'][s]:>3}" for s in sensors)
                     + "  | " + " ".join(cells))
    final = cex.get("final", {})
    lines.append(f"{indent}final potentials: " + " ".join(f"{n}={v}" for n, v in final.items()))
    outputs = cex.get("outputs", {})
    lines.append(f"{indent}outputs: " + " ".join(f"{n}={'1' if v else '0'}" for n, v in outputs.items())
                 + f"; guards holding: {', '.join(cex.get('guards_holding', [])) or 'none'}"
                 + f"; selected: {', '.join(cex.get('selected', [])) or 'nothing'}")
    for mismatch in cex.get("mismatches", []):
        lines.append(f"{indent}cell {mismatch['column']}: published {mismatch['published']}, "
                     f"computed {mismatch['computed']} ({mismatch['at']})")
    return lines


def render_obligation(o: Obligation, verbose: bool) -> list[str]:
    lines = [f"  {LABEL[o.status]:<9} {o.id:<30} {o.message}"]
    if o.status is not Status.PROVED and o.span is not None:
        lines.append(f"  {'':<9} {'':<30} at {o.span}")
    if verbose and o.counterexample is not None and o.status is Status.VIOLATED:
        lines.extend(render_counterexample(o.counterexample))
    return lines


def render_report(report: CheckReport, verbose: bool = False) -> str:
    lines = [f"bvverify check {report.spec}: vehicle {report.vehicle}, {len(report.obligations)} obligations"]
    kind = None
    for o in report.obligations:
        if o.kind != kind:
            kind = o.kind
            lines.append(f"{kind}:")
        lines.extend(render_obligation(o, verbose))
    lines.append(f"summary: {report.count(Status.PROVED)} proved, {report.count(Status.VIOLATED)} violated, "
                 f"{report.count(Status.UNKNOWN)} unknown")
    simulated = len({m["motion"] for o in report.obligations if o.kind == "behaviour"
                     for m in (o.details or {}).get("motions", [])})
    for evidence, counts in report.by_evidence().items():
        what = EVIDENCE_TEXT[evidence] + (f", {simulated} motion(s)" if evidence == "simulation" else "")
        lines.append(f"  {evidence:<10} {counts['proved']} proved, {counts['violated']} violated, "
                     f"{counts['unknown']} unknown -- {what}")
    if report.by_evidence().get("simulation"):
        lines.append("  fuzzing    not run by check -- bvverify fuzz SPEC searches mate motions beyond the simulated ones")
    if not verbose and any(o.counterexample for o in report.obligations if o.status is Status.VIOLATED):
        lines.append("(run with -v to see each counterexample step by step)")
    return "\n".join(lines) + "\n"
