"""The wheel logic: evaluating guards and selecting the wheel action (no solver here)."""

from __future__ import annotations

import functools
from collections import OrderedDict
from collections.abc import Callable, Iterator, Mapping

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


def _source(expr: m.Expr) -> str:
    """``expr`` as a Python expression over the mapping ``v`` (names quoted by ``repr``, so no name is code)."""
    if isinstance(expr, m.Ref):
        return f"v[{expr.name!r}]"
    if isinstance(expr, m.Not):
        return f"(not {_source(expr.operand)})"
    op = {"and": "and", "or": "or"}.get(expr.op, "!=")  # xor of two Booleans
    return f"({_source(expr.left)} {op} {_source(expr.right)})"


Test = Callable[[Mapping[str, bool]], bool]
_COMPILED: OrderedDict[int, tuple[m.Actuation, tuple[tuple[m.Case, Test], ...]]] = OrderedDict()
_COMPILED_KEPT = 64


def _guard_tests(actuation: m.Actuation) -> tuple[tuple[m.Case, Test], ...]:
    """Each guarded case with its guard compiled to Python bytecode, once per actuation (the closed loop
    evaluates the same guards on every tick: the tree walk of :func:`evaluate` was most of a tick's cost).
    A guard Python cannot compile (nesting beyond its parser's limit) is evaluated by :func:`evaluate`."""
    entry = _COMPILED.get(id(actuation))
    if entry is not None and entry[0] is actuation:
        _COMPILED.move_to_end(id(actuation))
        return entry[1]
    tests: list[tuple[m.Case, Test]] = []
    for case in actuation.cases:
        guard = case.guard
        if guard is None:
            continue
        try:
            test: Test = eval(f"lambda v: {_source(guard)}", {"__builtins__": {}})  # noqa: S307 -- names are repr()-quoted
        except (RecursionError, SyntaxError, MemoryError, ValueError):
            test = functools.partial(evaluate, guard)
        tests.append((case, test))
    _COMPILED[id(actuation)] = (actuation, tuple(tests))  # the actuation is kept, so its id is not reused
    if len(_COMPILED) > _COMPILED_KEPT:
        _COMPILED.popitem(last=False)
    return tuple(tests)


def holding_cases(actuation: m.Actuation, values: Mapping[str, bool]) -> tuple[m.Case, ...]:
    """The guarded cases whose guards hold (``otherwise`` is never listed)."""
    return tuple(case for case, test in _guard_tests(actuation) if test(values))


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
