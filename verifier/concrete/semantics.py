"""The concrete semantics of a circuit: a discrete-time integrate-and-fire interpreter.

This module is the reference execution of the rules in ``spec/SEMANTICS.md``;
:mod:`verifier.smt.encode` is the symbolic execution of the same rules and the
two are tested against each other (``tests/test_agreement.py``).

Summary of the rules, for steps ``t = 1..T``::

    x_j(t)   = s_j(t) for a sensor, spike_j(t) in {0, 1} for a neuron, 0 for t < 1
    I_i(t)   = sum over synapses j->i of  weight * x_j(t - delay)
    u_i(t)   = max(0, v_i(t-1) + I_i(t)),        v_i(0) = 0 (a carried neuron: its carried potential)
    spike_i  = u_i(t) >= threshold_i
    v_i(t)   = u_i(t) - threshold_i if spike_i(t) else u_i(t)

Within a step, neurons are evaluated in :func:`evaluation_order` so that a
delay-0 synapse sees its source's spike of the same step.

Simulation and fuzzing call :func:`simulate` many times on one circuit: compile it
once with :func:`compile_circuit` and pass the :class:`CompiledCircuit`.
"""

from __future__ import annotations

import heapq
import threading
from collections import OrderedDict
from collections.abc import Mapping, Sequence

from verifier.model import Circuit
from verifier.records import record

__all__ = [
    "CompiledCircuit",
    "Run",
    "carried_state",
    "compile_circuit",
    "evaluation_order",
    "never_true_outputs",
    "output_values",
    "run_circuit",
]


@record
class Run:
    """One execution of a circuit over a window of ``window`` steps.

    Every tuple is indexed by step: element ``k`` is step ``t = k + 1``.
    """

    window: int
    inputs: dict[str, tuple[int, ...]]
    """Sensor id -> s(1..T), padded with 0 to the window."""
    potentials: dict[str, tuple[int, ...]]
    """Neuron id -> u(1..T), the potential before the spike test (neurons in ``circuit.neurons`` order)."""
    residuals: dict[str, tuple[int, ...]]
    """Neuron id -> v(1..T), the potential after the (soft) reset."""
    spikes: dict[str, tuple[bool, ...]]
    """Neuron id -> spike(1..T)."""

    @property
    def final(self) -> dict[str, int]:
        """Neuron id -> final potential v(T) (``v(0) = 0`` for an empty window)."""
        return {name: (values[-1] if values else 0) for name, values in self.residuals.items()}


@record
class CompiledCircuit:
    """A circuit with the per-circuit work of :func:`simulate` done once.

    Sources (sensors, then neurons in evaluation order) are numbered ``0..K-1``.
    A run keeps a flat, time-major signal table ``H`` where the signal of source
    ``k`` at step ``tau`` is ``H[(pad + tau) * K + k]`` and ``pad`` is the largest
    delay, so every read ``x_k(t - d)`` with ``t >= 1`` lands inside the table
    (rows ``0..pad`` are the silent steps ``tau <= 0``). A synapse is then the pair
    ``(weight, (pad - d) * K + k)`` and its read at step ``t`` is
    ``H[t * K + offset]``, independent of the window.
    """

    circuit: Circuit
    sensors: tuple[str, ...]
    """Sensor ids in ``circuit.sensors`` order."""
    order: tuple[str, ...]
    """Neuron ids in evaluation order."""
    thresholds: tuple[int, ...]
    """Threshold of ``order[n]``."""
    incoming: tuple[tuple[tuple[int, int], ...], ...]
    """For ``order[n]``: its synapses as ``(weight, offset)`` pairs."""
    pad: int
    """The largest delay of any synapse (0 if none)."""
    listed: tuple[int, ...]
    """Position in ``order`` of each neuron of ``circuit.neurons``: runs report neurons in listing order."""

    @property
    def outputs(self) -> tuple[str, ...]:
        """Output neuron ids, in ``circuit.outputs`` order."""
        return self.circuit.outputs

    @property
    def readout(self) -> int:
        """The readout threshold on final potentials."""
        return self.circuit.readout


def evaluation_order(circuit: Circuit) -> tuple[str, ...]:
    """The order in which neurons are evaluated within one step.

    A topological order of the zero-delay synapses between neurons (a source
    before its targets); among the neurons that are ready, the one listed first
    in ``circuit.neurons`` goes first. Raises :class:`ValueError` on a zero-delay
    cycle (including a zero-delay self-loop) or on a synapse naming an unknown node.
    """
    position = {neuron.id: index for index, neuron in enumerate(circuit.neurons)}
    if len(position) != len(circuit.neurons):
        raise ValueError("duplicate neuron id in circuit")
    sensors = {sensor.id for sensor in circuit.sensors}
    successors: list[list[int]] = [[] for _ in circuit.neurons]
    indegree = [0] * len(circuit.neurons)
    for synapse in circuit.synapses:
        if synapse.target not in position:
            raise ValueError(f"synapse {synapse.source}->{synapse.target}: target is not a neuron")
        if synapse.source not in position and synapse.source not in sensors:
            raise ValueError(f"synapse {synapse.source}->{synapse.target}: unknown source")
        if synapse.delay == 0 and synapse.source in position:
            successors[position[synapse.source]].append(position[synapse.target])
            indegree[position[synapse.target]] += 1
    ready = [index for index, degree in enumerate(indegree) if degree == 0]
    heapq.heapify(ready)
    order: list[int] = []
    while ready:
        index = heapq.heappop(ready)
        order.append(index)
        for successor in successors[index]:
            indegree[successor] -= 1
            if indegree[successor] == 0:
                heapq.heappush(ready, successor)
    if len(order) != len(circuit.neurons):
        stuck = [circuit.neurons[i].id for i, degree in enumerate(indegree) if degree > 0]
        raise ValueError(f"zero-delay cycle among neurons: {', '.join(stuck)}")
    return tuple(circuit.neurons[index].id for index in order)


class _Recent:
    """The last few results of a function of an object, found by the object's identity (each entry holds its
    object, so an id in it is never another object's).  ``check`` of a large circuit compiles the same circuit
    and runs it on the same inputs many times over (the obligations, their counterexamples and the diagnoser each
    ask for the runs they need): at N = 10,000, W = 4 a run takes about 40 ms (issue 30).  The values kept are
    immutable (records of tuples; a :class:`Run`'s dicts are never written to after it is made)."""

    def __init__(self, size: int):
        self.size = size
        """The most the entries may weigh together (each entry's weight is given with it: 1, or its size)."""
        self.entries: OrderedDict[object, tuple[object, object, int]] = OrderedDict()
        self.weight = 0
        self.lock = threading.Lock()

    def get(self, key: object, owner: object) -> object | None:
        with self.lock:
            hit = self.entries.get(key)
            if hit is None or hit[0] is not owner:
                return None
            self.entries.move_to_end(key)
            return hit[1]

    def put(self, key: object, owner: object, value: object, weight: int = 1) -> None:
        with self.lock:
            if key in self.entries:
                self.weight -= self.entries.pop(key)[2]
            self.entries[key] = (owner, value, weight)
            self.weight += weight
            while self.weight > self.size and len(self.entries) > 1:
                self.weight -= self.entries.popitem(last=False)[1][2]


_COMPILED = _Recent(8)
CACHED_RUN_STEPS = 20_000
"""A run of at least this many neuron-steps (window x neurons, from rest) is kept for the same circuit and inputs:
below it a run costs about as much as looking it up (the closed loop's ticks on an 11-neuron circuit)."""
KEPT_RUN_STEPS = 1_000_000
"""The neuron-steps of the runs kept together (about 40 MB): 25 runs at N = 10,000, W = 4, where ``check`` makes 12
distinct runs and asks for them 76 times."""
_RUNS = _Recent(KEPT_RUN_STEPS)


def compile_circuit(circuit: Circuit) -> CompiledCircuit:
    """Check ``circuit`` and precompute what :func:`simulate` needs (the same circuit object compiled again
    gives the same compiled circuit, from :class:`_Recent`).

    Raises :class:`ValueError` if an id is duplicated or unknown, a threshold is
    missing or below 1, a delay is negative, or the zero-delay subgraph has a cycle.
    """
    found = _COMPILED.get(id(circuit), circuit)
    if found is not None:
        assert isinstance(found, CompiledCircuit)
        return found
    compiled = _compile(circuit)
    _COMPILED.put(id(circuit), circuit, compiled)
    return compiled


def _compile(circuit: Circuit) -> CompiledCircuit:
    order = evaluation_order(circuit)
    sensors = tuple(sensor.id for sensor in circuit.sensors)
    if len(set(sensors)) != len(sensors):
        raise ValueError("duplicate sensor id in circuit")
    if set(sensors) & set(order):
        raise ValueError("an id names both a sensor and a neuron")
    thresholds: dict[str, int] = {}
    for neuron in circuit.neurons:
        if neuron.threshold is None or neuron.threshold < 1:
            raise ValueError(f"neuron {neuron.id}: threshold must be an integer >= 1, got {neuron.threshold}")
        thresholds[neuron.id] = neuron.threshold
    for output in circuit.outputs:
        if output not in thresholds:
            raise ValueError(f"output {output} is not a neuron")
    for synapse in circuit.synapses:
        if synapse.delay < 0:
            raise ValueError(f"synapse {synapse.source}->{synapse.target}: negative delay {synapse.delay}")

    index = {name: k for k, name in enumerate(sensors + order)}
    width = len(index)
    pad = max((synapse.delay for synapse in circuit.synapses), default=0)
    incoming: dict[str, list[tuple[int, int]]] = {name: [] for name in order}
    for synapse in circuit.synapses:
        if synapse.weight == 0:
            continue
        offset = (pad - synapse.delay) * width + index[synapse.source]
        incoming[synapse.target].append((synapse.weight, offset))
    return CompiledCircuit(
        circuit=circuit,
        sensors=sensors,
        order=order,
        thresholds=tuple(thresholds[name] for name in order),
        incoming=tuple(tuple(incoming[name]) for name in order),
        pad=pad,
        listed=tuple(index[neuron.id] - len(sensors) for neuron in circuit.neurons),
    )


def _normalise_inputs(sensors: tuple[str, ...], inputs: Mapping[str, Sequence[int]], window: int) -> dict[str, tuple[int, ...]]:
    for name in inputs:
        if name not in sensors:
            raise ValueError(f"input for unknown sensor {name!r}")
    silent = (0,) * window
    result: dict[str, tuple[int, ...]] = {}
    for name in sensors:
        values = inputs.get(name)
        if values is None:
            result[name] = silent
            continue
        if len(values) > window:
            raise ValueError(f"sensor {name}: {len(values)} input values for a window of {window}")
        for value in values:
            if not isinstance(value, int):
                raise TypeError(f"sensor {name}: input {value!r} is not an int")
            if value < 0:
                raise ValueError(f"sensor {name}: negative input {value}")
        result[name] = tuple(values) + silent[len(values) :]
    return result


def run_circuit(circuit: Circuit | CompiledCircuit, inputs: Mapping[str, Sequence[int]], window: int,
             initial: Mapping[str, int] | None = None) -> Run:
    """Run ``circuit`` for steps ``1..window`` on sensor ``inputs``.

    ``inputs`` maps a sensor id to its intensities s(1), s(2), ...; a missing
    sensor is silent and a short sequence is padded with 0. ``initial`` gives
    ``v_i(0)`` of some neurons (a carried neuron's potential from the previous
    control tick, spec/SEMANTICS.md, *Carried state*); every other neuron starts
    at 0. Raises :class:`ValueError` for a sequence longer than the window, a
    negative intensity or initial potential, an unknown sensor or neuron, a
    negative window, or an invalid circuit. Pass a :class:`CompiledCircuit` when
    calling repeatedly.
    """
    compiled = circuit if isinstance(circuit, CompiledCircuit) else compile_circuit(circuit)
    if window < 0:
        raise ValueError(f"negative window {window}")
    padded = _normalise_inputs(compiled.sensors, inputs, window)
    if initial or window * len(compiled.order) < CACHED_RUN_STEPS:
        return _run(compiled, padded, window, initial)
    key = (id(compiled), window, tuple(padded[name] for name in compiled.sensors))
    found = _RUNS.get(key, compiled)
    if found is not None:
        assert isinstance(found, Run)
        return found
    run = _run(compiled, padded, window, initial)
    _RUNS.put(key, compiled, run, window * len(compiled.order))
    return run


def _run(compiled: CompiledCircuit, padded: dict[str, tuple[int, ...]], window: int,
         initial: Mapping[str, int] | None) -> Run:

    sensor_count = len(compiled.sensors)
    width = sensor_count + len(compiled.order)
    table = [0] * ((compiled.pad + window + 1) * width)
    first_row = (compiled.pad + 1) * width
    for k, name in enumerate(compiled.sensors):
        table[first_row + k : first_row + k + window * width : width] = padded[name]

    neurons = tuple(zip(range(sensor_count, width), compiled.thresholds, compiled.incoming))
    count = len(neurons)
    residual = [0] * count
    if initial:
        position = {name: n for n, name in enumerate(compiled.order)}
        for name, value in initial.items():
            if name not in position:
                raise ValueError(f"initial potential for unknown neuron {name!r}")
            if not isinstance(value, int) or value < 0:
                raise ValueError(f"neuron {name}: initial potential {value!r} is not an int >= 0")
            residual[position[name]] = value
    u_trace: list[list[int]] = [[] for _ in range(count)]
    v_trace: list[list[int]] = [[] for _ in range(count)]
    spike_trace: list[list[bool]] = [[] for _ in range(count)]
    pad_row = compiled.pad * width
    for t in range(1, window + 1):
        base = t * width
        for n, (k, threshold, synapses) in enumerate(neurons):
            u = residual[n]
            for weight, offset in synapses:
                u += weight * table[base + offset]
            if u < 0:
                u = 0
            u_trace[n].append(u)
            if u >= threshold:
                spike_trace[n].append(True)
                table[pad_row + base + k] = 1
                u -= threshold
            else:
                spike_trace[n].append(False)
            residual[n] = u
            v_trace[n].append(u)

    order = compiled.order
    return Run(
        window=window,
        inputs=padded,
        potentials={order[n]: tuple(u_trace[n]) for n in compiled.listed},
        residuals={order[n]: tuple(v_trace[n]) for n in compiled.listed},
        spikes={order[n]: tuple(spike_trace[n]) for n in compiled.listed},
    )


def carried_state(circuit: Circuit | CompiledCircuit, run: Run) -> tuple[int, ...]:
    """What the run carries into the next control tick: each carried neuron's final potential capped at
    its ceiling, in ``circuit.neurons`` order (spec/SEMANTICS.md, *Carried state*)."""
    plain = circuit.circuit if isinstance(circuit, CompiledCircuit) else circuit
    final = run.final
    return tuple(min(neuron.carry, final[neuron.id]) for neuron in plain.neurons if neuron.carry is not None)


def output_values(circuit: Circuit | CompiledCircuit, run: Run) -> tuple[bool, ...]:
    """The readout: for each output neuron in ``circuit.outputs`` order, final potential >= readout."""
    final = run.final
    return tuple(final[name] >= circuit.readout for name in circuit.outputs)


def never_true_outputs(circuit: Circuit, window: int, max_intensity: int) -> frozenset[str]:
    """The output neurons whose readout is false on *every* input with intensities at most
    ``max_intensity``, shown by an upper bound of every potential (an interval analysis; sound, not complete).

    Per step, an upper bound ``U_i(t)`` of ``u_i(t)``: ``max(0, U_i(t-1) + sum of the excitatory weights
    times an upper bound of their signal)``, where a sensor's signal is at most ``max_intensity`` and a
    neuron's at most 1 at the steps where its bound reaches its threshold (it *may* spike), 0 where it
    cannot; inhibition and the reset only lower a potential, so leaving them out keeps ``U`` an upper
    bound (rule 8: ``v <= u``).  Delay-0 synapses within a step are followed to a fixed point (the bounds
    only grow).  An output whose ``U(T)`` is below the readout is never true (rules 10-11)."""
    if window < 1:  # the final potential is v(0): 0, or at most the ceiling of a carried neuron
        return frozenset(n.id for n in circuit.neurons if n.id in circuit.outputs and (n.carry or 0) < circuit.readout)
    sensors = {s.id for s in circuit.sensors}
    # a neuron without a threshold (a template) may spike at 1: the bound stays an upper bound
    thresholds = {n.id: n.threshold if n.threshold is not None else 1 for n in circuit.neurons}
    excitatory: dict[str, list[tuple[int, str, int]]] = {n: [] for n in thresholds}
    for synapse in circuit.synapses:
        if synapse.weight > 0 and synapse.target in excitatory:
            excitatory[synapse.target].append((synapse.weight, synapse.source, synapse.delay))
    may: dict[str, set[int]] = {n: set() for n in thresholds}  # the steps at which a neuron may spike
    bound = {n.id: n.carry or 0 for n in circuit.neurons}  # a carried neuron starts at most at its ceiling
    for t in range(1, window + 1):
        while True:
            step = {}
            for neuron, inputs in excitatory.items():
                current = 0
                for weight, source, delay in inputs:
                    tau = t - delay
                    if tau >= 1:
                        current += weight * (max_intensity if source in sensors else (1 if tau in may[source] else 0))
                step[neuron] = max(0, bound[neuron] + current)
            newly = [n for n, u in step.items() if u >= thresholds[n] and t not in may[n]]
            for neuron in newly:
                may[neuron].add(t)
            if not newly:
                break
        bound = step
    return frozenset(o for o in circuit.outputs if bound[o] < circuit.readout)
