"""Counterexamples and messages a person can read, shared by both engines (no solver here).

The SMT engine (:mod:`verifier.obligations.solver`) and the enumeration engine (:mod:`verifier.obligations.enumerated`)
decide verdicts differently but explain them the same way: a counterexample is a run of the
concrete interpreter (:mod:`verifier.concrete.semantics`) on the failing window, shown step by step.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from fractions import Fraction

from verifier.concrete import logic
from verifier import model as m
from verifier.counterexamples import (Collision, Collisions, DeadCases, IntentFailure, RobustFailure, Replay, RunStep,
                                      SpeedFailure, Unclassified, UnclassifiedKind)
from verifier.concrete.semantics import CompiledCircuit, output_values, run_circuit
from verifier.concrete.semantics import Run as SemanticRun
from verifier.concrete.stimulus import Track, scenario_inputs, sensor_inputs, speed_samples, speed_track
from verifier.notation import output_vector as _bits
from verifier.notation import output_vector_of, track_text
from verifier.records import record
from verifier.results import Kind, Obligation, Status, obligation_id

__all__ = ["MAX_FAILING_STATES", "FailingOutputs", "coverage_obligation", "demands_elsewhere", "describe_run", "levels",
           "overlap_message", "realizability_message", "scenario_run", "scenario_vector", "trace_back",
           "why_not", "intent_obligation", "exhaustive_obligation", "robust_obligation", "robustness_table",
           "DEFAULT_SPEEDS"]


def describe_run(vehicle: m.Vehicle, run: SemanticRun, track: Sequence[tuple[str | None, int]] | None = None) -> Replay:
    """A run as a counterexample a person can read: per step the mate, inputs, potentials, spikes."""
    neurons = [n.id for n in vehicle.circuit.neurons]
    steps = []
    for k in range(run.window):
        steps.append(RunStep(
            t=k + 1,
            mate=track[k] if track is not None and k < len(track) else None,
            inputs={s: run.inputs[s][k] for s in run.inputs},
            potentials={n: run.potentials[n][k] for n in neurons},
            residuals={n: run.residuals[n][k] for n in neurons},
            spikes=tuple(n for n in neurons if run.spikes[n][k])))
    values = logic.output_map(vehicle.circuit.outputs, output_values(vehicle.circuit, run))
    holding = tuple(c.id for c in logic.holding_cases(vehicle.actuation, values))
    selected = tuple(str(c.action) for c in logic.select(vehicle.actuation, values))
    final = run.final  # a property that builds a dict: once, not once per neuron
    return Replay(tuple(steps), {n: final[n] for n in neurons}, values, holding, selected)


def why_not(vehicle: m.Vehicle, run: Replay, case: m.Case | None, action: m.WheelAction) -> str:
    """Why ``run`` does not select exactly ``action`` (``case`` is the case producing it, if any)."""
    vector = output_vector_of(run.outputs, vehicle.circuit.outputs)
    if case is None:
        return f"no case of the logic produces {action}"
    if len(run.selected) > 1:
        return f"outputs {vector} make {' and '.join(run.guards_holding)} hold at once (ambiguous)"
    if not run.selected:
        return f"outputs {vector} satisfy no guard and there is no otherwise case"
    return f"outputs {vector} select {run.selected[0]}"


def overlap_message(vehicle: m.Vehicle, run: Replay, scenarios: Sequence[str]) -> str:
    """The ``determinism`` violation in words: the reachable output state of ``run`` and its guards."""
    vector = output_vector_of(run.outputs, vehicle.circuit.outputs)
    if len(run.guards_holding) > 1:
        message = (f"reachable output state {'/'.join(vehicle.circuit.outputs)} = {vector} satisfies "
                   f"{' and '.join(run.guards_holding)} at once")
    else:
        message = f"reachable output state {vector} satisfies no guard and there is no otherwise case"
    if scenarios:
        message += f"; Table 1 scenarios reaching it: {', '.join(scenarios)}"
    return message


def overlap_span(vehicle: m.Vehicle, run: Replay) -> m.Span | None:
    """Where a ``determinism`` violation is located: the line of the second case whose guard holds on the
    reachable state (the guard that overlaps an earlier one), or the actuation block when no guard holds
    and it has no ``otherwise`` (what is missing is a case)."""
    holding = [c for c in vehicle.actuation.cases if c.id in run.guards_holding]
    if len(holding) > 1 and holding[1].span is not None:
        return holding[1].span
    return vehicle.actuation.span


def realizability_message(found: Collisions, undecided: Sequence[str] = ()) -> str:
    """The ``realizability`` violation in words: each collision with its verdict, each unreachable action."""
    parts = [f"{c.scenarios[0]} and {c.scenarios[1]} need {c.actions[0]} and {c.actions[1]} but both "
             f"give outputs {c.outputs}; {c.verdict}" for c in found.collisions]
    parts += [f"{u.action} is unreachable: {u.reason}" for u in found.unreachable]
    if undecided:
        parts.append("not decided (solver limit): " + "; ".join(undecided))
    return "; ".join(parts)


MAX_FAILING_STATES = 16
"""At most this many output states of a violated intent's failing windows are collected (both engines);
beyond it none are reported."""


@record
class FailingOutputs:
    """Where a violated intent's failing windows land (both engines compute it; spec/SEMANTICS.md, *Locations
    at the cause*): each output state a failing window gives, in the order of their bit strings, with the first
    situation or other intent (spec order) needing another action on a window that gives it and its least such
    window (None when none does); empty when there are more than :data:`MAX_FAILING_STATES` states."""

    states: tuple[tuple[tuple[bool, ...], tuple[str, Track] | None], ...]

    def details(self) -> dict[str, object]:
        """JSON-ready: ``failing_outputs``, a list of ``{"outputs", "needed_otherwise"}`` (None, or the
        obligation and its window), or None when there were too many states to list."""
        if not self.states:
            return {"failing_outputs": None}
        return {"failing_outputs": [
            {"outputs": _bits(state), "needed_otherwise": None if shared is None else
             {"obligation": shared[0], "window": track_text(shared[1])}} for state, shared in self.states]}


def demands_elsewhere(vehicle: m.Vehicle, intent: m.Intent) -> list[tuple[str, m.Situation | m.Intent]]:
    """The patterns that need another action than ``intent``'s, in the order :class:`FailingOutputs` searches
    them: the situations, then the other intents, each in spec order, with their obligation ids."""
    return [*((obligation_id(Kind.SITUATION, q.id), q) for q in vehicle.situations if q.action != intent.action),
            *((obligation_id(Kind.INTENT, i.id), i) for i in vehicle.intents if i.id != intent.id and i.action != intent.action)]


def intent_obligation(vehicle: m.Vehicle, intent: m.Intent, failing: tuple[Replay, Track] | None,
                      matches_any: bool = True, answer: FailingOutputs | None = None) -> Obligation:
    """The ``intent/I`` verdict, shared by both engines: proved, violated on the least ``failing`` window
    (its replayed run and track, and where the failing windows land: ``answer``, None if undecided), or
    violated because the pattern matches no window at all."""
    oid, span = obligation_id(Kind.INTENT, intent.id), intent.span
    details: dict[str, object] = {"pattern": intent.pattern(), **(answer.details() if answer is not None else {})}
    if not matches_any:
        return Obligation(id=oid, kind=Kind.INTENT, subject=intent.id, status=Status.VIOLATED,
                          message=f"{intent.windows()}: no window of the input domain is one of them, so the intent would "
                          "hold of nothing", span=span, requirements=intent.requirements, details=details)
    if failing is None:
        return Obligation(id=oid, kind=Kind.INTENT, subject=intent.id, status=Status.PROVED,
                          message=f"{intent.windows()} yield exactly {intent.action}",
                          span=span, requirements=intent.requirements, details=details)
    run, track = failing
    case = _case(vehicle, intent.action)
    return Obligation(id=oid, kind=Kind.INTENT, subject=intent.id, status=Status.VIOLATED,
                      message=f"{intent.windows()} should yield {intent.action}, but on {track_text(track)} "
                      f"{why_not(vehicle, run, case, intent.action)}", counterexample=IntentFailure(run, intent.id,
                                                                                                    str(intent.action)),
                      span=span, requirements=intent.requirements, details=details)


def robust_obligation(vehicle: m.Vehicle, scenario: m.Scenario,
                      failing: Sequence[tuple[tuple[Fraction, Fraction], Track, Replay]]) -> Obligation:
    """The ``robust/S`` verdict, shared by both engines, from the failing speed intervals (each with its
    track and replayed run), in increasing speed; none: proved over the declared range."""
    claim = vehicle.robust
    assert claim is not None
    oid = obligation_id(Kind.ROBUST, scenario.id)
    name = f"{scenario.motion.horizontal.value} {scenario.motion.depth.value}"
    if not failing:
        return Obligation(id=oid, kind=Kind.ROBUST, subject=scenario.id, status=Status.PROVED,
                          message=f"a {name} crossing at any speed in {claim.text()} sectors per step yields exactly "
                          f"{scenario.action}", span=claim.span, requirements=scenario.requirements)
    rows = tuple(SpeedFailure(_speeds(low, high), track_text(track), run.selected)
                 for (low, high), track, run in failing)
    case = _case(vehicle, scenario.action)
    text = "; ".join(f"at {r.speeds} ({r.window}) {why_not(vehicle, run, case, scenario.action)}"
                     for r, (_, _, run) in zip(rows, failing))
    return Obligation(id=oid, kind=Kind.ROBUST, subject=scenario.id, status=Status.VIOLATED,
                      message=f"a {name} crossing at speeds {claim.text()} should yield {scenario.action}, but not {text}",
                      counterexample=RobustFailure(failing[0][2], scenario.id, str(scenario.action), rows), span=claim.span,
                      requirements=scenario.requirements)


def _case(vehicle: m.Vehicle, action: m.WheelAction) -> m.Case | None:
    return next((c for c in vehicle.actuation.cases if c.action == action), None)


def _speeds(low: Fraction, high: Fraction) -> str:
    """An interval of :func:`verifier.concrete.stimulus.speed_samples` in words: ``1/3 up to 1/2`` (the upper end
    excluded), or one speed."""
    first, last = m.RobustClaim(low, high).text().split(" .. ")
    return first if low == high else f"{first} up to {last}"


DEFAULT_SPEEDS = (Fraction(1, 3), Fraction(2))
"""The speed range ``check --robustness`` tabulates when the spec claims none."""


def robustness_table(vehicle: m.Vehicle, compiled: CompiledCircuit) -> tuple[tuple[str, ...],
                                                                              tuple[tuple[m.Scenario, tuple[str, ...]], ...]]:
    """Per scenario, the action the logic selects on its class's track at each distinct speed of the spec's
    ``robust`` range (or :data:`DEFAULT_SPEEDS`): the speed intervals in words, and per scenario one entry
    per interval (``ambiguous`` or ``none`` when not exactly one action)."""
    assert vehicle.stimulus is not None
    low, high = (vehicle.robust.low, vehicle.robust.high) if vehicle.robust is not None else DEFAULT_SPEEDS
    samples = speed_samples(vehicle.stimulus, low, high)
    rows = []
    for scenario in vehicle.scenarios:
        cells = []
        for first, _ in samples:
            track = speed_track(vehicle.stimulus, scenario.motion, first)
            run = run_circuit(compiled, sensor_inputs(vehicle.stimulus, vehicle.circuit, track), vehicle.stimulus.window)
            selected = logic.select(vehicle.actuation, logic.output_map(vehicle.circuit.outputs,
                                                                        output_values(vehicle.circuit, run)))
            cells.append(str(selected[0].action) if len(selected) == 1 else "ambiguous" if selected else "none")
        rows.append((scenario, tuple(cells)))
    return tuple(_speeds(a, b) for a, b in samples), tuple(rows)


def exhaustive_obligation(vehicle: m.Vehicle, kinds: Sequence[UnclassifiedKind], in_view_windows: int | None) -> Obligation:
    """The ``exhaustive`` verdict, shared by both engines: proved when no kind has a window, else violated
    with each kind's count (None: not counted) and least example."""
    assert vehicle.exhaustive is not None
    span = vehicle.exhaustive.span
    if not kinds:
        return Obligation(id="exhaustive", kind=Kind.EXHAUSTIVE, subject="behaviour", status=Status.PROVED,
                          message="every window with the mate in view is of one of the six classes (general meaning), or "
                          f"matched by one of {len(vehicle.intents)} intent(s) or {len(vehicle.situations)} "
                          "situation(s)", span=span)
    counted = all(k.count is not None for k in kinds)
    listing = "; ".join(f"{k.kind}: {k.count if k.count is not None else 'some'} (e.g. {k.example})" for k in kinds)
    head = (f"{sum(k.count or 0 for k in kinds)} of the {in_view_windows} windows with the mate in view are of no "
            "class, intent or situation" if counted and in_view_windows is not None else
            "some windows with the mate in view are of no class, intent or situation")
    return Obligation(id="exhaustive", kind=Kind.EXHAUSTIVE, subject="behaviour", status=Status.VIOLATED, message=f"{head}: {listing}",
                      counterexample=Unclassified(tuple(kinds), in_view_windows if counted else None), span=span)


def levels(track: Track) -> str:
    """The proximity levels of a track's in-view steps, e.g. ``3 2 1``."""
    return " ".join(str(level) for sector, level in track if sector is not None)


def scenario_run(vehicle: m.Vehicle, compiled: CompiledCircuit, scenario: m.Scenario) -> SemanticRun:
    """The interpreter's run on a scenario's own track."""
    assert vehicle.stimulus is not None
    values = scenario_inputs(vehicle.stimulus, vehicle.circuit, scenario.motion)
    return run_circuit(compiled, values, vehicle.stimulus.window)


def scenario_vector(vehicle: m.Vehicle, compiled: CompiledCircuit, scenario: m.Scenario) -> str:
    """The output vector (:func:`output_vector`) of a scenario's run."""
    run = scenario_run(vehicle, compiled, scenario)
    values = logic.output_map(vehicle.circuit.outputs, output_values(vehicle.circuit, run))
    return output_vector_of(values, vehicle.circuit.outputs)


def trace_back(vehicle: m.Vehicle, compiled: CompiledCircuit, a: m.Scenario, b: m.Scenario) -> Collision:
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
    return Collision((a.id, b.id), (str(a.action), str(b.action)), output_vector_of(values, vehicle.circuit.outputs),
                     phase, verdict, tuple(final_diff), tuple(spike_diff), tuple(input_diff))


def coverage_obligation(vehicle: m.Vehicle, exercised: Mapping[str, list[str]],
                        undecided: Sequence[tuple[str, str]] = ()) -> Obligation:
    """The ``coverage`` verdict from which scenarios select each case (``exercised``: case id -> scenario
    ids), shared by both engines.  ``undecided``: ``(scenario, case)`` pairs the engine could not decide;
    a case counted dead is certain only if none of its pairs is undecided, else the verdict is unknown."""
    oid, span = obligation_id(Kind.COVERAGE), vehicle.actuation.span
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
            return Obligation(id=oid, kind=Kind.COVERAGE, subject="actuation", status=Status.UNKNOWN,
                              message="no verdict: undecided queries: " + text,
                              span=span, details=details)
    if dead:
        return Obligation(id=oid, kind=Kind.COVERAGE, subject="actuation", status=Status.VIOLATED,
                          message=f"dead cases, selected by no scenario: {', '.join(dead)}" + note,
                          counterexample=DeadCases(tuple(dead), {case: tuple(names) for case, names in exercised.items()}), span=span,
                          details=details)
    return Obligation(id=oid, kind=Kind.COVERAGE, subject="actuation", status=Status.PROVED,
                      message="every guarded case is selected by some scenario" + note, span=span,
                          details=details)
