"""Independent simulators of a circuit over many windows at once, for tests/test_nir.py and
benchmarks/bench_nir.py: the interpreter (the reference), Brian2, and snnTorch through the exported NIR graph.

Each ``*_runs`` function takes sensor inputs of shape ``(windows, W)`` per sensor and returns a :class:`Runs`:
``potential[i, n, t]`` (``u`` before the spike test), ``spike[i, n, t]`` and ``final[i, n]`` (``v(T)``), neurons
``i`` in ``circuit.neurons`` order.  ``initial`` gives a carried neuron's ``v(0)`` per window.

What each simulator is given, and what is ours in it (spec/SEMANTICS.md, *NIR*, *Cross-simulation*):

* **Brian2** (numpy code generation, ``dt`` = 1 ms = one step) builds one ``NeuronGroup`` of one neuron per
  window for every circuit neuron, and one ``Synapses`` object (window ``k`` to window ``k``, Brian2's own
  spike queue and ``delay``) per neuron-to-neuron synapse.  Ours: the step rule as Brian2 code strings
  (``u = clip(v + I, 0, inf)``, threshold ``u >= theta``, reset ``v = u - theta``), the sensors' intensities as
  ``TimedArray`` lookups ``w * s(t - d)``, and the schedule that makes a delay-0 synapse deliver within the
  step (rule 9): each neuron's update, threshold, reset and delay-0 pathways in evaluation order, pathways of
  delay ``d >= 1`` at the step's start with Brian2 delay ``d - 1`` (they read the previous step's spikes).
* **snnTorch** runs the ``.nir`` file as ``nir.read`` gives it back, wired by ``nirtorch.nir_to_torch`` (NIR's
  PyTorch graph executor: it orders the nodes, adds the fan-in, keeps the state), Linear nodes as nirtorch maps
  them, every IF node as ``snntorch.Leaky``.  Differences stated and bridged here: snnTorch 1.0.0's own
  ``import_from_nir`` maps IF to a *leaky* neuron (beta 0.9; fixed upstream after 1.0.0) and cannot read
  Delay, so the IF is mapped to ``snn.Leaky(beta=1, threshold=theta, reset_mechanism="subtract")`` with a
  spike function ``u - theta >= 0`` (snnTorch's default is ``> 0``) and the membrane floored at 0 after each
  step (snnTorch has no floor), and Delay to a shift register of its steps.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from verifier import model as m
from verifier.concrete.semantics import compile_circuit, evaluation_order, run_circuit

Inputs = Mapping[str, np.ndarray]


@dataclass(frozen=True)
class Runs:
    potential: np.ndarray
    """(neurons, windows, W) int64: u(t)."""
    spike: np.ndarray
    """(neurons, windows, W) bool."""
    final: np.ndarray
    """(neurons, windows) int64: v(T)."""


def interpreter_runs(circuit: m.Circuit, inputs: Inputs, window: int, initial: Inputs | None = None) -> Runs:
    """The reference: :func:`verifier.concrete.semantics.run_circuit`, one window at a time."""
    compiled = compile_circuit(circuit)
    count = len(next(iter(inputs.values())))
    neurons = [n.id for n in circuit.neurons]
    potential = np.zeros((len(neurons), count, window), dtype=np.int64)
    spike = np.zeros((len(neurons), count, window), dtype=bool)
    final = np.zeros((len(neurons), count), dtype=np.int64)
    rows = {name: np.asarray(values, dtype=np.int64).tolist() for name, values in inputs.items()}
    starts = {name: np.asarray(values, dtype=np.int64).tolist() for name, values in (initial or {}).items()}
    for k in range(count):
        run = run_circuit(compiled, {name: values[k] for name, values in rows.items()}, window,
                       {name: values[k] for name, values in starts.items()} or None)
        for i, name in enumerate(neurons):
            potential[i, k] = run.potentials[name]
            spike[i, k] = run.spikes[name]
        final[:, k] = [run.final[name] for name in neurons]
    return Runs(potential, spike, final)


# -- Brian2 -------------------------------------------------------------------------------------------------


def brian2_runs(circuit: m.Circuit, inputs: Inputs, window: int, initial: Inputs | None = None) -> Runs:
    """Every window at once in one Brian2 network (module docstring)."""
    import brian2 as b2

    b2.prefs.codegen.target = "numpy"
    b2.start_scope()
    step = 1 * b2.ms
    count = len(next(iter(inputs.values())))
    sensors = {s.id for s in circuit.sensors}
    pad = max((s.delay for s in circuit.synapses), default=0)
    namespace: dict[str, Any] = {}
    for k, sensor in enumerate(circuit.sensors):
        values = np.zeros((pad + window, count))
        values[pad:] = np.asarray(inputs.get(sensor.id, np.zeros((count, window))), dtype=float).T
        namespace[f"s{k}"] = b2.TimedArray(values, dt=step)
    column = {s.id: k for k, s in enumerate(circuit.sensors)}
    order = evaluation_order(circuit)
    groups: dict[str, Any] = {}
    objects: list[Any] = []
    for rank, name in enumerate(order):
        neuron = next(n for n in circuit.neurons if n.id == name)
        sensed = " + ".join(f"({s.weight}) * s{column[s.source]}(t + {pad - s.delay} * dt, i)"
                            for s in circuit.synapses if s.target == name and s.source in sensors) or "0"
        group = b2.NeuronGroup(count, "v : 1\nu : 1\nI : 1", threshold=f"u >= {neuron.threshold}",
                               reset=f"v = u - {neuron.threshold}", namespace=namespace, dt=step, name=f"n{rank}")
        group.run_regularly(f"u = clip(v + I + {sensed}, 0, inf)\nv = u\nI = 0", when="groups", order=10 * rank + 1,
                            name=f"n{rank}_step")
        group.thresholder["spike"].when, group.thresholder["spike"].order = "groups", 10 * rank + 2
        group.resetter["spike"].when, group.resetter["spike"].order = "groups", 10 * rank + 3
        if initial and name in initial:
            group.v = np.asarray(initial[name], dtype=float)
        groups[name] = group
        objects.append(group)
    rank_of = {name: rank for rank, name in enumerate(order)}
    for k, synapse in enumerate(circuit.synapses):
        if synapse.source in sensors:
            continue
        pathway = b2.Synapses(groups[synapse.source], groups[synapse.target], on_pre=f"I_post += {synapse.weight}",
                              dt=step, name=f"syn{k}")
        pathway.connect(i=np.arange(count), j=np.arange(count))  # window k to window k
        if synapse.delay == 0:  # the spike queue's push and delivery: the pathway ``pre``
            pathway.pre.when, pathway.pre.order = "groups", 10 * rank_of[synapse.source] + 4
        else:
            pathway.pre.when, pathway.pre.order = "start", 0
            pathway.delay = (synapse.delay - 1) * step
        objects.append(pathway)
    monitors = {name: (b2.StateMonitor(group, "u", record=True, when="end", dt=step), b2.SpikeMonitor(group))
                for name, group in groups.items()}
    network = b2.Network(objects, [x for pair in monitors.values() for x in pair])
    network.run(window * step, namespace=namespace)
    neurons = [n.id for n in circuit.neurons]
    potential = np.zeros((len(neurons), count, window), dtype=np.int64)
    spike = np.zeros((len(neurons), count, window), dtype=bool)
    final = np.zeros((len(neurons), count), dtype=np.int64)
    for i, name in enumerate(neurons):
        states, spikes = monitors[name]
        potential[i] = np.rint(np.asarray(states.u)).astype(np.int64)
        steps = np.rint(np.asarray(spikes.t / step)).astype(np.int64)
        spike[i, np.asarray(spikes.i), steps] = True
        final[i] = np.rint(np.asarray(groups[name].v)).astype(np.int64)
    return Runs(potential, spike, final)


# -- snnTorch through the NIR graph -----------------------------------------------------------------------


def snntorch_runs(graph: Any, circuit: m.Circuit, inputs: Inputs, window: int) -> Runs:
    """Every window as one batch through the NIR ``graph`` (module docstring); ``circuit`` only orders the
    sensors (the Input's components) and names the neurons of the result (each IF node's ``bvverify_id``)."""
    import nir
    import nirtorch
    import snntorch as snn
    import torch

    recorded: dict[str, list[tuple[torch.Tensor, torch.Tensor]]] = {}

    def at_or_above(shifted: torch.Tensor) -> torch.Tensor:
        return (shifted >= 0).to(shifted.dtype)

    class FlooredLeaky(torch.nn.Module):
        def __init__(self, node: Any) -> None:
            super().__init__()
            threshold = float(np.asarray(node.v_threshold).reshape(-1)[0])
            self.leaky = snn.Leaky(beta=1.0, threshold=threshold, reset_mechanism="subtract", init_hidden=True,
                                   spike_grad=at_or_above)
            self.trace: list[tuple[torch.Tensor, torch.Tensor]] = []
            recorded[str(node.metadata["bvverify_id"])] = self.trace

        def forward(self, current: torch.Tensor) -> torch.Tensor:
            spikes = self.leaky(current)
            self.leaky.mem = torch.clamp(self.leaky.mem, min=0.0)
            self.trace.append((self.leaky.mem.detach().clone(), spikes.detach().clone()))
            return spikes

    class ShiftDelay(torch.nn.Module):
        def __init__(self, node: Any) -> None:
            super().__init__()
            self.steps = int(np.asarray(node.delay).reshape(-1)[0])
            self.queue: list[torch.Tensor] = []

        def forward(self, signal: torch.Tensor) -> torch.Tensor:
            self.queue.append(signal)
            if len(self.queue) > self.steps:
                return self.queue.pop(0)
            return torch.zeros_like(signal)

    module = nirtorch.nir_to_torch(graph, {nir.IF: FlooredLeaky, nir.Delay: ShiftDelay})
    count = len(next(iter(inputs.values())))
    stacked = np.stack([np.asarray(inputs.get(s.id, np.zeros((count, window))), dtype=np.float32)
                        for s in circuit.sensors], axis=-1)  # (windows, W, sensors)
    with torch.no_grad():
        state = None
        for t in range(window):
            # nirtorch returns each input of the Output node (here every readout) and then the state
            state = module(torch.from_numpy(np.ascontiguousarray(stacked[:, t, :])), state)[-1]
    neurons = [n for n in circuit.neurons]
    potential = np.zeros((len(neurons), count, window), dtype=np.int64)
    spike = np.zeros((len(neurons), count, window), dtype=bool)
    final = np.zeros((len(neurons), count), dtype=np.int64)
    for i, neuron in enumerate(neurons):
        trace = recorded[neuron.id]
        for t, (u, s) in enumerate(trace):
            potential[i, :, t] = np.rint(u.numpy().reshape(-1)).astype(np.int64)
            spike[i, :, t] = s.numpy().reshape(-1) > 0
        final[i] = potential[i, :, -1] - spike[i, :, -1] * int(neuron.threshold or 0)
    return Runs(potential, spike, final)


def domain_inputs(vehicle: m.Vehicle) -> dict[str, np.ndarray]:
    """Every window of the spec's input domain (lexicographic order, :mod:`verifier.concrete.batched`): each sensor's
    readings, shape ``(windows, W)``."""
    from verifier.concrete.batched import domain_size, inputs_of_codes, window_codes

    stimulus = vehicle.stimulus
    codes = window_codes(stimulus, 0, domain_size(stimulus))
    return inputs_of_codes(stimulus, vehicle.circuit, codes)


def context_inputs(vehicle: m.Vehicle, seed: int) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Every track of the spec's input domain, each with one tick context drawn by ``random.Random(seed)``
    uniformly from its contexts (spec/SEMANTICS.md, *Per-tick channels*): a range-rate level or none (only
    none when the mate is out of view at step 1), each wheel level in the stimulus model's range, each
    carried neuron's starting potential in ``0..ceiling`` (the whole box: a superset of the reachable
    states).  The sensors' readings ``(windows, W)`` and the carried neurons' ``v(0)`` per window."""
    import random

    from verifier.concrete.batched import domain_size, track_of_codes, window_codes
    from verifier.concrete.stimulus import TickContext, initial_potentials, sensor_inputs

    stimulus, circuit = vehicle.stimulus, vehicle.circuit
    draw = random.Random(seed)
    carried = [n for n in circuit.neurons if n.carry is not None]
    low, high = stimulus.wheels or (0, 0)
    rows: dict[str, list[tuple[int, ...]]] = {s.id: [] for s in circuit.sensors}
    starts: dict[str, list[int]] = {n.id: [] for n in carried}
    for codes in window_codes(stimulus, 0, domain_size(stimulus)):
        track = track_of_codes(stimulus, codes)
        rates: list[str | None] = [None, *stimulus.rates] if track[0][0] is not None else [None]
        context = TickContext(draw.choice(rates), draw.randint(low, high), draw.randint(low, high),
                              tuple(draw.randint(0, n.carry or 0) for n in carried))
        for name, values in sensor_inputs(stimulus, circuit, track, context).items():
            rows[name].append(values)
        for name, value in initial_potentials(circuit, context).items():
            starts[name].append(value)
    return ({name: np.array(values, dtype=np.int64) for name, values in rows.items()},
            {name: np.array(values, dtype=np.int64) for name, values in starts.items()})
