"""The least model of a query in a fixed total order, found by construction, not by what one search returned.

An order is given as *costs*, then *choices*.  A cost is a weighted sum of Boolean literals, to be made as
small as possible; it is minimised by descent (a model with cost ``c``, then ``cost <= c - 1`` asked until
unsat) and then held at its minimum.  A choice is a term with its values in order of preference; choices are
fixed one after another, each to the most preferred value it can take given the costs at their minimum and
the choices fixed before it: with the current model's value ``v``, ``term`` is asked (inside push/pop) to be
one of the values preferred to ``v``; sat gives a better model, unsat fixes ``term = v``.

Every answer is a yes or no about the set of models, so the model reached is the least one in the order
whatever route the solver takes (its options, seeds, the order of the assertions): it is unique when the
choices determine the model's values of interest.  A solver ``unknown`` stops the search, and the result says
so; it is never taken as an answer.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import z3

__all__ = ["Choice", "Cost", "Least", "least_model"]


@dataclass(frozen=True, slots=True)
class Cost:
    """``sum(weight for literal, weight in terms if literal)``, to be minimised; ``label`` names it in progress lines."""

    label: str
    terms: tuple[tuple[z3.BoolRef, int], ...]

    def value(self, model: z3.ModelRef) -> int:
        """The cost of ``model``."""
        return sum(weight for literal, weight in self.terms if z3.is_true(model.eval(literal, model_completion=True)))


@dataclass(frozen=True, slots=True)
class Choice:
    """``term`` (a bit-vector or Boolean term) with its possible values, most preferred first."""

    term: z3.ExprRef
    preferred: tuple[z3.ExprRef, ...]


@dataclass(frozen=True, slots=True)
class Least:
    """How the search ended: ``status`` sat (``model`` is the least model, ``costs`` its costs), unsat (the query
    has no model) or unknown (``reason`` says why); ``queries`` counts the checks made."""

    status: z3.CheckSatResult
    model: z3.ModelRef | None
    costs: tuple[int, ...]
    queries: int
    reason: str = ""


def least_model(solver: z3.Solver, costs: Sequence[Cost], choices: Sequence[Choice],
                progress: Callable[[str], None] = lambda text: None, model: z3.ModelRef | None = None) -> Least:
    """The least model of ``solver``'s assertions: each cost minimised in turn, then each choice fixed in turn
    (module docstring).  What is fixed stays asserted in ``solver``, so a later call continues from there
    (pass its ``model`` to save the first check).  ``progress`` is told each cost bound tried."""
    queries = 0

    def check() -> z3.CheckSatResult:
        nonlocal queries
        queries += 1
        return solver.check()

    def stopped(why: str) -> Least:
        return Least(z3.unknown, None, (), queries, why or solver.reason_unknown() or "solver returned unknown")

    if model is None:
        status = check()
        if status != z3.sat:
            return Least(status, None, (), queries, solver.reason_unknown() if status == z3.unknown else "")
        model = solver.model()
    reached: list[int] = []
    for cost in costs:
        best = cost.value(model)
        while best > 0:
            progress(f"{cost.label} <= {best - 1}?")
            solver.push()
            solver.add(z3.PbLe(list(cost.terms), best - 1))
            status = check()
            if status == z3.sat:
                model = solver.model()
                solver.pop()
                best = cost.value(model)
                continue
            solver.pop()
            if status == z3.unknown:
                return stopped("")
            break
        progress(f"{cost.label} = {best}: the least")
        if cost.terms:  # (no terms: the cost is 0 whatever the model)
            solver.add(z3.PbLe(list(cost.terms), best))
        reached.append(best)
    for choice in choices:
        while True:
            now = model.eval(choice.term, model_completion=True)
            rank = _rank(choice, now)
            if rank == 0:
                solver.add(choice.term == choice.preferred[0])
                break
            solver.push()
            solver.add(z3.Or(*[choice.term == value for value in choice.preferred[:rank]]))
            status = check()
            if status == z3.sat:
                model = solver.model()
                solver.pop()
                continue
            solver.pop()
            if status == z3.unknown:
                return stopped("")
            solver.add(choice.term == now)
            break
    return Least(z3.sat, model, tuple(reached), queries)


def _rank(choice: Choice, value: z3.ExprRef) -> int:
    """The place of ``value`` (a model's value of ``choice.term``) in ``choice.preferred``."""
    for rank, preferred in enumerate(choice.preferred):
        if z3.is_true(z3.simplify(preferred == value)):
            return rank
    raise ValueError(f"{choice.term} = {value} is not among its values {choice.preferred}")
