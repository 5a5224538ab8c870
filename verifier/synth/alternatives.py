"""``bvverify synth SPEC --alternatives N``: every circuit the layered minimisation of :mod:`verifier.synth.circuit`
could return, and which verdicts of ``bvverify check`` depend on which one it is.

The paper's circuit is lost; synth reconstructs it as the circuit whose layers, one after another, have the
fewest synapses and then the smallest total weight, given the spike trains of the layers before.  When a
layer's query has several optima, which one z3 returns is a matter of its route through the search, not
of the spec.  A verdict that is the same on every such circuit is a finding about the spec (Table 1, the
template, the logic); one that is not is a finding about the pick.

The search (spec/SEMANTICS.md, *Reconstructions*): synth's own search, told by :data:`synth.OnOptimum` of
each layer's optimal model; a plain solver then asks, over the same hard constraints with both costs fixed
at the optimum, for thresholds, weights or delays (of a synapse that is there) unlike every optimum found
so far, until it answers unsat (the count is exact) or ``cap`` are found or the time runs out (the count is
a lower bound).  Each optimum is then extended by synth's search of the next layer, with the earlier layers
fixed by synth's ``hint``; an optimum with no completion (synth backs up past it) adds no circuit.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence

import z3

from verifier import limits
from verifier import model as m
from verifier.synth import circuit as synth
from verifier.obligations.runner import run_checks
from verifier.records import record
from verifier.smt.steady import steady

__all__ = ["Alternatives", "Reconstruction", "StageCount", "Spread", "alternatives", "spread"]


@record
class StageCount:
    """The optima of one layer's query given the earlier layers' choice ``after`` (reconstruction-name prefix,
    ``""`` for the first layer)."""

    stage: int
    neurons: tuple[str, ...]
    after: str
    optima: int
    exact: bool
    costs: tuple[int, ...]
    """(synapses, total weight) of every optimum."""
    backs_up: bool = False
    """The layer has no solution after ``after``: synth backs up past that choice (and what it then reaches is
    not listed), so no count is made (``optima`` 0, not exact)."""


@record
class Reconstruction:
    """One whole circuit: ``name`` is the index of its optimum in each layer (``1.2.2``: the first optimum of
    layer 1, the second of layer 2 after it, ...)."""

    name: str
    circuit: m.Circuit
    committed: bool


@record
class Alternatives:
    """What :func:`alternatives` found: the counts, layer by layer and choice by choice, and the circuits."""

    counts: tuple[StageCount, ...]
    reconstructions: tuple[Reconstruction, ...]
    exact: bool
    """The list is complete (spec/SEMANTICS.md): every count exact, no back-up, no limit reached; the
    reconstructions are then all the layered minimisation can return."""
    reason: str
    """Why not exact (a cap, the time limit, a back-up), or why there are none."""
    seconds: float
    no_circuit: bool = False
    """Synthesis proves that no circuit within the template reproduces the table (``reason`` says why)."""


@record
class Spread:
    """One obligation's verdict on each reconstruction (in their order)."""

    obligation: str
    verdicts: tuple[str, ...]

    @property
    def same(self) -> bool:
        return len(set(self.verdicts)) == 1


QUERY_S = 60.0
"""The most one count query may take (less when less of the overall time is left): one hard query must not
use up the time of the other layers and choices.  A query that reaches it leaves that count a lower bound."""


def _query_ms(deadline: float) -> int:
    return max(1, int(min(QUERY_S, max(0.001, deadline - time.perf_counter())) * 1000))


class _Counted(Exception):
    """Raised from the hook once the layer asked about is counted: the search stops there."""

    def __init__(self, count: StageCount, optima: list[synth._StageSolution]):
        super().__init__()
        self.count, self.optima = count, optima


def _differs(problem: synth._Problem, model: z3.ModelRef) -> z3.BoolRef:
    """Some threshold, some weight, or the delay of a synapse ``model`` has, differs from ``model``'s."""
    def value(term: z3.ExprRef) -> z3.ExprRef:
        return model.eval(term, model_completion=True)

    options = [var != value(var) for var in problem.threshold.values()]
    for key, weight in problem.weight.items():
        options.append(weight != value(weight))
        if synth._signed(value(weight)) != 0:
            options.append(problem.delay[key] != value(problem.delay[key]))
    return z3.Or(*options)


def _committed_fixed(problem: synth._Problem, committed: m.Circuit) -> list[z3.BoolRef] | None:
    """The layer's unknowns fixed to ``committed``'s numbers (None: it has a synapse the template does not
    allow into the layer)."""
    allowed = set(problem.weight)
    into = [syn for syn in committed.synapses if syn.target in problem.threshold]
    if any((syn.source, syn.target) not in allowed for syn in into):
        return None
    chosen = {(syn.source, syn.target): syn for syn in into}
    thresholds = {n.id: n.threshold for n in committed.neurons}
    fixed = [var == problem.const(thresholds[n] or 0) for n, var in problem.threshold.items()]
    for c in problem.cands:
        key = (c.source, c.target)
        syn = chosen.get(key)
        fixed += [problem.weight[key] == problem.const(syn.weight if syn else 0),
                  problem.delay[key] == problem.const(syn.delay if syn else c.min_delay)]
    return fixed


def _optima(part: m.Vehicle, prefix: Sequence[synth._StageSolution], name: str, cap: int, deadline: float,
            committed: m.Circuit | None) -> tuple[StageCount, list[synth._StageSolution]] | synth.SynthResult:
    """The optima of the layer after ``prefix``, ``committed``'s numbers first when they are one of them; or,
    when no layer is left, synth's result (its circuit is the prefix's)."""
    target = len(prefix)

    def counted(search: synth._LayerSearch, k: int, problem: synth._Problem, separated: bool,
                model: z3.ModelRef) -> None:
        if k != target:
            return
        stage = tuple(search.stages[k])
        if any(search.solutions[i].thresholds != prefix[i].thresholds or search.solutions[i].weights != prefix[i].weights
               for i in range(target)):
            if search.retries == 0:  # every layer of the prefix is an optimum of its own query: synth keeps it
                raise RuntimeError(f"synth did not keep the reconstruction prefix {name} without backing up")
            raise _Counted(StageCount(k + 1, stage, name, 0, False, (), backs_up=True), [])
        costs = [model.eval(term, model_completion=True) for term in problem.cost_terms()]
        ties = z3.Solver(ctx=search.ctx)
        ties.add(*search.hard)
        ties.add(*[term == cost for term, cost in zip(problem.cost_terms(), costs)])
        models = [model]
        optima = [synth._stage_solution(model, problem, separated)]
        undecided = False
        fixed = None if committed is None else _committed_fixed(problem, committed)
        if fixed is not None:
            ties.push()
            ties.add(*fixed)
            ties.set("timeout", _query_ms(deadline))
            answer = ties.check()
            undecided = answer == z3.unknown  # then the count cannot be called exact
            if answer == z3.sat:  # the committed numbers are an optimum of this layer: listed first
                theirs = ties.model()
                listed = synth._stage_solution(theirs, problem, separated)
                if (listed.thresholds, listed.weights) != (optima[0].thresholds, optima[0].weights):
                    models.insert(0, theirs)
                    optima.insert(0, listed)
            ties.pop()
        for known in models:
            ties.add(_differs(problem, known))
        status = z3.sat
        while len(optima) < cap:
            if time.perf_counter() >= deadline:
                status = z3.unknown
                break
            ties.set("timeout", _query_ms(deadline))
            status = ties.check()
            if status != z3.sat:
                break
            last = ties.model()
            optima.append(synth._stage_solution(last, problem, separated))
            ties.add(_differs(problem, last))
        values = tuple(int(str(c)) for c in costs)
        raise _Counted(StageCount(k + 1, stage, name, len(optima), status == z3.unsat and not undecided, values), optima)

    left = max(0.001, deadline - time.perf_counter())
    try:
        with steady():
            return synth._synthesize(part, left, True, lambda text: None, hint=prefix, on_optimum=counted,
                                     hints_as_solved=True)
    except _Counted as done:
        return done.count, done.optima


def _part_circuit(part: m.Vehicle, solutions: Sequence[synth._StageSolution]) -> m.Circuit:
    """The synthesized part's circuit with the numbers of ``solutions``, synapses in the order synth writes them."""
    thresholds = {n: t for s in solutions for n, t in s.thresholds.items()}
    weights = {key: value for s in solutions for key, value in s.weights.items()}
    return synth._build_circuit(part, thresholds, weights)


def _whole(vehicle: m.Vehicle, made: m.Circuit) -> m.Circuit:
    """``vehicle``'s circuit with the synthesized part ``made`` in place (the excluded neurons and their synapses
    as the spec has them)."""
    thresholds = {n.id: n.threshold for n in made.neurons}
    old = vehicle.circuit
    neurons = tuple(dataclasses.replace(n, threshold=thresholds.get(n.id, n.threshold)) for n in old.neurons)
    kept = tuple(s for s in old.synapses if s.target not in thresholds)
    return dataclasses.replace(old, neurons=neurons, synapses=made.synapses + kept)


def numbers(circuit: m.Circuit) -> tuple[object, ...]:
    """A circuit's thresholds and synapses as numbers, in a canonical order (no source locations)."""
    return (tuple(sorted((n.id, n.threshold) for n in circuit.neurons)),
            tuple(sorted((s.source, s.target, s.weight, s.delay) for s in circuit.synapses)))


def alternatives(vehicle: m.Vehicle, committed: m.Circuit | None, cap: int, timeout_s: float,
                 progress: Callable[[str], None] = lambda text: None) -> Alternatives:
    """Every circuit the layered minimisation can return for ``vehicle`` (loaded for synthesis), up to ``cap``
    optima per layer and choice and ``timeout_s`` in all; ``committed`` (the circuit file's, if there is
    one) is marked where it is among them."""
    template = vehicle.synth
    if template is None or vehicle.stimulus is None:
        raise ValueError("the spec needs a synth block and a stimulus model")
    if "intent" in template.requires:
        raise ValueError("require intent makes synthesis a loop of rounds; its alternatives are not enumerated")
    started = time.perf_counter()
    deadline = started + timeout_s
    part = synth.synthesized_part(vehicle)
    counts: list[StageCount] = []
    found: list[Reconstruction] = []
    reasons: list[str] = []
    pending: list[tuple[str, list[synth._StageSolution]]] = [("", [])]
    while pending:
        name, prefix = pending.pop(0)
        if time.perf_counter() > deadline:
            reasons.append(f"time limit of {timeout_s:g} s reached")
            break
        outcome = _optima(part, prefix, name, cap, deadline, committed)
        if isinstance(outcome, synth.SynthResult):
            if outcome.status is not synth.SynthStatus.SAT:
                if not prefix and outcome.status is synth.SynthStatus.UNSAT:
                    return Alternatives((), (), True, outcome.reason, time.perf_counter() - started, no_circuit=True)
                reasons.append(f"synthesis after {name or 'the start'}: {outcome.status.value}: {outcome.reason}")
                if not prefix:
                    break
                continue
            made = _part_circuit(part, prefix)
            if outcome.circuit is None or numbers(outcome.circuit) != numbers(made):
                raise RuntimeError(f"synth completed the reconstruction prefix {name} with other numbers")
            circuit = _whole(vehicle, made)
            found.append(Reconstruction(name, circuit, committed is not None and numbers(circuit) == numbers(committed)))
            progress(f"reconstruction {name}, {time.perf_counter() - started:.1f} s so far")
            continue
        count, optima = outcome
        counts.append(count)
        progress(f"layer {count.stage} ({', '.join(count.neurons)}) after {name or 'the start'}: "
                 f"{'' if count.exact else '>= '}{count.optima} optim{'um' if count.optima == 1 else 'a'}, "
                 f"{time.perf_counter() - started:.1f} s so far")
        if count.backs_up:
            reasons.append(f"layer {count.stage} has no solution after {name}: synth backs up from there, and the "
                           "circuits it reaches then are not listed")
        elif not count.exact:
            reasons.append(f"layer {count.stage} after {name or 'the start'}: counted to "
                           f"{'the cap of ' + str(cap) if count.optima >= cap else 'a time limit'}")
        room = limits.RECONSTRUCTIONS - len(found) - len(pending)
        if len(optima) > room:
            reasons.append(f"the limit of {limits.RECONSTRUCTIONS} circuits listed (spec/README.md, Limits)")
            optima = optima[:max(0, room)]
        pending.extend((f"{name}{'.' if name else ''}{k + 1}", [*prefix, optimum]) for k, optimum in enumerate(optima))
    exact = not reasons and not pending
    return Alternatives(tuple(counts), tuple(found), exact, "; ".join(reasons), time.perf_counter() - started)


def spread(vehicle: m.Vehicle, reconstructions: Sequence[Reconstruction], timeout_s: float = 10.0) -> list[Spread]:
    """Every obligation of ``bvverify check`` with its verdict on each reconstruction (``vehicle`` loaded for
    synthesis: each reconstruction's circuit is put in place of its circuit)."""
    per = [{o.id: o.status.value for o in run_checks(dataclasses.replace(vehicle, circuit=r.circuit), timeout_s).obligations}
           for r in reconstructions]
    order = list(dict.fromkeys(oid for verdicts in per for oid in verdicts))
    return [Spread(oid, tuple(verdicts.get(oid, "absent") for verdicts in per)) for oid in order]
