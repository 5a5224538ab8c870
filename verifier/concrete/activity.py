"""Activity figures of one concrete run (spec/SEMANTICS.md, *Activity bounds*): the reference
definition of what a ``bounds`` limit measures; :mod:`verifier.smt.activity` states the same as z3
terms, and every witness z3 finds is replayed here to the figure it claims.

* ``spikes-per-step``: the largest number of neurons spiking at one step;
* ``rate``: the largest number of spikes one neuron fires over the run;
* ``potential``: the largest total potential at one step, the sum over every neuron of ``u_i(t)``
  (before the spike test; the residual ``v_i(t)`` never exceeds it).
"""

from __future__ import annotations


from verifier.model import Quantity
from verifier.concrete.semantics import Run
from verifier.records import record

__all__ = ["Figure", "figure", "figures"]


@record
class Figure:
    """The value of one quantity on one run, and where it is reached first: ``step`` (1-based) for the
    per-step quantities, ``neuron`` for ``rate``."""

    quantity: Quantity
    value: int
    step: int | None = None
    neuron: str | None = None

    def where(self) -> str:
        """``at step 5`` or ``by neuron 2``."""
        return f"by neuron {self.neuron}" if self.neuron is not None else f"at step {self.step}"


def figure(run: Run, quantity: Quantity) -> Figure:
    """The value of ``quantity`` on ``run`` (0 on a run without neurons or steps)."""
    neurons = list(run.spikes)
    if quantity is Quantity.RATE:
        best = Figure(quantity, 0, neuron=neurons[0] if neurons else None)
        for name in neurons:
            count = sum(run.spikes[name])
            if count > best.value:
                best = Figure(quantity, count, neuron=name)
        return best
    best = Figure(quantity, 0, step=1 if run.window else None)
    for k in range(run.window):
        if quantity is Quantity.SPIKES_PER_STEP:
            value = sum(1 for name in neurons if run.spikes[name][k])
        else:
            value = sum(run.potentials[name][k] for name in neurons)
        if value > best.value:
            best = Figure(quantity, value, step=k + 1)
    return best


def figures(run: Run) -> dict[Quantity, Figure]:
    """Every quantity's figure on ``run``."""
    return {q: figure(run, q) for q in Quantity}
