"""The part of a circuit its outputs read: what a question about the outputs alone needs to run or encode."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

from verifier.model import Circuit

__all__ = ["neuron_cone", "output_cone"]


def output_cone(circuit: Circuit) -> Circuit:
    """``circuit`` restricted to the neurons an output reads, directly or through others (at any delay), with
    their synapses and every sensor: the outputs' potentials at every step are those of the whole circuit (a
    neuron's potential depends only on its sources', spec/SEMANTICS.md).  ``circuit`` itself when that is every
    neuron (the Opportunist circuits).  At N = 10,000, W = 4 the outputs read 484 neurons (issue 30)."""
    return neuron_cone(circuit, circuit.outputs)


def neuron_cone(circuit: Circuit, roots: Iterable[str]) -> Circuit:
    """:func:`output_cone` for the neurons ``roots`` (the follower's carried cells read 64 of its 106 neurons)."""
    neurons = {n.id for n in circuit.neurons}
    sources: dict[str, list[str]] = {}
    for synapse in circuit.synapses:
        sources.setdefault(synapse.target, []).append(synapse.source)
    cone = {o for o in roots if o in neurons}
    todo = list(cone)
    while todo:
        for source in sources.get(todo.pop(), ()):
            if source in neurons and source not in cone:
                cone.add(source)
                todo.append(source)
    if len(cone) == len(circuit.neurons):
        return circuit
    return dataclasses.replace(circuit, neurons=tuple(n for n in circuit.neurons if n.id in cone),
                               synapses=tuple(s for s in circuit.synapses if s.target in cone))
