"""The carried states a circuit can reach (spec/SEMANTICS.md, *Carried state*), by z3.

A carried neuron starts each control tick's window with its potential at the end of the previous
window, capped at its ceiling (the first tick starts at 0).  The *carried state* is the vector of those
potentials, in ``circuit.neurons`` order.  The reachable states are the least fixpoint of

    R_0 = {0},   R_{k+1} = R_k  U  { cap(final(s, w)) : s in R_k, w a window of the input domain }

where a window ranges over every track and every tick context the stimulus model allows
(:func:`verifier.smt.domain.domain_steps`): a superset of the windows any closed loop produces, so every
state a closed loop reaches is in the fixpoint.  The space is finite (each potential lies in
``0..ceiling``), so the iteration ends; it runs breadth first, each layer's successors not yet seen
found by one z3 query per new state (every state found is blocked for good: about one query per
reachable state, 16 s for the follower's 432, against 79 s state by state).  When the fixpoint would
exceed :data:`verifier.limits.CARRIED_STATES` states or a query reaches its time limit, the result is
every state up to the ceilings (an over-approximation, still sound for claims over every reachable
state) and says so.
"""

from __future__ import annotations

import itertools

import z3

from verifier import limits
from verifier.model import Stimulus
from verifier.records import record
from verifier.concrete.semantics import CompiledCircuit
from verifier.smt.domain import carried_vars, domain_constraints
from verifier.smt.encode import encode_circuit, symbolic_inputs

__all__ = ["CarriedStates", "reachable_carried"]

PREFIX = "reach!"


@record
class CarriedStates:
    """The carried states obligations quantify over."""

    neurons: tuple[str, ...]
    """The carried neurons, in ``circuit.neurons`` order."""
    states: tuple[tuple[int, ...], ...]
    """Sorted; ``((),)`` when nothing is carried."""
    exact: bool
    """True: the reachable states exactly; False: every state up to the ceilings (see :attr:`reason`)."""
    reason: str = ""

    def describe(self) -> str:
        """One sentence for messages: how many states and how they were obtained."""
        if not self.neurons:
            return "no carried neuron"
        if self.exact:
            return f"{len(self.states)} reachable carried state(s) of {', '.join(self.neurons)} (fixpoint)"
        return f"all {len(self.states)} carried states up to the ceilings ({self.reason}; an over-approximation)"


def _box(ceilings: tuple[int, ...]) -> tuple[tuple[int, ...], ...]:
    return tuple(itertools.product(*(range(c + 1) for c in ceilings)))


def reachable_carried(compiled: CompiledCircuit, stimulus: Stimulus, ctx: z3.Context, timeout_ms: int = 60_000,
                      seed: int = 0) -> CarriedStates:
    """The fixpoint above for ``compiled`` over ``stimulus``'s input domain."""
    circuit = compiled.circuit
    carried = [(n.id, n.carry) for n in circuit.neurons if n.carry is not None]
    if not carried:
        return CarriedStates((), ((),), True)
    names = tuple(name for name, _ in carried)
    ceilings = tuple(int(c) for _, c in carried if c is not None)
    window = stimulus.window
    inputs = symbolic_inputs(circuit, window, ctx, PREFIX)
    domain, _ = domain_constraints(stimulus, circuit, inputs, ctx, PREFIX)
    initial = carried_vars(circuit, ctx, PREFIX)
    encoding = encode_circuit(compiled, window, inputs, ctx, initial=initial)
    nxt = [z3.If(encoding.final[name] > ceiling, z3.IntVal(ceiling, ctx), encoding.final[name])
           for name, ceiling in zip(names, ceilings)]
    solver = z3.SolverFor("QF_LIA", ctx=ctx)  # linear integer arithmetic: 1.6x faster than the default here
    solver.set("timeout", max(1, timeout_ms))
    solver.set("random_seed", seed)
    solver.add(*domain)
    start = tuple(0 for _ in names)
    seen = {start}
    frontier = [start]

    def block(state: tuple[int, ...]) -> None:  # a state found is never asked for again
        solver.add(z3.Or(*(term != z3.IntVal(v, ctx) for term, v in zip(nxt, state))))

    block(start)
    while frontier:  # breadth first: one scope per layer, its successors not yet seen one query each
        solver.push()
        solver.add(z3.Or(*[z3.And(*[initial[name] == z3.IntVal(v, ctx) for name, v in zip(names, state)])
                           for state in frontier]))
        layer: list[tuple[int, ...]] = []
        while True:
            answer = solver.check()
            if answer == z3.unknown:
                why = (solver.reason_unknown() or "unknown").splitlines()[0][:120]
                reason = f"a reachability query returned unknown ({why})"
                return CarriedStates(names, _box(ceilings), False, reason)
            if answer == z3.unsat:
                break
            model = solver.model()
            found = tuple(int(model.eval(term, model_completion=True).as_long()) for term in nxt)
            seen.add(found)
            layer.append(found)
            block(found)  # within the layer's scope; blocked again for good after the pop below
            if len(seen) > limits.CARRIED_STATES:
                reason = f"more than {limits.CARRIED_STATES:,} reachable states"
                return CarriedStates(names, _box(ceilings), False, reason)
        solver.pop()
        for state in layer:  # the blocks made inside the scope were popped with it
            block(state)
        frontier = layer
    return CarriedStates(names, tuple(sorted(seen)), True)
