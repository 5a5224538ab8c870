"""Everything a report shows, computed once as JSON-ready values (no files, no rendering).

The renderers (:mod:`verifier.report.html`, :mod:`verifier.report.markdown`) and
``report.json`` all read the same :func:`build_data` result, so the three files can
never disagree.  Expensive parts have size limits (:data:`REPORT_LIMITS`); a part skipped for
its size is listed in ``data["skipped"]`` with the reason, and the report says so.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from verifier.concrete import logic
from verifier import model as m
from verifier.results import EVIDENCE_TEXT, KIND_ORDER, CheckReport, Status
from verifier.concrete.semantics import CompiledCircuit, Run, compile_circuit, output_values, run_circuit
from verifier.concrete.stimulus import Position, mate_track, positions, scenario_inputs
from verifier.obligations.trace import partition_members
from verifier.notation import output_vector

REPORT_LIMITS: dict[str, int] = {
    # Reachability enumerates every input the stimulus model allows: (1 + sectors * max_intensity) ** window
    # runs of the interpreter.  Above this many runs (or the neuron-step budget below) it is "not computed".
    "reachability_runs": 100_000,
    # ... and above this many neuron-steps in total (runs * neurons * window): about 2 s of interpreter time
    # (measured 0.7 us per neuron-step on the development machine).
    "reachability_neuron_steps": 3_000_000,
    # The truth table has 2 ** outputs rows.
    "truth_table_outputs": 10,
    # graphviz layouts of bigger graphs take long and are unreadable; they are skipped.
    "circuit_diagram_nodes": 150,
    "circuit_diagram_synapses": 600,
    "trace_diagram_nodes": 200,
    # Spike rasters: one row per sensor and neuron.
    "raster_rows": 400,
    # Counterexample step tables: one column per neuron.
    "counterexample_neurons": 60,
}


def loc(span: m.Span | None) -> str | None:
    return str(span) if span else None


# Summary -------------------------------------------------------------------------------------------


def fuzz_evidence(document: dict[str, Any] | None) -> dict[str, Any] | None:
    """The third kind of evidence, from a ``bvverify fuzz --json`` document: per property, the examples
    drawn, exercised, passed, failed and beyond the body (None: fuzzing was not part of this report)."""
    if document is None:
        return None
    keys = ("property", "status", "examples", "exercised", "passed", "failed", "beyond_body", "weakly_tested",
            "expectation")
    spec = document.get("spec")
    return {"seed": document.get("seed"), "examples_per_property": document.get("examples_per_property"),
            "properties": [{**{k: p.get(k) for k in keys}, "failure": _fuzz_failure(spec, p.get("failure"))}
                           for p in document.get("properties", [])]}


def fuzz_findings(fuzz: dict[str, Any] | None) -> list[str]:
    """What a ``fuzz --json`` document found that is no pass, in words: a failure (status ``failed``), an expected
    finding no longer found (``stale``), a property no example exercised (``not exercised``)."""
    properties = (fuzz or {}).get("properties", [])
    named = {status: [p["property"] for p in properties if p.get("status") == status]
             for status in ("failed", "stale", "not exercised")}
    found = []
    if named["failed"]:
        found.append(f"fuzzing found {'a failure' if len(named['failed']) == 1 else 'failures'} of "
                     f"{', '.join(named['failed'])}")
    if named["stale"]:
        found.append(f"fuzzing no longer finds the expected finding of {', '.join(named['stale'])} (stale)")
    if named["not exercised"]:
        found.append(f"fuzzing exercised {', '.join(named['not exercised'])} with no example (not a pass)")
    return found


def with_fuzz(base: dict[str, Any], fuzz: dict[str, Any] | None) -> dict[str, Any]:
    """The summary with the fuzz evidence beside it, its headline saying what fuzzing found that is no pass
    (:func:`fuzz_findings`), whatever check's own exit code: a green "nothing is violated" above a fuzzed
    counterexample would be read as a pass.  ``fuzz_failed``: the failed and stale properties; ``fuzz_idle``: those
    no example exercised."""
    properties = (fuzz or {}).get("properties", [])
    found = "; ".join(fuzz_findings(fuzz))
    verdict = base["verdict"]
    if found:
        verdict = {0: f"no obligation is violated, but {found}", 1: f"{verdict}; {found}",
                   3: f"no obligation is violated and some are unknown (not a pass); {found}"}[base["exit_code"]]
    return {**base, "verdict": verdict, "fuzz": fuzz,
            "fuzz_failed": [p["property"] for p in properties if p.get("status") in ("failed", "stale")],
            "fuzz_idle": [p["property"] for p in properties if p.get("status") == "not exercised"]}


def _fuzz_failure(spec: object, failure: object) -> dict[str, Any] | None:
    """A fuzzed failure as the report shows it: its message and figure, the motion (shrunk unless the search
    kept going), and the command that replays it (``None`` when the motion was not saved to a file)."""
    if not isinstance(failure, dict):
        return None
    saved = failure.get("saved")
    replay = (f"bvverify sim {spec} --mate {saved} -o replay/" if isinstance(saved, str) and isinstance(spec, str)
              else None)
    return {"message": failure.get("message"), "figure": failure.get("figure"), "motion": failure.get("motion"),
            "shrunk": failure.get("shrunk", True), "saved": saved, "replay": replay}


FUZZ_STATUS_TEXT = {"expected": " -- expected finding found again (the spec's expect line)",
                    "not exercised": " -- exercised by no example: not a pass",
                    "stale": " -- STALE expectation: the expected finding was not found by this run",
                    "counterexample": " -- failures under edge-seeking search of a statistical guarantee: they refute "
                                      "nothing unless the estimate over the declared distribution falls below P "
                                      "(check's statistical obligation decides)"}
"""What the evidence table adds for a fuzzed property with an expected finding or a statistical guarantee
(``fuzz --json`` status)."""


def summary(report: CheckReport) -> dict[str, Any]:
    by_kind: dict[str, dict[str, int]] = {}
    kinds = [k for k in KIND_ORDER if any(o.kind == k for o in report.obligations)]
    kinds += sorted({o.kind for o in report.obligations} - set(kinds))
    for kind in kinds:
        group = [o for o in report.obligations if o.kind == kind]
        by_kind[kind] = {s.value: sum(1 for o in group if o.status is s)
                         for s in (Status.PROVED, Status.HOLDS, Status.VIOLATED, Status.UNKNOWN, Status.EXPECTED)}
    expected = report.expected()
    nothing = ("nothing is violated" if report.by_evidence().get("simulation") else "every obligation is proved")
    if expected:
        nothing = (f"nothing is violated but the {len(expected)} expected finding{'' if len(expected) == 1 else 's'} "
                   "the spec declares, still as stated")
    return {
        "counts": {s.value: report.count(s) for s in (Status.PROVED, Status.HOLDS, Status.VIOLATED, Status.UNKNOWN,
                                                       Status.EXPECTED)},
        "total": len(report.obligations),
        "exit_code": report.exit_code,
        "verdict": {0: nothing,
                    1: "some obligations are violated",
                    3: "nothing is violated, but some obligations are unknown (not a pass)"}[report.exit_code],
        "evidence": [{"kind": kind, "meaning": EVIDENCE_TEXT[kind], **counts}
                     for kind, counts in report.by_evidence().items()],
        "by_kind": by_kind,
        "holds": [{"id": o.id, "status": o.status.value, "message": o.message}
                  for o in report.obligations if o.status.passed],
        "fails": [{"id": o.id, "status": o.status.value, "message": o.message, "location": loc(o.span)}
                  for o in report.obligations if not o.status.passed and o.status is not Status.EXPECTED],
        # expected findings the spec declares (expect violated ...): still found, or judged by fuzz only
        "expected": [{"id": o.id, "status": o.status.value, "reason": o.expectation.reason,
                      "scopes": list(o.expectation.scopes), "declared": loc(o.expectation.span),
                      "judged_here": o.expectation.judged_by("check")}
                     for o in report.obligations if o.expectation is not None],
    }


# The four phases (Fig. 1) and the circuit (Fig. 2) --------------------------------------------------


def guard_text(case: m.Case) -> str:
    return "otherwise" if case.guard is None else logic.render(case.guard)


def process(vehicle: m.Vehicle) -> dict[str, Any]:
    """The paper's Fig. 1: behaviour -> partitions -> circuit -> actuation, with every item."""
    c = vehicle.circuit
    return {
        "behaviour": {
            "requirements": [{"id": r.id, "text": " ".join(r.text.split())} for r in vehicle.requirements],
            "scenarios": [{"id": s.id, "motion": f"{s.motion.horizontal.value} {s.motion.depth.value}",
                           "action": str(s.action), "exercises": list(s.requirements)} for s in vehicle.scenarios],
            "situations": [{"id": q.id, "window": q.pattern(), "action": str(q.action), "exercises": list(q.requirements)}
                           for q in vehicle.situations],
        },
        "partitions": [{"id": p.id, "within": p.parent, "realizes": list(p.requirements),
                        "neurons": [n.id for n in c.neurons if n.partition == p.id]} for p in vehicle.partitions],
        "circuit": {
            "sensors": [{"id": s.id, "kind": s.kind.value, "sector": s.sector} for s in c.sensors],
            "neurons": [{"id": n.id, "partition": n.partition, "threshold": n.threshold} for n in c.neurons],
            "synapses": [{"source": s.source, "target": s.target, "kind": s.kind.value, "weight": s.weight,
                          "delay": s.delay} for s in c.synapses],
            "outputs": list(c.outputs),
            "readout": c.readout,
        },
        "actuation": {
            "mode": vehicle.actuation.mode.value,
            "cases": [{"action": str(k.action), "guard": guard_text(k), "traces": list(k.requirements)}
                      for k in vehicle.actuation.cases],
        },
    }


# Traceability matrix -----------------------------------------------------------------------------


def traceability(vehicle: m.Vehicle) -> dict[str, Any]:
    """Requirements x partitions x neurons x cases x scenarios; empty cells the trace rules need are gaps."""
    order = {n.id: i for i, n in enumerate(vehicle.circuit.neurons)}
    from verifier.obligations.trace import trace_rules

    rules = {rule.id: rule for rule in trace_rules(vehicle)}  # the rules themselves live in verifier.obligations.trace
    rows = []
    for r in vehicle.requirements:
        partitions = [p.id for p in vehicle.partitions if r.id in p.requirements]
        neurons: set[str] = set()
        for p in partitions:
            neurons |= partition_members(vehicle, p)
        cases = [c.id for c in vehicle.actuation.cases if r.id in c.requirements]
        scenarios = [s.id for s in vehicle.exercisers() if r.id in s.requirements]
        gaps = []
        if r.id in rules["requirements-realized"].offenders:
            gaps.append("partitions")
        if partitions and not neurons:
            gaps.append("neurons")
        if r.id in rules["requirements-exercised"].offenders:
            gaps += ["cases", "scenarios"]
        rows.append({"requirement": r.id, "partitions": partitions,
                     "neurons": sorted(neurons, key=lambda n: order[n]), "cases": cases,
                     "scenarios": scenarios, "gaps": gaps})
    per_requirement = ("requirements-realized", "requirements-exercised")  # shown as the rows' gaps
    unlinked = {rule.fails: list(rule.offenders) for rule in rules.values() if rule.id not in per_requirement}
    return {"columns": ["requirement", "partitions", "neurons", "cases", "scenarios"], "rows": rows,
            "unlinked": unlinked,
            "gap_count": sum(len(r["gaps"]) for r in rows) + sum(len(v) for v in unlinked.values())}


# Simulation of the scenarios -----------------------------------------------------------------------


def compiled_circuit(vehicle: m.Vehicle) -> tuple[CompiledCircuit | None, str | None]:
    try:
        return compile_circuit(vehicle.circuit), None
    except ValueError as error:
        return None, f"the circuit cannot be simulated: {error}"


def scenario_runs(vehicle: m.Vehicle, compiled: CompiledCircuit | None) -> dict[str, Run]:
    if compiled is None or vehicle.stimulus is None:
        return {}
    stimulus = vehicle.stimulus
    return {s.id: run_circuit(compiled, scenario_inputs(stimulus, vehicle.circuit, s.motion), stimulus.window)
            for s in vehicle.scenarios}


def state_of(vehicle: m.Vehicle, run: Run) -> str:
    return output_vector(output_values(vehicle.circuit, run))


def positions_text(track: Sequence[Position]) -> str:
    return " ".join(f"{s}@{p}" if s else "-" for s, p in track)


def scenarios_section(vehicle: m.Vehicle, runs: dict[str, Run], report: CheckReport | None = None) -> list[dict[str, Any]]:
    """Each scenario's run, with the violated obligations about it (``failing``: the rasters mark them)."""
    failing: dict[str, list[str]] = {}
    for o in report.obligations if report is not None else ():
        if o.status is Status.VIOLATED and o.kind in ("table", "action", "perception"):
            failing.setdefault(o.subject, []).append(o.id)
    result = []
    neurons = [n.id for n in vehicle.circuit.neurons]
    for s in vehicle.scenarios:
        run = runs.get(s.id)
        if run is None:
            continue
        assert vehicle.stimulus is not None
        values = logic.output_map(vehicle.circuit.outputs, output_values(vehicle.circuit, run))
        final = run.final  # a dict made on each read: once, not once per neuron (57 s at 10,000 neurons, issue 30)
        result.append({
            "scenario": s.id,
            "motion": f"{s.motion.horizontal.value} {s.motion.depth.value}",
            "intended": str(s.action),
            "track": positions_text(mate_track(vehicle.stimulus, s.motion)),
            "inputs": {k: list(v) for k, v in run.inputs.items()},
            "potentials": {n: list(run.potentials[n]) for n in neurons},
            "spikes": {n: [t + 1 for t, x in enumerate(run.spikes[n]) if x] for n in neurons},
            "final": {n: final[n] for n in neurons},
            "outputs": state_of(vehicle, run),
            "guards_holding": [c.id for c in logic.holding_cases(vehicle.actuation, values)],
            "selected": [str(c.action) for c in logic.select(vehicle.actuation, values)],
            "failing": failing.get(s.id, []),
        })
    return result


# Table 1 published vs computed ------------------------------------------------------------------------


def tables(vehicle: m.Vehicle, runs: dict[str, Run]) -> list[dict[str, Any]]:
    result = []
    for table in vehicle.tables:
        rows: list[dict[str, Any]] = []
        for row in table.rows:
            run = runs.get(row.scenario)
            final = run.final if run is not None else None
            cells: list[dict[str, Any]] = []
            for cell in row.cells:
                computed = final[cell.column] if final is not None else None
                cells.append({"column": cell.column, "published": cell.value, "blank": cell.blank,
                              "computed": computed, "match": None if computed is None else computed == cell.value,
                              "location": loc(cell.span)})
            for aggregate, cell in zip(table.aggregates, row.aggregates):
                computed = aggregate.value(table.columns, final) if final is not None else None
                cells.append({"column": aggregate.id, "aggregate": True, "published": cell.value, "blank": cell.blank,
                              "computed": computed, "match": None if computed is None else computed == cell.value,
                              "location": loc(cell.span)})
            rows.append({"scenario": row.scenario, "cells": cells,
                         "mismatches": sum(1 for c in cells if c["match"] is False)})
        result.append({"id": table.id, "title": table.title,
                       "columns": list(table.columns) + [a.id for a in table.aggregates],
                       "aggregates": [{"id": a.id, "meaning": a.meaning, "function": a.function,
                                       "columns": list(a.columns) or "all"} for a in table.aggregates],
                       "rows": rows, "computed": bool(runs),
                       "mismatches": sum(r["mismatches"] for r in rows)})
    return result


# Truth table and reachability ----------------------------------------------------------------------------


def reachability(vehicle: m.Vehicle, compiled: CompiledCircuit | None) -> dict[str, Any]:
    """Every output state some allowed input reaches, by enumerating all inputs (when that is small)."""
    stimulus = vehicle.stimulus
    if stimulus is None:
        return {"computed": False, "reason": "the spec has no stimulus model"}
    if compiled is None:
        return {"computed": False, "reason": "the circuit cannot be simulated"}
    choices = positions(stimulus)
    runs = len(choices) ** stimulus.window
    work = runs * max(1, len(vehicle.circuit.neurons)) * stimulus.window
    if runs > REPORT_LIMITS["reachability_runs"] or work > REPORT_LIMITS["reachability_neuron_steps"]:
        return {"computed": False, "runs": runs,
                "reason": f"{len(choices)}^{stimulus.window} = {runs} inputs x {len(vehicle.circuit.neurons)} neurons is "
                          f"above the limit ({REPORT_LIMITS['reachability_runs']} inputs, "
                          f"{REPORT_LIMITS['reachability_neuron_steps']} neuron-steps); the SMT obligations "
                          f"(determinism, realizability) still cover every input"}
    from verifier.concrete import batched as en

    # every window, batched through the numpy form of the semantics (the interpreter's twin, agreement-tested)
    witnesses: dict[str, str] = {}
    counts: dict[str, int] = {}
    for state_bits, count, first in en.state_counts(en.compile_batch(vehicle.circuit), stimulus):
        state = output_vector(state_bits)
        witnesses[state] = positions_text([choices[k] for k in first])
        counts[state] = count
    return {"computed": True, "runs": runs, "choices_per_step": len(choices),
            "states": {s: {"inputs": counts[s], "example": witnesses[s]} for s in sorted(witnesses)}}


def truth_table(vehicle: m.Vehicle, runs: dict[str, Run], reach: dict[str, Any]) -> dict[str, Any]:
    outputs = vehicle.circuit.outputs
    k = len(outputs)
    if k > REPORT_LIMITS["truth_table_outputs"]:
        return {"computed": False, "outputs": list(outputs),
                "reason": f"{k} outputs give 2^{k} rows, above the limit of 2^{REPORT_LIMITS['truth_table_outputs']}"}
    by_state: dict[str, list[str]] = {}
    for sid, run in runs.items():
        by_state.setdefault(state_of(vehicle, run), []).append(sid)
    reached = reach.get("states") if reach.get("computed") else None
    rows = []
    exclusive = vehicle.actuation.mode is m.ActuationMode.EXCLUSIVE
    for index in range(2 ** k):
        bits = format(index, f"0{k}b") if k else ""
        values = {o: b == "1" for o, b in zip(outputs, bits)}
        holding = [c.id for c in logic.holding_cases(vehicle.actuation, values)]
        selected = [str(c.action) for c in logic.select(vehicle.actuation, values)]
        rows.append({
            "state": bits,
            "values": {o: int(b) for o, b in zip(outputs, bits)},
            "guards_holding": holding,
            "selected": selected,
            "ambiguous": exclusive and len(holding) > 1,
            "undefined": not selected,
            "reachable": None if reached is None else bits in reached,
            "example_input": reached[bits]["example"] if reached is not None and bits in reached else None,
            "scenarios": by_state.get(bits, []),
        })
    return {"computed": True, "outputs": list(outputs), "mode": vehicle.actuation.mode.value,
            "guards": [{"action": str(c.action), "guard": guard_text(c)} for c in vehicle.actuation.cases],
            "rows": rows,
            "ambiguous": [r["state"] for r in rows if r["ambiguous"]],
            "ambiguous_reachable": [r["state"] for r in rows if r["ambiguous"] and r["reachable"]],
            "reachability": {k2: v for k2, v in reach.items() if k2 != "states"}}


# Everything --------------------------------------------------------------------------------------


def robustness(vehicle: m.Vehicle, compiled: CompiledCircuit | None) -> dict[str, Any]:
    """The heat map of ``check --robustness``: per class, the action selected at each mate speed of the
    spec's ``robust`` range (or the default range), and whether it is the intended one."""
    if compiled is None or vehicle.stimulus is None:
        return {"computed": False}
    from verifier.obligations.explain import robustness_table

    speeds, rows = robustness_table(vehicle, compiled)
    return {"computed": True, "claimed": vehicle.robust.text() if vehicle.robust is not None else None,
            "speeds": list(speeds),
            "rows": [{"scenario": s.id, "intended": str(s.action),
                      "cells": [{"action": c, "intended": c == str(s.action)} for c in cells]} for s, cells in rows]}


def build_data(vehicle: m.Vehicle, report: CheckReport, fuzz: dict[str, Any] | None = None) -> dict[str, Any]:
    """All the report shows, JSON-ready, in the report's section order (``fuzz``: a ``bvverify fuzz --json``
    document to show as the third kind of evidence)."""
    compiled, why = compiled_circuit(vehicle)
    runs = scenario_runs(vehicle, compiled)
    reach = reachability(vehicle, compiled)
    truth = truth_table(vehicle, runs, reach)
    skipped = []
    if why:
        skipped.append({"part": "simulation", "reason": why})
    if vehicle.stimulus is None:
        skipped.append({"part": "simulation", "reason": "the spec has no stimulus model: nothing is computed"})
    if not reach.get("computed"):
        skipped.append({"part": "reachability", "reason": reach["reason"]})
    if not truth.get("computed"):
        skipped.append({"part": "truth table", "reason": truth["reason"]})
    c = vehicle.circuit
    nodes, synapses = REPORT_LIMITS["circuit_diagram_nodes"], REPORT_LIMITS["circuit_diagram_synapses"]
    if len(c.neurons) + len(c.sensors) > nodes or len(c.synapses) > synapses:
        skipped.append({"part": "circuit diagram",
                        "reason": f"{len(c.sensors)} sensors + {len(c.neurons)} neurons, {len(c.synapses)} synapses: above "
                                  f"the limit ({nodes} nodes, {synapses} synapses) for a readable graphviz drawing"})
    trace_nodes = (len(vehicle.requirements) + len(vehicle.partitions) + len(c.sensors) + len(c.neurons)
                   + len(vehicle.actuation.cases) + len(vehicle.scenarios) + len(vehicle.situations) + len(vehicle.tables))
    if trace_nodes > REPORT_LIMITS["trace_diagram_nodes"]:
        skipped.append({"part": "traceability graph",
                        "reason": f"{trace_nodes} nodes, above the limit of {REPORT_LIMITS['trace_diagram_nodes']}; "
                                  "the matrix below still lists every link"})
    if len(c.neurons) + len(c.sensors) > REPORT_LIMITS["raster_rows"]:
        skipped.append({"part": "spike rasters",
                        "reason": f"{len(c.neurons) + len(c.sensors)} rows, above the limit of {REPORT_LIMITS['raster_rows']}"})
    if len(c.neurons) > REPORT_LIMITS["counterexample_neurons"]:
        skipped.append({"part": "counterexample step tables",
                        "reason": f"{len(c.neurons)} neurons, above the limit of {REPORT_LIMITS['counterexample_neurons']} "
                                  "columns; the steps are in report.json"})
    return {
        "summary": with_fuzz(summary(report), fuzz_evidence(fuzz)),
        "process": process(vehicle),
        "traceability": traceability(vehicle),
        "tables": tables(vehicle, runs),
        "truth_table": truth,
        "robustness": robustness(vehicle, compiled),
        "scenarios": scenarios_section(vehicle, runs, report),
        "notes": [{"id": n.id, "text": " ".join(n.text.split()), "location": loc(n.span)} for n in vehicle.notes],
        "window": vehicle.stimulus.window if vehicle.stimulus else None,
        "skipped": skipped,
        "limits": dict(REPORT_LIMITS),
    }


def skipped(data: dict[str, Any], part: str) -> str | None:
    """The reason ``part`` was skipped, or None when it is drawn."""
    return next((s["reason"] for s in data["skipped"] if s["part"] == part), None)
