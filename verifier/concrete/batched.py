"""The concrete semantics batched over many windows at once, with numpy: the enumeration engine.

An independent second execution of the rules in ``spec/SEMANTICS.md`` (it shares no code with
:mod:`verifier.concrete.semantics` or with z3): every window of a batch is a column of a numpy array, and
one step of the circuit is a handful of array operations per *level* of the delay-0 neuron graph.
``tests/test_enumerate.py`` checks that it agrees with the interpreter on random circuits and
inputs.  numpy is imported here and in :mod:`verifier.obligations.enumerated` only.

Windows are numbered in lexicographic order.  At one step the mate's *position code* is 0 when it
is out of view and ``1 + (k - 1) * L + (p - 1)`` in sector ``k`` (1-based, the
:func:`verifier.smt.domain.sector_codes` numbering) at proximity ``p`` in ``1..L``,
``L = max_intensity``; so positions are ordered out of view first, then by sector in listing order,
then by proximity.  Window ``i`` has code ``(i // b ** (W - t)) % b`` at step ``t``, ``b = 1 + S * L``:
enumerating ``i = 0, 1, ...`` visits windows in lexicographic order, and the first failing window
found is the lexicographically least one.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from verifier import model as m
from verifier.concrete.cone import output_cone
from verifier.concrete.stimulus import Track

__all__ = [
    "MAX_WINDOWS",
    "MAX_WORK",
    "ActivityMaxima",
    "BatchCircuit",
    "DomainOutputs",
    "activity_maxima",
    "batch_windows",
    "codes_of_tracks",
    "compile_batch",
    "domain_outputs",
    "domain_size",
    "evaluate_guard",
    "final_potentials",
    "inputs_of_codes",
    "output_states",
    "select_mask",
    "step_codes",
    "track_of_codes",
    "unclassified_windows",
    "window_codes",
    "work",
]

MAX_WINDOWS = 10**6
"""The largest number of windows the engine enumerates for one question (all windows of the
input domain, or of one situation)."""
MAX_WORK = 4 * 10**9
"""The largest ``windows * steps * (neurons + synapses)`` the engine takes on (about a minute of
numpy on one core); above it a question is left to the solver."""
_BATCH_ELEMENTS = 1 << 23
"""Elements of the signal table per batch (bounds memory to some tens of MB per batch)."""

Codes = npt.NDArray[np.int64]
"""Position codes, shape ``(windows, W)``."""


def domain_size(stimulus: m.Stimulus) -> int:
    """How many windows the input domain has: ``(1 + sectors * max_intensity) ** window``."""
    return (1 + len(stimulus.sectors) * stimulus.max_intensity) ** stimulus.window


def work(circuit: m.Circuit, window: int, windows: int) -> int:
    """The cost measure :data:`MAX_WORK` bounds: windows times steps times (neurons + synapses)."""
    return windows * window * (len(circuit.neurons) + len(circuit.synapses))


def window_codes(stimulus: m.Stimulus, start: int, stop: int) -> Codes:
    """The position codes of windows ``start..stop-1`` (lexicographic numbering), shape ``(n, W)``."""
    base = 1 + len(stimulus.sectors) * stimulus.max_intensity
    index = np.arange(start, stop, dtype=np.int64)
    powers = base ** np.arange(stimulus.window - 1, -1, -1, dtype=np.int64)
    return (index[:, None] // powers[None, :]) % base


def codes_of_tracks(stimulus: m.Stimulus, tracks: Sequence[Track]) -> Codes:
    """The position codes of explicit tracks (as :func:`verifier.concrete.stimulus.mate_track` gives them)."""
    sector_index = {sector: k for k, sector in enumerate(stimulus.sectors, start=1)}
    width = stimulus.max_intensity
    rows = []
    for track in tracks:
        if len(track) != stimulus.window:
            raise ValueError(f"a track of {len(track)} steps for a window of {stimulus.window}")
        row = []
        for sector, proximity in track:
            if sector is None or proximity == 0:  # in view at proximity 0 reads as out of view
                row.append(0)
            elif sector not in sector_index or not 1 <= proximity <= width:
                raise ValueError(f"position {sector}{proximity} is outside the input domain")
            else:
                row.append(1 + (sector_index[sector] - 1) * width + proximity - 1)
        rows.append(row)
    return np.array(rows, dtype=np.int64).reshape(len(tracks), stimulus.window)


def track_of_codes(stimulus: m.Stimulus, codes: Sequence[int]) -> Track:
    """One window's position codes back as a track (``(None, 0)`` out of view)."""
    width = stimulus.max_intensity
    return tuple((None, 0) if c == 0 else (stimulus.sectors[(c - 1) // width], (c - 1) % width + 1)
                 for c in (int(x) for x in codes))


def inputs_of_codes(stimulus: m.Stimulus, circuit: m.Circuit, codes: Codes) -> dict[str, npt.NDArray[np.int64]]:
    """Every sensor's reading, shape ``(n, W)``: a bearing sensor reads the proximity while the mate
    is in its sector, a range sensor while the mate is in view (spec/SEMANTICS.md, *Stimulus*)."""
    width = stimulus.max_intensity
    seen = codes > 0
    sector = np.where(seen, (codes - 1) // width + 1, 0)
    proximity = np.where(seen, (codes - 1) % width + 1, 0)
    sector_index = {s: k for k, s in enumerate(stimulus.sectors, start=1)}
    result = {}
    for sensor in circuit.sensors:
        if sensor.kind is m.SensorKind.BEARING:
            if sensor.sector not in sector_index:
                raise ValueError(f"bearing sensor {sensor.id}: sector {sensor.sector!r} is not a stimulus sector")
            result[sensor.id] = np.where(sector == sector_index[sensor.sector], proximity, 0)
        else:
            result[sensor.id] = proximity
    return result


@dataclass(frozen=True)
class _Level:
    """Neurons evaluated together within a step (no delay-0 synapse between them)."""

    neurons: npt.NDArray[np.int64]
    """Their source indices (sensors first, then neurons in listing order)."""
    thresholds: npt.NDArray[np.int64]
    driven: npt.NDArray[np.int64]
    """Positions (within the level) of the neurons with at least one synapse."""
    sources: npt.NDArray[np.int64]
    """Source index of each incoming synapse, grouped by target."""
    delays: npt.NDArray[np.int64]
    weights: npt.NDArray[np.int64]
    starts: npt.NDArray[np.int64]
    """Where each driven neuron's group of synapses starts (for ``np.add.reduceat``)."""


@dataclass(frozen=True)
class BatchCircuit:
    """A circuit prepared for batched runs: sources numbered sensors first, then neurons in
    ``circuit.neurons`` order; neurons grouped in levels of the delay-0 neuron graph."""

    circuit: m.Circuit
    sensors: tuple[str, ...]
    neurons: tuple[str, ...]
    levels: tuple[_Level, ...]
    pad: int
    """The largest delay: the signal table has ``pad`` silent rows before step 1."""
    drive: int
    """The largest sum of |weight| into one neuron: with the largest input it bounds one step's current."""


def compile_batch(circuit: m.Circuit) -> BatchCircuit:
    """Prepare ``circuit`` for :func:`final_potentials`.  Raises :class:`ValueError` on a delay-0
    cycle, an unknown synapse end, a threshold below 1 or a negative delay."""
    sensors = tuple(s.id for s in circuit.sensors)
    neurons = tuple(n.id for n in circuit.neurons)
    index = {name: k for k, name in enumerate(sensors + neurons)}
    if len(index) != len(sensors) + len(neurons):
        raise ValueError("duplicate id among the circuit's sensors and neurons")
    for neuron in circuit.neurons:
        if neuron.threshold is None or neuron.threshold < 1:
            raise ValueError(f"neuron {neuron.id}: threshold must be an integer >= 1, got {neuron.threshold}")
    incoming: dict[str, list[m.Synapse]] = {n: [] for n in neurons}
    for synapse in circuit.synapses:
        if synapse.target not in incoming or synapse.source not in index:
            raise ValueError(f"synapse {synapse.source}->{synapse.target}: unknown end")
        if synapse.delay < 0:
            raise ValueError(f"synapse {synapse.source}->{synapse.target}: negative delay {synapse.delay}")
        incoming[synapse.target].append(synapse)
    # level of a neuron = length of the longest delay-0 neuron path into it
    depth: dict[str, int] = {}
    for name in neurons:
        _iterative_levels(name, incoming, depth)
    thresholds = {n.id: int(n.threshold or 0) for n in circuit.neurons}
    levels = []
    for d in range(max(depth.values(), default=-1) + 1):
        members = [n for n in neurons if depth[n] == d]
        driven: list[int] = []
        sources: list[int] = []
        delays: list[int] = []
        weights: list[int] = []
        starts: list[int] = []
        for position, name in enumerate(members):
            synapses = [s for s in incoming[name] if s.weight != 0]
            if not synapses:
                continue
            driven.append(position)
            starts.append(len(sources))
            for s in synapses:
                sources.append(index[s.source])
                delays.append(s.delay)
                weights.append(s.weight)
        levels.append(_Level(
            neurons=np.array([index[n] for n in members], dtype=np.int64),
            thresholds=np.array([thresholds[n] for n in members], dtype=np.int64),
            driven=np.array(driven, dtype=np.int64),
            sources=np.array(sources, dtype=np.int64),
            delays=np.array(delays, dtype=np.int64),
            weights=np.array(weights, dtype=np.int64),
            starts=np.array(starts, dtype=np.int64),
        ))
    pad = max((s.delay for s in circuit.synapses), default=0)
    drive = max((sum(abs(s.weight) for s in incoming[n]) for n in neurons), default=0)
    return BatchCircuit(circuit, sensors, neurons, tuple(levels), pad, drive)


def _iterative_levels(root: str, incoming: Mapping[str, list[m.Synapse]], depth: dict[str, int]) -> None:
    """Fill ``depth`` for ``root`` and everything it depends on through delay-0 neuron synapses,
    without recursion (a long delay-0 chain must not hit Python's recursion limit)."""
    if root in depth:
        return
    on_path: set[str] = set()
    stack: list[tuple[str, int]] = [(root, 0)]
    while stack:
        name, phase = stack.pop()
        parents = [s.source for s in incoming[name] if s.delay == 0 and s.source in incoming]
        if phase == 0:
            if name in depth:
                continue
            if name in on_path:
                raise ValueError(f"zero-delay cycle through neuron {name}")
            on_path.add(name)
            stack.append((name, 1))
            for parent in parents:
                if parent not in depth:
                    if parent in on_path:
                        raise ValueError(f"zero-delay cycle through neuron {parent}")
                    stack.append((parent, 0))
        else:
            on_path.discard(name)
            depth[name] = max((depth[p] + 1 for p in parents), default=0)


def final_potentials(batch: BatchCircuit, inputs: Mapping[str, npt.NDArray[np.int64]], window: int,
                     count: int, initial: npt.NDArray[np.int64] | None = None) -> npt.NDArray[np.int64]:
    """Run every window of a batch of ``count``; the final potentials ``v(T)``, shape ``(neurons, count)`` in
    ``circuit.neurons`` order.  ``inputs`` maps each sensor to its readings, shape ``(count, window)``
    (a missing sensor is silent; a circuit without sensors still runs ``count`` windows, all alike);
    ``initial``, when given, the potentials ``v(0)`` the windows start with, shape ``(neurons, count)``
    (spec/SEMANTICS.md, *Carried state*; else 0)."""
    return _run(batch, inputs, window, None, count, initial)


StepObserver = Callable[[npt.NDArray[np.int64], npt.NDArray[np.bool_]], None]
"""Told, after each step, every neuron's ``u(t)`` (before the spike test) and spikes, shape ``(neurons, n)``."""


def _run(batch: BatchCircuit, inputs: Mapping[str, npt.NDArray[np.int64]], window: int,
         observe: StepObserver | None, count: int,
         initial: npt.NDArray[np.int64] | None = None) -> npt.NDArray[np.int64]:
    """:func:`final_potentials`, telling ``observe`` (when given) each step's potentials and spikes."""
    assert all(len(v) == count for v in inputs.values())
    width = len(batch.sensors) + len(batch.neurons)
    # signal table: row pad + t is step t; rows 0..pad are the silent steps t <= 0
    largest = max((int(np.max(v)) for v in inputs.values() if np.size(v)), default=0)
    # signals and one step's current in 32 bits when they surely fit (about 20 % faster), else 64
    narrow = max(1, largest) * max(1, batch.drive) < 2**31
    table = np.zeros((batch.pad + window + 1, width, count), dtype=np.int32 if narrow else np.int64)
    for k, name in enumerate(batch.sensors):
        if name in inputs:
            table[batch.pad + 1:, k, :] = np.asarray(inputs[name], dtype=np.int64).T
    sensor_count = len(batch.sensors)
    potential = np.zeros((len(batch.neurons), count), dtype=np.int64)
    if initial is not None:
        assert initial.shape == potential.shape
        potential += initial
    before = np.zeros_like(potential) if observe is not None else None
    for t in range(1, window + 1):
        row = batch.pad + t
        for level in batch.levels:
            local = level.neurons - sensor_count
            u = potential[local]
            if len(level.driven):
                signals = table[row - level.delays, level.sources, :] * level.weights.astype(table.dtype)[:, None]
                u[level.driven] += np.add.reduceat(signals, level.starts, axis=0)
            np.maximum(u, 0, out=u)
            if before is not None:
                before[local] = u
            spike = u >= level.thresholds[:, None]
            u -= spike * level.thresholds[:, None]
            potential[local] = u
            table[row, level.neurons, :] = spike
        if observe is not None and before is not None:
            observe(before, table[row, sensor_count:, :].astype(bool))
    return potential


def potential_levels(batch: BatchCircuit, stimulus: m.Stimulus) -> dict[str, npt.NDArray[np.int64]]:
    """Per neuron, the distinct potentials ``u(t)`` it reaches before its spike test at any step of any window
    of the input domain, ascending: the thresholds between two of them behave alike on the first spike.

    Raises :class:`ValueError` above :data:`MAX_WINDOWS`."""
    total = domain_size(stimulus)
    if total > MAX_WINDOWS:
        raise ValueError(f"{total} windows, above the enumeration limit of {MAX_WINDOWS}")
    seen: list[set[int]] = [set() for _ in batch.neurons]

    def observe(u: npt.NDArray[np.int64], _spikes: npt.NDArray[np.bool_]) -> None:
        for k, row in enumerate(u):
            seen[k].update(np.unique(row).tolist())

    for start, stop in _batches(total, batch_windows(batch, stimulus.window)):
        codes = window_codes(stimulus, start, stop)
        _run(batch, inputs_of_codes(stimulus, batch.circuit, codes), stimulus.window, observe, len(codes))
    return {name: np.array(sorted(values), dtype=np.int64) for name, values in zip(batch.neurons, seen)}


@dataclass(frozen=True)
class ActivityMaxima:
    """Each activity quantity's largest value over a set of windows (spec/SEMANTICS.md, *Activity bounds*), with
    the position codes of the least window reaching it."""

    maxima: Mapping[m.Quantity, int]
    witnesses: Mapping[m.Quantity, tuple[int, ...]]
    windows: int


class _Activity:
    """A :data:`StepObserver` keeping each window's figures so far."""

    def __init__(self, neurons: int, windows: int):
        self.per_step = np.zeros(windows, dtype=np.int64)
        self.potential = np.zeros(windows, dtype=np.int64)
        self.spikes = np.zeros((neurons, windows), dtype=np.int64)

    def __call__(self, u: npt.NDArray[np.int64], spikes: npt.NDArray[np.bool_]) -> None:
        np.maximum(self.per_step, spikes.sum(axis=0), out=self.per_step)
        np.maximum(self.potential, u.sum(axis=0), out=self.potential)
        self.spikes += spikes


def activity_maxima(batch: BatchCircuit, stimulus: m.Stimulus) -> ActivityMaxima:
    """Run every window of the input domain from rest and find each quantity's maximum: ``spikes-per-step``
    (neurons spiking at one step), ``rate`` (spikes of one neuron in the window), ``potential`` (the sum of
    every neuron's ``u`` at one step), each with the least window reaching it.  Raises :class:`ValueError`
    above :data:`MAX_WINDOWS`."""
    window, total = stimulus.window, domain_size(stimulus)
    if total > MAX_WINDOWS:
        raise ValueError(f"{total} windows, above the enumeration limit of {MAX_WINDOWS}")
    best: dict[m.Quantity, int] = {}
    witnesses: dict[m.Quantity, tuple[int, ...]] = {}
    for start, stop in _batches(total, batch_windows(batch, window)):
        codes = window_codes(stimulus, start, stop)
        seen = _Activity(len(batch.neurons), stop - start)
        _run(batch, inputs_of_codes(stimulus, batch.circuit, codes), window, seen, len(codes))
        figures = {m.Quantity.SPIKES_PER_STEP: seen.per_step, m.Quantity.POTENTIAL: seen.potential,
                   m.Quantity.RATE: seen.spikes.max(axis=0, initial=0)}
        for quantity, values in figures.items():
            at = int(np.argmax(values))  # the first, so the least window of the batch reaching its maximum
            if quantity not in best or int(values[at]) > best[quantity]:
                best[quantity] = int(values[at])
                witnesses[quantity] = tuple(int(c) for c in codes[at])
    return ActivityMaxima(best, witnesses, total)


def evaluate_guard(expr: m.Expr, values: Mapping[str, npt.NDArray[np.bool_]]) -> npt.NDArray[np.bool_]:
    """A guard's truth on many output states at once (``values``: output neuron -> Booleans)."""
    if isinstance(expr, m.Ref):
        return values[expr.name]
    if isinstance(expr, m.Not):
        return ~evaluate_guard(expr.operand, values)
    left = evaluate_guard(expr.left, values)
    right = evaluate_guard(expr.right, values)
    if expr.op == "and":
        return left & right
    if expr.op == "or":
        return left | right
    return left ^ right


def select_mask(actuation: m.Actuation, case: m.Case, values: Mapping[str, npt.NDArray[np.bool_]],
                count: int) -> npt.NDArray[np.bool_]:
    """Where ``case`` is the one and only case the logic selects (:func:`verifier.concrete.logic.select`):
    ``exclusive``, its guard and no other; ``ordered``, its guard and no earlier one; ``otherwise``,
    no guard at all."""
    guards = [(c, evaluate_guard(c.guard, values)) for c in actuation.cases if c.guard is not None]
    none = np.ones(count, dtype=bool)
    for _, g in guards:
        none &= ~g
    if case.guard is None:
        return none
    result = np.ones(count, dtype=bool)
    for c, g in guards:
        if c is case:
            result &= g
            if actuation.mode is m.ActuationMode.ORDERED:
                break
        else:
            result &= ~g
    return result


@dataclass(frozen=True)
class DomainOutputs:
    """The reachable output states of a set of windows, each with the least window reaching it."""

    states: npt.NDArray[np.bool_]
    """Shape ``(states, outputs)``, one row per distinct reachable output state, in lexicographic
    order of their least windows."""
    first: tuple[tuple[int, ...], ...]
    """For each state, the position codes of the least window reaching it."""
    windows: int
    """How many windows were run."""


def batch_windows(batch: BatchCircuit, window: int) -> int:
    """Windows per batch, so that one batch's signal table holds about :data:`_BATCH_ELEMENTS` elements."""
    return max(1, _BATCH_ELEMENTS // max(1, (len(batch.sensors) + len(batch.neurons)) * (window + batch.pad + 1)))


def _batches(total: int, size: int) -> Iterator[tuple[int, int]]:
    for start in range(0, total, size):
        yield start, min(total, start + size)


def domain_outputs(batch: BatchCircuit, stimulus: m.Stimulus, allowed: Sequence[Sequence[int]] | None = None) -> DomainOutputs:
    """Run every window of the input domain (or, with ``allowed``, every window whose code at step
    ``t`` is one of ``allowed[t-1]``, e.g. one situation's windows) and collect the output states.

    Raises :class:`ValueError` above :data:`MAX_WINDOWS`."""
    window = stimulus.window
    base = 1 + len(stimulus.sectors) * stimulus.max_intensity
    choices = [np.array(sorted(set(a)), dtype=np.int64) for a in allowed] if allowed is not None \
        else [np.arange(base, dtype=np.int64)] * window
    total = 1
    for c in choices:
        total *= len(c)
    if total > MAX_WINDOWS:
        raise ValueError(f"{total} windows, above the enumeration limit of {MAX_WINDOWS}")
    cone = output_cone(batch.circuit)  # only the outputs are collected: the neurons they read are run (issue 30)
    if cone is not batch.circuit:
        batch = compile_batch(cone)
    outputs = batch.circuit.outputs
    rows = {name: k for k, name in enumerate(batch.neurons)}
    size = batch_windows(batch, window)
    radices = [len(c) for c in choices]
    seen: dict[bytes, int] = {}
    states: list[npt.NDArray[np.bool_]] = []
    first: list[tuple[int, ...]] = []
    for start, stop in _batches(total, size):
        index = np.arange(start, stop, dtype=np.int64)
        codes = np.empty((stop - start, window), dtype=np.int64)
        for t in range(window - 1, -1, -1):  # mixed radix, the last step varies fastest
            codes[:, t] = choices[t][index % radices[t]]
            index //= radices[t]
        final = final_potentials(batch, inputs_of_codes(stimulus, batch.circuit, codes), window, len(codes))
        if not outputs:  # one (empty) output state, reached by every window
            unique, where = np.zeros((1, 0), dtype=bool), np.zeros(1, dtype=np.int64)
        else:
            vectors = np.stack([final[rows[o]] >= batch.circuit.readout for o in outputs], axis=1)
            unique, where = np.unique(vectors, axis=0, return_index=True)
        for state, at in sorted(zip(unique, where), key=lambda pair: int(pair[1])):
            key = state.tobytes()
            if key not in seen:
                seen[key] = len(states)
                states.append(state)
                first.append(tuple(int(c) for c in codes[at]))
    matrix = np.array(states, dtype=bool).reshape(len(states), len(outputs))
    return DomainOutputs(matrix, tuple(first), total)


def output_states(batch: BatchCircuit, stimulus: m.Stimulus, codes: Codes) -> npt.NDArray[np.bool_]:
    """The output state of each window of ``codes``: shape ``(windows, outputs)``, run in batches so that
    only the states, not every neuron's potentials, are held for all of them."""
    outputs = batch.circuit.outputs
    rows = {name: k for k, name in enumerate(batch.neurons)}
    size = batch_windows(batch, stimulus.window)
    result = np.zeros((len(codes), len(outputs)), dtype=bool)
    for start, stop in _batches(len(codes), size):
        final = final_potentials(batch, inputs_of_codes(stimulus, batch.circuit, codes[start:stop]), stimulus.window,
                                 stop - start)
        for k, o in enumerate(outputs):
            result[start:stop, k] = final[rows[o]] >= batch.circuit.readout
    return result


def state_counts(batch: BatchCircuit, stimulus: m.Stimulus) -> list[tuple[tuple[bool, ...], int, tuple[int, ...]]]:
    """Every output state the whole input domain reaches: ``(state, windows reaching it, the position codes
    of the least such window)``, in the order of those least windows (the report's reachability table)."""
    window, total = stimulus.window, domain_size(stimulus)
    if total > MAX_WINDOWS:
        raise ValueError(f"{total} windows, above the enumeration limit of {MAX_WINDOWS}")
    cone = output_cone(batch.circuit)  # only the outputs are collected: the neurons they read are run (issue 30)
    if cone is not batch.circuit:
        batch = compile_batch(cone)
    outputs = batch.circuit.outputs
    rows = {name: k for k, name in enumerate(batch.neurons)}
    size = batch_windows(batch, window)
    counts: dict[tuple[bool, ...], int] = {}
    least: dict[tuple[bool, ...], tuple[int, ...]] = {}
    for start, stop in _batches(total, size):
        codes = window_codes(stimulus, start, stop)
        final = final_potentials(batch, inputs_of_codes(stimulus, batch.circuit, codes), window, len(codes))
        vectors = (np.stack([final[rows[o]] >= batch.circuit.readout for o in outputs], axis=1) if outputs
                   else np.zeros((len(codes), 0), dtype=bool))
        unique, first, count = np.unique(vectors, axis=0, return_index=True, return_counts=True)
        for state_bits, at, n in sorted(zip(unique, first, count), key=lambda item: int(item[1])):
            state = tuple(bool(b) for b in state_bits)
            if state not in least:
                least[state] = tuple(int(c) for c in codes[at])
            counts[state] = counts.get(state, 0) + int(n)
    return [(state, counts[state], first) for state, first in least.items()]


def step_codes(stimulus: m.Stimulus, step: m.PatternStep | m.SituationStep) -> list[int]:
    """The position codes a pattern or situation step allows (module docstring numbering)."""
    width = stimulus.max_intensity
    index = {s: k for k, s in enumerate(stimulus.sectors)}
    every = list(range(1 + len(stimulus.sectors) * width))
    if isinstance(step, m.SituationStep):
        if step.sector is None:
            return [0]
        base = 1 + index[step.sector] * width
        return [base + step.level - 1] if step.level is not None else list(range(base, base + width))
    if step.anything:
        return every
    allowed = set(every[1:]) if step.any_in_view else set()
    if step.out_of_view:
        allowed.add(0)
    for sector, level in step.sectors:
        base = 1 + index[sector] * width
        allowed.update([base + level - 1] if level is not None else range(base, base + width))
    return sorted(allowed)


@dataclass(frozen=True)
class WindowFeatures:
    """The pattern facts of many windows at once (one entry per row of ``codes``), as
    :mod:`verifier.concrete.patterns` defines them: whether the mate is in view at some step, each trend, each
    sweep, and the (one) sector of a window that stays."""

    codes: Codes
    in_view: npt.NDArray[np.bool_]
    trend: dict[m.Trend, npt.NDArray[np.bool_]]
    sweep: dict[m.Sweep, npt.NDArray[np.bool_]]
    sector: npt.NDArray[np.int64]
    """The largest sector code of a window's in-view steps (its one sector when it stays), 0 never in view."""

    def classified(self) -> npt.NDArray[np.bool_]:
        """Of one of the six classes in their general meaning: a one-way sweep without a mixed trend."""
        one_way = self.sweep[m.Sweep.RIGHT_TO_LEFT] | self.sweep[m.Sweep.LEFT_TO_RIGHT]
        return one_way & ~self.trend[m.Trend.MIXED]

    def matching(self, stimulus: m.Stimulus, intent: m.Intent) -> npt.NDArray[np.bool_]:
        """The windows the intent's pattern matches."""
        match = self.trend[intent.trend] & self.sweep[intent.sweep]
        for t, step in enumerate(intent.steps):
            match = match & np.isin(self.codes[:, t], step_codes(stimulus, step))
        return match

    def situated(self, stimulus: m.Stimulus, situation: m.Situation) -> npt.NDArray[np.bool_]:
        """The windows of a situation."""
        match = np.ones(len(self.codes), dtype=bool)
        for t, step in enumerate(situation.steps):
            match &= np.isin(self.codes[:, t], step_codes(stimulus, step))
        return match


def window_features(stimulus: m.Stimulus, codes: Codes) -> WindowFeatures:
    """:class:`WindowFeatures` of the windows ``codes`` (shape ``(n, W)``)."""
    width, steps = stimulus.max_intensity, stimulus.window
    seen = codes > 0
    sector = np.where(seen, (codes - 1) // width + 1, 0)
    level = np.where(seen, (codes - 1) % width + 1, 0)
    n = len(codes)
    rises, falls = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    left, right = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    for i in range(steps):
        between = np.zeros(n, dtype=bool)
        for j in range(i + 1, steps):  # consecutive in-view steps i < j: both in view, none between
            pair = seen[:, i] & seen[:, j] & ~between
            rises |= pair & (level[:, i] < level[:, j])
            falls |= pair & (level[:, i] > level[:, j])
            left |= pair & (sector[:, i] < sector[:, j])
            right |= pair & (sector[:, i] > sector[:, j])
            between |= seen[:, j]
    in_view: npt.NDArray[np.bool_] = np.asarray(seen.any(axis=1), dtype=bool)
    every = np.ones(n, dtype=bool)
    trend = {m.Trend.RISING: rises & ~falls, m.Trend.FALLING: falls & ~rises, m.Trend.MIXED: rises & falls,
             m.Trend.CONSTANT: in_view & ~rises & ~falls, m.Trend.ANY: every}
    sweep = {m.Sweep.RIGHT_TO_LEFT: left & ~right, m.Sweep.LEFT_TO_RIGHT: right & ~left, m.Sweep.STAYS: ~left & ~right,
             m.Sweep.REVERSES: left & right, m.Sweep.ANY: every}
    return WindowFeatures(codes, in_view, trend, sweep, sector.max(axis=1) if steps else np.zeros(n, dtype=np.int64))


def unclassified_windows(stimulus: m.Stimulus, intents: Sequence[m.Intent],
                         situations: Sequence[m.Situation]) -> dict[str, tuple[int, Track]]:
    """Every window of the domain at once: per unclassified kind (:func:`verifier.concrete.patterns.unclassified_kind`),
    how many windows with the mate in view are of no class (general meaning), intent or situation, and
    the lexicographically least of them.  The vectorised twin of the concrete meaning in
    :mod:`verifier.concrete.patterns`; ``tests/test_patterns.py`` compares the two window by window."""
    f = window_features(stimulus, window_codes(stimulus, 0, domain_size(stimulus)))
    covered = f.classified()
    for intent in intents:
        covered = covered | f.matching(stimulus, intent)
    for situation in situations:
        covered = covered | f.situated(stimulus, situation)
    open_ = f.in_view & ~covered
    stays = f.sweep[m.Sweep.STAYS]
    kinds: dict[str, npt.NDArray[np.bool_]] = {}
    for k, name in enumerate(stimulus.sectors, start=1):
        kinds[f"stays in {name}"] = open_ & stays & (f.sector == k)
    kinds["reverses direction"] = open_ & f.sweep[m.Sweep.REVERSES]
    kinds["mixed trend"] = open_ & (f.sweep[m.Sweep.RIGHT_TO_LEFT] | f.sweep[m.Sweep.LEFT_TO_RIGHT])
    return {kind: (int(mask.sum()), track_of_codes(stimulus, [int(c) for c in f.codes[int(np.argmax(mask))]]))
            for kind, mask in kinds.items() if mask.any()}
