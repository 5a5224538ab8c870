"""Reconstructing a circuit by synthesis: thresholds, weights and delays that reproduce a table.

The spec fixes the structure (sensors, neurons, partitions, outputs), the stimulus
model and the published table; its ``synth`` block says which connections are
allowed and the limits on thresholds, weight sizes and delays.  z3 is asked for
parameters under which every published neuron cell is reproduced, following
spec/SEMANTICS.md exactly.

Solving is done layer by layer in dependency order (:func:`layers`: neurons grouped by their longest
path from the sensors in the allowed-connection graph; a template with cycles among neurons falls back
to its strongly connected blocks).  Each layer is minimised given the spike trains of the layers before
it: fewest synapses, then smallest total weight (:meth:`_Problem.cost_literals`).  When a layer has no
solution given its inputs, it is retried without its separations, then the search backs up a layer and
asks it for other spike trains (:class:`_LayerSearch`); a layer that depends on nothing chosen earlier
and has no solution proves there is no circuit, and its unsat core names the table cells that conflict.
Minimality is therefore per layer given upstream spike trains, not global.  Nor is the minimum unique in
general: when a layer has several optima, the one kept is the least in a fixed order (spec/SEMANTICS.md,
*The canonical optimum*: :func:`canonical_order`, :func:`canonical_numbers`), found by construction
(:func:`verifier.smt.least.least_model`: z3's optimiser gives the least costs, then each threshold, synapse,
weight and delay in turn is fixed by yes/no queries), so the circuit does not depend on z3's route;
``bvverify synth --alternatives N`` (:mod:`verifier.synth.alternatives`) lists all the optima and says which
``check`` verdicts depend on the pick.

``require perception`` in the synth block adds, besides the cells, one more demand on the
layer of output neurons: on every clearly classified window of every scenario's motion class
(:func:`verifier.concrete.stimulus.class_tracks`), the wheel logic applied to the outputs selects
exactly the scenario's intended action -- the ``perception`` obligation of ``bvverify check``.
``require situations`` adds the same demand on every window of every declared ``situation``
(:func:`verifier.concrete.stimulus.situation_tracks`) with the situation's action -- the ``situation``
obligations.

``require intent`` demands that every window each declared ``intent`` matches yields the intent's
action -- the ``intent`` obligations, over the whole input domain (thousands of windows or far more).
It is met counterexample-guided (:func:`_meet_intents`): synthesis as above against a growing set of
intent windows; the circuit found is checked with the ``intent`` obligation of ``bvverify check``
(:func:`verifier.obligations.solver.check_circuit_smt`), whose least failing window of each failing intent is added
to the set (with a few more, :func:`_more_failures`); repeat until every intent is proved.  The answer
is therefore sound by the same proof ``check`` gives.  A round starts from the previous round's numbers:
a layer keeps them while they still meet its query (so mostly the output layer alone is solved again).
When the layered search finds no circuit for the windows so far, one query over all neurons at once
(:func:`_joint_core`) decides whether any circuit within the template meets them: if none, the intent
is unmet and the unsat core names the windows and cells that conflict; if one, the layers are solved
again, each made to reproduce that circuit's spike trains.
"""

from __future__ import annotations

import dataclasses
import itertools
import time
from collections.abc import Callable, Mapping, Sequence
from enum import StrEnum
from typing import TYPE_CHECKING, NamedTuple, cast

import z3

from verifier import limits
from verifier import model as m
from verifier.obligations.solver import SolverOptions, check_circuit_smt
from verifier.counterexamples import IntentFailure
from verifier.errors import Diagnostic, SpecError
from verifier.concrete.logic import output_map, select
from verifier.concrete.semantics import output_values, run_circuit
from verifier.smt.least import Choice, Cost, least_model
from verifier.smt.logic import encode_selected
from verifier.smt.patterns import Shape, free_window, pattern_formula
from verifier.smt.steady import steady
from verifier.concrete.stimulus import (Track, class_tracks, mate_track, positions, scenario_inputs, sensor_inputs,
                               situation_size, situation_text, situation_tracks)
from verifier.notation import output_vector_of, synapse_lines
from verifier.concrete.patterns import matches
from verifier.results import Kind, Status, obligation_id
from verifier.records import record

if TYPE_CHECKING:
    from verifier.synth.by_neuron import Layer, Pick


@record
class Candidate:
    source: str
    target: str
    min_delay: int
    max_delay: int


@record
class ConflictingCell:
    scenario: str
    neuron: str
    value: int
    span: m.Span | None


class SynthStatus(StrEnum):
    """How synthesis ended; the value is the word the command line prints."""

    SAT = "sat"
    """A circuit was found (``SynthResult.circuit``)."""
    UNSAT = "unsat"
    """No circuit within the template's limits exists; ``SynthResult.unmet`` says what cannot be met."""
    UNKNOWN = "unknown"
    """Neither was shown (time limit, solver gave up, incomplete decomposition); ``SynthResult.reason`` says why."""


class Unmet(StrEnum):
    """What an ``unsat`` synthesis cannot meet, and so what its conflicting cells are."""

    CELLS = "cells"
    """The table's cells together: the conflicts are an unsat core of them."""
    PERCEPTION = "perception"
    """``require perception``: a scenario's published output cells make the logic select another action
    than its intended one; the conflicts are that row's output cells."""
    INTENT = "intent"
    """``require intent``: no circuit within the template makes the windows of ``SynthResult.windows``
    (each with its required action) yield their actions together with the table's cells and the other
    requirements; ``conflicts`` and ``windows`` are an unsat core, or ``windows`` is empty and
    ``reason`` says why (a pattern that matches no window)."""


@record
class RequiredWindow:
    """One window an ``unsat`` synthesis could not give its required action: what asks for it
    (``intent approach``, ``situation frontal``, ``perception RLS``, ``scenario RLS``), the window and
    the action."""

    what: str
    window: str
    action: str


@record
class SynthResult:
    """Either a circuit (:attr:`SynthStatus.SAT`), no circuit (:attr:`SynthStatus.UNSAT`, with the
    conflicting cells and what is unmet) or :attr:`SynthStatus.UNKNOWN` (``reason`` says why)."""

    status: SynthStatus
    circuit: m.Circuit | None
    conflicts: tuple[ConflictingCell, ...]
    reason: str
    seconds: float
    queries: int
    retries: int
    unmet: Unmet | None = None
    """``unsat`` only: what cannot be met."""
    rounds: int = 0
    """``require intent``: how many rounds of counterexample-guided synthesis ran (0 without it)."""
    intent_windows: int = 0
    """``require intent``: how many intent windows the last round synthesized against."""
    windows: tuple[RequiredWindow, ...] = ()
    """``unsat`` with :attr:`Unmet.INTENT`: the windows in the unsat core."""


def candidates(vehicle: m.Vehicle, template: m.SynthTemplate) -> tuple[Candidate, ...]:
    """Every allowed connection, in a fixed order (target, then source, in declaration order)."""
    sensors = {s.id for s in vehicle.circuit.sensors}
    found: dict[tuple[str, str], Candidate] = {}
    for allow in template.allows:
        lo = template.delays[0] if allow.min_delay is None else allow.min_delay
        hi = template.delays[1] if allow.max_delay is None else allow.max_delay
        for source_group in allow.sources:
            for source in vehicle.group_members(source_group):
                for target_group in allow.targets:
                    for target in vehicle.group_members(target_group):
                        if source == target or target in sensors or (source, target) in found:
                            continue
                        found[(source, target)] = Candidate(source, target, lo, hi)
    order = {name: i for i, name in enumerate([*(s.id for s in vehicle.circuit.sensors),
                                                 *(n.id for n in vehicle.circuit.neurons)])}
    return tuple(sorted(found.values(), key=lambda c: (order[c.target], order[c.source])))


def _blocks(neurons: Sequence[str], cands: Sequence[Candidate]) -> list[tuple[str, ...]]:
    """Strongly connected components of the candidate graph, upstream first (Tarjan)."""
    succ: dict[str, list[str]] = {n: [] for n in neurons}
    for c in cands:
        if c.source in succ:
            succ[c.source].append(c.target)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    result: list[tuple[str, ...]] = []
    counter = [0]

    def connect(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in succ[v]:
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            position = {n: i for i, n in enumerate(neurons)}
            result.append(tuple(sorted(component, key=position.__getitem__)))

    for n in neurons:
        if n not in index:
            connect(n)
    result.reverse()
    return result


def expected_cells(vehicle: m.Vehicle) -> dict[tuple[str, str], tuple[int, m.Span | None]]:
    """(scenario, neuron) -> published final potential, from every table of the spec."""
    cells: dict[tuple[str, str], tuple[int, m.Span | None]] = {}
    for table in vehicle.tables:
        for row in table.rows:
            for cell in row.cells:
                cells.setdefault((row.scenario, cell.column), (cell.value, cell.span))
    return cells


class _Problem:
    """The z3 encoding of a set of neurons with unknown parameters over all table scenarios."""

    def __init__(self, vehicle: m.Vehicle, template: m.SynthTemplate, neurons: Sequence[str],
                 cands: Sequence[Candidate], fixed_spikes: Mapping[tuple[str, str, int], bool],
                 inputs: Mapping[str, Mapping[str, tuple[int, ...]]], window: int, ctx: z3.Context):
        self.ctx = ctx
        self.neurons = tuple(neurons)
        members = set(neurons)
        self.cands = tuple(c for c in cands if c.target in members)
        t_lo, t_hi = template.thresholds
        w_lo, w_hi = template.magnitudes
        self.magnitudes = (w_lo, w_hi)
        self.thresholds = (t_lo, t_hi)
        sensors = {s.id for s in vehicle.circuit.sensors}
        max_input = max([1, *(v for per in inputs.values() for seq in per.values() for v in seq)])
        # Overflow-free width: a neuron's input in one step is at most the sum of its synapses' largest
        # contributions, and its potential grows by at most that per step (it starts at 0 and a
        # reset only lowers it), so over the window it stays within window * that sum; inhibition
        # takes a floored potential at most that sum below 0.  One bit more than that needs, signed.
        per_step = [sum(w_hi * (max_input if c.source in sensors else 1) for c in self.cands if c.target == n)
                    for n in neurons]
        bound = t_hi + window * max(per_step, default=0) + 1
        self.width = max(4, (2 * bound).bit_length() + 1)
        bv = lambda name: z3.BitVec(name, self.width, ctx)  # noqa: E731
        self.const = lambda v: z3.BitVecVal(v, self.width, ctx)  # noqa: E731
        self.threshold = {n: bv(f"theta!{n}") for n in neurons}
        self.weight = {(c.source, c.target): bv(f"w!{c.source}!{c.target}") for c in self.cands}
        self.delay = {(c.source, c.target): bv(f"d!{c.source}!{c.target}") for c in self.cands}
        self.domain: list[z3.BoolRef] = []
        for n in neurons:
            self.domain += [self.threshold[n] >= t_lo, self.threshold[n] <= t_hi]
        for c in self.cands:
            w, d = self.weight[(c.source, c.target)], self.delay[(c.source, c.target)]
            self.domain += [w >= -w_hi, w <= w_hi, z3.Or(w == 0, w >= w_lo, w <= -w_lo),
                            d >= c.min_delay, d <= c.max_delay]
            # an absent synapse has no delay to choose: pin it, so models are canonical
            self.domain.append(z3.Implies(w == 0, d == c.min_delay))
        self.order = _topological(self.neurons, self.cands)
        self.position = {n: i for i, n in enumerate(self.order)}
        for c in self.cands:
            # a same-step link against the step order would be a delay-0 cycle (an error under the
            # semantics), so it may not be chosen: the encoding below never reads one
            if c.source in members and c.min_delay == 0 and not self._earlier(c.source, c.target):
                self.domain.append(z3.Implies(self.weight[(c.source, c.target)] != self.const(0),
                                              self.delay[(c.source, c.target)] != self.const(0)))
        self.final: dict[tuple[str, str], z3.BitVecRef] = {}
        self.spikes: dict[tuple[str, str, int], z3.BoolRef] = {}
        zero = self.const(0)
        outside = sorted({c.source for c in self.cands if c.source not in members})
        encoded: dict[tuple[tuple[object, ...], ...], str] = {}
        self.signal_of: dict[str, int] = {}
        """Input key -> the index of its distinct input (the inputs that feed the stage the same share one)."""
        arrivals: dict[tuple[tuple[object, ...], ...], dict[str, tuple[object, ...]]] = {}
        for scenario, sensor_values in inputs.items():
            # inputs that feed the stage the same (sensor readings and upstream spike trains) share one encoding
            signature = tuple(tuple(sensor_values.get(source, ())) if source in sensors or source in sensor_values
                              else tuple(fixed_spikes.get((scenario, source, t), False) for t in range(1, window + 1))
                              for source in outside)
            same = encoded.setdefault(signature, scenario)
            arrivals.setdefault(signature, {source: value for source, value in zip(outside, signature)})
            self.signal_of[scenario] = list(arrivals).index(signature)
            if same != scenario:
                for n in neurons:
                    self.final[(scenario, n)] = self.final[(same, n)]
                    for t in range(1, window + 1):
                        self.spikes[(scenario, n, t)] = self.spikes[(same, n, t)]
                continue
            residual = {n: zero for n in neurons}
            for t in range(1, window + 1):
                for n in self._order(neurons):
                    current = zero
                    for c in self.cands:
                        if c.target != n:
                            continue
                        key = (c.source, c.target)
                        for d in range(c.min_delay, c.max_delay + 1):
                            tau = t - d
                            if tau < 1:
                                continue
                            if c.source in sensor_values or c.source in sensors:
                                value = sensor_values.get(c.source, ())[tau - 1] if c.source in sensor_values else 0
                                if value == 0:
                                    continue
                                term = self.weight[key] * self.const(value)
                            elif c.source in members:
                                if d == 0 and not self._earlier(c.source, n):
                                    continue  # a zero-delay link must point downstream in the order
                                term = z3.If(self.spikes[(scenario, c.source, tau)], self.weight[key], zero)
                            else:
                                if not fixed_spikes[(scenario, c.source, tau)]:
                                    continue
                                term = self.weight[key]
                            current = current + z3.If(self.delay[key] == d, term, zero)
                    raw = residual[n] + current
                    u = z3.If(raw > 0, raw, zero)
                    spike = u >= self.threshold[n]
                    self.spikes[(scenario, n, t)] = spike
                    residual[n] = z3.If(spike, u - self.threshold[n], u)
            for n in neurons:
                self.final[(scenario, n)] = residual[n]

        self.window = window
        self._signals = list(arrivals.values())

    def dominated(self) -> list[z3.BoolRef]:
        """Constraints that only exclude optima the canonical order ranks below an equal one (so the least
        optimum meets them, and the least costs are the same with them): a delay whose arrivals, on every
        input, are those of a smaller delay of the same synapse is not taken; a synapse from a source whose
        signal never arrives within the window (silent at every delay) has the least delay and weight."""
        found: list[z3.BoolRef] = []
        low = weight_preference(*self.magnitudes)[0]
        for c in self.cands:
            if c.source in self.threshold:
                continue  # a source solved in this stage: its arrivals are not known yet
            key = (c.source, c.target)
            seen: dict[tuple[tuple[object, ...], ...], int] = {}
            for d in range(c.min_delay, c.max_delay + 1):
                arriving = tuple(tuple(signals[c.source][t - d - 1] if t - d >= 1 and signals[c.source] else 0
                                       for t in range(1, self.window + 1)) for signals in self._signals)
                if arriving in seen:
                    found.append(self.delay[key] != self.const(d))
                else:
                    seen[arriving] = d
            if len(seen) == 1 and not any(value for per in next(iter(seen)) for value in per):
                found.append(z3.Implies(self.weight[key] != self.const(0),
                                        z3.And(self.weight[key] == self.const(low),
                                               self.delay[key] == self.const(c.min_delay))))
        return found

    def _order(self, neurons: Sequence[str]) -> Sequence[str]:
        return self.order

    def _earlier(self, source: str, target: str) -> bool:
        return self.position[source] < self.position[target]

    def cost_literals(self) -> tuple[tuple[tuple[z3.BoolRef, int], ...], tuple[tuple[z3.BoolRef, int], ...]]:
        """The two costs, most important first, as weighted literals: the number of synapses (one per
        weight that is not 0), then their total weight size (``k`` for a weight of ``+-k``)."""
        none = self.const(0)
        used = tuple((w != none, 1) for w in self.weight.values())
        low, high = self.magnitudes
        size = tuple((z3.Or(w == self.const(k), w == self.const(-k)), k)
                     for w in self.weight.values() for k in range(low, high + 1))
        return used, size

    def cost_terms(self) -> list[z3.ArithRef]:
        """The two costs (:meth:`cost_literals`) as integer sums."""
        ctx = self.ctx
        zero = z3.IntVal(0, ctx)
        return [z3.Sum([z3.If(literal, z3.IntVal(k, ctx), zero) for literal, k in terms]) if terms else zero
                for terms in self.cost_literals()]


def weight_preference(low: int, high: int) -> tuple[int, ...]:
    """The signed weights of a present synapse, most preferred first: the smaller magnitude first, and at one
    magnitude excitatory before inhibitory (``1, -1, 2, -2, 3, -3``)."""
    return tuple(w for k in range(low, high + 1) for w in (k, -k))


def canonical_order(problem: _Problem) -> tuple[tuple[Cost, ...], tuple[Choice, ...]]:
    """The first part of the canonical order of a stage's optima (spec/SEMANTICS.md, *The canonical optimum*):
    the costs (fewest synapses, then least total weight), then which synapses there are -- each candidate in
    the candidate order (target, then source, in declaration order) present if it can be, so that the list of
    synapses is the lexicographically least one."""
    used, size = problem.cost_literals()
    costs = (Cost("synapses", used), Cost("total weight", size))
    ctx, const = problem.ctx, problem.const
    yes, no = z3.BoolVal(True, ctx), z3.BoolVal(False, ctx)
    thresholds = tuple(Choice(problem.threshold[n], tuple(const(v) for v in range(problem.thresholds[0],
                                                                                 problem.thresholds[1] + 1)))
                       for n in problem.order)
    presence = tuple(Choice(problem.weight[(c.source, c.target)] != const(0), (yes, no)) for c in problem.cands)
    return costs, thresholds + presence


def canonical_numbers(problem: _Problem, model: z3.ModelRef) -> tuple[Choice, ...]:
    """The rest of the canonical order, once the synapses are fixed (``model`` says which are present): each
    neuron's threshold, least first, in the step order; then each present synapse's weight
    (:func:`weight_preference`), then each present synapse's delay, least first, in the candidate order."""
    present = [c for c in problem.cands
               if _signed(model.eval(problem.weight[(c.source, c.target)], model_completion=True)) != 0]
    const = problem.const
    low, high = problem.magnitudes
    choices = [Choice(problem.weight[(c.source, c.target)], tuple(const(w) for w in weight_preference(low, high)))
                for c in present]
    choices += [Choice(problem.delay[(c.source, c.target)], tuple(const(d) for d in range(c.min_delay, c.max_delay + 1)))
                for c in present]
    return tuple(choices)


def _assert_all(solver: z3.Solver | z3.Optimize, constraints: Sequence[z3.BoolRef]) -> None:
    """Add ``constraints`` to ``solver`` (one place, so that a test can shuffle them: the answer must not change)."""
    solver.add(*constraints)


def _topological(neurons: Sequence[str], cands: Sequence[Candidate]) -> tuple[str, ...]:
    """A topological order of ``neurons`` under the candidate links among them that may have delay 0
    (only those order a step, spec/SEMANTICS.md rule 9; declaration order breaks ties); on a cycle of
    such links, the remaining neurons keep declaration order and :class:`_Problem` forbids delay 0 on
    the links that would point upstream."""
    members = set(neurons)
    preds = {n: {c.source for c in cands
                 if c.target == n and c.source in members and c.source != n and c.min_delay == 0}
             for n in neurons}
    order: list[str] = []
    placed: set[str] = set()
    while len(order) < len(neurons):
        ready = [n for n in neurons if n not in placed and preds[n] <= placed]
        if not ready:
            rest = [n for n in neurons if n not in placed]
            order.extend(rest)
            break
        order.append(ready[0])
        placed.add(ready[0])
    return tuple(order)


def _seeded(solver: z3.Solver | z3.Optimize, timeout_ms: int) -> None:
    solver.set("timeout", timeout_ms)
    solver.set("random_seed", 0)


def layers(neurons: Sequence[str], cands: Sequence[Candidate], sensors: set[str]) -> list[tuple[str, ...]]:
    """Neurons grouped by their longest path from the sensors in the allowed-connection graph.

    Neurons of one layer never feed each other, so a layer is solved as one problem.
    A template with cycles among neurons falls back to its strongly connected blocks.
    """
    preds = {n: {c.source for c in cands if c.target == n and c.source not in sensors} for n in neurons}
    level: dict[str, int] = {}
    for _ in range(len(neurons) + 1):
        changed = False
        for n in neurons:
            value = 1 + max((level.get(p, 0) for p in preds[n]), default=0)
            if level.get(n) != value:
                level[n] = value
                changed = True
        if not changed:
            break
    else:
        return _blocks(neurons, cands)
    if any(level.get(p, 0) >= level[n] for n in neurons for p in preds[n]):
        return _blocks(neurons, cands)
    depth = max(level.values(), default=0)
    return [tuple(n for n in neurons if level[n] == k) for k in range(1, depth + 1)]


MAX_RETRIES = 8
_BY_NEURON: Callable[..., Pick | None] | None = None
"""A stand-in for :func:`verifier.synth.by_neuron.least_by_neuron` (tests: ``lambda *args: None`` forces the
one-query route); None: the real one."""
MAX_SITUATION_WINDOWS = limits.SITUATION_WINDOWS
"""``require situations`` enumerates every window of every situation; one situation may stand for at most this many."""


def synthesize(vehicle: m.Vehicle, timeout_s: float = 120.0, minimise: bool = True,
               progress: Callable[[str], None] | None = None) -> SynthResult:
    """Find thresholds, weights and delays reproducing every published neuron cell.

    With ``minimise`` each layer is minimised (see the module docstring); without it the
    first solution z3 finds is taken, which is much faster but has more synapses.  Runs with
    Python's cyclic collector paused (:mod:`verifier.smt.steady`), so that the result does not
    depend on what the process did before.  ``progress(text)`` is told each stage as it starts and each
    retry (the command line prints them; nothing else depends on them).
    """
    with steady():
        return _synthesize(synthesized_part(vehicle), timeout_s, minimise, progress or (lambda text: None))


def excluded_neurons(vehicle: m.Vehicle) -> tuple[str, ...]:
    """The neurons of the template's ``exclude`` partitions, in circuit order."""
    template = vehicle.synth
    groups = template.excludes if template is not None else ()
    members = {n for group in groups for n in vehicle.group_members(group)}
    return tuple(n.id for n in vehicle.circuit.neurons if n.id in members)


def synthesized_part(vehicle: m.Vehicle) -> m.Vehicle:
    """The vehicle synthesis works on: without the neurons of the template's ``exclude`` partitions and their
    synapses, the logic read with their outputs false (each guard simplified: ``X and not E`` is ``X``).  They
    are designed another way; synthesis makes the rest meet the table and the requirements on its own, and
    ``bvverify check`` verifies the whole.  A located error (exit 2) when an excluded neuron feeds a
    synthesized one, has a table column, or leaves a guard that no longer depends on a synthesized output."""
    excluded = set(excluded_neurons(vehicle))
    if not excluded:
        return vehicle
    template = vehicle.synth
    assert template is not None
    circuit = vehicle.circuit
    problems = [Diagnostic(syn.span, f"synapse {syn.source} -> {syn.target} feeds the synthesized neuron "
                           f"{syn.target} from the excluded neuron {syn.source}",
                           (f"exclude at {template.exclude_span} leaves out {syn.source}; synthesis cannot "
                            "reproduce what it feeds",))
                for syn in circuit.synapses if syn.source in excluded and syn.target not in excluded]
    problems += [Diagnostic(table.span, f"table {table.id} has a column for the excluded neuron {column}",
                            (f"exclude at {template.exclude_span} leaves it out of synthesis",))
                 for table in vehicle.tables for column in table.columns if column in excluded]
    cases = []
    for case in vehicle.actuation.cases:
        guard = case.guard if case.guard is None else _without(case.guard, excluded)
        if isinstance(guard, bool):
            problems.append(Diagnostic(case.span, f"the guard of {case.action} is constant once the excluded outputs "
                                       "are read as false",
                                       (f"exclude at {template.exclude_span}; with them false it is always {guard}",)))
            continue
        cases.append(dataclasses.replace(case, guard=guard))
    if problems:
        raise SpecError(problems)
    kept = dataclasses.replace(
        circuit, neurons=tuple(n for n in circuit.neurons if n.id not in excluded),
        synapses=tuple(syn for syn in circuit.synapses if syn.source not in excluded and syn.target not in excluded),
        outputs=tuple(o for o in circuit.outputs if o not in excluded))
    return dataclasses.replace(vehicle, circuit=kept, actuation=dataclasses.replace(vehicle.actuation, cases=tuple(cases)))


def _without(expr: m.Expr, excluded: set[str]) -> m.Expr | bool:
    """``expr`` with every excluded output read as false, simplified (a constant when nothing else is left)."""
    if isinstance(expr, m.Ref):
        return False if expr.name in excluded else expr
    if isinstance(expr, m.Not):
        inner = _without(expr.operand, excluded)
        return (not inner) if isinstance(inner, bool) else dataclasses.replace(expr, operand=inner)
    left, right = _without(expr.left, excluded), _without(expr.right, excluded)
    if isinstance(left, bool) and isinstance(right, bool):
        return {"and": left and right, "or": left or right}.get(expr.op, left != right)
    if isinstance(left, bool) or isinstance(right, bool):
        value, rest = (left, right) if isinstance(left, bool) else (right, left)
        assert not isinstance(rest, bool)
        if expr.op == "and":
            return rest if value else False
        if expr.op == "or":
            return True if value else rest
        return m.Not(rest, expr.span) if value else rest  # xor
    return dataclasses.replace(expr, left=left, right=right)


def _synthesize(vehicle: m.Vehicle, timeout_s: float, minimise: bool, progress: Callable[[str], None],
                hint: Sequence[_StageSolution] = (), on_optimum: OnOptimum | None = None,
                hints_as_solved: bool = False) -> SynthResult:
    """:func:`synthesize`: the inputs and required actions, a contradiction the table already shows, then the
    layer-by-layer search (:class:`_LayerSearch`; ``hint``, ``on_optimum`` and ``hints_as_solved`` are passed to
    it, for :mod:`verifier.synth.alternatives`, and do not go with ``require intent``)."""
    started = time.perf_counter()
    template = vehicle.synth
    stimulus = vehicle.stimulus
    if template is None or stimulus is None:
        raise ValueError("the spec needs a synth block and a stimulus model")
    cells = expected_cells(vehicle)
    order = [sc.id for sc in vehicle.scenarios]
    scenario_ids = sorted({s for s, _ in cells}, key=order.index)
    inputs = {s: scenario_inputs(stimulus, vehicle.circuit, vehicle.scenario(s).motion) for s in scenario_ids}
    described: dict[str, tuple[str, Track]] = {}
    actions = _required_actions(vehicle, template, inputs, described)
    contradiction = _table_contradicts_actions(vehicle, cells, actions)
    if contradiction is not None:
        return SynthResult(SynthStatus.UNSAT, None, contradiction.conflicts, contradiction.reason,
                           time.perf_counter() - started, 0, 0, contradiction.unmet)
    if "intent" in template.requires:
        if hint or on_optimum is not None:
            raise ValueError("a hint or an optimum hook does not go with require intent")
        return _meet_intents(vehicle, template, cells, scenario_ids, inputs, actions, described, minimise, progress,
                             started, timeout_s)
    search = _LayerSearch(vehicle, template, stimulus.window, cells, scenario_ids, inputs, actions, minimise, progress,
                          started, timeout_s, hint, on_optimum=on_optimum, hints_as_solved=hints_as_solved)
    return search.run()


def _meet_intents(vehicle: m.Vehicle, template: m.SynthTemplate, cells: _Cells, scenario_ids: Sequence[str],
                  inputs: dict[str, dict[str, tuple[int, ...]]], actions: dict[str, m.Case],
                  described: dict[str, tuple[str, Track]], minimise: bool, progress: Callable[[str], None],
                  started: float, timeout_s: float) -> SynthResult:
    """``require intent``, counterexample-guided (module docstring): the layered search against the table,
    the other requirements and the intent windows so far; the circuit found checked with the ``intent``
    obligations of ``bvverify check``; each failing intent's least failing window (and a few more) added;
    until every intent is proved, no circuit meets the windows so far (:func:`_joint_core`) or the time is
    up.  ``rounds`` and ``intent_windows`` of the result say how far it went."""
    stimulus = vehicle.stimulus
    assert stimulus is not None
    deadline = started + timeout_s
    by_action = {c.action: c for c in vehicle.actuation.cases}
    wanted = {i.id: _case_for(by_action, i.action, i.action_span or i.span, "intent", f"intent {i.id}")
              for i in vehicle.intents}
    totals = {"queries": 0, "retries": 0}

    def finish(result: SynthResult, rounds: int, added: int, *, status: SynthStatus | None = None,
               reason: str | None = None, conflicts: tuple[ConflictingCell, ...] | None = None,
               unmet: Unmet | None = None, windows: tuple[RequiredWindow, ...] = ()) -> SynthResult:
        """``result`` with the totals over the rounds, and what ``status`` .. ``windows`` change."""
        status = result.status if status is None else status
        return SynthResult(status, result.circuit if status is SynthStatus.SAT else None,
                           result.conflicts if conflicts is None else conflicts,
                           result.reason if reason is None else reason, time.perf_counter() - started,
                           totals["queries"] + result.queries, totals["retries"] + result.retries,
                           result.unmet if unmet is None else unmet, rounds, added, windows)

    empty = _matching_nothing(stimulus, vehicle.intents)
    if empty is not None:
        reason = (f"no circuit within the template meets intent {empty.id}: no window of the input domain is one of "
                  f"{empty.windows()}, so the intent would hold of nothing (check reports it violated whatever the "
                  "circuit)")
        return SynthResult(SynthStatus.UNSAT, None, (), reason, time.perf_counter() - started, 1, 0, Unmet.INTENT)
    stages = layers([n.id for n in vehicle.circuit.neurons], candidates(vehicle, template),
                    {s.id for s in vehicle.circuit.sensors})
    if not any(set(vehicle.circuit.outputs) <= set(stage) for stage in stages):
        return SynthResult(SynthStatus.UNKNOWN, None, (), "require intent needs every output neuron in one layer of "
                           "the template, but they are solved in different layers", time.perf_counter() - started, 0, 0)
    inputs, actions, described = dict(inputs), dict(actions), dict(described)
    added: list[str] = []
    hint: list[_StageSolution] = []
    rounds = 0
    while True:
        rounds += 1
        progress(f"intent round {rounds}: synthesizing against {len(added)} intent window"
                 f"{'' if len(added) == 1 else 's'}, {time.perf_counter() - started:.1f} s so far")
        search = _LayerSearch(vehicle, template, stimulus.window, cells, scenario_ids, inputs, actions, minimise,
                              progress, started, timeout_s, hint)
        result = search.run()
        hint = list(search.solutions)
        del search  # its z3 context goes now, before the check's (see _LayerSearch.__init__)
        if result.status is not SynthStatus.SAT or result.circuit is None:
            if not added or time.perf_counter() > deadline or result.status is SynthStatus.UNSAT:
                return finish(result, rounds, len(added))
            totals["queries"] += result.queries
            totals["retries"] += result.retries
            progress(f"intent round {rounds}: the layered search found no circuit; one query over all neurons "
                     f"decides whether any meets the {len(added)} intent windows")
            verdict = _joint_core(vehicle, template, inputs, actions, described, cells, deadline)
            totals["queries"] += 1
            if verdict is None:
                return finish(result, rounds, len(added), reason=(
                    f"{result.reason}; the query over all neurons at once was not decided either"))
            if isinstance(verdict, tuple):
                windows, conflicts = verdict
                return finish(result, rounds, len(added), status=SynthStatus.UNSAT, conflicts=conflicts,
                              unmet=Unmet.INTENT, windows=windows, reason=_intent_unmet(windows, conflicts))
            progress(f"intent round {rounds}: the query over all neurons finds a circuit; the layers again, each "
                     "reproducing its spike trains")
            search = _LayerSearch(vehicle, template, stimulus.window, cells, scenario_ids, inputs, actions, minimise,
                                  progress, started, timeout_s, guide=verdict)
            result = search.run()
            hint = list(search.solutions)
            del search
            if result.status is not SynthStatus.SAT or result.circuit is None:
                return finish(result, rounds, len(added), status=SynthStatus.UNKNOWN, reason=(
                    f"a circuit within the template meets the table, the other requirements and the {len(added)} "
                    f"intent windows so far (the query over all neurons at once finds one), but the layers solved "
                    f"to its spike trains did not: {result.reason}"))
        failing = _intent_failures(vehicle, result.circuit, deadline)
        if isinstance(failing, str):
            return finish(result, rounds, len(added), status=SynthStatus.UNKNOWN, reason=failing)
        if not failing:
            progress(f"intent round {rounds}: every intent is proved")
            return finish(result, rounds, len(added))
        totals["queries"] += result.queries + 1
        totals["retries"] += result.retries
        for intent, least in failing:
            more_tracks, count, whole = _more_failures(vehicle, result.circuit, intent, wanted[intent.id], least)
            tracks = [least, *more_tracks]
            for track in tracks:
                key = f"intent {intent.id}@{situation_text(track)}"
                if key in inputs:
                    raise AssertionError(f"synthesis met window {situation_text(track)} of intent {intent.id}, "
                                         "but the check says it fails there")
                inputs[key] = sensor_inputs(stimulus, vehicle.circuit, track)
                actions[key] = wanted[intent.id]
                described[key] = (f"intent {intent.id}", track)
                added.append(key)
            more = f" and {len(tracks) - 1} more" if len(tracks) > 1 else ""
            among = "of the domain" if whole else f"among the first {INTENT_SCAN} windows"
            progress(f"intent round {rounds}: fails intent {intent.id} on {situation_text(least)}{more} "
                     f"({count} failing {among}); window{'s' if more else ''} added")


INTENT_BATCH = 8
"""``require intent``: at most this many windows per failing intent join a round's set (the check's least
failing window and :func:`_more_failures`)."""
INTENT_SCAN = 20_000
""":func:`_more_failures` looks at the first this many windows of the domain only."""


def _more_failures(vehicle: m.Vehicle, circuit: m.Circuit, intent: m.Intent, case: m.Case,
                   least: Track) -> tuple[list[Track], int, bool]:
    """More windows of ``intent`` on which ``circuit`` fails, besides the check's ``least`` one: among the first
    :data:`INTENT_SCAN` windows in the enumeration order, the least failing window of each pattern of inner
    spike trains (the spikes of every neuron that is not an output) not yet seen, up to :data:`INTENT_BATCH` - 1
    of them; with how many of those windows fail (for the progress lines) and whether they are the whole
    domain.  A heuristic to need fewer rounds: windows the circuit's inner layers tell apart ask the
    output layer different things, and one the inner layers confuse with a window needing another action
    makes the inner layers be solved anew; only the check decides when synthesis is done."""
    stimulus = vehicle.stimulus
    assert stimulus is not None
    inner = [n.id for n in circuit.neurons if n.id not in circuit.outputs]

    def inner_spikes(track: Track) -> tuple[tuple[bool, ...], ...] | None:
        """The run's inner spike trains, or None if the logic selects exactly ``case`` on it."""
        run = run_circuit(circuit, sensor_inputs(stimulus, circuit, track), stimulus.window)
        if select(vehicle.actuation, output_map(circuit.outputs, output_values(circuit, run))) == (case,):
            return None
        return tuple(run.spikes[n] for n in inner)

    seen = {inner_spikes(least)}
    found: list[Track] = []
    failing = 1
    windows = itertools.islice(itertools.product(positions(stimulus), repeat=stimulus.window), INTENT_SCAN)
    for track in windows:
        if track == least or not matches(stimulus, intent, track):
            continue
        spikes = inner_spikes(track)
        if spikes is None:
            continue
        failing += 1
        if spikes not in seen and len(found) < INTENT_BATCH - 1:
            seen.add(spikes)
            found.append(track)
    return found, failing, len(positions(stimulus)) ** stimulus.window <= INTENT_SCAN


def _matching_nothing(stimulus: m.Stimulus, intents: Sequence[m.Intent]) -> m.Intent | None:
    """The first intent whose pattern matches no window of the input domain (its obligation is violated
    whatever the circuit), or None."""
    ctx = z3.Context()
    mate, bounds = free_window(stimulus, ctx)
    shape = Shape(stimulus, mate, ctx)
    for intent in intents:
        solver = z3.Solver(ctx=ctx)
        _seeded(solver, 60_000)
        solver.add(*bounds, pattern_formula(shape, intent))
        if solver.check() == z3.unsat:
            return intent
    return None


def _intent_failures(vehicle: m.Vehicle, circuit: m.Circuit, deadline: float) -> list[tuple[m.Intent, Track]] | str:
    """The ``intent`` obligations of ``bvverify check`` on ``circuit``: each failing intent with its least
    failing window, or why there is no verdict."""
    candidate = dataclasses.replace(vehicle, circuit=circuit)
    timeout = max(1.0, min(60.0, deadline - time.perf_counter()))
    obligations = check_circuit_smt(candidate, SolverOptions(timeout_s=timeout), kinds=frozenset({"intent"}))
    by_id = {obligation_id(Kind.INTENT, i.id): i for i in vehicle.intents}
    failing: list[tuple[m.Intent, Track]] = []
    for obligation in obligations:
        intent = by_id[obligation.id]
        if obligation.status is Status.UNKNOWN:
            return f"the intent check of the circuit found gave no verdict on intent {intent.id}: {obligation.message}"
        if obligation.status is Status.VIOLATED:
            found = obligation.counterexample
            if not isinstance(found, IntentFailure):
                raise AssertionError(f"intent {intent.id} is violated without a failing window: {obligation.message}")
            track = tuple(step.mate for step in found.run.steps)
            if any(p is None for p in track):
                raise AssertionError(f"intent {intent.id}'s failing window has a step without the mate")
            failing.append((intent, cast(Track, track)))
    return failing


def _joint_core(vehicle: m.Vehicle, template: m.SynthTemplate, inputs: _Inputs, actions: Mapping[str, m.Case],
                described: Mapping[str, tuple[str, Track]], cells: _Cells,
                deadline: float) -> tuple[tuple[RequiredWindow, ...], tuple[ConflictingCell, ...]] | _Spikes | None:
    """Whether any circuit within the template reproduces the cells and gives every input of ``actions`` its
    action, all neurons solved at once (no decomposition; every neuron feeding on, as the layered search
    demands): if one does, its spike trains; None if undecided; else an unsat core -- the windows and cells
    in it."""
    ctx = z3.Context()
    cands = candidates(vehicle, template)
    neurons = [n.id for n in vehicle.circuit.neurons]
    stimulus = vehicle.stimulus
    assert stimulus is not None
    problem = _Problem(vehicle, template, neurons, cands, {}, inputs, stimulus.window, ctx)
    solver = z3.Solver(ctx=ctx)
    _seeded(solver, max(1, int((deadline - time.perf_counter()) * 1000)))
    solver.add(*problem.domain)
    for n in neurons:
        targets = [c.target for c in cands if c.source == n]
        if targets:
            solver.add(z3.Or(*[problem.weight[(n, t)] != problem.const(0) for t in targets]))
    trackers: dict[str, tuple[str, str]] = {}
    for (s, n), expr in sorted(problem.final.items()):
        if (s, n) in cells:
            name = f"cell!{s}!{n}"
            trackers[name] = ("cell", f"{s}\0{n}")
            solver.assert_and_track(expr == problem.const(cells[(s, n)][0]), z3.Bool(name, ctx))
    readout = problem.const(vehicle.circuit.readout)
    for key, case in sorted(actions.items()):
        values = {o: problem.final[(key, o)] >= readout for o in vehicle.circuit.outputs}
        name = f"action!{key}"
        trackers[name] = ("action", key)
        solver.assert_and_track(encode_selected(vehicle.actuation, case, values, ctx), z3.Bool(name, ctx))
    status = solver.check()
    if status == z3.sat:
        model = solver.model()
        return {key: z3.is_true(model.eval(spike, model_completion=True)) for key, spike in problem.spikes.items()}
    if status != z3.unsat:
        return None
    core = sorted(trackers[str(b)] for b in solver.unsat_core())
    windows = []
    conflicts = []
    for kind, what in core:
        if kind == "action":
            who, track = described[what]
            windows.append(RequiredWindow(who, situation_text(track), str(actions[what].action)))
        else:
            s, n = what.split("\0")
            conflicts.append(ConflictingCell(s, n, cells[(s, n)][0], cells[(s, n)][1]))
    return tuple(windows), tuple(conflicts)


def _intent_unmet(windows: Sequence[RequiredWindow], conflicts: Sequence[ConflictingCell]) -> str:
    """The ``unsat`` reason of ``require intent``: the intents that cannot be met, and with what (the core)."""
    mine = [w for w in windows if w.what.startswith("intent ")]
    others = len(windows) - len(mine)
    named = " and ".join(sorted({w.what for w in mine})) or "the intents"
    shown = "; ".join(f"{w.window} the action {w.action}" for w in mine)
    together = ([f"{len(conflicts)} of the table's cells"] if conflicts else []) + \
        ([f"{others} window{'' if others == 1 else 's'} of the other requirements"] if others else [])
    with_what = f" while meeting {' and '.join(together)}" if together else ""
    return (f"no circuit within the template meets {named}: none gives its window{'' if len(mine) == 1 else 's'} "
            f"{shown}{with_what}")


_Spikes = dict[tuple[str, str, int], bool]
"""(input key, neuron, step) -> whether the neuron fires at that step."""
_Cells = Mapping[tuple[str, str], tuple[int, m.Span | None]]
"""(scenario, neuron) -> published final potential and where it is published (:func:`expected_cells`)."""
_Inputs = Mapping[str, Mapping[str, tuple[int, ...]]]
"""Input key -> sensor -> its value at each step of the window."""
OnOptimum = Callable[["_LayerSearch", int, "_Problem", bool, z3.ModelRef], None]
"""Told, with the search, the stage's index, its encoding, whether its query has the separations and the
optimum, of each minimised stage's least optimum before it is kept (the query's hard constraints are
``search.hard``; :mod:`verifier.synth.alternatives`)."""


@record
class _StageSolution:
    """The numbers chosen for one stage's neurons and the spike trains they give."""

    thresholds: dict[str, int]
    weights: dict[tuple[str, str], tuple[int, int]]
    """(source, target) -> (signed weight, delay) of each synapse chosen."""
    spikes: _Spikes
    separated: bool = True
    """Solved with the stage's separations (False: in the retry without them)."""


def _separations(stages: Sequence[tuple[str, ...]], scenario_ids: Sequence[str], cells: _Cells,
                 outputs: Sequence[str], actions: Mapping[str, m.Case]) -> list[set[tuple[str, str]]]:
    """For each stage, the pairs of inputs its spike trains are asked to keep apart.

    Downstream neurons see only spikes.  Each stage is asked to keep apart every pair of scenarios
    that some later neuron's published cells keep apart and, when the outputs come later, every pair
    of inputs that must end in different actions.  This is a heuristic of the decomposition, stronger
    than needed where later neurons also read sensors; a stage that fails with it is retried without it.
    """
    required_pairs: list[set[tuple[str, str]]] = []
    for k in range(len(stages)):
        later = [n for stage in stages[k + 1:] for n in stage]
        pairs = set()
        for i, a in enumerate(scenario_ids):
            for b in scenario_ids[i + 1:]:
                if any(cells.get((a, n), (None,))[0] != cells.get((b, n), (None,))[0] for n in later):
                    pairs.add((a, b))
        if any(n in outputs for stage in stages[k + 1:] for n in stage):
            # inputs that must end in different actions must reach the outputs apart
            keys = sorted(actions)
            pairs |= {(a, b) for i, a in enumerate(keys) for b in keys[i + 1:] if actions[a] != actions[b]}
        required_pairs.append(pairs)
    return required_pairs


class _LayerSearch:
    """The search over the layers of :func:`layers`, upstream first (see the module docstring).

    Each stage is solved given the spike trains of the stages before it.  A stage with no solution
    is retried once without its separations (:func:`_separations`); if it still has none, either it
    depends on nothing chosen earlier (then an unsat core proves there is no circuit) or the search
    backs up one stage and asks it for other spike trains, at most :data:`MAX_RETRIES` times.
    """

    def __init__(self, vehicle: m.Vehicle, template: m.SynthTemplate, window: int, cells: _Cells,
                 scenario_ids: Sequence[str], inputs: _Inputs, actions: Mapping[str, m.Case], minimise: bool,
                 progress: Callable[[str], None], started: float, timeout_s: float,
                 hint: Sequence[_StageSolution] = (), guide: _Spikes | None = None,
                 on_optimum: OnOptimum | None = None, hints_as_solved: bool = False):
        self.vehicle, self.template, self.window = vehicle, template, window
        self.cells, self.inputs, self.actions = cells, inputs, actions
        self.minimise, self.progress = minimise, progress
        self.started, self.timeout_s, self.deadline = started, timeout_s, started + timeout_s
        self.cands = candidates(vehicle, template)
        self.neurons = [n.id for n in vehicle.circuit.neurons]
        self.sensors = {s.id for s in vehicle.circuit.sensors}
        self.ctx = z3.Context()
        self.stages = layers(self.neurons, self.cands, self.sensors)
        self.feeds_later = {c.source for c in self.cands}
        self.required_pairs = _separations(self.stages, scenario_ids, cells, vehicle.circuit.outputs, actions)
        self.solutions: list[_StageSolution] = []
        # per stage, the spike trains (of its neurons that feed on) the next stage found no solution for
        self.blocked: list[list[_Spikes]] = [[] for _ in self.stages]
        self.queries = 0
        self.retries = 0
        self._opt: z3.Solver | None = None
        self._separating = True
        self.hard: list[z3.BoolRef] = []
        """The hard constraints of the stage being solved (its query before any cost or choice is fixed)."""
        # require intent (_meet_intents): the previous round's solutions, stage by stage; a stage whose query they
        # still meet keeps them (:meth:`_keeps_hint`)
        self.hint = list(hint)
        # require intent, after the layered search failed but the query over all neurons found a circuit: its spike
        # trains, which each stage's neurons that feed on must reproduce (so the later stages have a solution)
        self.guide = guide
        # verifier.synth.alternatives: told of each minimised stage's optimal model before it is kept; and its hints
        # are each checked against the query they were found for (with or without the separations), where a
        # require-intent round checks a hint with the separations always
        self.on_optimum = on_optimum
        self.hints_as_solved = hints_as_solved

    @property
    def _solver_now(self) -> z3.Solver:
        """The solver of the stage being solved."""
        assert self._opt is not None
        return self._opt

    def _result(self, status: SynthStatus, reason: str, circuit: m.Circuit | None = None,
                conflicts: tuple[ConflictingCell, ...] = (), unmet: Unmet | None = None) -> SynthResult:
        return SynthResult(status, circuit, conflicts, reason, time.perf_counter() - self.started, self.queries,
                           self.retries, unmet)

    def run(self) -> SynthResult:
        """Solve stage after stage; the circuit, or why there is none, or why the search gave up."""
        k = 0
        use_separations = True
        while k < len(self.stages):
            if time.perf_counter() > self.deadline:
                return self._result(SynthStatus.UNKNOWN, f"time limit of {self.timeout_s:g} s reached")
            stage = self.stages[k]
            self.progress(f"stage {k + 1} of {len(self.stages)}: neurons {', '.join(stage)}"
                          f"{' (minimising synapses)' if self.minimise else ''}, "
                          f"{time.perf_counter() - self.started:.1f} s so far")
            split = self._outputs_split(stage)
            if split is not None:
                return split
            spikes: _Spikes = {}
            for solution in self.solutions[:k]:
                spikes.update(solution.spikes)
            problem = _Problem(self.vehicle, self.template, stage, self.cands, spikes, self.inputs, self.window,
                               self.ctx)
            if self._hinted(k) and use_separations:
                if self._keeps_hint(k, problem, spikes):
                    k += 1
                    continue
                self.hint = self.hint[:k]  # this stage and the later ones are solved anew
            self._build_solver(k, problem, spikes, use_separations)
            status, model, why = self._solve(k, problem)
            if status == z3.unknown:
                return self._result(SynthStatus.UNKNOWN, f"solver gave up on {', '.join(stage)}: {why}")
            if status == z3.sat:
                assert model is not None
                if self.on_optimum is not None and self.minimise:
                    self.on_optimum(self, k, problem, use_separations, model)
                self._keep(k, model, problem, use_separations)
                k += 1
                use_separations = True
                continue
            if use_separations and self.required_pairs[k]:
                use_separations = False  # the heuristic may be what fails: retry the stage without it
                continue
            verdict = self._no_solution(k, spikes)
            if verdict is not None:
                return verdict
            k = self._back_up(k)
        return self._found()

    def _hinted(self, k: int) -> bool:
        """Whether stage ``k`` has a hint and every stage before it kept its own."""
        return k < len(self.hint) and all(self.solutions[i].weights == self.hint[i].weights
                                          and self.solutions[i].thresholds == self.hint[i].thresholds
                                          for i in range(k))

    def _keeps_hint(self, k: int, problem: _Problem, spikes: _Spikes) -> bool:
        """Stage ``k``'s query, separations included, with its numbers fixed to the hint's: if they still meet
        it, they are kept (and are still minimal when they were: the query only grew) and True; else False.
        The separations matter here: a new window that the hint's spike trains confuse with one needing
        another action is what makes the stage be solved anew, rather than the later stages fail on it."""
        hint = self.hint[k]
        # a reconstruction's hint is checked against the query it is an optimum of (verifier.synth.alternatives)
        separated = hint.separated or not self.hints_as_solved
        self._build_solver(k, problem, spikes, separated, fixed=hint)
        self.queries += 1
        if self._solver_now.check() != z3.sat:
            return False
        self._keep(k, self._solver_now.model(), problem, separated)
        self.progress(f"stage {k + 1}: the previous round's numbers still meet it; kept")
        return True

    def _outputs_split(self, stage: Sequence[str]) -> SynthResult | None:
        """``unknown`` if actions are required and ``stage`` holds some of the output neurons but not all."""
        outputs = self.vehicle.circuit.outputs
        outputs_here = [o for o in outputs if o in stage]
        if self.actions and outputs_here and len(outputs_here) != len(outputs):
            return self._result(SynthStatus.UNKNOWN, f"require {' and '.join(self.template.requires)} needs every "
                                "output neuron in one layer "
                                f"of the template, but {', '.join(outputs_here)} are solved apart from the others")
        return None

    def _build_solver(self, k: int, problem: _Problem, spikes: _Spikes, use_separations: bool,
                      fixed: _StageSolution | None = None) -> None:
        """The query for stage ``k``, as the solver now: its domain and published cells, the separations
        (if used), every neuron feeding on, the required actions (where the stage holds the outputs) and the
        spike trains already refused (:attr:`hard`); with ``fixed``, the stage's numbers fixed to those."""
        ctx = self.ctx
        hard: list[z3.BoolRef] = [*problem.domain]
        hard += [expr == problem.const(self.cells[(s, n)][0]) for (s, n), expr in problem.final.items()
                 if (s, n) in self.cells]
        if use_separations and self.guide is None:
            hard += self._separate(k, problem, spikes)
        if self.guide is not None:
            hard += [spike == z3.BoolVal(self.guide[key], ctx) for key, spike in problem.spikes.items()
                     if key[1] in self.feeds_later]
        hard += self._feed_on(k, problem)
        outputs_here = [o for o in self.vehicle.circuit.outputs if o in self.stages[k]]
        if self.actions and outputs_here:
            readout = problem.const(self.vehicle.circuit.readout)
            for key, case in sorted(self.actions.items()):
                values = {o: problem.final[(key, o)] >= readout for o in outputs_here}
                hard.append(encode_selected(self.vehicle.actuation, case, values, ctx))
        for previous in self.blocked[k]:
            hard.append(z3.Or(*[problem.spikes[key] != z3.BoolVal(value, ctx) for key, value in previous.items()]))
        if fixed is not None:
            for n, var in problem.threshold.items():
                hard.append(var == problem.const(fixed.thresholds[n]))
            for c in problem.cands:
                key = (c.source, c.target)
                weight, delay = fixed.weights.get(key, (0, c.min_delay))
                hard += [problem.weight[key] == problem.const(weight), problem.delay[key] == problem.const(delay)]
        self.hard = hard
        self._separating = use_separations
        solver = z3.SolverFor("QF_BV", ctx=ctx)
        self._opt = solver  # releases the previous stage's solver
        _seeded(solver, max(1, int((self.deadline - time.perf_counter()) * 1000)))
        _assert_all(solver, hard)

    def _solve(self, k: int, problem: _Problem) -> tuple[z3.CheckSatResult, z3.ModelRef | None, str]:
        """Stage ``k``'s query as built: any model without ``minimise``, else the least optimum
        (spec/SEMANTICS.md, *The canonical optimum*: :func:`canonical_order`)."""
        solver = self._solver_now
        label = f"layer {k + 1} of {len(self.stages)} ({', '.join(self.stages[k])})"
        if not self.minimise:
            self.queries += 1
            status = solver.check()
            return status, solver.model() if status == z3.sat else None, solver.reason_unknown()
        costs, presence = canonical_order(problem)
        tell = lambda text: self.progress(f"{label}: {text}")  # noqa: E731
        pruned = problem.dominated()
        _assert_all(solver, pruned)
        decomposed = self._solve_by_neuron(k, problem, tell)
        if decomposed is not None:
            return decomposed
        status, model, values, why = self._least_costs(problem, costs, pruned, tell)
        if status != z3.sat or model is None:
            return status, None, why
        for cost, value in zip(costs, values):
            solver.add(z3.PbLe(list(cost.terms), value))
        found = least_model(solver, (), presence, tell, model=model)
        self.queries += found.queries
        if found.status != z3.sat or found.model is None:
            return found.status, None, found.reason
        # the synapses are now fixed: the numbers of the ones present, in the order's priority
        finer = least_model(solver, (), canonical_numbers(problem, found.model), tell, model=found.model)
        self.queries += finer.queries
        if finer.status != z3.sat or finer.model is None:
            return finer.status, None, finer.reason
        tell(f"least optimum: {values[0]} synapses, weight {values[1]} ({found.queries + finer.queries + 1} "
             "queries)")
        return z3.sat, finer.model, ""

    def _solve_by_neuron(self, k: int, problem: _Problem, tell: Callable[[str], None]
                         ) -> tuple[z3.CheckSatResult, z3.ModelRef | None, str] | None:
        """Stage ``k``'s least optimum decomposed per neuron (:mod:`verifier.synth.by_neuron`): the same optimum
        (spec/SEMANTICS.md, *The canonical optimum*), found by enumerating each neuron and solving what couples
        them.  The numbers found are then fixed in the stage's own query, which must be sat (the model returned
        is that query's).  None when the stage does not decompose (neurons reading each other, a guide) or its
        enumeration would be too large: then the stage is solved as one query."""
        if self.guide is not None or any(c.source in problem.threshold for c in problem.cands):
            return None
        from verifier.synth.by_neuron import least_by_neuron  # numpy: imported only when synth minimises
        layer = self._layer(k, problem)
        started = time.perf_counter()
        pick = (least_by_neuron if _BY_NEURON is None else _BY_NEURON)(layer, tell, self.deadline)
        if pick is None:
            return None
        self.queries += pick.queries
        if pick.status != z3.sat:
            return pick.status, None, pick.reason
        solver = self._solver_now
        for n, var in problem.threshold.items():
            solver.add(var == problem.const(pick.thresholds[n]))
        for c in problem.cands:
            weight, delay = pick.weights.get((c.source, c.target), (0, c.min_delay))
            solver.add(problem.weight[(c.source, c.target)] == problem.const(weight),
                       problem.delay[(c.source, c.target)] == problem.const(delay))
        self.queries += 1
        status = solver.check()
        if status == z3.unknown:
            return status, None, solver.reason_unknown()
        if status != z3.sat:
            raise AssertionError(f"the optimum of {', '.join(self.stages[k])} found by enumeration does not meet "
                                 "the stage's query")
        used, size = (sum(1 for w, _ in pick.weights.values()),
                      sum(abs(w) for w, _ in pick.weights.values()))
        tell(f"least optimum: {used} synapses, weight {size} ({pick.queries + 1} queries, by neuron, "
             f"{time.perf_counter() - started:.1f} s)")
        return z3.sat, solver.model(), ""

    def _layer(self, k: int, problem: _Problem) -> Layer:
        """Stage ``k``'s query in the plain numbers of :class:`verifier.synth.by_neuron.Layer`."""
        of = problem.signal_of
        cells: dict[str, dict[int, int] | None] = {}
        for n in problem.neurons:
            mine: dict[int, int] | None = {}
            for (s, target), (value, _) in self.cells.items():
                if target != n or s not in of:
                    continue
                assert mine is not None
                if mine.setdefault(of[s], value) != value:
                    mine = None
                    break
            cells[n] = mine
        spikes: _Spikes = {}
        for solution in self.solutions[:k]:
            spikes.update(solution.spikes)
        window = self.window
        pairs: set[tuple[int, int]] = set()
        if self.guide is None and self._separating:
            earlier = [n for st in self.stages[:k] for n in st if n in self.feeds_later]
            for a, b in sorted(self.required_pairs[k]):
                if any(spikes[(a, n, t)] != spikes[(b, n, t)] for n in earlier for t in range(1, window + 1)):
                    continue
                pairs.add((of[a], of[b]))
        blocked = tuple(tuple(sorted({(n, of[key], t, value) for (key, n, t), value in previous.items()}))
                        for previous in self.blocked[k])
        chosen = {key for solution in self.solutions[:k] for key in solution.weights}
        feed_on = []
        stage = self.stages[k]
        for n in self.neurons:
            targets = [c.target for c in self.cands if c.source == n]
            if not targets or any(src == n for src, _ in chosen):
                continue
            if max(i for i, st in enumerate(self.stages) if any(t in st for t in targets)) == k:
                feed_on.append(n)
        outputs_here = tuple(o for o in self.vehicle.circuit.outputs if o in stage)
        index = {id(case): i for i, case in enumerate(self.vehicle.actuation.cases)}
        demanded = {(of[key], index[id(case)]) for key, case in self.actions.items()} if outputs_here else set()
        actions = tuple((signal, self.vehicle.actuation.cases[i]) for signal, i in sorted(demanded))
        forced: dict[str, dict[int, bool]] = {o: {} for o in outputs_here}
        for signal, case in actions:
            allowed = [bits for bits in itertools.product((False, True), repeat=len(outputs_here))
                       if select(self.vehicle.actuation, dict(zip(outputs_here, bits))) == (case,)]
            for position, o in enumerate(outputs_here):
                values = {bits[position] for bits in allowed}
                if len(values) == 1:
                    forced[o][signal] = values.pop()
        from verifier.synth.by_neuron import Layer
        return Layer(problem.order, tuple((c.source, c.target, c.min_delay, c.max_delay) for c in problem.cands),
                     tuple(cast(list[Mapping[str, Sequence[int]]], problem._signals)), window,
                     range(problem.thresholds[0], problem.thresholds[1] + 1),
                     weight_preference(*problem.magnitudes), cells,
                     frozenset(n for n in stage if n in self.feeds_later), tuple(sorted(pairs)), blocked,
                     tuple(feed_on), actions, self.vehicle.actuation, outputs_here, self.vehicle.circuit.readout,
                     forced)

    def _least_costs(self, problem: _Problem, costs: Sequence[Cost], pruned: Sequence[z3.BoolRef],
                     tell: Callable[[str], None]) -> tuple[z3.CheckSatResult, z3.ModelRef | None, tuple[int, ...], str]:
        """The least costs of the stage's query, in order (z3's optimiser proves them least; they are numbers, so
        whatever route it takes, they are the same), with a model reaching them; or unsat, or unknown and why."""
        tell("least " + " and then ".join(cost.label for cost in costs) + "?")
        opt = z3.Optimize(ctx=self.ctx)
        _seeded(opt, max(1, int((self.deadline - time.perf_counter()) * 1000)))
        _assert_all(opt, [*self.hard, *pruned])
        for term in problem.cost_terms():
            opt.minimize(term)
        self.queries += 1
        status = opt.check()
        if status != z3.sat:
            return status, None, (), (opt.reason_unknown() or "solver returned unknown") if status == z3.unknown else ""
        model = opt.model()
        values = tuple(cost.value(model) for cost in costs)
        tell(", ".join(f"{cost.label} {value}" for cost, value in zip(costs, values)) + ": the least")
        return status, model, values, ""

    def _separate(self, k: int, problem: _Problem, spikes: _Spikes) -> list[z3.BoolRef]:
        """Stage ``k``'s separations: each pair the earlier stages do not already keep apart must differ
        in the spikes of this stage's neurons that feed on."""
        window, ctx = self.window, self.ctx
        visible = [n for n in self.stages[k] if n in self.feeds_later]
        earlier = [n for st in self.stages[:k] for n in st if n in self.feeds_later]
        found: list[z3.BoolRef] = []
        for a, b in sorted(self.required_pairs[k]):
            if any(spikes[(a, n, t)] != spikes[(b, n, t)] for n in earlier for t in range(1, window + 1)):
                continue
            differ = [z3.Xor(problem.spikes[(a, n, t)], problem.spikes[(b, n, t)], ctx)
                      for n in visible for t in range(1, window + 1)]
            found.append(z3.Or(*differ) if differ else z3.BoolVal(False, ctx))
        return found

    def _feed_on(self, k: int, problem: _Problem) -> list[z3.BoolRef]:
        """Every neuron must feed on: the last stage its allowed targets reach gives it a synapse,
        unless an earlier stage already has."""
        chosen = {key for solution in self.solutions[:k] for key in solution.weights}
        stage = self.stages[k]
        found: list[z3.BoolRef] = []
        for n in self.neurons:
            targets = [c.target for c in self.cands if c.source == n]
            if not targets or any(src == n for src, _ in chosen):
                continue
            last = max(i for i, st in enumerate(self.stages) if any(t in st for t in targets))
            if last == k:
                found.append(z3.Or(*[problem.weight[(n, t)] != problem.const(0) for t in targets if t in stage]))
        return found

    def _keep(self, k: int, model: z3.ModelRef, problem: _Problem, separated: bool = True) -> None:
        """Take ``model`` as stage ``k``'s solution (``separated``: of the query with the separations), dropping
        the solutions of the stages after it."""
        solution = _stage_solution(model, problem, separated)
        del self.solutions[k:]
        self.solutions.append(solution)

    def _no_solution(self, k: int, spikes: _Spikes) -> SynthResult | None:
        """The verdict when stage ``k`` has no solution, or None if the search may back up and retry.

        A stage that depends on nothing chosen earlier (the first, or one fed by sensors only) and was
        refused no spike trains is asked for an unsat core of the cells: ``unsat`` if there is one.
        """
        stage = self.stages[k]
        upstream_free = all(c.source in self.sensors for c in self.cands if c.target in stage)
        if (k == 0 or upstream_free) and not self.blocked[k]:
            core = _core(self.vehicle, self.template, stage, self.cands, spikes, self.inputs, self.window, self.cells,
                         self.ctx)
            self.queries += 1
            if not core:
                return self._result(SynthStatus.UNKNOWN, f"no solution for {', '.join(stage)}, but the unsat core is "
                                    "empty: the search did not prove that none exists")
            return self._result(SynthStatus.UNSAT, "no circuit within the template's limits reproduces these cells "
                                "together", conflicts=core, unmet=Unmet.CELLS)
        if k == 0 or self.retries >= MAX_RETRIES:
            return self._result(SynthStatus.UNKNOWN,
                                f"no solution for {', '.join(stage)} given the earlier layers after {self.retries} "
                                "retries; the decomposition is incomplete, so this is not a proof that none exists")
        return None

    def _back_up(self, k: int) -> int:
        """Back up from stage ``k`` to the one before and refuse its spike trains; the stage to solve next."""
        self.retries += 1
        self.progress(f"stage {k + 1}: no solution given the earlier layers; retry {self.retries} of {MAX_RETRIES}")
        self.blocked[k] = []
        k -= 1
        self.blocked[k].append({key: v for key, v in self.solutions[k].spikes.items()
                                if key[1] in self.feeds_later})
        return k

    def _found(self) -> SynthResult:
        """``sat``: the circuit of every stage's solution, replayed in the interpreter (:func:`_confirm`)."""
        thresholds_all: dict[str, int] = {}
        weights_all: dict[tuple[str, str], tuple[int, int]] = {}
        for solution in self.solutions:
            thresholds_all.update(solution.thresholds)
            weights_all.update(solution.weights)
        circuit = _build_circuit(self.vehicle, thresholds_all, weights_all)
        _confirm(self.vehicle, circuit, self.inputs, self.cells, self.window, self.actions)
        return self._result(SynthStatus.SAT, "", circuit=circuit)


def _core(vehicle: m.Vehicle, template: m.SynthTemplate, stage: Sequence[str], cands: Sequence[Candidate],
          spikes: Mapping[tuple[str, str, int], bool], inputs: _Inputs, window: int, cells: _Cells,
          ctx: z3.Context) -> tuple[ConflictingCell, ...]:
    """The cells of ``stage`` (given the upstream ``spikes``) in an unsat core of its published cells;
    empty unless the solver shows those cells unsatisfiable together."""
    problem = _Problem(vehicle, template, stage, cands, spikes, inputs, window, ctx)
    solver = z3.Solver(ctx=ctx)
    _seeded(solver, 60_000)
    solver.add(*problem.domain)
    trackers: dict[str, tuple[str, str]] = {}
    for (s, n), expr in problem.final.items():
        if (s, n) in cells:
            name = f"cell!{s}!{n}"
            trackers[name] = (s, n)
            solver.assert_and_track(expr == problem.const(cells[(s, n)][0]), z3.Bool(name, ctx))
    if solver.check() != z3.unsat:
        return ()
    core = sorted(trackers[str(b)] for b in solver.unsat_core())
    return tuple(ConflictingCell(s, n, cells[(s, n)][0], cells[(s, n)][1]) for s, n in core)


def _signed(value: z3.BitVecNumRef) -> int:
    return int(value.as_signed_long())


def _stage_solution(model: z3.ModelRef, problem: _Problem, separated: bool = True) -> _StageSolution:
    """``model``'s numbers and spike trains for ``problem``'s stage (``separated``: of the query with the
    separations)."""
    thresholds: dict[str, int] = {}
    weights: dict[tuple[str, str], tuple[int, int]] = {}
    spikes: _Spikes = {}
    _read_model(model, problem, thresholds, weights, spikes)
    return _StageSolution(thresholds, weights, spikes, separated)


def _read_model(model: z3.ModelRef, problem: _Problem, thresholds: dict[str, int],
                weights: dict[tuple[str, str], tuple[int, int]], spikes: dict[tuple[str, str, int], bool]) -> None:
    for n, var in problem.threshold.items():
        thresholds[n] = _signed(model.eval(var, model_completion=True))
    for key, var in problem.weight.items():
        w = _signed(model.eval(var, model_completion=True))
        d = _signed(model.eval(problem.delay[key], model_completion=True))
        if w != 0:
            weights[key] = (w, d)
        else:
            weights.pop(key, None)
    for key, expr in problem.spikes.items():
        spikes[key] = z3.is_true(model.eval(expr, model_completion=True))


def _build_circuit(vehicle: m.Vehicle, thresholds: Mapping[str, int],
                   weights: Mapping[tuple[str, str], tuple[int, int]]) -> m.Circuit:
    old = vehicle.circuit
    neurons = tuple(m.Neuron(n.id, n.partition, thresholds[n.id], n.span) for n in old.neurons)
    order = {name: i for i, name in enumerate([*(s.id for s in old.sensors), *(n.id for n in old.neurons)])}
    synapses = tuple(
        m.Synapse(src, dst, m.SynapseKind.EXCITATORY if w > 0 else m.SynapseKind.INHIBITORY, abs(w), d)
        for (src, dst), (w, d) in sorted(weights.items(), key=lambda kv: (order[kv[0][1]], order[kv[0][0]]))
    )
    return m.Circuit(old.sensors, neurons, synapses, old.outputs, old.readout, old.span, old.readout_span)


def _required_actions(vehicle: m.Vehicle, template: m.SynthTemplate, inputs: dict[str, dict[str, tuple[int, ...]]],
                      described: dict[str, tuple[str, Track]] | None = None) -> dict[str, m.Case]:
    """With ``require perception`` / ``require situations``: input key -> the case the logic must
    select on it.

    Adds to ``inputs`` one entry ``SCENARIO@LEVELS`` per clearly classified track of each
    scenario's class other than the scenario's own track (which is ``inputs[SCENARIO]``), and one
    entry ``SITUATION@TRACK`` per window of each situation.  A situation window that is also a
    scenario's own track, or (with ``require perception``) a clearly classified track, but needs
    another action is a located error: no circuit can meet both.  ``described`` (when given) is told what
    asks for each input key's action and its window (for :func:`_joint_core`'s verdict).
    """
    described = {} if described is None else described
    stimulus = vehicle.stimulus
    assert stimulus is not None
    by_action = {c.action: c for c in vehicle.actuation.cases}
    actions: dict[str, m.Case] = {}
    demanded: dict[tuple[object, ...], tuple[str, m.WheelAction]] = {}
    for scenario in vehicle.scenarios:
        demanded[mate_track(stimulus, scenario.motion)] = (f"scenario {scenario.id}'s own track", scenario.action)
    if "perception" in template.requires:
        for scenario in vehicle.scenarios:
            case = _case_for(by_action, scenario.action, scenario.action_span or scenario.span, "perception", scenario.id)
            own = mate_track(stimulus, scenario.motion)
            for track in class_tracks(stimulus, scenario.motion):
                key = scenario.id
                if track != own or key not in inputs:
                    key = f"{scenario.id}@{''.join(str(level) for sector, level in track if sector is not None)}"
                    inputs[key] = sensor_inputs(stimulus, vehicle.circuit, track)
                    demanded[track] = (f"a clearly classified {scenario.id} track", scenario.action)
                actions[key] = case
                described[key] = (f"scenario {scenario.id}" if key == scenario.id else f"perception {scenario.id}", track)
    if "situations" in template.requires:
        for situation in vehicle.situations:
            case = _case_for(by_action, situation.action, situation.action_span or situation.span, "situations",
                             f"situation {situation.id}")
            size = situation_size(stimulus, situation)
            if size > MAX_SITUATION_WINDOWS:
                raise SpecError([Diagnostic(situation.span,
                                            f"require situations: situation {situation.id} stands for {size} windows; "
                                            f"synthesis enumerates them and takes at most {MAX_SITUATION_WINDOWS}",
                                            ("fix more of the window's levels (e.g. C3 instead of C)",))])
            for track in situation_tracks(stimulus, situation):
                shown = situation_text(track)
                other = demanded.get(track)
                if other is not None and other[1] != situation.action:
                    raise SpecError([Diagnostic(situation.span,
                                                f"require situations: situation {situation.id}'s window {shown} is "
                                                f"{other[0]}, which needs {other[1]}, not {situation.action}",
                                                ("narrow the situation's window so that it leaves that track out",))])
                demanded[track] = (f"a window of situation {situation.id}", situation.action)
                key = f"{situation.id}@{shown}"
                inputs[key] = sensor_inputs(stimulus, vehicle.circuit, track)
                actions[key] = case
                described[key] = (f"situation {situation.id}", track)
    return actions


def _case_for(by_action: Mapping[m.WheelAction, m.Case], action: m.WheelAction, span: m.Span | None,
              requirement: str, who: str) -> m.Case:
    """The case producing ``action``; a located error when there is none (``require`` cannot hold)."""
    case = by_action.get(action)
    if case is None:
        raise SpecError([Diagnostic(span, f"require {requirement}: no case of the logic produces {who}'s intended "
                                    f"action {action}",
                                    (f"add a case for it, or drop `require {requirement}` from the synth block",))])
    return case


class _Contradiction(NamedTuple):
    """What the spec itself rules out before any solving: what is unmet, why, and the cells that show it."""

    unmet: Unmet
    reason: str
    conflicts: tuple[ConflictingCell, ...]


def _table_contradicts_actions(vehicle: m.Vehicle, cells: Mapping[tuple[str, str], tuple[int, m.Span | None]],
                               actions: Mapping[str, m.Case]) -> _Contradiction | None:
    """A scenario whose published output cells already make the logic select something other than
    its required action: no circuit can reproduce those cells and meet ``require perception``."""
    outputs = vehicle.circuit.outputs
    for scenario in vehicle.scenarios:
        case = actions.get(scenario.id)
        if case is None or not all((scenario.id, o) in cells for o in outputs):
            continue
        values = {o: cells[(scenario.id, o)][0] >= vehicle.circuit.readout for o in outputs}
        selected = select(vehicle.actuation, values)
        if selected != (case,):
            vector = output_vector_of(values, outputs)
            got = " and ".join(str(c.action) for c in selected) or "nothing"
            reason = (f"require perception cannot hold: {scenario.id}'s published outputs {vector} make the logic "
                      f"select {got}, not {case.action}")
            return _Contradiction(Unmet.PERCEPTION, reason,
                                  tuple(ConflictingCell(scenario.id, o, cells[(scenario.id, o)][0], cells[(scenario.id, o)][1])
                                        for o in outputs))
    return None


def _confirm(vehicle: m.Vehicle, circuit: m.Circuit, inputs: Mapping[str, Mapping[str, tuple[int, ...]]],
             cells: Mapping[tuple[str, str], tuple[int, m.Span | None]], window: int,
             actions: Mapping[str, m.Case] = {}) -> None:
    """Replay the synthesized circuit in the interpreter: the encodings must agree."""
    for scenario, sensor_values in inputs.items():
        run = run_circuit(circuit, sensor_values, window)
        final = run.final
        for (s, n), (value, _) in cells.items():
            if s == scenario and final[n] != value:
                raise AssertionError(f"synthesis and interpreter disagree on {s}/{n}: {final[n]} != {value}")
        if scenario in actions:
            selected = select(vehicle.actuation, output_map(circuit.outputs, output_values(circuit, run)))
            if selected != (actions[scenario],):
                raise AssertionError(f"synthesis and interpreter disagree on the action of {scenario}")


def render_circuit_file(vehicle: m.Vehicle, result: SynthResult, command: str, minimised: bool = True) -> str:
    """The synthesized numbers as a model file the spec imports (deterministic text)."""
    assert result.circuit is not None
    circuit = result.circuit
    template = vehicle.synth
    assert template is not None
    left_out = excluded_neurons(vehicle)
    vehicle = synthesized_part(vehicle)
    lines = [
        f"# Generated by `{command}`; do not edit by hand, regenerate instead.",
        f"# Vehicle {vehicle.name}: thresholds, weights and delays reconstructed by z3 so that the circuit",
        "# reproduces every published neuron cell under spec/SEMANTICS.md.",
        *(["# Required too (require perception): every clearly classified window of each scenario's motion",
            "# class yields the scenario's intended action."] if "perception" in template.requires else []),
        *(["# Required too (require situations): every window of each situation yields its intended action:",
           *(f"#   situation {q.id}: window {q.pattern()} -> {q.action}" for q in vehicle.situations)]
          if "situations" in template.requires else []),
        *(["# Required too (require intent): every window each intent matches yields its intended action:",
           *(f"#   intent {i.id}: {i.pattern()} -> {i.action}" for i in vehicle.intents),
           f"# met counterexample-guided in {result.rounds} round{'' if result.rounds == 1 else 's'}: the circuit of "
           f"each round checked by the intent obligations, {result.intent_windows}",
           f"# failing window{'' if result.intent_windows == 1 else 's'} (the least of each failing intent per round) "
           "added to the next."]
          if "intent" in template.requires else []),
        f"# Template: thresholds {template.thresholds[0]}..{template.thresholds[1]}, weights "
        f"{template.magnitudes[0]}..{template.magnitudes[1]}, delays {template.delays[0]}..{template.delays[1]}; "
        + "; ".join(f"allow {', '.join(a.sources)} -> {', '.join(a.targets)}" for a in template.allows) + ".",
        *([f"# Not synthesized (exclude {', '.join(template.excludes)}): neurons {', '.join(left_out)}, designed "
           "another way; this",
           "# circuit meets the table and the requirements with the logic reading their outputs as false."]
          if left_out else []),
        *(["# Every neuron feeds on.  Minimised layer by layer, upstream first: fewest synapses, then smallest",
            "# total weight (minimal per layer given its inputs)."]
          if minimised else ["# Every neuron feeds on.  Not minimised (--no-minimise): the first solution z3 found."]),
        f"# Solver: z3 {z3.get_version_string()}; {len(circuit.synapses)} synapses.",
        "",
        "circuit {",
    ]
    for n in circuit.neurons:
        lines.append(f"  set threshold {n.id} {n.threshold}")
    lines.append("")
    lines.extend(synapse_lines(circuit.synapses))
    lines.append("}")
    return "\n".join(lines) + "\n"
