"""Counterexamples and messages a person can read, shared by both engines (no solver here).

The SMT engine (:mod:`verifier.checks`) and the enumeration engine (:mod:`verifier.enumerate_checks`)
decide verdicts differently but explain them the same way: a counterexample is a run of the
concrete interpreter (:mod:`verifier.semantics`) on the failing window, shown step by step.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from verifier import logic
from verifier import model as m
from verifier.semantics import CompiledCircuit, Run, output_values, simulate
from verifier.stimulus import Track, scenario_inputs
from verifier.notation import output_vector_of
from verifier.results import Kind, Obligation, Status

__all__ = ["describe_run", "levels", "output_vector", "scenario_run", "scenario_vector", "trace_back", "why_not"]


def describe_run(vehicle: m.Vehicle, run: Run, track: Sequence[tuple[str | None, int]] | None = None) -> dict[str, Any]:
    """A run as a counterexample a person can read: per step the mate, inputs, potentials, spikes."""
    neurons = [n.id for n in vehicle.circuit.neurons]
    steps = []
    for k in range(run.window):
        step: dict[str, Any] = {"t": k + 1}
        if track is not None and k < len(track):
            sector, proximity = track[k]
            step["mate"] = {"sector": sector, "proximity": proximity} if sector else None
        step["inputs"] = {s: run.inputs[s][k] for s in run.inputs}
        step["potentials"] = {n: run.potentials[n][k] for n in neurons}
        step["residuals"] = {n: run.residuals[n][k] for n in neurons}
        step["spikes"] = [n for n in neurons if run.spikes[n][k]]
        steps.append(step)
    values = logic.output_map(vehicle.circuit.outputs, output_values(vehicle.circuit, run))
    holding = [c.id for c in logic.holding_cases(vehicle.actuation, values)]
    selected = [str(c.action) for c in logic.select(vehicle.actuation, values)]
    final = run.final  # a property that builds a dict: once, not once per neuron
    return {
        "steps": steps,
        "final": {n: final[n] for n in neurons},
        "outputs": values,
        "guards_holding": holding,
        "selected": selected,
    }


def output_vector(values: Mapping[str, bool], outputs: Sequence[str]) -> str:
    """Output-neuron truth values as a bit string in ``outputs`` order, e.g. ``1001``."""
    return output_vector_of(values, outputs)


def why_not(vehicle: m.Vehicle, cex: Mapping[str, Any], case: m.Case | None, action: m.WheelAction) -> str:
    """Why the run ``cex`` does not select exactly ``action`` (``case`` is the case producing it, if any)."""
    vector = output_vector(cex["outputs"], vehicle.circuit.outputs)
    if case is None:
        return f"no case of the logic produces {action}"
    if len(cex["selected"]) > 1:
        return f"outputs {vector} make {' and '.join(cex['guards_holding'])} hold at once (ambiguous)"
    if not cex["selected"]:
        return f"outputs {vector} satisfy no guard and there is no otherwise case"
    return f"outputs {vector} select {cex['selected'][0]}"


def levels(track: Track) -> str:
    """The proximity levels of a track's in-view steps, e.g. ``3 2 1``."""
    return " ".join(str(level) for sector, level in track if sector is not None)


def scenario_run(vehicle: m.Vehicle, compiled: CompiledCircuit, scenario: m.Scenario) -> Run:
    """The interpreter's run on a scenario's own track."""
    assert vehicle.stimulus is not None
    values = scenario_inputs(vehicle.stimulus, vehicle.circuit, scenario.motion)
    return simulate(compiled, values, vehicle.stimulus.window)


def scenario_vector(vehicle: m.Vehicle, compiled: CompiledCircuit, scenario: m.Scenario) -> str:
    """The output vector (:func:`output_vector`) of a scenario's run."""
    run = scenario_run(vehicle, compiled, scenario)
    values = logic.output_map(vehicle.circuit.outputs, output_values(vehicle.circuit, run))
    return output_vector(values, vehicle.circuit.outputs)


def trace_back(vehicle: m.Vehicle, compiled: CompiledCircuit, a: m.Scenario, b: m.Scenario) -> dict[str, Any]:
    """Two scenarios with the same outputs: the first phase that tells them apart, and what must change."""
    run_a, run_b = scenario_run(vehicle, compiled, a), scenario_run(vehicle, compiled, b)
    outputs = set(vehicle.circuit.outputs)
    inner = [n.id for n in vehicle.circuit.neurons if n.id not in outputs]
    final_a, final_b = run_a.final, run_b.final
    final_diff = [n for n in inner if final_a[n] != final_b[n]]
    spike_diff = [n for n in inner if run_a.spikes[n] != run_b.spikes[n]]
    input_diff = [s for s in run_a.inputs if run_a.inputs[s] != run_b.inputs[s]]
    if spike_diff:
        phase = "partition realization (the synapses into the output neurons)"
        verdict = (f"neurons {', '.join(spike_diff)} spike differently in the two scenarios but no output "
                   f"neuron separates them: the output layer of the circuit must change")
    elif final_diff:
        phase = "partition realization (the circuit)"
        verdict = (f"neurons {', '.join(final_diff)} differ only in their final potential, which the outputs "
                   "cannot see (only spikes travel): the circuit must change")
    elif input_diff:
        phase = "partition realization (the circuit)"
        verdict = f"the sensors ({', '.join(input_diff)}) tell them apart but no neuron does: the circuit must change"
    else:
        phase = "behaviour partitioning (the perception model)"
        verdict = "even the sensor inputs are identical: the perception (stimulus model) must change"
    values = logic.output_map(vehicle.circuit.outputs, output_values(vehicle.circuit, run_a))
    return {"scenarios": [a.id, b.id], "actions": [str(a.action), str(b.action)],
            "outputs": output_vector(values, vehicle.circuit.outputs), "phase": phase, "verdict": verdict,
            "differing_neurons": final_diff, "differing_spikes": spike_diff, "differing_inputs": input_diff}


def coverage_obligation(vehicle: m.Vehicle, exercised: Mapping[str, list[str]],
                        undecided: Sequence[tuple[str, str]] = ()) -> Obligation:
    """The ``coverage`` verdict from which scenarios select each case (``exercised``: case id -> scenario
    ids), shared by both engines.  ``undecided``: ``(scenario, case)`` pairs the engine could not decide;
    a case counted dead is certain only if none of its pairs is undecided, else the verdict is unknown."""
    oid, span = "coverage", vehicle.actuation.span
    dead = [c.id for c in vehicle.actuation.cases if c.guard is not None and not exercised[c.id]]
    default = logic.otherwise_case(vehicle.actuation)
    note = ""
    if default is not None:
        if exercised[default.id]:
            note = f"; otherwise {default.action} is exercised by {', '.join(exercised[default.id])}"
        else:
            note = f"; otherwise {default.action} is exercised by no scenario (it is the default, not required)"
    details = {"exercised": dict(exercised)}
    if undecided:
        open_cases = {case for _, case in undecided}
        dead = [c for c in dead if c not in open_cases]
        if not dead:
            text = ", ".join(f"{scenario} selects {case}?" for scenario, case in undecided)
            return Obligation(oid, Kind.COVERAGE, "actuation", Status.UNKNOWN, "no verdict: undecided queries: " + text,
                              None, span, details=details)
    if dead:
        return Obligation(oid, Kind.COVERAGE, "actuation", Status.VIOLATED,
                          f"dead cases, selected by no scenario: {', '.join(dead)}" + note,
                          {"dead": dead, "exercised": dict(exercised)}, span, details=details)
    return Obligation(oid, Kind.COVERAGE, "actuation", Status.PROVED,
                      "every guarded case is selected by some scenario" + note, None, span, details=details)
