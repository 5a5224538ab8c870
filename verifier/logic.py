"""The wheel logic: evaluating guards and selecting the wheel action (no solver here)."""

from __future__ import annotations

from collections.abc import Iterator, Mapping

from verifier import model as m


def evaluate(expr: m.Expr, values: Mapping[str, bool]) -> bool:
    """The truth of a guard for the given output-neuron values."""
    if isinstance(expr, m.Ref):
        return values[expr.name]
    if isinstance(expr, m.Not):
        return not evaluate(expr.operand, values)
    left = evaluate(expr.left, values)
    right = evaluate(expr.right, values)
    if expr.op == "and":
        return left and right
    if expr.op == "or":
        return left or right
    return left != right


def render(expr: m.Expr) -> str:
    """A guard as text, parenthesised so that it reads back the same."""
    if isinstance(expr, m.Ref):
        return expr.name
    if isinstance(expr, m.Not):
        inner = render(expr.operand)
        return f"not {inner}" if isinstance(expr.operand, (m.Ref, m.Not)) else f"not ({inner})"
    parts = []
    for side in (expr.left, expr.right):
        text = render(side)
        needs = isinstance(side, m.BinOp) and side.op != expr.op
        parts.append(f"({text})" if needs else text)
    return f" {expr.op} ".join(parts)


def references(expr: m.Expr) -> Iterator[str]:
    """Every neuron a guard reads (with repetitions, in reading order)."""
    if isinstance(expr, m.Ref):
        yield expr.name
    elif isinstance(expr, m.Not):
        yield from references(expr.operand)
    else:
        yield from references(expr.left)
        yield from references(expr.right)


def holding_cases(actuation: m.Actuation, values: Mapping[str, bool]) -> tuple[m.Case, ...]:
    """The guarded cases whose guards hold (``otherwise`` is never listed)."""
    return tuple(c for c in actuation.cases if c.guard is not None and evaluate(c.guard, values))


def otherwise_case(actuation: m.Actuation) -> m.Case | None:
    return next((c for c in actuation.cases if c.guard is None), None)


def select(actuation: m.Actuation, values: Mapping[str, bool]) -> tuple[m.Case, ...]:
    """The cases the logic selects: one when it is well defined.

    ``exclusive``: the single holding guard; all of them when several hold (the
    logic is ambiguous there); ``otherwise`` when none holds.  ``ordered``: the
    first holding guard, else ``otherwise``.  Empty when nothing applies.
    """
    holding = holding_cases(actuation, values)
    if holding:
        if actuation.mode is m.ActuationMode.ORDERED:
            return holding[:1]
        return holding
    fallback = otherwise_case(actuation)
    return (fallback,) if fallback is not None else ()


def output_map(outputs: tuple[str, ...], values: tuple[bool, ...]) -> dict[str, bool]:
    return dict(zip(outputs, values))
