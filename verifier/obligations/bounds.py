"""The ``bound`` obligations: activity limits over every input the stimulus model allows, on runs of
many windows (spec/SEMANTICS.md, *Activity bounds*).

A run is ``steps`` steps long, starts from rest and is never reset; at each step the mate is out of
view or in one sector at any proximity level, independently of the other steps
(:mod:`verifier.smt.domain`).  Each quantity's maximum over all such runs is found by a bound proof:
``figure >= b`` is asked of z3 for a rising ``b`` (each ``b`` one above the best witness so far),
each sat answer's model is replayed in the interpreter
(:mod:`verifier.concrete.semantics`, :mod:`verifier.concrete.activity`) and must reach the figure z3 claims, and an
unsat answer proves ``figure <= b - 1``.  A query that hits the time limit leaves the maximum
between the two, and a declared limit the search did not decide is ``unknown``, never a pass.
"""

from __future__ import annotations

import dataclasses

import z3

from verifier.concrete import batched as en
from verifier import model as m
from verifier.concrete.activity import Figure, figure
from verifier.obligations.explain import describe_run
from verifier.counterexamples import BoundWitness
from verifier.results import Kind, Obligation, Status, obligation_id
from verifier.concrete.semantics import CompiledCircuit, compile_circuit, run_circuit
from verifier.smt.activity import a_priori_maximum, figure_term, reaches
from verifier.smt.domain import decode_track, domain_constraints
from verifier.smt.encode import Encoding, encode_circuit, symbolic_inputs
from verifier.smt.steady import steady
from verifier.concrete.stimulus import Track, sensor_inputs, situation_text
from verifier.records import record

__all__ = ["Maximum", "check_bounds", "maximise"]


@record
class Maximum:
    """What the search established about one quantity on runs of ``steps`` steps.

    ``low`` is reached by ``witness`` (replayed: ``reached`` is its figure, ``reached.value == low``);
    ``high`` is proved: no run exceeds it.  ``low == high`` is the exact maximum; otherwise ``reason``
    says why the search stopped (a solver limit)."""

    quantity: m.Quantity
    steps: int
    low: int
    high: int
    witness: Track
    reached: Figure
    queries: int
    reason: str = ""

    @property
    def exact(self) -> bool:
        return self.low == self.high


class _Search:
    """One z3 context, the circuit unrolled once over ``steps`` steps on the symbolic input domain."""

    def __init__(self, vehicle: m.Vehicle, steps: int, timeout_s: float, seed: int):
        assert vehicle.stimulus is not None
        self.vehicle, self.stimulus, self.steps = vehicle, vehicle.stimulus, steps
        self.timeout_s, self.seed = timeout_s, seed
        self.ctx = z3.Context()
        self.compiled: CompiledCircuit = compile_circuit(vehicle.circuit)
        inputs = symbolic_inputs(vehicle.circuit, steps, self.ctx)
        self.domain, self.mate = domain_constraints(self.stimulus, vehicle.circuit, inputs, self.ctx)
        self.encoding: Encoding = encode_circuit(self.compiled, steps, inputs, self.ctx)

    def ask(self, quantity: m.Quantity, at_least: int) -> tuple[z3.CheckSatResult, z3.ModelRef | None, str]:
        """Is there a run whose figure is ``>= at_least``?  A fresh solver per query, so an answer
        depends on its own question only."""
        solver = z3.Solver(ctx=self.ctx)
        solver.set("timeout", max(1, int(self.timeout_s * 1000)))
        solver.set("random_seed", self.seed)
        solver.add(*self.domain)
        solver.add(reaches(self.encoding, self.vehicle.circuit, quantity, at_least, self.ctx))
        status = solver.check()
        if status == z3.sat:
            return status, solver.model(), ""
        return status, None, (solver.reason_unknown() or "solver returned unknown") if status == z3.unknown else ""

    def replay(self, quantity: m.Quantity, track: Track) -> Figure:
        values = sensor_inputs(self.stimulus, self.vehicle.circuit, track)
        return figure(run_circuit(self.compiled, values, self.steps), quantity)

    def witness(self, quantity: m.Quantity, model: z3.ModelRef) -> tuple[Track, Figure]:
        """The model's input as a track, replayed in the interpreter; z3's figure must be the same."""
        track = decode_track(self.stimulus, model, self.mate)
        replayed = self.replay(quantity, track)
        terms = figure_term(self.encoding, self.vehicle.circuit, quantity, self.ctx)
        claimed = max((model.eval(t, model_completion=True).as_long() for t in terms), default=0)
        if claimed != replayed.value:
            raise RuntimeError(f"the interpreter and the z3 encoding disagree on {quantity.value}: z3 "
                               f"{claimed}, interpreter {replayed.value} on {situation_text(track)}")
        return track, replayed


MAX_QUERIES = 24
"""Queries the search for one maximum may make after the declared limit is decided; beyond them the
maximum is left as a range (the verdict on a declared limit never depends on this)."""


def _search(search: _Search, quantity: m.Quantity, limit: int | None) -> tuple[Maximum, str | None]:
    """The maximum of ``quantity``; with a declared ``limit``, first whether it holds: the verdict
    is ``"proved"``, ``"violated"`` or ``None`` (the solver limit was reached on that question).

    The maximum is climbed from below: each sat answer to ``figure >= low + 1`` is a replayed witness
    with a figure of its own (often well above ``low + 1``), and the first unsat answer proves it.
    (Bisecting from the rules' own upper limit asks z3 to refute figures far above the maximum, which
    takes it longer than the climb; ``tests/test_bounds.py`` pins the answers, not the route.)"""
    steps = search.steps
    silent: Track = tuple((None, 0) for _ in range(steps))
    witness, reached = silent, search.replay(quantity, silent)
    low = reached.value
    high = a_priori_maximum(search.vehicle.circuit, quantity, steps, search.stimulus.max_intensity)
    queries, reason, verdict = 0, "", None
    if limit is not None and low > limit:
        verdict = "violated"
    elif limit is not None:
        status, model, why = search.ask(quantity, limit + 1)
        queries += 1
        if status == z3.unsat:
            verdict, high = "proved", limit
        elif status == z3.sat:
            assert model is not None
            verdict = "violated"
            witness, reached = search.witness(quantity, model)
            low = reached.value
        else:
            reason = why
    climbed = 0
    while low < high and not reason:
        if climbed == MAX_QUERIES:
            reason = f"the search stopped after {MAX_QUERIES} queries"
            break
        status, model, why = search.ask(quantity, low + 1)
        queries, climbed = queries + 1, climbed + 1
        if status == z3.sat:
            assert model is not None
            witness, reached = search.witness(quantity, model)
            low = reached.value
        elif status == z3.unsat:
            high = low
        else:
            reason = why
    return Maximum(quantity, steps, low, high, witness, reached, queries, reason), verdict


def maximise(vehicle: m.Vehicle, steps: int, quantities: tuple[m.Quantity, ...] = tuple(m.Quantity),
             timeout_s: float = 10.0, seed: int = 0) -> dict[m.Quantity, Maximum]:
    """The maximum of each quantity over every run of ``steps`` steps the stimulus model allows, each
    with a replayed witness (or the range left open by the solver limit, with the reason)."""
    if vehicle.stimulus is None:
        raise ValueError("activity maxima need a stimulus model")
    with steady():
        search = _Search(vehicle, steps, timeout_s, seed)
        return {q: _search(search, q, None)[0] for q in quantities}


def _run_text(steps: int, window: int) -> str:
    if steps == window:
        return "every window from rest"
    windows = f"{steps // window} windows of {window}" if steps % window == 0 else f"{steps / window:g} windows of {window}"
    return f"every run of {steps} steps from rest ({windows}, never reset)"


def _one_run(steps: int, window: int) -> str:
    if steps == window:
        return f"one window of {steps} steps from rest"
    return f"a run of {steps} steps from rest ({steps / window:g} windows of {window}, never reset)"


def _details(bound: m.Bound, found: Maximum, window: int) -> dict[str, object]:
    return {"steps": found.steps, "window": window, "limit": bound.limit,
            "maximum": found.low if found.exact else None, "range": [found.low, found.high],
            "witness": situation_text(found.witness), "where": found.reached.where(), "queries": found.queries}


def _obligation(vehicle: m.Vehicle, bound: m.Bound, found: Maximum, verdict: str | None, window: int) -> Obligation:
    q = bound.quantity.value
    oid, runs = obligation_id(Kind.BOUND, q), _run_text(found.steps, window)
    details = _details(bound, found, window)
    shown = situation_text(found.witness)
    if found.exact:
        maximum = f"the maximum is {found.low}, reached {found.reached.where()} on the input {shown}"
    else:
        maximum = (f"the maximum is between {found.low} (reached {found.reached.where()} on {shown}) and "
                   f"{found.high} (solver limit: {found.reason})")
    if verdict == "proved":
        return Obligation(id=oid, kind=Kind.BOUND, subject=q, status=Status.PROVED,
                          message=f"over {runs} the stimulus model allows, {q} <= "
                          f"{bound.limit}; {maximum}", span=bound.span, details=details)
    if verdict is None:
        return Obligation(id=oid, kind=Kind.BOUND, subject=q, status=Status.UNKNOWN,
                          message=f"no verdict on {q} <= {bound.limit} over {runs}: "
                          f"{found.reason}", span=bound.span, details=details)
    assert vehicle.stimulus is not None
    run = run_circuit(compile_circuit(vehicle.circuit), sensor_inputs(vehicle.stimulus, vehicle.circuit, found.witness),
                   found.steps)
    cex = BoundWitness(describe_run(vehicle, run, found.witness), q, bound.limit, found.reached.value,
                       found.reached.where(), shown, found.steps)
    tail = "the maximum" if found.exact else f"the maximum is between {found.low} and {found.high} ({found.reason})"
    return Obligation(id=oid, kind=Kind.BOUND, subject=q, status=Status.VIOLATED,
                      message=f"{q} reaches {found.reached.value} > {bound.limit} {found.reached.where()} on the input "
                      f"{shown}, {_one_run(found.steps, window)}; {found.reached.value} is {tail}"
                      if found.exact else
                      f"{q} reaches {found.reached.value} > {bound.limit} {found.reached.where()} on the input "
                      f"{shown}, {_one_run(found.steps, window)}; {tail}", counterexample=cex, span=bound.span, details=details)


def check_bounds(vehicle: m.Vehicle, timeout_s: float = 10.0, seed: int = 0, windows: int | None = None) -> list[Obligation]:
    """One ``bound/QUANTITY`` obligation per declared limit of the spec's ``bounds`` block, owed over one control
    window from rest: decided by enumeration when the input domain is enumerable (every window run, the exact
    maximum and the least window reaching it), else by z3.  ``windows`` (``check --activity K``) asks instead
    about every run of that many windows, never reset, by z3 (unrolled over all of them: far costlier)."""
    if vehicle.bounds is None or vehicle.stimulus is None or not vehicle.bounds.limits:
        return []
    window = vehicle.stimulus.window
    if windows is None and _enumerable(vehicle):
        return _by_enumeration(vehicle)
    steps = window * (windows or 1)
    results = []
    with steady():
        search = _Search(vehicle, steps, timeout_s, seed)
        for bound in vehicle.bounds.limits:
            found, verdict = _search(search, bound.quantity, bound.limit)
            results.append(_obligation(vehicle, bound, found, verdict, window))
    return results


def _enumerable(vehicle: m.Vehicle) -> bool:
    """Whether every window of the input domain can be run (:data:`verifier.concrete.batched.MAX_WINDOWS`, ``MAX_WORK``)."""
    assert vehicle.stimulus is not None
    size = en.domain_size(vehicle.stimulus)
    return size <= en.MAX_WINDOWS and en.work(vehicle.circuit, vehicle.stimulus.window, size) <= en.MAX_WORK


def _by_enumeration(vehicle: m.Vehicle) -> list[Obligation]:
    """The bounds decided by running every window (:func:`verifier.concrete.batched.activity_maxima`); each maximum's
    least window is replayed in the interpreter and must reach it (the two executions agree)."""
    stimulus, bounds = vehicle.stimulus, vehicle.bounds
    assert stimulus is not None and bounds is not None
    found = en.activity_maxima(en.compile_batch(vehicle.circuit), stimulus)
    compiled = compile_circuit(vehicle.circuit)
    results = []
    for bound in bounds.limits:
        quantity = bound.quantity
        track = en.track_of_codes(stimulus, found.witnesses[quantity])
        reached = figure(run_circuit(compiled, sensor_inputs(stimulus, vehicle.circuit, track), stimulus.window), quantity)
        if reached.value != found.maxima[quantity]:
            raise RuntimeError(f"the interpreter and the enumeration disagree on {quantity.value}: enumeration "
                               f"{found.maxima[quantity]}, interpreter {reached.value} on {situation_text(track)}")
        maximum = Maximum(quantity, stimulus.window, reached.value, reached.value, track, reached, 0)
        verdict = "proved" if reached.value <= bound.limit else "violated"
        obligation = _obligation(vehicle, bound, maximum, verdict, stimulus.window)
        details = dict(obligation.details or {})
        details.update(engine="enumerate", windows=found.windows)
        results.append(dataclasses.replace(
            obligation, message=f"{obligation.message} (all {found.windows} windows run)", details=details))
    return results
