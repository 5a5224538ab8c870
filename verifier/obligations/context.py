"""The window obligations of a circuit that reads the tick context (spec/SEMANTICS.md, *Per-tick channels*,
*Carried state*): z3 over every track, every context and every reachable carried state.

A circuit with a rate or wheel sensor or a carried neuron decides differently on one track under different
contexts, so every claim about a track (a scenario's action, a class's perception, a situation, an intent)
quantifies over the contexts as well: the track is fixed (or constrained by the pattern), and the range
rate, the wheel levels and the carried potentials are free within their domain
(:func:`verifier.smt.domain.domain_steps`, :func:`verifier.smt.carried.reachable_carried`).  The queries
are plain: none of the concrete shortcuts of :mod:`verifier.obligations.solver`, which assume that a window alone
decides a run.  A violation names the window and the context z3 found, replayed in the interpreter.

A scenario's track (and every clearly classified track of its class, and its class at every speed) reads
a range rate among the stimulus model's ``looming`` levels of its depth (all levels when none are declared).
``table`` cells are claimed at every such context (a published number is a claim about the scenario, not about
one reading of the tick).  ``exhaustive`` is a claim about windows alone and is decided by
:func:`verifier.obligations.solver.check_exhaustive`.  Activity bounds over carried state are not decided here
(*unknown*, with the reason).
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Callable

import z3

from verifier.concrete import logic
from verifier import model as m
from verifier.counterexamples import (CellMismatch, Collision, Collisions, FailingTrack, Overlap, PerceptionFailure,
                                      SituationFailure, TableMismatch, Unreachable, WrongAction)
from verifier.counterexamples import Replay
from verifier.obligations.solver import table_claims, unknown_obligation
from verifier.obligations.explain import (coverage_obligation, describe_run, intent_obligation, overlap_message, overlap_span,
                              realizability_message, robust_obligation)
from verifier.obligations.explain import levels as level_text
from verifier.obligations.explain import why_not
from verifier.results import Kind, Obligation, Status, obligation_id, table_row_id
from verifier.concrete.semantics import Run, compile_circuit, run_circuit
from verifier.smt.carried import CarriedStates, reachable_carried
from verifier.smt.domain import (MateVars, carried_vars, context_vars, decode_context, decode_track, domain_steps,
                                 sector_codes)
from verifier.smt.encode import Encoding, StateLiterals, disjunction, encode_circuit, symbolic_inputs
from verifier.smt.logic import encode_selected, forbidden_states
from verifier.smt.patterns import Shape, free_window, pattern_formula
from verifier.concrete.stimulus import (TickContext, Track, class_tracks, context_text, initial_potentials, mate_track,
                               sensor_inputs, situation_size, speed_samples, speed_track)

__all__ = ["ContextSession", "check_context_circuit", "undecided_bounds"]


class ContextSession:
    """One z3 context; the unrolling over the domain with the tick context free (one copy per prefix)."""

    def __init__(self, vehicle: m.Vehicle, timeout_s: float, seed: int = 0):
        assert vehicle.stimulus is not None
        self.vehicle = vehicle
        self.stimulus = vehicle.stimulus
        self.window = vehicle.stimulus.window
        self.timeout_ms = max(1, int(timeout_s * 1000))
        self.seed = seed
        self.ctx = z3.Context()
        self.compiled = compile_circuit(vehicle.circuit)
        self._copies: dict[str, tuple[Encoding, list[z3.BoolRef], dict[int, MateVars]]] = {}
        self._guards: dict[int, tuple[dict[str, z3.BoolRef], dict[int, z3.BoolRef]]] = {}

    @functools.cached_property
    def carried(self) -> CarriedStates:
        """The reachable carried states, computed when an obligation first needs them."""
        return reachable_carried(self.compiled, self.stimulus, self.ctx, self.timeout_ms, self.seed)

    def copy(self, prefix: str = "") -> tuple[Encoding, list[z3.BoolRef], dict[int, MateVars]]:
        """The unrolling, its domain (the steps, the context, the carried states) and its mate variables."""
        if prefix not in self._copies:
            circuit = self.vehicle.circuit
            inputs = symbolic_inputs(circuit, self.window, self.ctx, prefix)
            steps, mate = domain_steps(self.stimulus, circuit, inputs, self.ctx, prefix)
            start = carried_vars(circuit, self.ctx, prefix)
            encoding = encode_circuit(self.compiled, self.window, inputs, self.ctx, initial=start)
            domain = [c for step in steps for c in step]
            if start:
                literals = StateLiterals(self.ctx, list(start.values()))
                domain.append(disjunction(self.ctx, [literals.equals(state) for state in self.carried.states]))
            self._copies[prefix] = (encoding, domain, mate)
        return self._copies[prefix]

    def solver(self) -> z3.Solver:
        solver = z3.SolverFor("QF_LIA", ctx=self.ctx)  # the encoding is linear integer arithmetic (1.6x faster)
        solver.set("timeout", self.timeout_ms)
        solver.set("random_seed", self.seed)
        return solver

    def at_track(self, track: Track, mate: dict[int, MateVars], depth: m.Depth | None = None,
                 prefix: str = "") -> list[z3.BoolRef]:
        """The mate variables fixed to ``track`` (the proximity of an out-of-view step left free); for a
        crossing of ``depth`` (a scenario's class), the range rate within the stimulus model's ``looming``
        levels of that depth."""
        index = sector_codes(self.stimulus)
        fixed: list[z3.BoolRef] = []
        for t, (sector, level) in zip(sorted(mate), track):
            fixed.append(mate[t].sector == z3.IntVal(index[sector] if sector is not None else 0, self.ctx))
            if sector is not None:
                fixed.append(mate[t].proximity == z3.IntVal(level, self.ctx))
        if depth is not None and self.stimulus.rates and track and track[0][0] is not None:
            rate = context_vars(self.ctx, prefix).rate
            codes = [self.stimulus.rates.index(level) + 1 for level in self.stimulus.looming_of(depth)]
            fixed.append(z3.Or(*[rate == z3.IntVal(code, self.ctx) for code in codes]))
        return fixed

    def replay(self, model: z3.ModelRef, prefix: str = "") -> tuple[Run, Track, TickContext]:
        """The window and context of ``model``, run by the interpreter."""
        _, _, mate = self.copy(prefix)
        track = decode_track(self.stimulus, model, mate)
        context = decode_context(self.stimulus, self.vehicle.circuit, model, self.ctx, prefix)
        circuit = self.vehicle.circuit
        run = run_circuit(self.compiled, sensor_inputs(self.stimulus, circuit, track, context), self.window,
                       initial_potentials(circuit, context))
        return run, track, context

    def selects(self, case: m.Case | None, outputs: dict[str, z3.BoolRef]) -> z3.BoolRef:
        """The logic selects exactly ``case`` (false when there is none)."""
        if case is None:
            return z3.BoolVal(False, self.ctx)
        entry = self._guards.get(id(outputs))
        if entry is None or entry[0] is not outputs:  # each guard encoded once per copy of the unrolling
            entry = (outputs, {})
            self._guards[id(outputs)] = entry
        return encode_selected(self.vehicle.actuation, case, outputs, self.ctx, entry[1])

    def scope(self) -> str:
        """What the claims range over, for proved messages."""
        return f"every tick context ({self.carried.describe()})"


def _at(context: TickContext) -> str:
    return f"at tick context {context_text(context)}"


def _failing_on_track(session: ContextSession, track: Track, case: m.Case | None, depth: m.Depth | None
                      ) -> tuple[z3.CheckSatResult, z3.Solver, tuple[Replay, TickContext] | None]:
    """Whether some context (with a rate of ``depth``'s looming levels) makes the logic select anything but
    ``case`` on ``track``."""
    enc, domain, mate = session.copy()
    solver = session.solver()
    solver.add(*domain, *session.at_track(track, mate, depth), z3.Not(session.selects(case, enc.outputs)))
    status = solver.check()
    if status != z3.sat:
        return status, solver, None
    run, found, context = session.replay(solver.model())
    return status, solver, (describe_run(session.vehicle, run, found), context)


def _tables(session: ContextSession) -> list[Obligation]:
    vehicle = session.vehicle
    results = []
    for table in vehicle.tables:
        for row in table.rows:
            scenario = vehicle.scenario(row.scenario)
            oid = table_row_id(len(vehicle.tables), table.id, row.scenario)
            track = mate_track(session.stimulus, scenario.motion)
            enc, domain, mate = session.copy()
            claims = table_claims(table, row, enc.final, session.ctx)
            solver = session.solver()
            solver.add(*domain, *session.at_track(track, mate, scenario.motion.depth),
                       z3.Or(*[term != z3.IntVal(v, session.ctx) for _, term, v, _ in claims]))
            status = solver.check()
            if status == z3.unknown:
                results.append(unknown_obligation(oid, Kind.TABLE, row.scenario, solver, row.span, scenario.requirements))
                continue
            if status == z3.unsat:
                results.append(Obligation(id=oid, kind=Kind.TABLE, subject=row.scenario, status=Status.PROVED,
                                          message=f"all {len(claims)} published cells of {row.scenario} are reproduced "
                                                  f"at {session.scope()}",
                                          span=row.span, requirements=scenario.requirements))
                continue
            model = solver.model()
            mismatches = [CellMismatch(name, published, model.eval(term, model_completion=True).as_long(),
                                       str(cell.span) if cell.span else None)
                          for name, term, published, cell in claims
                          if model.eval(term, model_completion=True).as_long() != published]
            run, found, context = session.replay(model)
            text = "; ".join(f"{x.column} published {x.published}, computed {x.computed}" for x in mismatches)
            results.append(Obligation(
                id=oid, kind=Kind.TABLE, subject=row.scenario, status=Status.VIOLATED,
                message=f"{row.scenario} {_at(context)}: {text}",
                counterexample=TableMismatch(describe_run(vehicle, run, found), row.scenario, tuple(mismatches)),
                span=row.span, requirements=scenario.requirements))
    return results


def _actions(session: ContextSession) -> list[Obligation]:
    vehicle = session.vehicle
    by_action = {c.action: c for c in vehicle.actuation.cases}
    results = []
    for scenario in vehicle.scenarios:
        oid, span = obligation_id(Kind.ACTION, scenario.id), scenario.action_span or scenario.span
        case = by_action.get(scenario.action)
        status, solver, found = _failing_on_track(session, mate_track(session.stimulus, scenario.motion), case,
                                                 scenario.motion.depth)
        if status == z3.unknown:
            results.append(unknown_obligation(oid, Kind.ACTION, scenario.id, solver, span, scenario.requirements))
        elif found is None:
            results.append(Obligation(id=oid, kind=Kind.ACTION, subject=scenario.id, status=Status.PROVED,
                                      message=f"{scenario.id} yields exactly {scenario.action} at {session.scope()}",
                                      span=span, requirements=scenario.requirements))
        else:
            run, context = found
            results.append(Obligation(
                id=oid, kind=Kind.ACTION, subject=scenario.id, status=Status.VIOLATED,
                message=f"{scenario.id} should yield {scenario.action}, but {_at(context)} "
                        f"{why_not(vehicle, run, case, scenario.action)}",
                counterexample=WrongAction(run, scenario.id, str(scenario.action)), span=span,
                requirements=scenario.requirements))
    return results


def _perception(session: ContextSession) -> list[Obligation]:
    vehicle = session.vehicle
    by_action = {c.action: c for c in vehicle.actuation.cases}
    results = []
    for scenario in vehicle.scenarios:
        oid, span = obligation_id(Kind.PERCEPTION, scenario.id), scenario.span
        case = by_action.get(scenario.action)
        name = f"{scenario.motion.horizontal.value} {scenario.motion.depth.value}"
        tracks = class_tracks(session.stimulus, scenario.motion)
        failing: list[tuple[FailingTrack, Replay]] = []
        undecided: list[str] = []
        for track in tracks:
            status, solver, found = _failing_on_track(session, track, case, scenario.motion.depth)
            if status == z3.unknown:
                undecided.append(f"levels {level_text(track)}: {solver.reason_unknown() or 'unknown'}")
            elif found is not None:
                run, context = found
                failing.append((FailingTrack(level_text(track), f"{_at(context)} "
                                             f"{why_not(vehicle, run, case, scenario.action)}"), run))
        details = {"class": name, "tracks": [level_text(t) for t in tracks]}
        if failing:
            text = "; ".join(f"levels {f.levels}: {f.why}" for f, _ in failing)
            results.append(Obligation(
                id=oid, kind=Kind.PERCEPTION, subject=scenario.id, status=Status.VIOLATED,
                message=f"a clearly classified {name} window should yield {scenario.action}, but not on "
                        f"{len(failing)} of its {len(tracks)} track(s) ({text})",
                counterexample=PerceptionFailure(failing[0][1], scenario.id, str(scenario.action),
                                                 tuple(f for f, _ in failing)),
                span=span, requirements=scenario.requirements, details=details))
        elif undecided:
            results.append(Obligation(id=oid, kind=Kind.PERCEPTION, subject=scenario.id, status=Status.UNKNOWN,
                                      message="no verdict: " + "; ".join(undecided), span=span,
                                      requirements=scenario.requirements, details=details))
        else:
            results.append(Obligation(id=oid, kind=Kind.PERCEPTION, subject=scenario.id, status=Status.PROVED,
                                      message=f"every clearly classified {name} window ({len(tracks)} track(s)) yields "
                                              f"exactly {scenario.action} at {session.scope()}",
                                      span=span, requirements=scenario.requirements, details=details))
    return results


def _situations(session: ContextSession) -> list[Obligation]:
    vehicle = session.vehicle
    by_action = {c.action: c for c in vehicle.actuation.cases}
    index = sector_codes(session.stimulus)
    results = []
    for situation in vehicle.situations:
        oid, span = obligation_id(Kind.SITUATION, situation.id), situation.span
        case = by_action.get(situation.action)
        enc, domain, mate = session.copy()
        solver = session.solver()
        solver.add(*domain, z3.Not(session.selects(case, enc.outputs)))
        for t, step in enumerate(situation.steps, start=1):
            if t in mate:
                solver.add(mate[t].sector == z3.IntVal(index[step.sector] if step.sector else 0, session.ctx))
                if step.level is not None:
                    solver.add(mate[t].proximity == z3.IntVal(step.level, session.ctx))
        status = solver.check()
        count = situation_size(session.stimulus, situation)
        details = {"window": situation.pattern(), "tracks": count}
        if status == z3.unknown:
            results.append(unknown_obligation(oid, Kind.SITUATION, situation.id, solver, span, situation.requirements))
        elif status == z3.unsat:
            results.append(Obligation(id=oid, kind=Kind.SITUATION, subject=situation.id, status=Status.PROVED,
                                      message=f"every window {situation.pattern()} ({count} track(s)) yields exactly "
                                              f"{situation.action} at {session.scope()}",
                                      span=span, requirements=situation.requirements, details=details))
        else:
            raw, track, context = session.replay(solver.model())
            run = describe_run(vehicle, raw, track)
            results.append(Obligation(
                id=oid, kind=Kind.SITUATION, subject=situation.id, status=Status.VIOLATED,
                message=f"the window {situation.pattern()} should yield {situation.action}, but {_at(context)} "
                        f"{why_not(vehicle, run, case, situation.action)}",
                counterexample=SituationFailure(run, situation.id, str(situation.action)), span=span,
                requirements=situation.requirements, details=details))
    return results


def _determinism(session: ContextSession) -> Obligation:
    vehicle = session.vehicle
    actuation = vehicle.actuation
    oid, span = obligation_id(Kind.DETERMINISM), actuation.span
    enc, domain, _ = session.copy()
    bad = forbidden_states(actuation, enc.outputs, session.ctx)
    if not bad:
        return Obligation(id=oid, kind=Kind.DETERMINISM, subject="actuation", status=Status.PROVED,
                          message="a single case, or ordered cases ending in otherwise: nothing to overlap", span=span)
    solver = session.solver()
    solver.add(*domain, z3.Or(*bad))
    status = solver.check()
    if status == z3.unknown:
        return unknown_obligation(oid, Kind.DETERMINISM, "actuation", solver, span)
    if status == z3.unsat:
        return Obligation(id=oid, kind=Kind.DETERMINISM, subject="actuation", status=Status.PROVED,
                          message=f"over every input the stimulus model allows ({session.window} steps) and "
                                  f"{session.scope()}, no reachable output state satisfies two guards"
                                  + ("" if logic.otherwise_case(actuation) else " or none"), span=span)
    raw, track, context = session.replay(solver.model())
    run = describe_run(vehicle, raw, track)
    return Obligation(id=oid, kind=Kind.DETERMINISM, subject="actuation", status=Status.VIOLATED,
                      message=f"{overlap_message(vehicle, run, ())} ({_at(context)})",
                      counterexample=Overlap(run, ()), span=overlap_span(vehicle, run))


def _realizability(session: ContextSession) -> Obligation:
    """Scenarios needing different actions give different outputs under any two contexts; each intended
    action is selected by some reachable state."""
    vehicle = session.vehicle
    oid, span = obligation_id(Kind.REALIZABILITY), vehicle.actuation.span
    outputs = vehicle.circuit.outputs
    collisions: list[Collision] = []
    undecided: list[str] = []
    enc_a, domain_a, mate_a = session.copy("a!")
    enc_b, domain_b, mate_b = session.copy("b!")
    for i, a in enumerate(vehicle.scenarios):
        for b in vehicle.scenarios[i + 1:]:
            if a.action == b.action:
                continue
            solver = session.solver()
            solver.add(*domain_a, *session.at_track(mate_track(session.stimulus, a.motion), mate_a, a.motion.depth, "a!"),
                       *domain_b, *session.at_track(mate_track(session.stimulus, b.motion), mate_b, b.motion.depth, "b!"),
                       *[enc_a.outputs[o] == enc_b.outputs[o] for o in outputs])
            status = solver.check()
            if status == z3.unknown:
                undecided.append(f"{a.id} vs {b.id}: {solver.reason_unknown() or 'unknown'}")
            elif status == z3.sat:
                model = solver.model()
                run_a, _, context_a = session.replay(model, "a!")
                run_b, _, context_b = session.replay(model, "b!")
                state = "".join("1" if run_a.final[o] >= vehicle.circuit.readout else "0" for o in outputs)
                collisions.append(Collision(
                    (a.id, b.id), (str(a.action), str(b.action)), state, "tick context",
                    f"{a.id} {_at(context_a)} and {b.id} {_at(context_b)} give the same outputs",
                    (), (), ()))
    unreachable: list[Unreachable] = []
    enc, domain, _ = session.copy()
    for action in sorted({s.action for s in vehicle.scenarios}):
        case = next((c for c in vehicle.actuation.cases if c.action == action), None)
        if case is None:
            unreachable.append(Unreachable(str(action), "no case of the logic produces it"))
            continue
        solver = session.solver()
        solver.add(*domain, session.selects(case, enc.outputs))
        status = solver.check()
        if status == z3.unknown:
            undecided.append(f"reachability of {action}: {solver.reason_unknown() or 'unknown'}")
        elif status == z3.unsat:
            unreachable.append(Unreachable(str(action), "no input and tick context the stimulus model allows selects it"))
    if not collisions and not unreachable and undecided:
        return Obligation(id=oid, kind=Kind.REALIZABILITY, subject="scenarios", status=Status.UNKNOWN,
                          message="no verdict: " + "; ".join(undecided), span=span)
    if not collisions and not unreachable:
        return Obligation(id=oid, kind=Kind.REALIZABILITY, subject="scenarios", status=Status.PROVED,
                          message="every pair of scenarios needing different actions has distinct outputs at any two "
                                  "tick contexts, and every intended action is selected by some reachable state",
                          span=span)
    found = Collisions(tuple(collisions), tuple(unreachable))
    first = vehicle.scenario(collisions[0].scenarios[1]).span if collisions else span
    return Obligation(id=oid, kind=Kind.REALIZABILITY, subject="scenarios", status=Status.VIOLATED,
                      message=realizability_message(found, undecided), counterexample=found, span=first)


def _coverage(session: ContextSession) -> Obligation:
    vehicle = session.vehicle
    exercised: dict[str, list[str]] = {c.id: [] for c in vehicle.actuation.cases}
    undecided: list[tuple[str, str]] = []
    enc, domain, mate = session.copy()
    for scenario in vehicle.scenarios:
        track = mate_track(session.stimulus, scenario.motion)
        for case in vehicle.actuation.cases:
            solver = session.solver()
            solver.add(*domain, *session.at_track(track, mate, scenario.motion.depth), session.selects(case, enc.outputs))
            status = solver.check()
            if status == z3.unknown:
                undecided.append((scenario.id, case.id))
            elif status == z3.sat:
                exercised[case.id].append(scenario.id)
    return coverage_obligation(vehicle, exercised, undecided)


def _intents(session: ContextSession) -> list[Obligation]:
    vehicle = session.vehicle
    by_action = {c.action: c for c in vehicle.actuation.cases}
    enc, domain, mate = session.copy()
    if not mate:
        mate, extra = free_window(session.stimulus, session.ctx)
        domain = [*domain, *extra]
    shape = Shape(session.stimulus, mate, session.ctx)
    results = []
    for intent in vehicle.intents:
        matched = pattern_formula(shape, intent)
        solver = session.solver()
        solver.add(*domain, matched)
        status = solver.check()
        if status == z3.unsat:
            results.append(intent_obligation(vehicle, intent, None, matches_any=False))
            continue
        if status == z3.sat:
            solver = session.solver()
            solver.add(*domain, matched, z3.Not(session.selects(by_action.get(intent.action), enc.outputs)))
            status = solver.check()
        if status == z3.unknown:
            results.append(unknown_obligation(obligation_id(Kind.INTENT, intent.id), Kind.INTENT, intent.id, solver, intent.span,
                                    intent.requirements))
        elif status == z3.unsat:
            results.append(intent_obligation(vehicle, intent, None))
        else:
            raw, track, context = session.replay(solver.model())
            verdict = intent_obligation(vehicle, intent, (describe_run(vehicle, raw, track), track))
            results.append(Obligation(id=verdict.id, kind=verdict.kind, subject=verdict.subject, status=verdict.status,
                                      message=f"{verdict.message} ({_at(context)})",
                                      counterexample=verdict.counterexample, span=verdict.span,
                                      requirements=verdict.requirements, details=verdict.details))
    return results


def _robust(session: ContextSession) -> list[Obligation]:
    vehicle = session.vehicle
    if vehicle.robust is None:
        return []
    by_action = {c.action: c for c in vehicle.actuation.cases}
    results = []
    for scenario in vehicle.scenarios:
        case = by_action.get(scenario.action)
        failing = []
        undecided: list[z3.Solver] = []
        for interval in speed_samples(session.stimulus, vehicle.robust.low, vehicle.robust.high):
            track = speed_track(session.stimulus, scenario.motion, interval[0])
            status, solver, found = _failing_on_track(session, track, case, scenario.motion.depth)
            if status == z3.unknown:
                undecided.append(solver)
            elif found is not None:
                failing.append((interval, track, found[0]))
        if undecided and not failing:
            results.append(unknown_obligation(obligation_id(Kind.ROBUST, scenario.id), Kind.ROBUST, scenario.id, undecided[0],
                                    vehicle.robust.span, scenario.requirements))
        else:
            results.append(robust_obligation(vehicle, scenario, failing))
    return results


EXHAUSTIVE_COUNT = 200_000
"""Windows times range-rate readings up to which :func:`_exhaustive` counts the unclassified ones."""


def _exhaustive(session: ContextSession) -> list[Obligation]:
    """``exhaustive`` when an intent names the range rate: every window with the mate in view, at every
    reading of the tick's range rate, is of a class (at a rate of its depth's ``looming`` levels, when
    declared), or matched by an intent (at a rate it admits) or a situation.  Proved by one query; when
    violated, the unclassified windows counted by enumeration (each kind with its rate) up to
    :data:`EXHAUSTIVE_COUNT`, else each kind's least example by the solver."""
    from verifier.obligations.solver import SolverOptions, check_exhaustive
    from verifier.concrete.patterns import general_class, matches, unclassified_kind
    from verifier.smt.patterns import class_formula, in_view_term, situation_formula
    from verifier.concrete.stimulus import positions, situation_text, situation_tracks

    vehicle, stimulus = session.vehicle, session.stimulus
    if vehicle.exhaustive is None:
        return []
    if not stimulus.rates or all(i.looming is None for i in vehicle.intents) and not stimulus.looming:
        return check_exhaustive(vehicle, SolverOptions(timeout_s=session.timeout_ms / 1000))
    from verifier.counterexamples import UnclassifiedKind
    from verifier.obligations.explain import exhaustive_obligation

    mate, bounds = free_window(stimulus, session.ctx)
    shape = Shape(stimulus, mate, session.ctx)
    classified = [class_formula(shape, m.Motion(h, d)) for h in m.Horizontal for d in m.Depth]
    classified += [pattern_formula(shape, i) for i in vehicle.intents]
    classified += [situation_formula(shape, q) for q in vehicle.situations]
    solver = session.solver()
    solver.add(*bounds, in_view_term(shape), z3.Not(z3.Or(*classified)))
    status = solver.check()
    if status == z3.unknown:
        return [unknown_obligation("exhaustive", Kind.EXHAUSTIVE, "behaviour", solver, vehicle.exhaustive.span)]
    if status == z3.unsat:
        return [exhaustive_obligation(vehicle, (), None)]
    readings: list[str | None] = [None, *stimulus.rates]
    size = len(positions(stimulus)) ** stimulus.window * len(readings)
    if size > EXHAUSTIVE_COUNT:
        model = solver.model()
        track = decode_track(stimulus, model, mate)
        rate = int(model.eval(context_vars(session.ctx).rate, model_completion=True).as_long())
        example = f"{situation_text(track)} rate {readings[rate] or 'none'}"
        return [exhaustive_obligation(vehicle, [UnclassifiedKind("unclassified", None, example)], None)]
    situated = {t for q in vehicle.situations if len(q.steps) == stimulus.window for t in situation_tracks(stimulus, q)}
    declared = {depth for depth, _ in stimulus.looming}
    counts: dict[str, tuple[int, str]] = {}
    in_view_windows = 0
    for track in itertools.product(positions(stimulus), repeat=stimulus.window):
        if all(sector is None for sector, _ in track):
            continue
        motion = general_class(stimulus, track)
        for rate in (readings if track[0][0] is not None else [None]):
            in_view_windows += 1
            if motion is not None and (motion.depth not in declared or rate in stimulus.looming_of(motion.depth)):
                continue
            if track in situated or any(matches(stimulus, i, track) and (i.looming is None or rate in i.looming)
                                        for i in vehicle.intents):
                continue
            base = unclassified_kind(stimulus, track) or (
                f"{motion.horizontal.value} {motion.depth.value}" if motion is not None else "unclassified")
            kind = f"{base}, rate {rate or 'none'}"
            count, example = counts.get(kind, (0, f"{situation_text(track)} rate {rate or 'none'}"))
            counts[kind] = (count + 1, example)
    if not counts:
        raise RuntimeError("exhaustive: z3 found an unclassified window, but the enumeration finds none")
    kinds = [UnclassifiedKind(kind, count, example) for kind, (count, example) in counts.items()]
    return [exhaustive_obligation(vehicle, kinds, in_view_windows)]


def undecided_bounds(vehicle: m.Vehicle) -> list[Obligation]:
    """The declared activity bounds, each *unknown*: not yet computed over carried state."""
    if vehicle.bounds is None:
        return []
    return [Obligation(id=obligation_id(Kind.BOUND, limit.quantity.value), kind=Kind.BOUND, subject=limit.quantity.value,
                       status=Status.UNKNOWN, span=limit.span,
                       message="not decided: activity bounds over carried state and per-tick channels are not "
                               "yet computed; never counted as a pass")
            for limit in vehicle.bounds.limits]


def check_context_circuit(vehicle: m.Vehicle, timeout_s: float, kinds: frozenset[str] | None = None) -> list[Obligation]:
    """Every window obligation of a circuit that reads the tick context, in catalogue order."""
    if vehicle.stimulus is None:
        return []
    session = ContextSession(vehicle, timeout_s)
    return [o for kind in Kind if kind in _DECIDERS and (kinds is None or kind in kinds) for o in _DECIDERS[kind](session)]


_DECIDERS: dict[Kind, Callable[[ContextSession], list[Obligation]]] = {
    Kind.TABLE: _tables, Kind.ACTION: _actions, Kind.PERCEPTION: _perception, Kind.SITUATION: _situations,
    Kind.DETERMINISM: lambda s: [_determinism(s)], Kind.REALIZABILITY: lambda s: [_realizability(s)],
    Kind.COVERAGE: lambda s: [_coverage(s)], Kind.INTENT: _intents, Kind.EXHAUSTIVE: _exhaustive, Kind.ROBUST: _robust,
}
"""The window obligations each kind gives rise to, decided in :class:`~verifier.results.Kind` order."""

