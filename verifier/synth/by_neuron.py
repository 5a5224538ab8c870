"""A layer's least optimum, decomposed per neuron: each neuron's configurations by enumeration
(:mod:`verifier.synth.neurons`), then what couples them solved over those configurations.

The layer query of spec/SEMANTICS.md (*Reconstructions*) asks each neuron for its published cells, and the
layer as a whole for its separations, every earlier neuron feeding on, the required actions and refused
spike trains.  Within a layer the neurons do not read each other, so the first part is per neuron; the
second reads of each neuron only its spike trains, its output bits (final potential at least the readout)
and which sources it reads.  So each neuron's cell-reproducing configurations are grouped into *classes*
that agree on all of that and on the threshold and both costs; of a class only its least member in the
canonical order is kept (any optimum using another member is outranked by the same optimum with the least
one: the canonical order compares thresholds, then which synapses, then weights, then delays, each neuron's
part independent of the others').  A small query over one Boolean per class (exactly one per neuron) then
gives the least costs and, choice by choice, the least optimum, by the same yes/no queries as before
(:func:`verifier.smt.least.least_model`).

Enumeration goes by number of synapses.  With ``m_n`` the fewest synapses neuron ``n`` needs for its cells,
each neuron is first enumerated up to ``m_n + s`` (``s = 0``); an optimum found with ``B`` synapses (not
counting those from sources that never arrive, which change nothing but feeding on) is exact when
``B <= sum(m) + s``, since then every assignment as cheap has each neuron within its bound; otherwise ``s``
grows and the classes are extended.  A synapse from a source that never arrives is one Boolean (least weight
and delay, as ``_Problem.dominated`` pins it).  When the enumeration would exceed :data:`MAX_CONFIGURATIONS`
per neuron or :data:`MAX_CLASSES` classes, :func:`least_by_neuron` returns None and the caller solves the
layer as one query.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import z3

from verifier import model as m
from verifier.smt.least import Cost, least_model
from verifier.smt.logic import encode_selected
from verifier.synth import neurons as enum

__all__ = ["Layer", "Pick", "least_by_neuron"]

MAX_CONFIGURATIONS = 30_000_000
"""Configurations (times thresholds) one neuron may enumerate before the layer goes to one query instead."""
MAX_CLASSES = 40_000
"""Classes one neuron may have before the layer goes to one query instead."""


@dataclass(frozen=True, slots=True)
class Layer:
    """What the decomposed query needs of one layer, in plain numbers (``signal`` = index of a distinct input)."""

    neurons: tuple[str, ...]
    """The layer's neurons in the step order (their thresholds are compared in this order)."""
    candidates: tuple[tuple[str, str, int, int], ...]
    """(source, target, least delay, largest delay) of every candidate into the layer, in the candidate order."""
    signals: tuple[Mapping[str, Sequence[int]], ...]
    """Per distinct input: source -> its value (sensor reading, or spike 0/1) at each step."""
    window: int
    thresholds: range
    weights: tuple[int, ...]
    """The signed weights of a present synapse, most preferred first."""
    cells: Mapping[str, Mapping[int, int] | None]
    """Neuron -> signal -> its published final potential (None: two cells on one input disagree)."""
    visible: frozenset[str]
    """The layer's neurons that feed a later layer (their spike trains are what separations compare)."""
    separations: tuple[tuple[int, int], ...]
    """Pairs of signals some visible neuron's spike train must tell apart."""
    blocked: tuple[tuple[tuple[str, int, int, bool], ...], ...]
    """Refused spike trains: each a conjunction of (neuron, signal, step, spike) that may not all hold."""
    feed_on: tuple[str, ...]
    """Sources that must have a synapse into some neuron of the layer."""
    actions: tuple[tuple[int, m.Case], ...]
    """(signal, case) pairs: on that input the logic over the outputs must select exactly that case."""
    actuation: m.Actuation | None
    outputs: tuple[str, ...]
    readout: int
    forced: Mapping[str, Mapping[int, bool]] = field(default_factory=dict)
    """Output -> signal -> its output bit, where every assignment of the outputs that gives that signal's
    required action has the same bit (a configuration without it cannot be part of any solution)."""


@dataclass(frozen=True, slots=True)
class Pick:
    """How the decomposed query ended: ``status`` sat (with the least optimum's numbers), unsat or unknown."""

    status: z3.CheckSatResult
    thresholds: dict[str, int] = field(default_factory=dict)
    weights: dict[tuple[str, str], tuple[int, int]] = field(default_factory=dict)
    """(source, target) -> (signed weight, delay) of each synapse present."""
    reason: str = ""
    queries: int = 0


@dataclass
class _Group:
    """The configurations of one neuron that agree on everything the coupling reads (its *signature*): the
    least of them in (costs, threshold, canonical key) order stands for all."""

    count: int
    weight: int
    threshold: int
    key: tuple[object, ...]
    """The neuron's part of the canonical order after its threshold: which synapses (present first), their
    weights (by preference), their delays."""
    synapses: tuple[tuple[int, int, int], ...]
    """(candidate index in the layer, signed weight, delay) of each synapse present, in candidate order."""
    spikes: np.ndarray
    bits: np.ndarray
    sources: frozenset[str]
    """The feed-on sources it reads."""

    @property
    def rank(self) -> tuple[object, ...]:
        return (self.count, self.weight, self.threshold, self.key)


class _Neuron:
    """One neuron's options and the groups enumerated so far."""

    def __init__(self, layer: Layer, name: str):
        self.name = name
        self.active: list[int] = []
        self.silent: list[int] = []
        self.options: list[list[enum.Option]] = []
        for index, (source, target, lo, hi) in enumerate(layer.candidates):
            if target != name:
                continue
            values = [signal.get(source, ()) for signal in layer.signals]
            options = enum.synapse_options(values, range(lo, hi + 1), layer.weights, layer.window)
            if all(not option.current.any() for option in options):
                self.silent.append(index)
            else:
                self.active.append(index)
                self.options.append(options)
        self.cells = layer.cells.get(name)
        self.groups: list[_Group] = []
        self.by_signature: dict[tuple[object, ...], int] = {}
        self.enumerated = -1
        """The largest number of synapses enumerated so far."""
        self.configurations = 0
        self.least: int | None = None
        """The fewest synapses that meet the cells (None: not found yet)."""

    @property
    def full(self) -> bool:
        return self.enumerated >= len(self.active)


def least_by_neuron(layer: Layer, progress: Callable[[str], None], deadline: float) -> Pick | None:
    """The layer's least optimum (module docstring), or unsat, or unknown; None when the enumeration would be
    too large (the caller then solves the layer as one query)."""
    neurons = [_Neuron(layer, n) for n in layer.neurons]
    silent_sources = {layer.candidates[i][0] for n in neurons for i in n.silent}
    active_sources = {layer.candidates[i][0] for n in neurons for i in n.active}
    if silent_sources & active_sources & set(layer.feed_on):
        return None  # a source that must feed on, silent into some neurons only: not decomposed
    for neuron in neurons:
        if neuron.cells is None:
            return Pick(z3.unsat, reason=f"neuron {neuron.name} has two different cells on one input")
        while neuron.least is None and not neuron.full:
            if not _extend(layer, neuron, progress):
                return None
        if neuron.least is None:
            progress(f"neuron {neuron.name}: no configuration within the template meets its cells")
            return Pick(z3.unsat)
    fewest = sum(n.least or 0 for n in neurons)
    slack = 0
    queries = 0
    while True:
        for neuron in neurons:
            while neuron.enumerated < (neuron.least or 0) + slack and not neuron.full:
                if not _extend(layer, neuron, progress):
                    return None
        if time.perf_counter() > deadline:
            return Pick(z3.unknown, reason="time limit reached", queries=queries)
        query = _Coupling(layer, neurons, deadline)
        found = least_model(query.solver, query.costs, (), progress)
        queries += found.queries
        if found.status == z3.unknown:
            return Pick(z3.unknown, reason=found.reason, queries=queries)
        if found.status == z3.unsat:
            if all(n.full for n in neurons):
                return Pick(z3.unsat, queries=queries)
            slack += 1
            progress(f"no solution within {fewest} + {slack - 1} synapses; each neuron enumerated further")
            continue
        if found.costs[0] - fewest > slack and not all(n.full for n in neurons):
            slack = found.costs[0] - fewest
            progress(f"the optimum found has {found.costs[0]} synapses; each neuron enumerated up to its least + "
                     f"{slack}")
            continue
        break
    # every optimum: each neuron's group is the least of its signature, so the optima are the assignments of
    # groups at the least costs; of each, the canonical order compares the groups' thresholds and keys
    best: tuple[object, ...] | None = None
    chosen: list[_Group] = []
    optima = 0
    while True:
        queries += 1
        status = query.solver.check()
        if status == z3.unknown:
            return Pick(z3.unknown, reason=query.solver.reason_unknown() or "solver returned unknown", queries=queries)
        if status == z3.unsat:
            break
        optima += 1
        if optima > MAX_OPTIMA:
            progress(f"more than {MAX_OPTIMA} assignments of groups at the least costs; one query instead")
            return None
        picked = query.read(query.solver.model())
        rank = (tuple(g.threshold for g in picked), *zip(*(g.key for g in picked)))
        if best is None or rank < best:
            best, chosen = rank, picked
        query.solver.add(z3.Or(*[z3.Not(x) for x in query.chosen(query.solver.model())], query.ctx))
    progress(f"{optima} assignment{'' if optima == 1 else 's'} of groups at the least costs; the least kept")
    thresholds = {n.name: g.threshold for n, g in zip(neurons, chosen)}
    weights: dict[tuple[str, str], tuple[int, int]] = {}
    for g in chosen:
        for i, w, d in g.synapses:
            weights[(layer.candidates[i][0], layer.candidates[i][1])] = (w, d)
    for source in layer.feed_on:
        if source in silent_sources:
            # a source that never arrives changes nothing: its one synapse goes to the first candidate
            first = min(i for n in neurons for i in n.silent if layer.candidates[i][0] == source)
            weights[(source, layer.candidates[first][1])] = (layer.weights[0], layer.candidates[first][2])
    return Pick(z3.sat, thresholds, weights, queries=queries)


MAX_OPTIMA = 5_000
"""Assignments of groups at the least costs that are compared before the layer goes to one query instead."""


def _extend(layer: Layer, neuron: _Neuron, progress: Callable[[str], None]) -> bool:
    """Enumerate ``neuron``'s next number of synapses; False when that would exceed the limits."""
    count = neuron.enumerated + 1
    size = enum.level_size(neuron.options, count, len(layer.thresholds))
    if neuron.configurations + size > MAX_CONFIGURATIONS:
        progress(f"neuron {neuron.name}: {count} synapses would be {size} configurations; one query instead")
        return False
    neuron.configurations += size
    assert neuron.cells is not None
    survivors = enum.level(neuron.options, count, layer.thresholds, neuron.cells)
    neuron.enumerated = count
    spikes, finals = enum.run_neuron(neuron.options, survivors, len(layer.signals), layer.window)
    bits = finals >= layer.readout
    forced = layer.forced.get(neuron.name, {})
    if forced:
        rows = np.array(sorted(forced))
        wanted = np.array([forced[r] for r in rows])
        keep = np.nonzero(np.all(bits[:, rows] == wanted, axis=1))[0]
        survivors = enum.Survivors(survivors.thresholds[keep], survivors.candidates[keep], survivors.options[keep])
        spikes, bits = spikes[keep], bits[keep]
    rank = {w: i for i, w in enumerate(layer.weights)}
    if len(survivors.thresholds) and neuron.least is None:
        neuron.least = count
    visible = neuron.name in layer.visible
    output = neuron.name in layer.outputs and bool(layer.actions)
    action_rows = sorted({signal for signal, _ in layer.actions})
    before = len(neuron.groups)
    for row, (threshold, picks) in enumerate(enum.configurations(survivors)):
        synapses = tuple((neuron.active[c], neuron.options[c][o].weight, neuron.options[c][o].delay) for c, o in picks)
        present = {index for index, _, _ in synapses}
        sources = frozenset(source for source in layer.feed_on
                            if any(layer.candidates[index][0] == source for index in present))
        signature = (spikes[row].tobytes() if visible else b"", bits[row, action_rows].tobytes() if output else b"",
                     sources)
        key = (tuple(0 if index in present else 1 for index in neuron.active),
               tuple(rank[w] for _, w, _ in synapses), tuple(d for _, _, d in synapses))
        group = _Group(count, sum(abs(w) for _, w, _ in synapses), threshold, key, synapses, spikes[row], bits[row],
                       sources)
        known = neuron.by_signature.get(signature)
        if known is None:
            neuron.by_signature[signature] = len(neuron.groups)
            neuron.groups.append(group)
        elif group.rank < neuron.groups[known].rank:
            neuron.groups[known] = group
        if len(neuron.groups) > MAX_CLASSES:
            progress(f"neuron {neuron.name}: more than {MAX_CLASSES} groups; one query instead")
            return False
    progress(f"neuron {neuron.name}: {count} synapse{'' if count == 1 else 's'}: {size} configurations, "
             f"{len(survivors.thresholds)} meet its cells{' and forced outputs' if forced else ''}, "
             f"{len(neuron.groups) - before} new groups")
    return True


class _Coupling:
    """The query over the groups: exactly one group per neuron, and what couples the neurons; its costs are the
    groups' (the synapses from sources that never arrive are added by the caller: one per such source that
    must feed on)."""

    def __init__(self, layer: Layer, neurons: Sequence[_Neuron], deadline: float):
        self.layer, self.neurons = layer, neurons
        ctx = self.ctx = z3.Context()
        solver = self.solver = z3.SolverFor("QF_FD", ctx=ctx)
        solver.set("timeout", max(1, int((deadline - time.perf_counter()) * 1000)))
        solver.set("random_seed", 0)
        self.pick = {n.name: [z3.Bool(f"group!{n.name}!{i}", ctx) for i in range(len(n.groups))] for n in neurons}
        count_terms: list[tuple[z3.BoolRef, int]] = []
        weight_terms: list[tuple[z3.BoolRef, int]] = []
        for n in neurons:
            picks = self.pick[n.name]
            solver.add(z3.PbEq([(x, 1) for x in picks], 1) if picks else z3.BoolVal(False, ctx))
            count_terms += [(x, g.count) for x, g in zip(picks, n.groups) if g.count]
            weight_terms += [(x, g.weight) for x, g in zip(picks, n.groups) if g.weight]
        self.costs = (Cost("synapses", tuple(count_terms)), Cost("total weight", tuple(weight_terms)))

        def any_of(n: _Neuron, mask: Sequence[bool]) -> z3.BoolRef:
            """Some group of ``n`` for which ``mask`` is true is chosen."""
            chosen = [x for x, yes in zip(self.pick[n.name], mask) if yes]
            return z3.Or(*chosen) if chosen else z3.BoolVal(False, ctx)

        by_name = {n.name: n for n in neurons}
        spike: dict[tuple[str, int, int], z3.BoolRef] = {}

        def spike_of(name: str, signal: int, t: int) -> z3.BoolRef:
            if (name, signal, t) not in spike:
                spike[(name, signal, t)] = any_of(by_name[name], [bool(g.spikes[signal, t - 1]) for g in by_name[name].groups])
            return spike[(name, signal, t)]

        visible = [n.name for n in neurons if n.name in layer.visible]
        for a, b in layer.separations:
            solver.add(z3.Or(*[z3.Xor(spike_of(n, a, t), spike_of(n, b, t), ctx)
                               for n in visible for t in range(1, layer.window + 1)], ctx))
        for refused in layer.blocked:
            solver.add(z3.Or(*[spike_of(n, s, t) != z3.BoolVal(v, ctx) for n, s, t, v in refused], ctx))
        silent = {layer.candidates[i][0] for n in neurons for i in n.silent}
        for source in layer.feed_on:
            if source not in silent:
                solver.add(z3.Or(*[any_of(n, [source in g.sources for g in n.groups]) for n in neurons], ctx))
        if layer.actions:
            assert layer.actuation is not None
            rows = sorted({s for s, _ in layer.actions})
            bit = {(o, s): any_of(by_name[o], [bool(g.bits[s]) for g in by_name[o].groups]) for o in layer.outputs for s in rows}
            for s, case in layer.actions:
                solver.add(encode_selected(layer.actuation, case, {o: bit[(o, s)] for o in layer.outputs}, ctx))

    def chosen(self, model: z3.ModelRef) -> list[z3.BoolRef]:
        """The group Booleans true in ``model``, one per neuron."""
        return [x for n in self.neurons for x in self.pick[n.name] if z3.is_true(model.eval(x, model_completion=True))]

    def read(self, model: z3.ModelRef) -> list[_Group]:
        """``model``'s group of each neuron, in the step order."""
        found = []
        for n in self.neurons:
            chosen = [g for x, g in zip(self.pick[n.name], n.groups) if z3.is_true(model.eval(x, model_completion=True))]
            assert len(chosen) == 1
            found.append(chosen[0])
        return found
