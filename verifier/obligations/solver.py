"""The SMT proof obligations: ``table``, ``action``, ``perception``, ``situation``, ``determinism``,
``realizability``, ``coverage``.

Every verdict comes from a z3 query over the bounded unrolling of the circuit
(:mod:`verifier.smt.encode`): *proved* means the negation of the claim is unsat;
*violated* means z3 found a model, which is replayed in the concrete interpreter
and shown step by step; a query that hits its time limit is *unknown*.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Protocol

import z3

from verifier.concrete import logic
from verifier import model as m
from verifier.counterexamples import (CellMismatch, Collision, Collisions, FailingTrack, Overlap,
                                      PerceptionFailure, SituationFailure, TableMismatch, UnclassifiedKind,
                                      Unreachable, WrongAction)
from verifier.counterexamples import Replay
from verifier.obligations.explain import (MAX_FAILING_STATES, FailingOutputs, coverage_obligation, describe_run, exhaustive_obligation,
                              demands_elsewhere, intent_obligation, overlap_message, overlap_span, realizability_message,
                              robust_obligation, scenario_vector, trace_back)
from verifier.obligations.explain import levels as _levels
from verifier.obligations.explain import why_not as _why_not
from verifier.notation import output_vector as _bits
from verifier.notation import output_vector_of
from verifier.results import Kind, Obligation, Status, obligation_id, table_row_id
from verifier.obligations.diagnose import tracks_answered
from verifier.concrete.cone import output_cone
from verifier.concrete.semantics import CompiledCircuit, Run, compile_circuit, never_true_outputs, output_values, run_circuit
from verifier.smt.domain import MateVars, decode_track, domain_steps, sector_codes
from verifier.smt.encode import Encoding, encode_circuit, symbolic_inputs
from verifier.smt.logic import encode_selected, forbidden_states
from verifier.concrete.patterns import matches, unclassified_counts
from verifier.smt.patterns import (Shape, class_formula, free_window, in_view_term, kind_formulas, least_window,
                                   pattern_formula, situation_formula)
from verifier.smt.steady import CHECK_PARAMS, global_params, steady
from verifier.records import record
from verifier.concrete.stimulus import (Track, class_tracks, mate_track, sensor_inputs, situation_size, situation_text,
                               positions, speed_samples, speed_track)


@record
class SolverOptions:
    timeout_s: float = 10.0
    seed: int = 0


if TYPE_CHECKING:
    from verifier.smt.smtlib import SecondSolver

SECOND_SOLVER_FROM = 10**6
"""Above this many windows (the enumeration engine's limit, verifier.concrete.batched.MAX_WINDOWS; a test keeps
them equal) a verdict-only query over the whole domain goes to yices first, when it is installed: on
those queries it answered in 0.01-0.3 s where z3 needed 3-40 s (verifier/smt/smtlib.py;
benchmarks/results/issue16_status.md)."""
SECOND_FIRST_S = 3.0
"""How long yices may take on such a query before z3 is asked instead (at most the query's time limit)."""


class _Query:
    """One independent query: assertions collected, then checked in a push/pop scope."""

    decided_by = ""
    """The solver that gave the verdict when it was not z3 (:class:`_Preprocessed`), else empty."""

    def __init__(self, shared: z3.Solver):
        self._shared = shared
        self._assertions: list[z3.BoolRef] = []
        self._model: z3.ModelRef | None = None
        self._reason = ""

    def add(self, *constraints: z3.BoolRef) -> None:
        self._assertions.extend(constraints)

    def check(self) -> z3.CheckSatResult:
        self._shared.push()
        try:
            self._shared.add(*self._assertions)
            status = self._shared.check()
            if status == z3.sat:
                self._model = self._shared.model()
            elif status == z3.unknown:
                self._reason = self._shared.reason_unknown()
        finally:
            self._shared.pop()
        return status

    def model(self) -> z3.ModelRef:
        assert self._model is not None, "model() after a check that was not sat"
        return self._model

    def least_model(self, choices: Sequence[Sequence[z3.BoolRef]]) -> z3.ModelRef:
        """After a sat :meth:`check`: the model whose choice at each position is the first one (in the
        order given) still satisfiable with the choices made before -- the lexicographically least
        solution, whatever model z3 happened to find first.  A choice the current model already
        satisfies needs no query; a candidate z3 cannot decide in time is skipped; if the final check
        is not sat, the first model is kept."""
        solver = self._shared
        known = self.model()
        solver.push()
        try:
            solver.add(*self._assertions)
            for options in choices:
                for option in options:
                    taken, known = _take(solver, option, known)
                    if taken:
                        break
            self._model = known
        finally:
            solver.pop()
        return self.model()

    def reason_unknown(self) -> str:
        return self._reason


class _Preprocessed(_Query):
    """One query on a solver of its own that preprocesses its assertions (z3 eliminates the
    sensor variables the domain defines and propagates constants) before the SMT core runs:
    several times faster than the shared incremental solver for a query over the whole domain.
    Only for queries whose verdict alone is used (a model may differ from the shared solver's).

    With ``second`` (the session's :meth:`_Session.second_solver`: a domain beyond enumeration, and
    yices installed), yices is asked first, for at most :data:`SECOND_FIRST_S`; its ``sat`` or ``unsat``
    is the verdict (:attr:`decided_by` names it), and z3 answers only when yices does not, within what is
    left of the query's time limit."""

    def __init__(self, shared: z3.Solver, ctx: z3.Context, second: SecondSolver | None, timeout_s: float):
        super().__init__(shared)
        self._ctx, self._second, self._limit = ctx, second, timeout_s

    def check(self) -> z3.CheckSatResult:
        if self._second is not None:
            from verifier.smt import smtlib

            answer = smtlib.solve(self._second, smtlib.script(self._assertions, self._ctx),
                                  min(self._limit, SECOND_FIRST_S))
            if answer.status in ("sat", "unsat"):
                self.decided_by = self._second.label
                return z3.sat if answer.status == "sat" else z3.unsat
            # the query's time limit is the sum over both solvers: z3 has what yices left of it
            self._shared.set("timeout", max(1, int((self._limit - answer.seconds) * 1000)))
        self._shared.add(*self._assertions)
        status = self._shared.check()
        if status == z3.unknown:
            self._reason = self._shared.reason_unknown()
        return status

    def model(self) -> z3.ModelRef:
        raise AssertionError("a preprocessed query gives a verdict, not a model")


@record
class Concrete:
    """The circuit on one concrete input: final potentials and output readouts as z3 constants, and the run."""

    final: dict[str, z3.ArithRef]
    outputs: dict[str, z3.BoolRef]
    run: Run


class _Session:
    """One z3 context per check; every query gets the same time limit and seed."""

    def __init__(self, vehicle: m.Vehicle, options: SolverOptions):
        self.vehicle = vehicle
        self.options = options
        self.ctx = z3.Context()
        self.compiled = compile_circuit(vehicle.circuit)
        assert vehicle.stimulus is not None
        self.stimulus = vehicle.stimulus
        self.window = vehicle.stimulus.window
        self._tracks: dict[Track, tuple[Concrete, dict[str, tuple[int, ...]]]] = {}
        self._symbolic: dict[int, tuple[Encoding, list[z3.BoolRef], dict[int, MateVars]]] = {}
        self._domain_steps: list[list[z3.BoolRef]] = []
        self._selected: dict[tuple[int, tuple[bool, ...]], tuple[m.Case, z3.BoolRef]] = {}
        self._ground: z3.Solver | None = None
        self._constants: dict[int, z3.ArithRef] = {}
        self._truth = {True: z3.BoolVal(True, self.ctx), False: z3.BoolVal(False, self.ctx)}
        self._shared: z3.Solver | None = None
        self._silent: frozenset[str] | None = None
        self._second: tuple[SecondSolver | None] | None = None

    def solver(self) -> _Query:
        """A fresh query on a fresh z3 solver with the session's seed and time limit, so that what a
        query answers depends on its own assertions, not on the queries before it."""
        return self.search_solver()

    def search_solver(self) -> _Query:
        """A query like :meth:`solver`'s that only looks for a counterexample (the verdict comes from
        other queries), like the candidate queries of :meth:`_Query.least_model`: a session that
        records its verdict queries (``check --confirm``, ``export --smt2``) does not record these."""
        solver = z3.Solver(ctx=self.ctx)
        solver.set("timeout", max(1, int(self.options.timeout_s * 1000)))
        solver.set("random_seed", self.options.seed)
        return _Query(solver)

    def selected(self, case: m.Case, outputs: Mapping[str, z3.BoolRef]) -> z3.BoolRef:
        """:func:`verifier.smt.logic.encode_selected` on constant outputs (a concrete track's), built once
        per case and output state: many tracks share an output state."""
        key = (id(case), tuple(z3.is_true(outputs[o]) for o in self.vehicle.circuit.outputs))
        if key not in self._selected:  # the case is kept with its formula, so that its id stays its own
            self._selected[key] = (case, encode_selected(self.vehicle.actuation, case, outputs, self.ctx))
        return self._selected[key][1]

    @property
    def records(self) -> bool:
        """Whether this session wraps its queries (``check --confirm`` and ``export --smt2`` record them
        for a second solver).  Such a session asks every claim over the domain by the queries over the
        whole domain, never by a query on one window z3 or the interpreter found (the shortcuts of
        :func:`check_determinism`, :func:`check_intents` and :func:`check_realizability`): what the
        second solver re-solves is then the claim itself, not the evaluation of one window."""
        return type(self).solver is not _Session.solver

    def ground_solver(self) -> _Query:
        """A query over ground assertions (the circuit on a concrete input: no variable in them), checked
        in a push/pop scope of one solver the session keeps for such queries.  A ground query has one
        answer whatever the solver's history, and a fresh solver's first push and check cost ~1.3 ms,
        forty times a scope on a solver already set up (about 100 such queries per check).  A session
        that :attr:`records` its queries gets an ordinary one, so that it sees every query."""
        if self.records:
            return self.solver()
        if self._ground is None:
            self._ground = z3.Solver(ctx=self.ctx)
            self._ground.set("timeout", max(1, int(self.options.timeout_s * 1000)))
            self._ground.set("random_seed", self.options.seed)
        return _Query(self._ground)

    def preprocessed_solver(self) -> _Query:
        """A fresh :class:`_Preprocessed` query with the session's time limit and seed."""
        solver = z3.Then("simplify", "solve-eqs", "propagate-values", "simplify", "smt", ctx=self.ctx).solver()
        solver.set("timeout", max(1, int(self.options.timeout_s * 1000)))
        solver.set("random_seed", self.options.seed)
        return _Preprocessed(solver, self.ctx, self.second_solver(), self.options.timeout_s)

    def second_solver(self) -> SecondSolver | None:
        """yices (:mod:`verifier.smt.smtlib`), for the verdict-only queries over the whole domain, when the
        domain has more than :data:`SECOND_SOLVER_FROM` windows (beyond enumeration: small domains are
        quick for z3, and the Opportunist checks never start a process) and yices is installed; never in a
        session that records its queries (``check --confirm`` asks yices itself, as the second opinion on
        z3's queries).  Looked up once per session."""
        if self._second is None:
            size = len(positions(self.stimulus)) ** self.window
            found = None
            if not self.records and size > SECOND_SOLVER_FROM:
                from verifier.smt import smtlib

                found = smtlib.find_solver()
            self._second = (found,)
        return self._second[0]

    def scenario_encoding(self, scenario: m.Scenario) -> tuple[Concrete, dict[str, tuple[int, ...]]]:
        """The circuit's final state on the scenario's concrete input (computed once per scenario)."""
        return self.track_encoding(mate_track(self.stimulus, scenario.motion))

    def track_encoding(self, track: Track) -> tuple[Concrete, dict[str, tuple[int, ...]]]:
        """The circuit's final state on the concrete input of one track, as z3 constants (computed once
        per track), and the sensor inputs.

        On a concrete input the unrolling of :mod:`verifier.smt.encode` simplifies to constants, the
        final potentials the interpreter computes (the two executions agree: tests/test_agreement.py);
        building and folding it cost 0.75 s (profiled) for the published spec's 41 tracks at window 4,
        growing with the window, so the constants are taken from the interpreter's run: the queries
        over them are the same (the same constants) and ask the same claims."""
        if track not in self._tracks:
            values = sensor_inputs(self.stimulus, self.vehicle.circuit, track)
            run = run_circuit(self.compiled, values, self.window)
            final = run.final
            readout = self.vehicle.circuit.readout
            self._tracks[track] = (Concrete(
                final={n: self._constant(v) for n, v in final.items()},
                outputs={n: self._truth[final[n] >= readout] for n in self.vehicle.circuit.outputs},
                run=run), values)
        return self._tracks[track]

    def silent_outputs(self) -> frozenset[str]:
        """:func:`verifier.concrete.semantics.never_true_outputs` of the circuit over the stimulus (computed once)."""
        if self._silent is None:
            self._silent = never_true_outputs(self.vehicle.circuit, self.window, self.stimulus.max_intensity)
        return self._silent

    def _constant(self, value: int) -> z3.ArithRef:
        """``z3.IntVal(value)`` of the session's context, made once per value (z3 shares the term anyway)."""
        if value not in self._constants:
            self._constants[value] = z3.IntVal(value, self.ctx)
        return self._constants[value]

    def symbolic_encoding(self, window: int | None = None) -> tuple[Encoding, list[z3.BoolRef], dict[int, MateVars]]:
        """The unrolling over every input the stimulus model allows (built once), over the stimulus
        window or (``window``) its first steps: a step's terms depend only on the steps up to it, so the
        unrolling over the first ``n`` steps is the whole one's terms of steps ``1..n``, with the domain
        constraints of those steps and the readout of the potentials at step ``n``."""
        if not self._symbolic:
            inputs = symbolic_inputs(self.vehicle.circuit, self.window, self.ctx)
            steps, mate = domain_steps(self.stimulus, self.vehicle.circuit, inputs, self.ctx)
            self._domain_steps = steps
            self._symbolic[self.window] = (encode_circuit(_output_cone(self.compiled), self.window, inputs, self.ctx),
                                           [c for step in steps for c in step], mate)
        steps = self.window if window is None else window
        if steps not in self._symbolic:
            whole, _, mate = self._symbolic[self.window]
            first = (lambda key: key[1] <= steps)
            final = {n: (whole.residuals[(n, steps)] if steps >= 1 else self._constant(0)) for n in whole.final}
            readout = self._constant(self.vehicle.circuit.readout)
            self._symbolic[steps] = (Encoding(
                window=steps,
                inputs={k: v for k, v in whole.inputs.items() if first(k)},
                potentials={k: v for k, v in whole.potentials.items() if first(k)},
                residuals={k: v for k, v in whole.residuals.items() if first(k)},
                spikes={k: v for k, v in whole.spikes.items() if first(k)},
                final=final,
                outputs={o: final[o] >= readout for o in self.vehicle.circuit.outputs},
            ), [c for step in self._domain_steps[:steps] for c in step], {t: mate[t] for t in mate if t <= steps})
        return self._symbolic[steps]


def _output_cone(compiled: CompiledCircuit) -> CompiledCircuit:
    """:func:`verifier.concrete.cone.output_cone` compiled: what the queries over the symbolic unrolling ask about (its
    ``outputs`` and ``inputs``; nothing reads the other neurons' terms of it); ``compiled`` itself when the outputs
    read every neuron.  At N = 10,000, W = 4 the whole unrolling took 2.5 s of the check's 10 s (issue 30)."""
    cone = output_cone(compiled.circuit)
    return compiled if cone is compiled.circuit else compile_circuit(cone)


class Undecided(Protocol):
    """A query that can say why it has no answer (a z3 solver, a :class:`_Query`)."""

    def reason_unknown(self) -> str: ...


def unknown_obligation(oid: str, kind: Kind, subject: str, solver: Undecided, span: m.Span | None,
                       requirements: tuple[str, ...] = ()) -> Obligation:
    """The *unknown* verdict of a query at its time limit, with the solver's reason."""
    reason = solver.reason_unknown() or "solver returned unknown"
    return Obligation(id=oid, kind=kind, subject=subject, status=Status.UNKNOWN, message=f"no verdict: {reason}", counterexample=None,
                      span=span, requirements=requirements)


def _position_choices(session: _Session, mate: Mapping[int, MateVars]) -> list[list[z3.BoolRef]]:
    """Per step, the mate's positions as formulas in the order of :func:`verifier.concrete.stimulus.positions`."""
    levels = range(1, session.stimulus.max_intensity + 1)
    codes = range(1, len(session.stimulus.sectors) + 1)
    return [[mate[t].sector == 0, *(z3.And(mate[t].sector == k, mate[t].proximity == p) for k in codes for p in levels)]
            for t in sorted(mate)]


def _least_window(session: _Session, query: _Query, mate: Mapping[int, MateVars]) -> z3.ModelRef:
    """The lexicographically least window satisfying ``query`` (sat): per step, out of view first, then
    by sector in the stimulus' listing order, then by proximity -- the order of the enumeration engine's
    windows, so the counterexample shown does not depend on query order or on z3's search."""
    return query.least_model(_position_choices(session, mate))


def _least_track(session: _Session, query: _Query, mate: Mapping[int, MateVars],
                 fails: Callable[[Track], bool] | None) -> Track:
    """:func:`_least_window`'s window, with the interpreter's shortcut: before a candidate position of
    a step is put to z3, the window of the positions chosen so far, the candidate, and every later step
    out of view is run; if it ``fails`` (the query's claim, evaluated concretely), it is the least
    window: each earlier candidate of the step was shown unsatisfiable (or, as in
    :meth:`_Query.least_model`, skipped), and out of view throughout is the least completion.  This
    replaces the queries that would fix each later step out of view one by one (three of the five
    queries of determinism's search on the published spec, ~50 ms).  Without ``fails``, or in a
    session that :attr:`~_Session.records` its queries, :meth:`_Query.least_model` as it is."""
    if fails is None or session.records:
        return decode_track(session.stimulus, _least_window(session, query, mate), mate)
    found = _least_track_from(session, query, mate, fails, query.model())
    assert found is not None, "the search keeps the model it starts from"
    return found


def _take(solver: z3.Solver, option: z3.BoolRef, known: z3.ModelRef | None) -> tuple[bool, z3.ModelRef | None]:
    """One step of a least-solution search: keep ``option`` (asserted on ``solver``) when the model in hand
    satisfies it, else when a scoped query finds it satisfiable (its model becomes the one in hand)."""
    if known is not None and z3.is_true(known.eval(option, model_completion=True)):
        solver.add(option)  # the model in hand shows it satisfiable
        return True, known
    solver.push()
    solver.add(option)
    found = solver.check() == z3.sat
    if found:
        known = solver.model()
    solver.pop()
    if found:
        solver.add(option)
    return found, known


def _least_track_from(session: _Session, query: _Query, mate: Mapping[int, MateVars], fails: Callable[[Track], bool],
                      known: z3.ModelRef | None) -> Track | None:
    """The search of :func:`_least_track` on ``query``'s assertions, from the model ``known`` of a sat
    check, or (None) from no model: then a failing window must be known to exist, and every candidate
    not settled by the shortcut is a query.  None when the search ends with no model (every query
    undecided)."""
    order = positions(session.stimulus)
    choices = _position_choices(session, mate)
    rest = ((None, 0),) * len(choices)
    solver = query._shared
    chosen: list[int] | None = []  # None once a step has no position chosen (all skipped): no shortcut
    # a failing window with the positions chosen so far: the model's, or one the interpreter showed failing
    hand: Track | None = decode_track(session.stimulus, known, mate) if known is not None else None
    solver.push()
    try:
        solver.add(*query._assertions)
        for options in choices:
            picked = None
            for k, option in enumerate(options):
                if chosen is not None:
                    step = len(chosen)
                    window = tuple(order[i] for i in chosen) + (order[k],) + rest[step + 1:]
                    if fails(window):
                        return window
                    # the later steps of the failing window in hand: if they fail with this position too,
                    # the position is possible and no query is needed
                    if hand is not None:
                        candidate = window[:step + 1] + hand[step + 1:]
                        if hand[step] == order[k] or fails(candidate):
                            solver.add(option)
                            if hand[step] != order[k]:
                                known = None  # the model in hand does not have this position
                            picked, hand = k, candidate
                            break
                taken, known = _take(solver, option, known)
                if taken:
                    picked = k
                    hand = decode_track(session.stimulus, known, mate) if known is not None else None
                    break
            chosen = chosen + [picked] if chosen is not None and picked is not None else None
    finally:
        solver.pop()
    if known is not None:
        return decode_track(session.stimulus, known, mate)
    return hand


def _replay_model(session: _Session, model: z3.ModelRef, mate: Mapping[int, MateVars]) -> tuple[Run, Track]:
    track = decode_track(session.stimulus, model, mate)
    values = sensor_inputs(session.stimulus, session.vehicle.circuit, track)
    return run_circuit(session.compiled, values, session.window), track


def _holds_on(session: _Session, formulas: Sequence[z3.BoolRef], enc: Encoding, mate: Mapping[int, MateVars],
              track: Track) -> bool:
    """Whether ``formulas`` (over the whole window's mate and input variables) hold on ``track``: a ground
    query (:meth:`_Session.ground_solver`), the variables replaced by the track's values (out of view,
    proximity 1) -- sat shows the query with the ``formulas`` satisfiable.  (The same query with the
    mate's positions asserted instead of substituted took z3 over 10 s on a window of 64 steps.)"""
    index, ctx = sector_codes(session.stimulus), session.ctx
    pairs: list[tuple[z3.ExprRef, z3.ExprRef]] = []
    for t, (sector, proximity) in zip(sorted(mate), track):
        pairs.append((mate[t].sector, z3.IntVal(index[sector] if sector is not None else 0, ctx)))
        pairs.append((mate[t].proximity, z3.IntVal(proximity if sector is not None else 1, ctx)))
    values = sensor_inputs(session.stimulus, session.vehicle.circuit, track)
    for (sensor, t), term in enc.inputs.items():
        if not z3.is_int_value(term):
            pairs.append((term, z3.IntVal(values[sensor][t - 1], ctx)))
    query = session.ground_solver()
    query.add(z3.substitute(z3.And(*formulas), *pairs) if pairs else z3.And(*formulas))
    return query.check() == z3.sat


def _short_windows(window: int) -> list[int]:
    """The window lengths :func:`_least_final_window` tries: 1, 2, 4, ... below ``window``."""
    lengths, n = [], 1
    while n < window:
        lengths.append(n)
        n *= 2
    return lengths


def _least_final_window(session: _Session, bad: Callable[[Encoding], z3.BoolRef], least: bool = True,
                        fails: Callable[[Track], bool] | None = None) -> Track | None:
    """The lexicographically least window (of the stimulus window ``W``) on which ``bad`` holds -- a
    claim about the circuit's final state alone -- found on a shorter window; None when no window of
    :func:`_short_windows` length shows one (the caller then searches the whole window).

    Why a shorter window gives the same window: out of view every sensor reads 0, and a circuit at rest
    (every potential 0, no spike: thresholds are at least 1) stays at rest on silent input, so
    ``_ + w`` ends in the state ``w`` ends in.  Out of view is the least position of a step, so the
    windows of length ``W`` that begin with ``W - n`` steps out of view are the first ``b ** n`` of the
    lexicographic order (``b`` positions per step), and ``w -> _ * (W - n) + w`` maps the windows of
    length ``n`` onto them keeping order and the final state.  If some window of length ``n`` fails,
    the least failing window of length ``W`` lies among those first ones, so it is the image of the
    least failing window of length ``n``: that one is found by the same least-model search, on an
    unrolling of ``n`` steps instead of ``W`` (the search on the whole window at window 16 took ~12 s).
    A query at its time limit counts as no window shown.  The queries here only look for the window
    (:meth:`_Session.search_solver`); the caller decides on the whole window.  With ``least`` False,
    any window z3 shows (a witness that ``bad`` is satisfiable, when only the verdict is used);
    ``fails``, ``bad`` evaluated concretely on a window, lets the search take the interpreter's
    shortcut (:func:`_least_track`)."""
    for n in _short_windows(session.window):
        enc, domain, mate = session.symbolic_encoding(n)
        query = session.search_solver()  # finds a window; the caller's query on the whole window decides
        query.add(*domain, bad(enc))
        if query.check() != z3.sat:
            continue
        short = _least_track(session, query, mate, fails) if least else decode_track(session.stimulus, query.model(), mate)
        return ((None, 0),) * (session.window - n) + short
    return None


def table_claims(table: m.Table, row: m.Row, final: Mapping[str, z3.ArithRef],
                 ctx: z3.Context) -> list[tuple[str, z3.ArithRef, int, m.Cell]]:
    """The published numbers of ``row`` as claims ``(column, term, published, cell)`` over the final
    potentials ``final``: each cell, then each aggregate (a sum, or a count of the nonzero columns)."""
    claims: list[tuple[str, z3.ArithRef, int, m.Cell]] = []
    for cell in row.cells:
        claims.append((cell.column, final[cell.column], cell.value, cell))
    for aggregate, cell in zip(table.aggregates, row.aggregates):
        terms = [final[c] for c in aggregate.columns or table.columns]
        if aggregate.function == "sum":
            term = z3.Sum(*terms) if terms else z3.IntVal(0, ctx)
        else:
            one, zero = z3.IntVal(1, ctx), z3.IntVal(0, ctx)
            term = z3.Sum(*[z3.If(t != 0, one, zero) for t in terms])
        claims.append((aggregate.id, term, cell.value, cell))
    return claims


def check_tables(vehicle: m.Vehicle, options: SolverOptions = SolverOptions(), session: _Session | None = None) -> list[Obligation]:
    """For each scenario, every published cell (and aggregate) equals what the circuit computes."""
    session = session or _Session(vehicle, options)
    results = []
    for table in vehicle.tables:
        for row in table.rows:
            scenario = vehicle.scenario(row.scenario)
            enc, values = session.scenario_encoding(scenario)
            oid = table_row_id(len(vehicle.tables), table.id, row.scenario)
            claims = table_claims(table, row, enc.final, session.ctx)
            solver = session.ground_solver()
            solver.add(z3.Or(*[term != z3.IntVal(v, session.ctx) for _, term, v, _ in claims]))
            status = solver.check()
            if status == z3.unknown:
                results.append(unknown_obligation(oid, Kind.TABLE, row.scenario, solver, row.span, scenario.requirements))
                continue
            if status == z3.unsat:
                results.append(Obligation(id=oid, kind=Kind.TABLE, subject=row.scenario, status=Status.PROVED,
                                          message=f"all {len(claims)} published cells of {row.scenario} are reproduced",
                                          span=row.span, requirements=scenario.requirements))
                continue
            model = solver.model()
            mismatches = []
            for name, term, published, cell in claims:
                computed = model.eval(term, model_completion=True).as_long()
                if computed != published:
                    mismatches.append(CellMismatch(name, published, computed, str(cell.span) if cell.span else None))
            run = enc.run
            cex = TableMismatch(describe_run(vehicle, run, mate_track(session.stimulus, scenario.motion)), row.scenario,
                                tuple(mismatches))
            text = "; ".join(f"{x.column} published {x.published}, computed {x.computed}" for x in mismatches)
            first = next((c.span for _, _, _, c in claims if c.column == mismatches[0].column), row.span) \
                if mismatches else row.span
            results.append(Obligation(id=oid, kind=Kind.TABLE, subject=row.scenario, status=Status.VIOLATED,
                                      message=f"{row.scenario}: {text}", counterexample=cex, span=first,
                                          requirements=scenario.requirements))
    return results


def _selects(session: _Session, track: Track, case: m.Case | None) -> tuple[_Query, z3.CheckSatResult]:
    """Ask whether the logic, on the circuit's outputs for ``track``, can select anything but ``case``.

    ``action`` and ``perception`` both ask this of a scenario's own track (each obligation has its
    own query).  The outputs are constants: a ground query."""
    enc, _ = session.track_encoding(track)
    solver = session.ground_solver()
    if case is not None:
        solver.add(z3.Not(session.selected(case, enc.outputs)))
    return solver, solver.check()


def _track_counterexample(session: _Session, track: Track) -> Replay:
    concrete, _ = session.track_encoding(track)
    return describe_run(session.vehicle, concrete.run, track)


def check_actions(vehicle: m.Vehicle, options: SolverOptions = SolverOptions(), session: _Session | None = None) -> list[Obligation]:
    """For each scenario, the logic applied to the circuit's outputs selects exactly the intended action."""
    session = session or _Session(vehicle, options)
    by_action = {c.action: c for c in vehicle.actuation.cases}
    results = []
    for scenario in vehicle.scenarios:
        oid = obligation_id(Kind.ACTION, scenario.id)
        span = scenario.action_span or scenario.span
        case = by_action.get(scenario.action)
        track = mate_track(session.stimulus, scenario.motion)
        solver, status = _selects(session, track, case)
        if status == z3.unknown:
            results.append(unknown_obligation(oid, Kind.ACTION, scenario.id, solver, span, scenario.requirements))
            continue
        if status == z3.unsat:
            results.append(Obligation(id=oid, kind=Kind.ACTION, subject=scenario.id, status=Status.PROVED,
                                      message=f"{scenario.id} yields exactly {scenario.action}", span=span,
                                      requirements=scenario.requirements))
            continue
        run = _track_counterexample(session, track)
        results.append(Obligation(id=oid, kind=Kind.ACTION, subject=scenario.id, status=Status.VIOLATED,
                                  message=f"{scenario.id} should yield {scenario.action}, but "
                                  f"{_why_not(vehicle, run, case, scenario.action)}",
                                  counterexample=WrongAction(run, scenario.id, str(scenario.action)), span=span,
                                      requirements=scenario.requirements))
    return results


def check_perception(vehicle: m.Vehicle, options: SolverOptions = SolverOptions(),
                     session: _Session | None = None) -> list[Obligation]:
    """For each scenario, every clearly classified window of its motion class yields exactly its
    intended action (:func:`verifier.concrete.stimulus.classify_track`): the scenario's own track and the
    same crossing at every other distance the class allows.  This is ``bvverify fuzz``'s
    ``perception`` property, proved over all such windows."""
    session = session or _Session(vehicle, options)
    by_action = {c.action: c for c in vehicle.actuation.cases}
    results = []
    for scenario in vehicle.scenarios:
        oid = obligation_id(Kind.PERCEPTION, scenario.id)
        span = scenario.span
        case = by_action.get(scenario.action)
        motion = scenario.motion
        name = f"{motion.horizontal.value} {motion.depth.value}"
        tracks = class_tracks(session.stimulus, motion)
        failing: list[tuple[FailingTrack, Replay]] = []
        undecided: list[str] = []
        for track in tracks:
            solver, status = _selects(session, track, case)
            if status == z3.unknown:
                undecided.append(f"levels {_levels(track)}: {solver.reason_unknown() or 'solver returned unknown'}")
            elif status == z3.sat:
                run = _track_counterexample(session, track)
                failing.append((FailingTrack(_levels(track), _why_not(vehicle, run, case, scenario.action)), run))
        listing = ", ".join(_levels(t) for t in tracks)
        details = {"class": name, "tracks": [_levels(t) for t in tracks]}
        if failing:
            text = "; ".join(f"levels {f.levels}: {f.why}" for f, _ in failing)
            cex = PerceptionFailure(failing[0][1], scenario.id, str(scenario.action), tuple(f for f, _ in failing))
            results.append(Obligation(id=oid, kind=Kind.PERCEPTION, subject=scenario.id, status=Status.VIOLATED,
                                      message=f"a clearly classified {name} window should yield {scenario.action}, but not on "
                                      f"{len(failing)} of its {len(tracks)} track(s) ({text})",
                                      counterexample=cex, span=span, requirements=scenario.requirements, details=details))
        elif undecided:
            results.append(Obligation(id=oid, kind=Kind.PERCEPTION, subject=scenario.id, status=Status.UNKNOWN,
                                      message="no verdict: " + "; ".join(undecided), span=span,
                                          requirements=scenario.requirements,
                                      details=details))
        else:
            results.append(Obligation(id=oid, kind=Kind.PERCEPTION, subject=scenario.id, status=Status.PROVED,
                                      message=f"every clearly classified {name} window ({len(tracks)} track(s), proximity "
                                      f"levels {listing}) yields exactly {scenario.action}", span=span,
                                      requirements=scenario.requirements, details=details))
    return results


def check_situations(vehicle: m.Vehicle, options: SolverOptions = SolverOptions(),
                     session: _Session | None = None) -> list[Obligation]:
    """For each ``situation``, every window it stands for (:func:`verifier.concrete.stimulus.situation_tracks`)
    yields exactly its intended action: one query over the symbolic input domain with the mate's
    position fixed to the situation's window (levels free where the window leaves them open)."""
    session = session or _Session(vehicle, options)
    by_action = {c.action: c for c in vehicle.actuation.cases}
    index = sector_codes(session.stimulus)
    results = []
    for situation in vehicle.situations:
        oid = obligation_id(Kind.SITUATION, situation.id)
        span = situation.span
        case = by_action.get(situation.action)
        count = situation_size(session.stimulus, situation)
        details = {"window": situation.pattern(), "tracks": count}
        enc, domain, mate = session.symbolic_encoding()
        solver = session.solver()
        solver.add(*domain)
        for t, step in enumerate(situation.steps, start=1):
            where = mate.get(t)
            if where is None:
                continue  # a circuit without sensors: nothing reads the mate's position
            solver.add(where.sector == z3.IntVal(index[step.sector] if step.sector else 0, session.ctx))
            if step.level is not None:
                solver.add(where.proximity == z3.IntVal(step.level, session.ctx))
        if case is not None:
            solver.add(z3.Not(encode_selected(vehicle.actuation, case, enc.outputs, session.ctx)))
        status = solver.check()
        if status == z3.unknown:
            results.append(unknown_obligation(oid, Kind.SITUATION, situation.id, solver, span, situation.requirements))
            continue
        if status == z3.unsat:
            results.append(Obligation(id=oid, kind=Kind.SITUATION, subject=situation.id, status=Status.PROVED,
                                      message=f"every window {situation.pattern()} ({count} track(s)) yields exactly "
                                      f"{situation.action}", span=span, requirements=situation.requirements,
                                          details=details))
            continue
        replayed, track = _replay_model(session, _least_window(session, solver, mate), mate)
        run = describe_run(vehicle, replayed, track)
        shown = situation_text(track) or situation.pattern()
        results.append(Obligation(id=oid, kind=Kind.SITUATION, subject=situation.id, status=Status.VIOLATED,
                                  message=f"the window {situation.pattern()} should yield {situation.action}, but on "
                                  f"{shown} {_why_not(vehicle, run, case, situation.action)}",
                                  counterexample=SituationFailure(run, situation.id, str(situation.action)), span=span,
                                  requirements=situation.requirements, details=details))
    return results


def _overlapping(vehicle: m.Vehicle, compiled: CompiledCircuit, stimulus: m.Stimulus, track: Track) -> bool:
    """:func:`_overlaps` on the interpreter's run of ``track`` (its length is the window): two guards hold,
    or (without ``otherwise``) none; for ordered cases only the latter."""
    actuation = vehicle.actuation
    run = run_circuit(compiled, sensor_inputs(stimulus, vehicle.circuit, track), len(track))
    holding = logic.holding_cases(actuation, logic.output_map(vehicle.circuit.outputs, output_values(compiled, run)))
    none = logic.otherwise_case(actuation) is None and not holding
    return none if actuation.mode is m.ActuationMode.ORDERED else len(holding) >= 2 or none


def check_determinism(vehicle: m.Vehicle, options: SolverOptions = SolverOptions(), session: _Session | None = None) -> Obligation:
    """No output state the circuit can reach (over the whole input domain) satisfies two guards at once.

    When violated, the least failing window comes from the shortest windows first
    (:func:`_least_final_window`) and is confirmed on the whole window by a ground query
    (:func:`_holds_on`); only when no window of at most half the length fails does the query over the
    whole window decide, and the search for the least window run on it."""
    session = session or _Session(vehicle, options)
    actuation = vehicle.actuation
    oid, span = obligation_id(Kind.DETERMINISM), actuation.span
    has_otherwise = logic.otherwise_case(actuation) is not None
    if actuation.mode is m.ActuationMode.ORDERED and has_otherwise:
        return Obligation(id=oid, kind=Kind.DETERMINISM, subject="actuation", status=Status.PROVED,
                          message="the cases are ordered (first match wins) and end in otherwise: every output state "
                          "selects exactly one action", span=span)
    enc, domain, mate = session.symbolic_encoding()
    bad = forbidden_states(actuation, enc.outputs, session.ctx)
    if not bad:
        return Obligation(id=oid, kind=Kind.DETERMINISM, subject="actuation", status=Status.PROVED,
                          message="a single case: nothing to overlap",
                          span=span)
    def fails(window: Track) -> bool:
        return _overlapping(vehicle, session.compiled, session.stimulus, window)

    track = _least_final_window(session, lambda short: z3.Or(*forbidden_states(actuation, short.outputs, session.ctx)),
                                fails=fails) if mate and not session.records else None
    if track is not None and not _holds_on(session, [*domain, z3.Or(*bad)], enc, mate, track):
        track = None  # not confirmed on the whole window (never expected): the whole query decides
    solver = session.solver()
    solver.add(*domain)
    solver.add(z3.Or(*bad))
    if track is None and mate and not session.records:
        # a track already run that fails shows a failing window exists: the search needs no model to start
        witness = next((t for t in session._tracks if fails(t)), None)
        if witness is not None and _holds_on(session, [*domain, z3.Or(*bad)], enc, mate, witness):
            track = _least_track_from(session, solver, mate, fails, None)
            if track is not None and not _holds_on(session, [*domain, z3.Or(*bad)], enc, mate, track):
                track = None  # never expected: the query over the whole domain decides
    status = z3.sat if track is not None else solver.check()  # shown on the track: not asked
    if status == z3.unknown:
        return unknown_obligation(oid, Kind.DETERMINISM, "actuation", solver, span)
    states = 2 ** len(vehicle.circuit.outputs)
    if status == z3.unsat:
        return Obligation(id=oid, kind=Kind.DETERMINISM, subject="actuation", status=Status.PROVED,
                          message=f"over every input the stimulus model allows ({session.window} steps), no reachable "
                          f"output state satisfies two guards" + ("" if has_otherwise else " or none"),
                          span=span, details={"output_states": states})
    if track is None:
        track = _least_track(session, solver, mate, fails)
        if not session.records and not _holds_on(session, [*domain, z3.Or(*bad)], enc, mate, track):
            track = decode_track(session.stimulus, _least_window(session, solver, mate), mate)  # never expected
    replayed = run_circuit(session.compiled, sensor_inputs(session.stimulus, vehicle.circuit, track), session.window)
    run = describe_run(vehicle, replayed, track)
    scenarios = tuple(s.id for s in vehicle.scenarios if _scenario_vector(session, s) == output_vector_of(
        run.outputs, vehicle.circuit.outputs))
    return Obligation(id=oid, kind=Kind.DETERMINISM, subject="actuation", status=Status.VIOLATED, message=overlap_message(vehicle,
                                                                                                                          run,
                                                                                                                              scenarios),
                      counterexample=Overlap(run, scenarios), span=overlap_span(vehicle, run))


def _scenario_vector(session: _Session, scenario: m.Scenario) -> str:
    return scenario_vector(session.vehicle, session.compiled, scenario)


def check_realizability(vehicle: m.Vehicle, options: SolverOptions = SolverOptions(), session: _Session | None = None) -> Obligation:
    """Scenarios needing different actions give distinguishable outputs; each intended action is reachable.

    Where two scenarios collide, the phases are traced back to find the first one
    that tells them apart: the phase after it is the one that must change.
    """
    session = session or _Session(vehicle, options)
    oid, span = obligation_id(Kind.REALIZABILITY), vehicle.actuation.span
    outputs = vehicle.circuit.outputs
    encodings = {s.id: session.scenario_encoding(s)[0] for s in vehicle.scenarios}
    collisions: list[Collision] = []
    undecided: list[str] = []
    for i, a in enumerate(vehicle.scenarios):
        for b in vehicle.scenarios[i + 1:]:
            if a.action == b.action:
                continue
            solver = session.ground_solver()
            # proved distinguishable when "all outputs equal" is unsat
            solver.add(*[encodings[a.id].outputs[o] == encodings[b.id].outputs[o] for o in outputs])
            status = solver.check()
            if status == z3.unknown:
                undecided.append(f"{a.id} vs {b.id}: {solver.reason_unknown() or 'unknown'}")
            if status == z3.sat:
                collisions.append(_trace_back(session, a, b))
    unreachable: list[Unreachable] = []
    by_second: list[str] = []  # the reachability verdicts the second solver gave (a domain beyond enumeration)
    second = ""  # its label, once it decided one
    enc, domain, mate = session.symbolic_encoding()
    for action in sorted({s.action for s in vehicle.scenarios}):
        case = next((c for c in vehicle.actuation.cases if c.action == action), None)
        if case is None:
            unreachable.append(Unreachable(str(action), "no case of the logic produces it"))
            continue
        selects = encode_selected(vehicle.actuation, case, enc.outputs, session.ctx)
        decided_by = ""  # the second solver's label when it, not z3, decided this action's reachability
        witness = _selecting_window(session, case) if mate and not session.records else None
        status = z3.unknown
        if witness is not None and _holds_on(session, [*domain, selects], enc, mate, witness):
            status = z3.sat  # reachable: shown on one window
        elif not session.records and _needs_a_silent_output(session, case):
            status = z3.unsat  # unreachable: it needs an output that no input makes true
        else:
            solver = session.preprocessed_solver()  # only the verdict is used
            solver.add(*domain)
            solver.add(selects)
            status = solver.check()
            decided_by = solver.decided_by
            if decided_by:
                second = decided_by
                by_second.append(f"{action} {'reachable' if status == z3.sat else 'unreachable'}")
        if status == z3.unknown:
            undecided.append(f"reachability of {action}: {solver.reason_unknown() or 'unknown'}")
        if status == z3.unsat:
            unreachable.append(Unreachable(str(action), "no input the stimulus model allows selects it"
                                           + (f" (decided by {decided_by})" if decided_by else "")))
    if not collisions and not unreachable and undecided:
        return Obligation(id=oid, kind=Kind.REALIZABILITY, subject="scenarios", status=Status.UNKNOWN,
                          message="no verdict: " + "; ".join(undecided), span=span)
    if not collisions and not unreachable:
        return Obligation(id=oid, kind=Kind.REALIZABILITY, subject="scenarios", status=Status.PROVED,
                          message="every pair of scenarios needing different actions has distinct outputs, and every "
                          "intended action is selected by some reachable output state"
                          + (f" ({'; '.join(by_second)}: decided by {second})" if by_second else ""),
                          span=span)
    found = Collisions(tuple(collisions), tuple(unreachable))
    first = vehicle.scenario(collisions[0].scenarios[1]).span if collisions else span
    return Obligation(id=oid, kind=Kind.REALIZABILITY, subject="scenarios", status=Status.VIOLATED,
                      message=realizability_message(found, undecided),
                      counterexample=found, span=first)


def _needs_a_silent_output(session: _Session, case: m.Case) -> bool:
    """Whether the logic selects ``case`` on no output state in which the outputs that
    :func:`verifier.concrete.semantics.never_true_outputs` shows never true are false: then no input selects it.
    Decided by the logic's interpreter over every value of the other outputs (at most 2^12 states; no z3
    term is made, so the session's queries are not disturbed)."""
    vehicle = session.vehicle
    silent = session.silent_outputs()
    free = [o for o in vehicle.circuit.outputs if o not in silent]
    if not silent or len(free) > 12:
        return False
    for values in itertools.product((False, True), repeat=len(free)):
        state = {**dict.fromkeys(silent, False), **dict(zip(free, values))}
        if logic.select(vehicle.actuation, state) == (case,):
            return False
    return True


def _selecting_window(session: _Session, case: m.Case) -> Track | None:
    """A window on which the logic selects exactly ``case``: one of the concrete tracks already run,
    else one found on a shorter window (:func:`_least_final_window`); None when neither shows one."""
    actuation, outputs = session.vehicle.actuation, session.vehicle.circuit.outputs
    for track, (concrete, _) in list(session._tracks.items()):
        values = logic.output_map(outputs, output_values(session.compiled, concrete.run))
        if logic.select(actuation, values) == (case,):
            return track
    return _least_final_window(session, lambda short: encode_selected(actuation, case, short.outputs, session.ctx),
                               least=False)


def _trace_back(session: _Session, a: m.Scenario, b: m.Scenario) -> Collision:
    return trace_back(session.vehicle, session.compiled, a, b)


def check_coverage(vehicle: m.Vehicle, options: SolverOptions = SolverOptions(), session: _Session | None = None) -> Obligation:
    """Every guarded case is selected by some scenario; dead cases named.

    The ``otherwise`` case is the default for stimuli outside the scenarios; it is
    reported (exercised or not, reachable or not) but not required.
    """
    session = session or _Session(vehicle, options)
    exercised: dict[str, list[str]] = {c.id: [] for c in vehicle.actuation.cases}
    undecided: list[tuple[str, str]] = []
    for scenario in vehicle.scenarios:
        enc, _ = session.scenario_encoding(scenario)
        for case in vehicle.actuation.cases:
            solver = session.ground_solver()
            solver.add(session.selected(case, enc.outputs))
            status = solver.check()
            if status == z3.unknown:
                undecided.append((scenario.id, case.id))
            if status == z3.sat:
                exercised[case.id].append(scenario.id)
    return coverage_obligation(vehicle, exercised, undecided)


def _pattern_shape(session: _Session) -> tuple[Encoding, list[z3.BoolRef], dict[int, MateVars], Shape]:
    """The symbolic domain with its mate variables (free ones when no sensor reads the mate) and their shape."""
    enc, domain, mate = session.symbolic_encoding()
    if not mate:
        mate, bounds = free_window(session.stimulus, session.ctx)
        domain = [*domain, *bounds]
    return enc, domain, mate, Shape(session.stimulus, mate, session.ctx)


def check_intents(vehicle: m.Vehicle, options: SolverOptions = SolverOptions(),
                  session: _Session | None = None) -> list[Obligation]:
    """For each ``intent``, every window of the input domain its pattern matches yields exactly its
    action: one query over the symbolic domain.  A pattern that matches no window is violated: the claim
    would hold of nothing."""
    session = session or _Session(vehicle, options)
    by_action = {c.action: c for c in vehicle.actuation.cases}
    held = _intents_holding_together(session, by_action)
    answerable = functools.cache(lambda: tracks_answered(vehicle))  # rule 3's condition, at the first violation
    results = []
    for intent in vehicle.intents:
        oid, span = obligation_id(Kind.INTENT, intent.id), intent.span
        if intent.id in held:
            results.append(intent_obligation(vehicle, intent, None))
            continue
        enc, domain, mate, shape = _pattern_shape(session)
        matched = pattern_formula(shape, intent)
        case = by_action.get(intent.action)
        # the interpreter's scan of the first PRESCAN_WINDOWS windows first: a failing window among them
        # is the least one, and a ground query on it (_holds_on) shows z3 the claim violated (the two
        # queries below over the whole domain took ~4 s at window 16 and hit the time limit at 32)
        scanned = not session.records
        found = _least_failing_scan(session, intent, case, 0, PRESCAN_WINDOWS) if scanned else None
        selects = encode_selected(vehicle.actuation, case, enc.outputs, session.ctx) if case is not None else None
        claim = [*domain, matched, *([z3.Not(selects)] if selects is not None else [])]
        if found is not None and _holds_on(session, claim, enc, mate, found):
            replayed = run_circuit(session.compiled, sensor_inputs(session.stimulus, vehicle.circuit, found), session.window)
            results.append(intent_obligation(vehicle, intent, (describe_run(vehicle, replayed, found), found),
                                             answer=_failing_outputs(session, intent, claim, replayed)
                                             if answerable() else None))
            continue
        # a window the pattern matches among the first ones shows the pattern matches some window, without
        # the query (the recording session of --confirm asks it, so that yices re-derives it too)
        status = z3.sat if scanned and _matches_early(session, intent) else None
        if status is None:
            solver = session.preprocessed_solver()  # only the verdict is used
            solver.add(*domain, matched)
            status = solver.check()
        if status == z3.unsat:
            results.append(intent_obligation(vehicle, intent, None, matches_any=False))
            continue
        if status == z3.sat:
            solver = session.preprocessed_solver()  # the verdict; a violation's least window is searched below
            solver.add(*claim)
            status = solver.check()
        if status == z3.unknown:
            results.append(unknown_obligation(oid, Kind.INTENT, intent.id, solver, span, intent.requirements))
        elif status == z3.unsat:
            results.append(intent_obligation(vehicle, intent, None))
        else:
            found = _least_failing_scan(session, intent, case, PRESCAN_WINDOWS if scanned else 0)
            if found is None:  # not among the first SCAN_WINDOWS windows: the solver finds the least one
                search = session.search_solver()  # the same assertions, on the solver that gives models
                search.add(*claim)
                if search.check() != z3.sat:
                    results.append(unknown_obligation(oid, Kind.INTENT, intent.id, search, span, intent.requirements))
                    continue
                replayed, found = _replay_model(session, _least_window(session, search, mate), mate)
            else:
                replayed = run_circuit(session.compiled, sensor_inputs(session.stimulus, vehicle.circuit, found),
                                    session.window)
            results.append(intent_obligation(vehicle, intent, (describe_run(vehicle, replayed, found), found),
                                             answer=_failing_outputs(session, intent, claim, replayed)
                                             if answerable() else None))
    return results


def _intents_holding_together(session: _Session, by_action: Mapping[m.WheelAction, m.Case]) -> frozenset[str]:
    """The intents proved at once: for each action at least two intents ask for (and the logic has a case
    for), one query -- no window any of their patterns matches fails to select it -- and one window each
    pattern matches among the first ones (:func:`_matches_early`).  Unsat proves them all; anything else
    leaves them to their own queries.  Not in a session that records its queries (``--confirm`` re-derives
    each obligation's own)."""
    vehicle = session.vehicle
    if session.records:
        return frozenset()
    held: set[str] = set()
    groups: dict[m.WheelAction, list[m.Intent]] = {}
    for intent in vehicle.intents:
        groups.setdefault(intent.action, []).append(intent)
    for action, intents in groups.items():
        case = by_action.get(action)
        if len(intents) < 2 or case is None or not all(_matches_early(session, i) for i in intents):
            continue
        enc, domain, _, shape = _pattern_shape(session)
        solver = session.preprocessed_solver()  # only the verdict is used
        solver.add(*domain, z3.Or(*[pattern_formula(shape, i) for i in intents]),
                   z3.Not(encode_selected(vehicle.actuation, case, enc.outputs, session.ctx)))
        if solver.check() == z3.unsat:
            held.update(i.id for i in intents)
    return frozenset(held)


def _failing_outputs(session: _Session, intent: m.Intent, claim: Sequence[z3.BoolRef], run: Run) -> FailingOutputs | None:
    """What :func:`verifier.obligations.diagnose.diagnose` needs to tell a wrong answer of the logic from a circuit that
    confuses windows (spec/SEMANTICS.md, *Locations at the cause*): every output state a window failing the
    intent gives (the counterexample's first, then one query per state more, at most
    :data:`verifier.obligations.explain.MAX_FAILING_STATES`), and for each the first situation or other intent, in spec
    order, needing another action on a window that gives it, with its least such window.  Search queries only
    (``--confirm`` re-derives verdicts, not these hints); an undecided query gives None."""
    vehicle, ctx = session.vehicle, session.ctx
    enc, domain, mate, shape = _pattern_shape(session)
    outputs = vehicle.circuit.outputs

    def same(state: tuple[bool, ...]) -> list[z3.BoolRef]:  # never empty (a circuit without outputs has one state)
        return [enc.outputs[o] == z3.BoolVal(v, ctx) for o, v in zip(outputs, state)] or [z3.BoolVal(True, ctx)]

    states = [output_values(session.compiled, run)]
    solver = z3.Solver(ctx=ctx)  # one incremental search, each state found blocked in turn (a hint: not recorded)
    solver.set("timeout", max(1, int(session.options.timeout_s * 1000)))
    solver.set("random_seed", session.options.seed)
    solver.add(*claim, z3.Not(z3.And(*same(states[0]))))
    while True:
        status = solver.check()
        if status == z3.unknown:
            return None
        if status == z3.unsat:
            break
        if len(states) == MAX_FAILING_STATES:
            return FailingOutputs(())
        model = solver.model()
        states.append(tuple(z3.is_true(model.eval(enc.outputs[o], model_completion=True)) for o in outputs))
        solver.add(z3.Not(z3.And(*same(states[-1]))))
    others = [(oid, situation_formula(shape, p) if isinstance(p, m.Situation) else pattern_formula(shape, p))
              for oid, p in demands_elsewhere(vehicle, intent)]
    found: list[tuple[tuple[bool, ...], tuple[str, Track] | None]] = []
    for state in sorted(states, key=_bits):
        shared: tuple[str, Track] | None = None
        for oid, formula in others:
            solver = session.search_solver()
            solver.add(*domain, formula, *same(state))
            status = solver.check()
            if status == z3.unknown:
                return None
            if status == z3.sat:
                shared = (oid, decode_track(session.stimulus, _least_window(session, solver, mate), mate))
                break
        found.append((state, shared))
    return FailingOutputs(tuple(found))


def check_robust(vehicle: m.Vehicle, options: SolverOptions = SolverOptions(),
                 session: _Session | None = None) -> list[Obligation]:
    """``robust/S`` (when the behaviour block claims a speed range): for each scenario, the class's track
    at every speed of the range (:func:`verifier.concrete.stimulus.speed_samples`: one query per distinct track)
    selects exactly the scenario's action."""
    if vehicle.robust is None:
        return []
    session = session or _Session(vehicle, options)
    by_action = {c.action: c for c in vehicle.actuation.cases}
    results = []
    for scenario in vehicle.scenarios:
        case = by_action.get(scenario.action)
        failing, undecided = [], []
        for interval in speed_samples(session.stimulus, vehicle.robust.low, vehicle.robust.high):
            track = speed_track(session.stimulus, scenario.motion, interval[0])
            solver, status = _selects(session, track, case)
            if status == z3.unknown:
                undecided.append(solver)
            elif status == z3.sat:
                failing.append((interval, track, _track_counterexample(session, track)))
        if undecided and not failing:
            results.append(unknown_obligation(obligation_id(Kind.ROBUST, scenario.id), Kind.ROBUST, scenario.id, undecided[0],
                                    vehicle.robust.span, scenario.requirements))
        else:
            results.append(robust_obligation(vehicle, scenario, failing))
    return results


SCAN_WINDOWS = 2000
"""How many windows, in lexicographic order, :func:`_least_failing_scan` tries before leaving the least
failing window of an intent to the solver's search."""
PRESCAN_WINDOWS = 200
"""How many of them :func:`check_intents` scans before any query: a failing window there is decided
without the queries over the whole domain; a claim that holds costs at most this many runs more
(~13 ms at window 4, ~70 ms at 64; the whole SCAN_WINDOWS took ~130 ms at window 4)."""


def _matches_early(session: _Session, intent: m.Intent) -> bool:
    """Whether the intent's pattern matches one of the first :data:`PRESCAN_WINDOWS` windows (lexicographic
    order; no circuit run)."""
    stimulus = session.stimulus
    windows = itertools.product(positions(stimulus), repeat=stimulus.window)
    return any(matches(stimulus, intent, track) for track in itertools.islice(windows, PRESCAN_WINDOWS))


def _least_failing_scan(session: _Session, intent: m.Intent, case: m.Case | None, start: int = 0,
                        stop: int | None = None) -> Track | None:
    """The lexicographically least window the intent's pattern matches on which the logic does not select
    exactly its action, found by running the interpreter on the windows ``start..stop-1`` in order --
    None if none is among them (the same window the solver's least-model search and the enumeration
    engine give, far cheaper when it comes early; with none before ``start``, the least of all).  ``stop``
    is at most :data:`SCAN_WINDOWS` (the default)."""
    stimulus, vehicle = session.stimulus, session.vehicle
    stop = SCAN_WINDOWS if stop is None else min(stop, SCAN_WINDOWS)
    for track in itertools.islice(itertools.product(positions(stimulus), repeat=stimulus.window), min(start, stop), stop):
        if not matches(stimulus, intent, track):
            continue
        run = run_circuit(session.compiled, sensor_inputs(stimulus, vehicle.circuit, track), session.window)
        selected = logic.select(vehicle.actuation, logic.output_map(vehicle.circuit.outputs,
                                                                    output_values(vehicle.circuit, run)))
        if case is None or [c.id for c in selected] != [case.id]:
            return track
    return None


def check_exhaustive(vehicle: m.Vehicle, options: SolverOptions = SolverOptions(),
                     session: _Session | None = None) -> list[Obligation]:
    """``exhaustive`` (when the behaviour block claims it): every window with the mate in view is of one
    of the six classes in their general meaning (:mod:`verifier.concrete.patterns`), or matched by an intent or a
    situation.  Proved by one query; when violated, each kind of unclassified window with its count and
    least example, counted without enumerating the windows (:func:`verifier.concrete.patterns.unclassified_counts`)."""
    if vehicle.exhaustive is None:
        return []
    session = session or _Session(vehicle, options)
    oid, span, stimulus = "exhaustive", vehicle.exhaustive.span, session.stimulus
    mate, domain = free_window(stimulus, session.ctx)  # a claim about windows only: no circuit in it
    shape = Shape(stimulus, mate, session.ctx)
    classified = [class_formula(shape, m.Motion(h, d)) for h in m.Horizontal for d in m.Depth]
    classified += [pattern_formula(shape, i) for i in vehicle.intents]
    classified += [situation_formula(shape, q) for q in vehicle.situations]
    open_window = z3.And(in_view_term(shape), z3.Not(z3.Or(*classified)))
    solver = session.solver()
    solver.add(*domain, open_window)
    status = solver.check()
    if status == z3.unknown:
        return [unknown_obligation(oid, Kind.EXHAUSTIVE, "behaviour", solver, span)]
    if status == z3.unsat:
        return [exhaustive_obligation(vehicle, (), None)]
    counted = unclassified_counts(stimulus, vehicle.intents, vehicle.situations)
    if counted is not None:
        kinds = [UnclassifiedKind(kind, count, situation_text(example)) for kind, (count, example) in counted.items()]
    else:  # too many states to count: the least example of each kind, by one query each, without a count
        kinds = []
        for kind, formula in kind_formulas(shape).items():
            search = z3.Solver(ctx=session.ctx)
            search.set("timeout", max(1, int(options.timeout_s * 1000)))
            search.add(*domain, open_window, formula)
            if search.check() == z3.sat:
                kinds.append(UnclassifiedKind(kind, None, situation_text(least_window(search, stimulus, mate))))
    if not kinds:
        raise RuntimeError("exhaustive: z3 found an unclassified window, but the count finds none (the solver's and "
                           "the concrete meaning of the patterns disagree)")
    windows = len(positions(stimulus)) ** stimulus.window
    return [exhaustive_obligation(vehicle, kinds, windows - 1 if counted is not None else None)]


def check_circuit_smt(vehicle: m.Vehicle, options: SolverOptions = SolverOptions(),
                  kinds: frozenset[str] | None = None) -> list[Obligation]:
    """All SMT obligations (or those of ``kinds``), in catalogue order, with Python's cyclic collector
    paused (:mod:`verifier.smt.steady`): the counterexamples z3 picks must not depend on the process's past."""
    if vehicle.stimulus is None:
        return []
    with steady(collect=False), global_params(CHECK_PARAMS):  # the session's z3 context is made inside the pause
        session = _Session(vehicle, options)
        return [o for kind in Kind if kind in _DECIDERS and (kinds is None or kind in kinds)
                for o in _DECIDERS[kind](vehicle, options, session)]


_Decider = Callable[[m.Vehicle, SolverOptions, _Session], list[Obligation]]
_DECIDERS: dict[Kind, _Decider] = {
    Kind.TABLE: check_tables, Kind.ACTION: check_actions, Kind.PERCEPTION: check_perception,
    Kind.SITUATION: check_situations, Kind.DETERMINISM: lambda *a: [check_determinism(*a)],
    Kind.REALIZABILITY: lambda *a: [check_realizability(*a)], Kind.COVERAGE: lambda *a: [check_coverage(*a)],
    Kind.INTENT: check_intents, Kind.EXHAUSTIVE: check_exhaustive, Kind.ROBUST: check_robust,
}
"""The solver obligations each kind gives rise to, decided in :class:`~verifier.results.Kind` order."""
