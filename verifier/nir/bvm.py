"""A circuit as the text of a ``.bvm`` model file (spec/README.md, *circuit*): what ``bvverify import-nir``
writes, and what a spec imports in place of its own ``circuit`` block."""

from __future__ import annotations

from collections.abc import Sequence

from verifier import model as m
from verifier.notation import synapse_lines

__all__ = ["circuit_text"]


def _sensor_line(sensor: m.Sensor) -> str:
    if sensor.kind is m.SensorKind.BEARING:
        return f"  sensor {sensor.id} bearing {sensor.sector}"
    if sensor.kind is m.SensorKind.RATE:
        return f"  sensor {sensor.id} rate {sensor.rate_level}"
    if sensor.kind is m.SensorKind.WHEEL:
        assert sensor.wheel is not None
        return f"  sensor {sensor.id} wheel {sensor.wheel[0]} {sensor.wheel[1]}"
    return f"  sensor {sensor.id} range"


def circuit_text(circuit: m.Circuit, header: Sequence[str] = ()) -> str:
    """One ``circuit { ... }`` block declaring every sensor, neuron (partition, threshold, carry), synapse,
    output and the readout, in the circuit's own order; ``header`` lines come first as comments."""
    lines = [f"# {line}".rstrip() for line in header]
    lines.append("circuit {")
    lines.extend(_sensor_line(s) for s in circuit.sensors)
    lines.append("")
    for neuron in circuit.neurons:
        place = f" in {neuron.partition}" if neuron.partition else ""
        carry = f" carry {neuron.carry}" if neuron.carry is not None else ""
        lines.append(f"  neuron {neuron.id}{place} threshold {neuron.threshold}{carry}")
    lines.append("")
    lines.extend(synapse_lines(circuit.synapses))
    lines.append("")
    if circuit.outputs:
        lines.append(f"  output {', '.join(circuit.outputs)}")
    lines.append(f"  readout >= {circuit.readout}")
    lines.append("}")
    return "\n".join(lines) + "\n"
