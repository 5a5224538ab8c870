"""The SMT obligations decided by enumeration instead of z3 (:mod:`verifier.concrete.batched`).

Each function here decides the same claim as its namesake in :mod:`verifier.obligations.solver` (see
``spec/SEMANTICS.md``, *What the obligations mean*) by running the circuit on every window the
claim is about, and states the verdict in the same words and with a counterexample of the same
shape.  Where z3 shows whatever model it found, this engine shows the lexicographically least
failing window (:mod:`verifier.concrete.batched` defines the order), so its counterexamples are canonical.

Claims about a few explicit tracks (``table``, ``action``, ``perception``, ``coverage``, the
collisions of ``realizability``) cost a few runs; claims over the input domain (``determinism``,
the reachability half of ``realizability``) or over a situation's windows are decided only up to
:data:`verifier.concrete.batched.MAX_WINDOWS` windows and :data:`verifier.concrete.batched.MAX_WORK`; above
that the function returns a :class:`Beyond` saying why, never a verdict.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import field

import numpy as np
import numpy.typing as npt

from verifier.concrete import batched as en
from verifier.concrete import logic
from verifier import model as m
from verifier.counterexamples import (CellMismatch, Collision, Collisions, FailingTrack, Overlap, PerceptionFailure,
                                      SituationFailure, TableMismatch, UnclassifiedKind, Unreachable, WrongAction)
from verifier.counterexamples import Replay
from verifier.obligations.explain import (MAX_FAILING_STATES, FailingOutputs, coverage_obligation, describe_run, exhaustive_obligation,
                              demands_elsewhere, intent_obligation, levels, overlap_message, overlap_span,
                              realizability_message, robust_obligation, scenario_vector, trace_back, why_not)
from verifier.results import Kind, Obligation, Status, obligation_id, table_row_id
from verifier.obligations.diagnose import tracks_answered
from verifier.notation import output_vector as _bits
from verifier.notation import output_vector_of
from verifier.concrete.semantics import compile_circuit, run_circuit
from verifier.records import record
from verifier.concrete.stimulus import (Track, class_tracks, mate_track, sensor_inputs, situation_size, situation_text,
                               speed_samples, speed_track)

__all__ = ["Beyond", "Engine", "enumerate_circuit"]


@record
class Beyond:
    """An obligation the enumeration engine leaves undecided, and why (too many windows)."""

    id: str
    kind: Kind
    subject: str
    reason: str
    span: m.Span | None = field(default=None, compare=False)
    requirements: tuple[str, ...] = ()

    def as_unknown(self) -> Obligation:
        """The obligation as *unknown* (never a pass), the reason in its message."""
        return Obligation(id=self.id, kind=self.kind, subject=self.subject, status=Status.UNKNOWN,
                          message=f"no verdict: {self.reason}", counterexample=None,
                          span=self.span, requirements=self.requirements)


Decided = Obligation | Beyond


class Engine:
    """One vehicle prepared for enumeration: the batched circuit, and the runs already made."""

    def __init__(self, vehicle: m.Vehicle):
        assert vehicle.stimulus is not None
        self.vehicle = vehicle
        self.stimulus = vehicle.stimulus
        self.window = vehicle.stimulus.window
        self.batch = en.compile_batch(vehicle.circuit)
        self.compiled = compile_circuit(vehicle.circuit)  # the interpreter, for counterexamples only
        self._finals: dict[Track, npt.NDArray[np.int64]] = {}
        self._domain: en.DomainOutputs | str | None = None

    def finals(self, tracks: Sequence[Track]) -> list[npt.NDArray[np.int64]]:
        """Final potentials (``circuit.neurons`` order) on each track; runs the missing ones in one batch."""
        missing = list(dict.fromkeys(t for t in tracks if t not in self._finals))
        if missing:
            codes = en.codes_of_tracks(self.stimulus, missing)
            final = en.final_potentials(self.batch, en.inputs_of_codes(self.stimulus, self.vehicle.circuit, codes),
                                        self.window, len(codes))
            for k, track in enumerate(missing):
                self._finals[track] = final[:, k].copy()
        return [self._finals[t] for t in tracks]

    def outputs(self, track: Track) -> dict[str, npt.NDArray[np.bool_]]:
        """The output neurons' truth on one track, as one-element arrays (for :func:`select_mask`)."""
        (final,) = self.finals([track])
        position = {n: k for k, n in enumerate(self.batch.neurons)}
        return {o: np.array([final[position[o]] >= self.vehicle.circuit.readout]) for o in self.vehicle.circuit.outputs}

    def selects(self, track: Track, case: m.Case | None) -> bool:
        """Whether the logic, on the circuit's outputs for ``track``, selects exactly ``case``."""
        if case is None:
            return False
        return bool(en.select_mask(self.vehicle.actuation, case, self.outputs(track), 1)[0])

    def too_big(self, windows: int) -> str | None:
        """Why ``windows`` windows are beyond the engine, or None."""
        if windows > en.MAX_WINDOWS:
            return f"{windows} windows, above the enumeration limit of {en.MAX_WINDOWS}"
        cost = en.work(self.vehicle.circuit, self.window, windows)
        if cost > en.MAX_WORK:
            return (f"{windows} windows x {self.window} steps x {len(self.vehicle.circuit.neurons)} neurons and "
                    f"{len(self.vehicle.circuit.synapses)} synapses, above the enumeration work limit of {en.MAX_WORK}")
        return None

    def domain(self) -> en.DomainOutputs | str:
        """The reachable output states over the whole input domain (run once), or why not."""
        if self._domain is None:
            reason = self.too_big(en.domain_size(self.stimulus))
            self._domain = reason if reason is not None else en.domain_outputs(self.batch, self.stimulus)
        return self._domain

    def state_values(self, states: npt.NDArray[np.bool_]) -> dict[str, npt.NDArray[np.bool_]]:
        """Output states (rows) as output neuron -> Booleans."""
        return {o: states[:, k] for k, o in enumerate(self.vehicle.circuit.outputs)}

    def counterexample(self, track: Track) -> Replay:
        """The interpreter's run on ``track``, described step by step."""
        run = run_circuit(self.compiled, sensor_inputs(self.stimulus, self.vehicle.circuit, track), self.window)
        return describe_run(self.vehicle, run, track)


def _by_action(vehicle: m.Vehicle) -> dict[m.WheelAction, m.Case]:
    return {c.action: c for c in vehicle.actuation.cases}


def enumerate_tables(engine: Engine) -> list[Decided]:
    """``table/S``: every published cell (and aggregate) equals the final potential computed."""
    vehicle = engine.vehicle
    position = {n: k for k, n in enumerate(engine.batch.neurons)}
    results: list[Decided] = []
    for table in vehicle.tables:
        for row in table.rows:
            scenario = vehicle.scenario(row.scenario)
            track = mate_track(engine.stimulus, scenario.motion)
            (final,) = engine.finals([track])
            value = {n: int(final[k]) for n, k in position.items()}
            oid = table_row_id(len(vehicle.tables), table.id, row.scenario)
            claims: list[tuple[str, int, m.Cell]] = [(cell.column, value[cell.column], cell) for cell in row.cells]
            for aggregate, cell in zip(table.aggregates, row.aggregates):
                claims.append((aggregate.id, aggregate.value(table.columns, value), cell))
            mismatches = [CellMismatch(name, cell.value, computed, str(cell.span) if cell.span else None)
                          for name, computed, cell in claims if computed != cell.value]
            if not mismatches:
                results.append(Obligation(id=oid, kind=Kind.TABLE, subject=row.scenario, status=Status.PROVED,
                                          message=f"all {len(claims)} published cells of {row.scenario} are reproduced",
                                          span=row.span, requirements=scenario.requirements))
                continue
            cex = TableMismatch(engine.counterexample(track), row.scenario, tuple(mismatches))
            text = "; ".join(f"{x.column} published {x.published}, computed {x.computed}" for x in mismatches)
            first = next((c.span for name, _, c in claims if name == mismatches[0].column), row.span)
            results.append(Obligation(id=oid, kind=Kind.TABLE, subject=row.scenario, status=Status.VIOLATED,
                                      message=f"{row.scenario}: {text}", counterexample=cex,
                                      span=first, requirements=scenario.requirements))
    return results


def enumerate_actions(engine: Engine) -> list[Decided]:
    """``action/S``: on the scenario's own track the logic selects exactly the intended action."""
    vehicle = engine.vehicle
    by_action = _by_action(vehicle)
    results: list[Decided] = []
    for scenario in vehicle.scenarios:
        oid = obligation_id(Kind.ACTION, scenario.id)
        span = scenario.action_span or scenario.span
        case = by_action.get(scenario.action)
        track = mate_track(engine.stimulus, scenario.motion)
        engine.finals([track])
        if engine.selects(track, case):
            results.append(Obligation(id=oid, kind=Kind.ACTION, subject=scenario.id, status=Status.PROVED,
                                      message=f"{scenario.id} yields exactly {scenario.action}", span=span,
                                          requirements=scenario.requirements))
            continue
        run = engine.counterexample(track)
        results.append(Obligation(id=oid, kind=Kind.ACTION, subject=scenario.id, status=Status.VIOLATED,
                                  message=f"{scenario.id} should yield {scenario.action}, but "
                                  f"{why_not(vehicle, run, case, scenario.action)}",
                                  counterexample=WrongAction(run, scenario.id, str(scenario.action)), span=span,
                                      requirements=scenario.requirements))
    return results


def enumerate_perception(engine: Engine) -> list[Decided]:
    """``perception/S``: every clearly classified window of the scenario's class yields its action."""
    vehicle = engine.vehicle
    by_action = _by_action(vehicle)
    results: list[Decided] = []
    for scenario in vehicle.scenarios:
        oid = obligation_id(Kind.PERCEPTION, scenario.id)
        span = scenario.span
        case = by_action.get(scenario.action)
        motion = scenario.motion
        name = f"{motion.horizontal.value} {motion.depth.value}"
        tracks = class_tracks(engine.stimulus, motion)
        engine.finals(tracks)
        failing: list[tuple[FailingTrack, Replay]] = []
        for track in tracks:
            if not engine.selects(track, case):
                run = engine.counterexample(track)
                failing.append((FailingTrack(levels(track), why_not(vehicle, run, case, scenario.action)), run))
        listing = ", ".join(levels(t) for t in tracks)
        details = {"class": name, "tracks": [levels(t) for t in tracks]}
        if failing:
            cex = PerceptionFailure(failing[0][1], scenario.id, str(scenario.action), tuple(f for f, _ in failing))
            text = "; ".join(f"levels {f.levels}: {f.why}" for f, _ in failing)
            results.append(Obligation(id=oid, kind=Kind.PERCEPTION, subject=scenario.id, status=Status.VIOLATED,
                                      message=f"a clearly classified {name} window should yield {scenario.action}, but not on "
                                      f"{len(failing)} of its {len(tracks)} track(s) ({text})",
                                      counterexample=cex, span=span, requirements=scenario.requirements, details=details))
        else:
            results.append(Obligation(id=oid, kind=Kind.PERCEPTION, subject=scenario.id, status=Status.PROVED,
                                      message=f"every clearly classified {name} window ({len(tracks)} track(s), proximity "
                                      f"levels {listing}) yields exactly {scenario.action}", span=span,
                                      requirements=scenario.requirements, details=details))
    return results


def _situation_codes(stimulus: m.Stimulus, situation: m.Situation) -> list[list[int]]:
    """Per step, the position codes a situation's window allows (a step it does not give is free)."""
    free = list(range(1 + len(stimulus.sectors) * stimulus.max_intensity))
    given = [en.step_codes(stimulus, step) for step in situation.steps[:stimulus.window]]
    return given + [free] * (stimulus.window - len(given))


def enumerate_situations(engine: Engine) -> list[Decided]:
    """``situation/Q``: every window the situation stands for yields exactly its action."""
    vehicle = engine.vehicle
    by_action = _by_action(vehicle)
    results: list[Decided] = []
    for situation in vehicle.situations:
        oid = obligation_id(Kind.SITUATION, situation.id)
        span = situation.span
        case = by_action.get(situation.action)
        count = situation_size(engine.stimulus, situation)
        details = {"window": situation.pattern(), "tracks": count}
        allowed = _situation_codes(engine.stimulus, situation)
        windows = 1
        for codes in allowed:
            windows *= len(codes)
        reason = engine.too_big(windows)
        if reason is not None:
            results.append(Beyond(oid, Kind.SITUATION, situation.id, reason, span, situation.requirements))
            continue
        reached = en.domain_outputs(engine.batch, engine.stimulus, allowed)
        if case is None:
            bad = np.ones(len(reached.states), dtype=bool)
        else:
            bad = ~en.select_mask(vehicle.actuation, case, engine.state_values(reached.states), len(reached.states))
        if not bad.any():
            results.append(Obligation(id=oid, kind=Kind.SITUATION, subject=situation.id, status=Status.PROVED,
                                      message=f"every window {situation.pattern()} ({count} track(s)) yields exactly "
                                      f"{situation.action}", span=span, requirements=situation.requirements,
                                          details=details))
            continue
        track = en.track_of_codes(engine.stimulus, reached.first[int(np.argmax(bad))])
        run = engine.counterexample(track)
        shown = situation_text(track) or situation.pattern()
        results.append(Obligation(id=oid, kind=Kind.SITUATION, subject=situation.id, status=Status.VIOLATED,
                                  message=f"the window {situation.pattern()} should yield {situation.action}, but on "
                                  f"{shown} {why_not(vehicle, run, case, situation.action)}",
                                  counterexample=SituationFailure(run, situation.id, str(situation.action)), span=span,
                                  requirements=situation.requirements, details=details))
    return results


def enumerate_determinism(engine: Engine) -> Decided:
    """``determinism``: no reachable output state makes two guards hold (nor none, without ``otherwise``)."""
    vehicle = engine.vehicle
    actuation = vehicle.actuation
    oid, span = obligation_id(Kind.DETERMINISM), actuation.span
    guarded = [c for c in actuation.cases if c.guard is not None]
    has_otherwise = logic.otherwise_case(actuation) is not None
    if actuation.mode is m.ActuationMode.ORDERED and has_otherwise:
        return Obligation(id=oid, kind=Kind.DETERMINISM, subject="actuation", status=Status.PROVED,
                          message="the cases are ordered (first match wins) and end in otherwise: every output state "
                          "selects exactly one action", span=span)
    overlaps = actuation.mode is m.ActuationMode.EXCLUSIVE and len(guarded) >= 2
    gaps = not has_otherwise
    if not overlaps and not gaps:
        return Obligation(id=oid, kind=Kind.DETERMINISM, subject="actuation", status=Status.PROVED,
                          message="a single case: nothing to overlap",
                          span=span)
    reached = engine.domain()
    if isinstance(reached, str):
        return Beyond(oid, Kind.DETERMINISM, "actuation", reached, span)
    values = engine.state_values(reached.states)
    holding = np.zeros(len(reached.states), dtype=np.int64)
    for c in guarded:
        holding += en.evaluate_guard(c.guard, values)  # type: ignore[arg-type]
    bad = np.zeros(len(reached.states), dtype=bool)
    if overlaps:
        bad |= holding >= 2
    if gaps:
        bad |= holding == 0
    if not bad.any():
        return Obligation(id=oid, kind=Kind.DETERMINISM, subject="actuation", status=Status.PROVED,
                          message=f"over every input the stimulus model allows ({engine.window} steps), no reachable "
                          f"output state satisfies two guards" + ("" if has_otherwise else " or none"),
                          span=span, details={"output_states": 2 ** len(vehicle.circuit.outputs)})
    track = en.track_of_codes(engine.stimulus, reached.first[int(np.argmax(bad))])
    run = engine.counterexample(track)
    vector = output_vector_of(run.outputs, vehicle.circuit.outputs)
    scenarios = tuple(s.id for s in vehicle.scenarios if scenario_vector(vehicle, engine.compiled, s) == vector)
    return Obligation(id=oid, kind=Kind.DETERMINISM, subject="actuation", status=Status.VIOLATED, message=overlap_message(vehicle,
                                                                                                                          run,
                                                                                                                              scenarios),
                      counterexample=Overlap(run, scenarios), span=overlap_span(vehicle, run))


def enumerate_realizability(engine: Engine) -> Decided:
    """``realizability``: scenarios needing different actions have different outputs, and every
    intended action is selected by some reachable output state."""
    vehicle = engine.vehicle
    oid, span = obligation_id(Kind.REALIZABILITY), vehicle.actuation.span
    outputs = vehicle.circuit.outputs
    tracks = {s.id: mate_track(engine.stimulus, s.motion) for s in vehicle.scenarios}
    engine.finals(list(tracks.values()))
    vectors = {sid: tuple(bool(engine.outputs(t)[o][0]) for o in outputs) for sid, t in tracks.items()}
    collisions: list[Collision] = []
    for i, a in enumerate(vehicle.scenarios):
        for b in vehicle.scenarios[i + 1:]:
            if a.action != b.action and vectors[a.id] == vectors[b.id]:
                collisions.append(trace_back(vehicle, engine.compiled, a, b))
    unreachable: list[Unreachable] = []
    # tracks already run witness reachability without the domain; only "unreachable" needs all of it
    known = [t for s in vehicle.scenarios for t in (tracks[s.id], *class_tracks(engine.stimulus, s.motion))]
    engine.finals(known)
    for action in sorted({s.action for s in vehicle.scenarios}):
        case = next((c for c in vehicle.actuation.cases if c.action == action), None)
        if case is None:
            unreachable.append(Unreachable(str(action), "no case of the logic produces it"))
            continue
        if any(engine.selects(t, case) for t in known):
            continue
        reached = engine.domain()
        if isinstance(reached, str):
            return Beyond(oid, Kind.REALIZABILITY, "scenarios", reached, span)
        values = engine.state_values(reached.states)
        if not en.select_mask(vehicle.actuation, case, values, len(reached.states)).any():
            unreachable.append(Unreachable(str(action), "no input the stimulus model allows selects it"))
    if not collisions and not unreachable:
        return Obligation(id=oid, kind=Kind.REALIZABILITY, subject="scenarios", status=Status.PROVED,
                          message="every pair of scenarios needing different actions has distinct outputs, and every "
                          "intended action is selected by some reachable output state", span=span)
    found = Collisions(tuple(collisions), tuple(unreachable))
    first = vehicle.scenario(collisions[0].scenarios[1]).span if collisions else span
    return Obligation(id=oid, kind=Kind.REALIZABILITY, subject="scenarios", status=Status.VIOLATED,
                      message=realizability_message(found), counterexample=found, span=first)


def enumerate_coverage(engine: Engine) -> Decided:
    """``coverage``: every guarded case is selected by some scenario; dead cases named."""
    vehicle = engine.vehicle
    exercised: dict[str, list[str]] = {c.id: [] for c in vehicle.actuation.cases}
    tracks = {s.id: mate_track(engine.stimulus, s.motion) for s in vehicle.scenarios}
    engine.finals(list(tracks.values()))
    for scenario in vehicle.scenarios:
        for case in vehicle.actuation.cases:
            if engine.selects(tracks[scenario.id], case):
                exercised[case.id].append(scenario.id)
    return coverage_obligation(vehicle, exercised)


def enumerate_intents(engine: Engine) -> list[Decided]:
    """``intent/I``: every window of the domain the pattern matches yields exactly the intent's action
    (the least failing window is the counterexample); a pattern matching no window is violated."""
    vehicle, stimulus = engine.vehicle, engine.stimulus
    if not vehicle.intents:
        return []
    reason = engine.too_big(en.domain_size(stimulus))
    if reason is not None:
        return [Beyond(obligation_id(Kind.INTENT, i.id), Kind.INTENT, i.id, reason, i.span, i.requirements) for i in vehicle.intents]
    features = en.window_features(stimulus, en.window_codes(stimulus, 0, en.domain_size(stimulus)))
    states = en.output_states(engine.batch, stimulus, features.codes)
    by_action = _by_action(vehicle)
    answerable = functools.cache(lambda: tracks_answered(vehicle))  # rule 3's condition, at the first violation
    results: list[Decided] = []
    for intent in vehicle.intents:
        mask = features.matching(stimulus, intent)
        if not mask.any():
            results.append(intent_obligation(vehicle, intent, None, matches_any=False))
            continue
        case = by_action.get(intent.action)
        selected = (en.select_mask(vehicle.actuation, case, engine.state_values(states), len(states)) if case is not None
                    else np.zeros(len(states), dtype=bool))
        failing = mask & ~selected
        if not failing.any():
            results.append(intent_obligation(vehicle, intent, None))
            continue
        least = int(np.argmax(failing))
        track = en.track_of_codes(stimulus, [int(c) for c in features.codes[least]])
        results.append(intent_obligation(vehicle, intent, (engine.counterexample(track), track),
                                         answer=_failing_outputs(engine, features, states, intent, failing)
                                         if answerable() else None))
    return results


def _failing_outputs(engine: Engine, features: en.WindowFeatures, states: npt.NDArray[np.bool_], intent: m.Intent,
                     failing: npt.NDArray[np.bool_]) -> FailingOutputs:
    """:class:`verifier.obligations.explain.FailingOutputs` of a violated intent, from the whole domain's output states
    (the z3 engine's :func:`verifier.obligations.solver._failing_outputs` by queries)."""
    vehicle, stimulus = engine.vehicle, engine.stimulus
    distinct = np.unique(states[failing], axis=0)
    if len(distinct) > MAX_FAILING_STATES:
        return FailingOutputs(())
    others = [(oid, features.situated(stimulus, p) if isinstance(p, m.Situation) else features.matching(stimulus, p))
              for oid, p in demands_elsewhere(vehicle, intent)]
    found: list[tuple[tuple[bool, ...], tuple[str, Track] | None]] = []
    for row in sorted((tuple(bool(v) for v in r) for r in distinct), key=_bits):
        same = (states == np.array(row, dtype=bool)).all(axis=1)
        shared: tuple[str, Track] | None = None
        for oid, where in others:
            hit = where & same
            if hit.any():
                codes = features.codes[int(np.argmax(hit))]
                shared = (oid, en.track_of_codes(stimulus, [int(c) for c in codes]))
                break
        found.append((row, shared))
    return FailingOutputs(tuple(found))


def enumerate_exhaustive(engine: Engine) -> list[Decided]:
    """``exhaustive``: every in-view window is of a class, an intent or a situation (one numpy pass)."""
    vehicle, stimulus = engine.vehicle, engine.stimulus
    if vehicle.exhaustive is None:
        return []
    windows = en.domain_size(stimulus)
    if windows > en.MAX_WINDOWS:
        return [Beyond("exhaustive", Kind.EXHAUSTIVE, "behaviour",
                       f"{windows} windows, above the enumeration limit of {en.MAX_WINDOWS}", vehicle.exhaustive.span)]
    found = en.unclassified_windows(stimulus, vehicle.intents, vehicle.situations)
    kinds = [UnclassifiedKind(kind, count, situation_text(example)) for kind, (count, example) in found.items()]
    return [exhaustive_obligation(vehicle, kinds, windows - 1)]


def enumerate_robust(engine: Engine) -> list[Decided]:
    """``robust/S``: the class's track at each distinct speed of the declared range gives the action."""
    vehicle, stimulus = engine.vehicle, engine.stimulus
    if vehicle.robust is None:
        return []
    by_action = _by_action(vehicle)
    results: list[Decided] = []
    for scenario in vehicle.scenarios:
        case = by_action.get(scenario.action)
        samples = speed_samples(stimulus, vehicle.robust.low, vehicle.robust.high)
        tracks = [speed_track(stimulus, scenario.motion, low) for low, _ in samples]
        engine.finals(tracks)
        failing = [(interval, track, engine.counterexample(track)) for interval, track in zip(samples, tracks)
                   if not engine.selects(track, case)]
        results.append(robust_obligation(vehicle, scenario, failing))
    return results


def enumerate_circuit(vehicle: m.Vehicle, kinds: frozenset[str] | None = None) -> list[Decided]:
    """Every SMT obligation of :func:`verifier.obligations.solver.check_circuit_smt`, in the same order, decided by
    enumeration (a :class:`Beyond` where the windows are too many); ``kinds`` restricts the kinds."""
    if vehicle.stimulus is None:
        return []
    engine = Engine(vehicle)
    return [o for kind in Kind if kind in _ENUMERATORS and (kinds is None or kind in kinds)
            for o in _ENUMERATORS[kind](engine)]


_ENUMERATORS: dict[Kind, Callable[[Engine], list[Decided]]] = {
    Kind.TABLE: enumerate_tables, Kind.ACTION: enumerate_actions, Kind.PERCEPTION: enumerate_perception,
    Kind.SITUATION: enumerate_situations, Kind.DETERMINISM: lambda e: [enumerate_determinism(e)],
    Kind.REALIZABILITY: lambda e: [enumerate_realizability(e)], Kind.COVERAGE: lambda e: [enumerate_coverage(e)],
    Kind.INTENT: enumerate_intents, Kind.EXHAUSTIVE: enumerate_exhaustive, Kind.ROBUST: enumerate_robust,
}
"""The same obligations as :data:`verifier.obligations.solver._DECIDERS`, decided by enumeration."""
