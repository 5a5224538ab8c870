"""The carried states a circuit can reach (spec/SEMANTICS.md, *Carried state*), by z3.

A carried neuron starts each control tick's window with its potential at the end of the previous
window, capped at its ceiling (the first tick starts at 0).  The *carried state* is the vector of those
potentials, in ``circuit.neurons`` order.  The reachable states are the least fixpoint of

    R_0 = {0},   R_{k+1} = R_k  U  { cap(final(s, w)) : s in R_k, w a window of the input domain }

where a window ranges over every track and every tick context the stimulus model allows
(:func:`verifier.smt.domain.domain_steps`): a superset of the windows any closed loop produces, so every
state a closed loop reaches is in the fixpoint.  The space is finite (each potential lies in
``0..ceiling``), so the iteration ends.

It is computed as *guess, then prove*.  The guess: a breadth-first exploration from the start state over
sampled windows, run many at once by the batched engine (:mod:`verifier.concrete.successors`); every state
it finds is reached (the interpreter confirms each on the window that reached it), so the guess holds no
state the fixpoint lacks.  The proof: one z3 query asks for a state found and a window of the whole domain
whose successor was not found.  Unsat proves the states found closed under every window, hence the least
fixpoint exactly; sat gives a new reachable state, the exploration goes on from it, and the query is asked
again.  The sample decides only how many queries the proof takes (the follower: 432 states, all found by
the guess, one query; before, one query per state took 16 s), never what is proved.  When the fixpoint
would exceed :data:`verifier.limits.CARRIED_STATES` states or a query reaches its time limit, the result
is every state up to the ceilings (an over-approximation, still sound for claims over every reachable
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
from verifier.smt.encode import StateLiterals, disjunction, encode_circuit, symbolic_inputs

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
    from verifier.concrete.batched import MAX_WORK  # numpy: only for a circuit that carries state
    from verifier.concrete.successors import CarriedExplorer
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
    # the next state in fresh variables: the tests of membership below are small to build
    after = [z3.Int(f"{PREFIX}next!{name}", ctx) for name in names]
    solver.add(*[a == term for a, term in zip(after, nxt)])
    now = [initial[name] for name in names]
    solver.add(*[z3.And(t >= 0, t <= z3.IntVal(c, ctx)) for t, c in zip(now, ceilings)])  # within the ceilings
    now_is, after_is = StateLiterals(ctx, now), StateLiterals(ctx, after)  # a state: one literal per neuron

    members: list[z3.BoolRef] = []  # members[k]: the current state is the k-th state found
    start = tuple(0 for _ in names)
    # the guesses' budget, in windows: about a minute of numpy (verifier.concrete.batched.MAX_WORK) however large
    # the circuit; past it each state left is found by a query of its own
    explorer = CarriedExplorer(compiled, stimulus, seed,
                               MAX_WORK // max(1, window * (len(circuit.neurons) + len(circuit.synapses))))
    news = [start]
    while True:
        # guess: every state the sampled windows reach from the new ones (each reached, none assumed)
        found = explorer.explore(news, limits.CARRIED_STATES + 1 - len(explorer.seen))
        if len(explorer.seen) > limits.CARRIED_STATES:
            reason = f"more than {limits.CARRIED_STATES:,} reachable states"
            return CarriedStates(names, _box(ceilings), False, reason)
        for state in sorted(found):
            member = z3.Bool(f"{PREFIX}member!{len(members)}", ctx)
            members.append(member)
            solver.add(z3.Implies(member, now_is.equals(state)))
            solver.add(z3.Not(after_is.equals(state)))  # for good: the states found only grow
        # prove: no window of the domain leads from a state found to one not found (else that one is new)
        solver.push()
        solver.add(disjunction(ctx, members))
        answer = solver.check()
        if answer == z3.unknown:
            why = (solver.reason_unknown() or "unknown").splitlines()[0][:120]
            reason = f"a reachability query returned unknown ({why})"
            return CarriedStates(names, _box(ceilings), False, reason)
        if answer == z3.unsat:
            return CarriedStates(names, tuple(sorted(explorer.seen)), True)
        model = solver.model()
        solver.pop()
        news = [tuple(int(model.eval(a, model_completion=True).as_long()) for a in after)]
