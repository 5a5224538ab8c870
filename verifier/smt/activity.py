"""The activity quantities of :mod:`verifier.concrete.activity` as z3 terms over an unrolled circuit.

``reaches(encoding, quantity, b)`` holds exactly when the run's figure for ``quantity`` is at
least ``b``; :func:`a_priori_maximum` is an upper limit on every figure that needs no solver.
"""

from __future__ import annotations

import z3

from verifier.model import Circuit, Quantity, SensorKind
from verifier.smt.encode import Encoding

__all__ = ["a_priori_maximum", "figure_term", "reaches"]


def _count(terms: list[z3.BoolRef], ctx: z3.Context) -> z3.ArithRef:
    one, zero = z3.IntVal(1, ctx), z3.IntVal(0, ctx)
    return z3.Sum([z3.If(t, one, zero) for t in terms]) if terms else zero


def figure_term(encoding: Encoding, circuit: Circuit, quantity: Quantity, ctx: z3.Context) -> list[z3.ArithRef]:
    """One term per step (``spikes-per-step``, ``potential``) or per neuron (``rate``); the figure is
    their maximum."""
    neurons = [n.id for n in circuit.neurons]
    steps = range(1, encoding.window + 1)
    if quantity is Quantity.RATE:
        return [_count([encoding.spikes[(n, t)] for t in steps], ctx) for n in neurons]
    if quantity is Quantity.SPIKES_PER_STEP:
        return [_count([encoding.spikes[(n, t)] for n in neurons], ctx) for t in steps]
    zero = z3.IntVal(0, ctx)
    return [z3.Sum([encoding.potentials[(n, t)] for n in neurons]) if neurons else zero for t in steps]


def reaches(encoding: Encoding, circuit: Circuit, quantity: Quantity, at_least: int, ctx: z3.Context) -> z3.BoolRef:
    """The run's figure for ``quantity`` is ``>= at_least``."""
    level = z3.IntVal(at_least, ctx)
    terms = figure_term(encoding, circuit, quantity, ctx)
    return z3.Or([t >= level for t in terms]) if terms else z3.BoolVal(at_least <= 0, ctx)


def a_priori_maximum(circuit: Circuit, quantity: Quantity, steps: int, max_intensity: int) -> int:
    """An upper limit on the figure over every input with intensities ``<= max_intensity``, from the
    rules alone: a neuron spikes at most once per step, and ``u_i(t) <= t * E_i`` where ``E_i`` is
    the sum of its excitatory weights times the largest signal each can carry."""
    if quantity is Quantity.SPIKES_PER_STEP:
        return len(circuit.neurons)
    if quantity is Quantity.RATE:
        return steps
    sensors = {s.id for s in circuit.sensors if s.kind in (SensorKind.BEARING, SensorKind.RANGE)}
    drive = sum(s.weight * (max_intensity if s.source in sensors else 1) for s in circuit.synapses if s.weight > 0)
    return steps * drive
