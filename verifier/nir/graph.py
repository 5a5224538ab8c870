"""A circuit as a NIR graph, and a NIR graph of the supported node kinds as a circuit.

The mapping (spec/SEMANTICS.md, *NIR*), one node or a fixed pair of nodes per element of the circuit:

* the sensors: one ``nir.Input`` named ``input`` whose component ``k`` is ``circuit.sensors[k]``
  (their ids and kinds in the graph's metadata, ``bvverify_sensors``);
* a neuron ``N``: a ``nir.IF`` named ``neuron_N`` of shape ``(1,)``, ``r = 1``, ``v_threshold`` its
  threshold, ``v_reset = 0``; its id, partition, carry ceiling and position in its metadata;
* a synapse ``S -> T``: a ``nir.Linear`` named ``synapse_S_to_T`` (weight ``[[w]]`` from a neuron, the
  row ``w e_k`` from the input for sensor ``k``), followed, when its delay ``d`` is at least 1, by a
  ``nir.Delay`` named ``delay_S_to_T`` (``delay = [d]``, in steps), into ``neuron_T``;
* the outputs: one ``nir.Output`` named ``output`` of shape ``(K,)``; output ``k`` reaches it through a
  ``nir.Linear`` named ``readout_N`` (the column ``e_k``).  The readout threshold is graph metadata.

What NIR does not express -- the floor at 0, integer potentials, the comparison ``u >= threshold``, the
soft reset, the readout of the final potential, carried state -- is written in the nodes' and the
graph's metadata and returned as warnings by :func:`circuit_graph`, never dropped silently.

:func:`graph_circuit` reads any graph whose nodes are ``Input``, ``Output``, ``IF``, ``Linear``,
``Affine`` (zero bias) and ``Delay``, with populations of any size; the metadata above, where present,
gives ids and kinds, otherwise names are derived from the node names (and said in its warnings).
"""

from __future__ import annotations

import io
import json
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import nir
import numpy as np

from verifier import limits
from verifier import model as m
from verifier.records import record
from verifier.concrete.semantics import compile_circuit
from verifier.text import read_regular

__all__ = ["FORMAT", "Exported", "Imported", "NirError", "SUPPORTED_NODES", "circuit_graph", "graph_bytes",
           "graph_circuit", "read_graph", "unexpressed"]

FORMAT = 1
"""The version of the metadata layout below (graph metadata ``bvverify_format``)."""
SUPPORTED_NODES = ("Input", "Output", "IF", "Linear", "Affine", "Delay")
_ID = re.compile(r"[^\W\d]\w*|\d+")


class NirError(ValueError):
    """A NIR graph that is not a circuit of the supported node kinds (the message says which node and why)."""


@record
class Exported:
    """:func:`circuit_graph`'s result: the graph, and what NIR does not express of the circuit."""

    graph: Any
    """The ``nir.NIRGraph``."""
    warnings: tuple[str, ...]


@record
class Imported:
    """:func:`graph_circuit`'s result: the circuit, and what was assumed in reading the graph."""

    circuit: m.Circuit
    warnings: tuple[str, ...]


def unexpressed(circuit: m.Circuit) -> tuple[str, ...]:
    """What a NIR reading of ``circuit``'s graph misses, one sentence each (spec/SEMANTICS.md, *NIR*)."""
    notes = [
        "NIR's IF resets to v_reset when v > v_threshold; bvverify spikes at u >= threshold and subtracts the threshold "
        "(soft reset: the excess carries over) -- metadata bvverify_spike, bvverify_reset on every neuron",
        "NIR has no floor on the membrane potential; bvverify's never goes below 0 (u = max(0, v + I)) -- metadata "
        "bvverify_floor on every neuron",
        "NIR's quantities are real; bvverify's potentials, weights and thresholds are integers, and time is steps "
        "(dt = 1; every Delay is in steps) -- graph metadata bvverify_time_step",
        f"NIR's Output carries the output neurons' spikes; bvverify reads the final potential v(T) >= {circuit.readout} "
        "(graph metadata bvverify_readout)",
    ]
    carried = [n.id for n in circuit.neurons if n.carry is not None]
    if carried:
        notes.append(f"neurons {', '.join(carried)} carry their potential across control ticks (capped); a NIR graph runs "
                     "from rest: the carried potential must be given as the initial state (metadata bvverify_carry)")
    per_tick = [s.id for s in circuit.sensors if s.per_tick]
    if per_tick:
        notes.append(f"sensors {', '.join(per_tick)} read the tick's context at step 1 only (rate or wheel); NIR sees "
                     "plain input components (graph metadata bvverify_sensors)")
    return tuple(notes)


def _sensor_record(sensor: m.Sensor) -> dict[str, Any]:
    entry: dict[str, Any] = {"id": sensor.id, "kind": sensor.kind.value}
    if sensor.sector is not None:
        entry["sector"] = sensor.sector
    if sensor.rate_level is not None:
        entry["rate_level"] = sensor.rate_level
    if sensor.wheel is not None:
        entry["wheel"] = list(sensor.wheel)
    return entry


def _unique(name: str, taken: Mapping[str, object]) -> str:
    if name not in taken:
        return name
    k = 2
    while f"{name}_{k}" in taken:
        k += 1
    return f"{name}_{k}"


def circuit_graph(circuit: m.Circuit) -> Exported:
    """``circuit`` as a ``nir.NIRGraph`` (the module docstring gives the mapping), with :func:`unexpressed`.

    Raises :class:`ValueError` for a circuit the interpreter refuses (a missing threshold, a delay-0 cycle)
    or one without sensors."""
    compile_circuit(circuit)
    if not circuit.sensors:
        raise ValueError("a circuit without sensors has no NIR input")
    column = {s.id: k for k, s in enumerate(circuit.sensors)}
    nodes: dict[str, Any] = {"input": nir.Input(input_type={"input": np.array([len(circuit.sensors)])})}
    edges: list[tuple[str, str]] = []
    neuron_node: dict[str, str] = {}
    for k, neuron in enumerate(circuit.neurons):
        name = _unique(f"neuron_{neuron.id}", nodes)
        neuron_node[neuron.id] = name
        assert neuron.threshold is not None  # compile_circuit checked it
        nodes[name] = nir.IF(r=np.ones(1), v_threshold=np.array([float(neuron.threshold)]), v_reset=np.zeros(1),
                             metadata={"bvverify_id": neuron.id, "bvverify_order": k,
                                       "bvverify_partition": neuron.partition or "", "bvverify_carry": neuron.carry or 0,
                                       "bvverify_spike": "u >= v_threshold", "bvverify_reset": "subtract v_threshold",
                                       "bvverify_floor": 0})
    for k, synapse in enumerate(circuit.synapses):
        stem = f"{synapse.source}_to_{synapse.target}"
        name = _unique(f"synapse_{stem}", nodes)
        if synapse.source in column:
            weight = np.zeros((1, len(circuit.sensors)))
            weight[0, column[synapse.source]] = synapse.weight
            source = "input"
        else:
            weight = np.array([[float(synapse.weight)]])
            source = neuron_node[synapse.source]
        nodes[name] = nir.Linear(weight=weight, metadata={"bvverify_order": k, "bvverify_source": synapse.source,
                                                          "bvverify_target": synapse.target})
        edges.append((source, name))
        last = name
        if synapse.delay:
            delay = _unique(f"delay_{stem}", nodes)
            nodes[delay] = nir.Delay(delay=np.array([float(synapse.delay)]))
            edges.append((name, delay))
            last = delay
        edges.append((last, neuron_node[synapse.target]))
    nodes["output"] = nir.Output(output_type={"output": np.array([len(circuit.outputs)])})
    for k, output in enumerate(circuit.outputs):
        name = _unique(f"readout_{output}", nodes)
        column_k = np.zeros((len(circuit.outputs), 1))
        column_k[k, 0] = 1.0
        nodes[name] = nir.Linear(weight=column_k, metadata={"bvverify_readout": circuit.readout})
        edges.append((neuron_node[output], name))
        edges.append((name, "output"))
    metadata = {"bvverify_format": FORMAT, "bvverify_readout": circuit.readout, "bvverify_time_step": "1 step",
                "bvverify_sensors": json.dumps([_sensor_record(s) for s in circuit.sensors], separators=(",", ":"))}
    fed = {s.target for s in circuit.synapses}
    feeding = {s.source for s in circuit.synapses} | set(circuit.outputs)
    loose = [n.id for n in circuit.neurons if n.id not in fed or n.id not in feeding]
    # NIR's type inference gives every node without an input an Input and every one without an output an
    # Output of its own; a circuit's loose neurons would gain such nodes, so their graph is left unchecked
    try:
        graph = nir.NIRGraph(nodes=nodes, edges=edges, metadata=metadata, type_check=not loose)
    except ValueError:
        # NIR's type inference cannot start when no input reaches a cycle (a neuron fed only by itself): the graph
        # is left unchecked, as for loose neurons
        graph = nir.NIRGraph(nodes=nodes, edges=edges, metadata=metadata, type_check=False)
    warnings = unexpressed(circuit)
    if loose:
        warnings += (f"neurons {', '.join(loose)} have no synapse in or none out (and are no output): nir.read adds an "
                     "Input or Output node for each unless read with type_check=False",)
    return Exported(graph=graph, warnings=warnings)


def graph_bytes(graph: Any) -> bytes:
    """The graph as the bytes of a ``.nir`` file (``nir.write``, HDF5)."""
    buffer = io.BytesIO()
    nir.write(buffer, graph)
    return buffer.getvalue()


def read_graph(path: str | Path) -> Any:
    """``nir.read`` of the regular file ``path`` (at most :data:`verifier.limits.NIR_BYTES`; never a FIFO or a
    device); :class:`OSError` when it cannot be read, :class:`NirError` when it is no NIR file."""
    data = read_regular(path, limits.NIR_BYTES)
    if len(data) > limits.NIR_BYTES:
        raise NirError(f"the file is larger than the limit of {limits.NIR_BYTES:,} bytes")
    if not data.startswith(b"\x89HDF\r\n\x1a\n"):
        raise NirError("not a NIR file (a NIR graph is an HDF5 file; this one lacks the HDF5 signature)")
    try:
        return nir.read(io.BytesIO(data), type_check=False)  # as written: no Input/Output added (circuit_graph)
    except Exception as error:  # the reader's own failures on a file of another shape: KeyError, AssertionError, ...
        raise NirError(f"not a NIR graph the nir package can read: {type(error).__name__}: {error}") from None


# -- reading ---------------------------------------------------------------------------------------------


def _text(value: Any) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.ndarray) and value.shape == ():
        return _text(value.item())
    return str(value)


def _integer(value: Any, what: str) -> int:
    number = float(np.asarray(value).reshape(-1)[0]) if np.size(value) else math.nan
    if not math.isfinite(number) or number != round(number):
        raise NirError(f"{what} is {number:g}, not an integer")
    return int(round(number))


def _vector(node: Any, field: str) -> np.ndarray:
    value = np.asarray(getattr(node, field), dtype=float)
    return value.reshape(-1) if value.ndim <= 1 else value


@record
class _Path:
    """A source component set, through at most one weight matrix and delays, into a target node."""

    source: str
    target: str
    weight: Any
    """(target size, source size)."""
    delay: Any
    """(target size, source size) delays in steps."""
    order: tuple[int, ...]


def graph_circuit(graph: Any) -> Imported:
    """A circuit from a NIR graph of :data:`SUPPORTED_NODES` (module docstring); :class:`NirError` names the
    node and the reason for anything else.  The warnings name what was assumed (default ids, readout)."""
    if not isinstance(graph, nir.NIRGraph):
        raise NirError(f"the file holds a {type(graph).__name__}, not a NIR graph")
    warnings: list[str] = []
    nodes: dict[str, Any] = dict(graph.nodes)
    for name, node in nodes.items():
        kind = type(node).__name__
        if kind not in SUPPORTED_NODES:
            why = {"LIF": "a leak (tau)", "CubaLIF": "a leak and a synaptic current", "LI": "a leak", "CubaLI": "a leak",
                   "I": "no threshold", "NIRGraph": "a nested graph"}.get(kind, "no discrete-time circuit element")
            raise NirError(f"node {name!r}: {kind} is not supported ({why}; supported: {', '.join(SUPPORTED_NODES)})")
    inputs = [k for k, v in nodes.items() if isinstance(v, nir.Input)]
    outputs = [k for k, v in nodes.items() if isinstance(v, nir.Output)]
    if len(inputs) != 1 or len(outputs) != 1:
        raise NirError(f"the graph has {len(inputs)} Input and {len(outputs)} Output nodes; a circuit needs one of each "
                       "(the sensors as one vector, the outputs as one vector)")
    metadata = {k: v for k, v in (graph.metadata or {}).items()}
    sensors = _sensors(nodes[inputs[0]], inputs[0], metadata, warnings)
    neurons, components = _neurons(nodes, warnings)
    incoming: dict[str, list[str]] = {k: [] for k in nodes}
    outgoing: dict[str, list[str]] = {k: [] for k in nodes}
    for source, target in graph.edges:
        if source not in nodes or target not in nodes:
            raise NirError(f"edge {source!r} -> {target!r} names a node the graph does not have")
        incoming[target].append(source)
        outgoing[source].append(target)
    paths = _paths(nodes, incoming, outgoing, inputs[0])
    sensor_ids = [s.id for s in sensors]
    synapses: list[tuple[tuple[int, ...], m.Synapse]] = []
    output_slots: dict[int, str] = {}
    for path in paths:
        source_ids = sensor_ids if path.source == inputs[0] else components[path.source]
        if isinstance(nodes[path.target], nir.Output):
            size = _integer(np.asarray(nodes[path.target].output_type["output"]).reshape(-1)[0], f"node {path.target!r}'s size")
            if path.weight.shape != (size, len(source_ids)):
                raise NirError(f"the path {path.source!r} -> {path.target!r} has weights of shape {path.weight.shape}, "
                               f"expected {(size, len(source_ids))}")
            if path.source == inputs[0]:
                if np.any(path.weight):
                    raise NirError("the Input reaches the Output directly; only neurons can be outputs")
                continue
            for i, j in zip(*np.nonzero(path.weight)):
                slot = int(i)
                if slot in output_slots and output_slots[slot] != source_ids[j]:
                    raise NirError(f"output component {slot} is fed by both {output_slots[slot]} and {source_ids[j]}")
                output_slots[slot] = source_ids[j]
            continue
        target_ids = components[path.target]
        if path.weight.shape != (len(target_ids), len(source_ids)):
            raise NirError(f"the path {path.source!r} -> {path.target!r} has weights of shape {path.weight.shape}, "
                           f"expected {(len(target_ids), len(source_ids))}")
        for i, j in zip(*np.nonzero(path.weight)):
            where = f"the weight from {source_ids[j]} to {target_ids[i]} (path {path.source!r} -> {path.target!r})"
            weight = _integer(path.weight[i, j], where)
            delay = _integer(path.delay[i, j], f"the delay from {source_ids[j]} to {target_ids[i]}")
            if not 1 <= abs(weight) <= limits.WEIGHT:
                raise NirError(f"{where} is {weight}; a synapse's weight is 1..{limits.WEIGHT} in size")
            if not 0 <= delay <= limits.DELAY:
                raise NirError(f"the delay from {source_ids[j]} to {target_ids[i]} is {delay} steps; a delay is "
                               f"0..{limits.DELAY}")
            pair = (source_ids[j], target_ids[i])  # two paths for one pair are parallel synapses (they add up)
            kind = m.SynapseKind.EXCITATORY if weight > 0 else m.SynapseKind.INHIBITORY
            synapses.append(((*path.order, int(i), int(j)), m.Synapse(pair[0], pair[1], kind, abs(weight), delay)))
    size = _integer(np.asarray(nodes[outputs[0]].output_type["output"]).reshape(-1)[0], "the Output's size")
    missing = [k for k in range(size) if k not in output_slots]
    if missing:
        raise NirError(f"output components {', '.join(map(str, missing))} are fed by no neuron")
    readout = metadata.get("bvverify_readout")
    if readout is None:
        readout_value = 1
        warnings.append("no bvverify_readout in the graph's metadata: readout >= 1 (the default) assumed")
    else:
        readout_value = _integer(readout, "the graph's bvverify_readout")
    synapses.sort(key=lambda item: item[0])
    circuit = m.Circuit(sensors=tuple(sensors), neurons=tuple(neurons), synapses=tuple(s for _, s in synapses),
                        outputs=tuple(output_slots[k] for k in range(size)), readout=readout_value)
    try:
        compile_circuit(circuit)
    except ValueError as error:
        raise NirError(f"the graph is no valid circuit: {error}") from None
    return Imported(circuit=circuit, warnings=tuple(warnings))


def _check_id(name: str, where: str) -> str:
    if not _ID.fullmatch(name):
        raise NirError(f"{where}: {name!r} is no bvverify name (a letter or '_' and then letters, digits, '_'; or digits)")
    return name


def _sensors(node: Any, name: str, metadata: Mapping[str, Any], warnings: list[str]) -> list[m.Sensor]:
    shape = np.asarray(node.input_type["input"]).reshape(-1)
    if len(shape) != 1:
        raise NirError(f"node {name!r}: the Input has shape {tuple(int(x) for x in shape)}; a circuit's sensors are one vector")
    count = int(shape[0])
    if "bvverify_sensors" not in metadata:
        warnings.append(f"no bvverify_sensors in the graph's metadata: the {count} input components are range sensors "
                        f"{name}_0 .. {name}_{count - 1}")
        return [m.Sensor(_check_id(f"{name}_{k}", "a sensor"), m.SensorKind.RANGE, None) for k in range(count)]
    try:
        entries = json.loads(_text(metadata["bvverify_sensors"]))
        sensors = []
        for entry in entries:
            kind = m.SensorKind(entry["kind"])
            wheel = tuple(entry["wheel"]) if "wheel" in entry else None
            if (kind is m.SensorKind.BEARING) != ("sector" in entry) or (kind is m.SensorKind.RATE) != ("rate_level" in entry) \
                    or (kind is m.SensorKind.WHEEL) != (wheel is not None and len(wheel) == 2):
                raise ValueError(f"sensor {entry['id']!r} of kind {kind.value} with fields {sorted(entry)}")
            sensors.append(m.Sensor(_check_id(str(entry["id"]), "a sensor"), kind, entry.get("sector"),
                                    rate_level=entry.get("rate_level"), wheel=wheel))  # type: ignore[arg-type]
    except (ValueError, KeyError, TypeError) as error:
        raise NirError(f"the graph's bvverify_sensors is not a list of sensors: {error}") from None
    if len(sensors) != count:
        raise NirError(f"the graph's bvverify_sensors lists {len(sensors)} sensors for an Input of {count} components")
    return sensors


def _neurons(nodes: Mapping[str, Any], warnings: list[str]) -> tuple[list[m.Neuron], dict[str, list[str]]]:
    found: list[tuple[tuple[int, str, int], m.Neuron]] = []
    components: dict[str, list[str]] = {}
    unnamed = []
    for name, node in nodes.items():
        if not isinstance(node, nir.IF):
            continue
        r, threshold, reset = (_vector(node, f) for f in ("r", "v_threshold", "v_reset"))
        if threshold.ndim != 1:
            raise NirError(f"node {name!r}: an IF population of shape {threshold.shape}; populations are vectors")
        if np.any(r != 1):
            raise NirError(f"node {name!r}: r = {r.tolist()}; a circuit's neuron integrates its input unscaled (r = 1)")
        if np.any(reset != 0):
            raise NirError(f"node {name!r}: v_reset = {reset.tolist()}; a circuit's neuron subtracts its threshold "
                           "(the continuous-time IF with v_reset = 0)")
        meta = dict(node.metadata or {})
        ids = []
        for k in range(len(threshold)):
            if len(threshold) == 1 and "bvverify_id" in meta:
                neuron_id = _text(meta["bvverify_id"])
            else:
                neuron_id = name.removeprefix("neuron_") if len(threshold) == 1 else f"{name}_{k}"
                unnamed.append(neuron_id)
            _check_id(neuron_id, f"node {name!r}")
            value = _integer(threshold[k], f"node {name!r}: v_threshold")
            if not 1 <= value <= limits.THRESHOLD:
                raise NirError(f"node {name!r}: v_threshold {value}; a threshold is 1..{limits.THRESHOLD}")
            partition = _text(meta.get("bvverify_partition", "")) or None
            carry = _integer(meta.get("bvverify_carry", 0), f"node {name!r}: bvverify_carry") or None
            order = _integer(meta["bvverify_order"], f"node {name!r}: bvverify_order") if "bvverify_order" in meta else -1
            found.append(((order, name, k), m.Neuron(neuron_id, partition, value, carry=carry)))
            ids.append(neuron_id)
        components[name] = ids
    if unnamed:
        warnings.append(f"neurons named after their nodes (no bvverify_id metadata): {', '.join(unnamed)}")
    found.sort(key=lambda item: item[0])
    neurons = [n for _, n in found]
    seen: set[str] = set()
    for neuron in neurons:
        if neuron.id in seen:
            raise NirError(f"two neurons are named {neuron.id!r}")
        seen.add(neuron.id)
    return neurons, components


def _paths(nodes: Mapping[str, Any], incoming: Mapping[str, Sequence[str]], outgoing: Mapping[str, Sequence[str]],
           input_name: str) -> list[_Path]:
    """Every chain from the Input or an IF node, through Linear / Affine / Delay nodes, into an IF or the Output."""
    paths: list[_Path] = []

    def walk(source: str, node_name: str, weight: np.ndarray | None, pre: np.ndarray, post: np.ndarray | None,
             seen: tuple[str, ...]) -> None:
        node = nodes[node_name]
        if isinstance(node, nir.IF | nir.Output):
            size = len(pre)
            matrix = np.eye(size) if weight is None else weight
            delays = pre[None, :] + (np.zeros(matrix.shape[0]) if post is None else post)[:, None]
            order = tuple(_integer(nodes[n].metadata.get("bvverify_order", -1), f"node {n!r}: bvverify_order")
                          for n in seen if isinstance(nodes[n], nir.Linear | nir.Affine)) or (-1,)
            paths.append(_Path(source=source, target=node_name, weight=matrix, delay=delays, order=(*order, len(paths))))
            return
        if node_name in seen:
            raise NirError(f"node {node_name!r} lies on a loop of Linear / Delay nodes with no neuron on it")
        if len(incoming[node_name]) != 1:
            raise NirError(f"node {node_name!r} ({type(node).__name__}) has {len(incoming[node_name])} inputs; "
                           "inputs may add up only at a neuron or the Output")
        if isinstance(node, nir.Linear | nir.Affine):
            if weight is not None:
                raise NirError(f"node {node_name!r}: a second weight matrix on one path (after {seen[-1]!r}); "
                               "a synapse has one weight")
            matrix = np.asarray(node.weight, dtype=float)
            if matrix.ndim != 2:
                raise NirError(f"node {node_name!r}: weights of shape {matrix.shape}; a synapse layer is a matrix")
            if isinstance(node, nir.Affine) and np.any(np.asarray(node.bias, dtype=float) != 0):
                raise NirError(f"node {node_name!r}: a nonzero bias is a constant current, which a circuit does not have")
            if matrix.shape[1] != len(pre):
                raise NirError(f"node {node_name!r}: weights for {matrix.shape[1]} inputs on a path of {len(pre)}")
            nxt_weight, nxt_pre, nxt_post = matrix, pre, np.zeros(matrix.shape[0]) if post is None else post
        else:  # Delay
            delay = np.asarray(node.delay, dtype=float).reshape(-1)
            if weight is None:
                if len(delay) != len(pre):
                    raise NirError(f"node {node_name!r}: {len(delay)} delays on a path of {len(pre)} components")
                nxt_weight, nxt_pre, nxt_post = None, pre + delay, post
            else:
                current = np.zeros(weight.shape[0]) if post is None else post
                if len(delay) != len(current):
                    raise NirError(f"node {node_name!r}: {len(delay)} delays on a path of {len(current)} components")
                nxt_weight, nxt_pre, nxt_post = weight, pre, current + delay
        for target in outgoing[node_name]:
            walk(source, target, nxt_weight, nxt_pre, nxt_post, (*seen, node_name))

    for name, node in nodes.items():
        if name == input_name:
            size = int(np.asarray(node.output_type["output"]).reshape(-1)[0])
        elif isinstance(node, nir.IF):
            size = len(_vector(node, "v_threshold"))
        else:
            continue
        for target in outgoing[name]:
            walk(name, target, None, np.zeros(size), None, ())
    for name, node in nodes.items():
        if isinstance(node, nir.Linear | nir.Affine | nir.Delay) and not incoming[name]:
            raise NirError(f"node {name!r} ({type(node).__name__}) has no input")
    return paths
