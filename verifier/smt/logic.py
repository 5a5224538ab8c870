"""The wheel logic as z3 formulas over output-neuron Booleans."""

from __future__ import annotations

from collections.abc import Mapping

import z3

from verifier.concrete import logic
from verifier import model as m


def encode_guard(expr: m.Expr, outputs: Mapping[str, z3.BoolRef], ctx: z3.Context) -> z3.BoolRef:
    if isinstance(expr, m.Ref):
        return outputs[expr.name]
    if isinstance(expr, m.Not):
        return z3.Not(encode_guard(expr.operand, outputs, ctx), ctx)
    left = encode_guard(expr.left, outputs, ctx)
    right = encode_guard(expr.right, outputs, ctx)
    if expr.op == "and":
        return z3.And(left, right)
    if expr.op == "or":
        return z3.Or(left, right)
    return z3.Xor(left, right, ctx)


def encode_selected(actuation: m.Actuation, case: m.Case, outputs: Mapping[str, z3.BoolRef],
                    ctx: z3.Context, encoded: dict[int, z3.BoolRef] | None = None) -> z3.BoolRef:
    """``case`` is the one and only case the logic selects (see :func:`verifier.concrete.logic.select`).

    ``encoded`` (case index -> its guard over ``outputs``), when given, keeps the guards encoded by an
    earlier call over the same ``outputs``: a guard of a thousand operators costs tens of milliseconds."""
    memo: dict[int, z3.BoolRef] = {} if encoded is None else encoded
    guards = []
    for index, c in enumerate(actuation.cases):
        if c.guard is None:
            continue
        if index not in memo:
            memo[index] = encode_guard(c.guard, outputs, ctx)
        guards.append((c, memo[index]))
    if case.guard is None:
        return z3.Not(z3.Or(*[g for _, g in guards]), ctx) if guards else z3.BoolVal(True, ctx)
    own = next(g for c, g in guards if c is case)
    if actuation.mode is m.ActuationMode.ORDERED:
        before = [g for c, g in guards[: [c for c, _ in guards].index(case)]]
        return z3.And(own, *[z3.Not(g, ctx) for g in before]) if before else own
    others = [z3.Not(g, ctx) for c, g in guards if c is not case]
    return z3.And(own, *others) if others else own


def forbidden_states(actuation: m.Actuation, outputs: Mapping[str, z3.BoolRef], ctx: z3.Context) -> list[z3.BoolRef]:
    """The output states determinism forbids, over ``outputs``: two guards at once, and (without
    ``otherwise``) no guard; for ordered cases only the latter (first match wins)."""
    guarded = [c for c in actuation.cases if c.guard is not None]
    guards = [encode_guard(c.guard, outputs, ctx) for c in guarded]  # type: ignore[arg-type]
    bad = [z3.And(guards[i], guards[j]) for i in range(len(guards)) for j in range(i + 1, len(guards))]
    if logic.otherwise_case(actuation) is None:
        bad.append(z3.Not(z3.Or(*guards)) if guards else z3.BoolVal(True, ctx))
    if actuation.mode is m.ActuationMode.ORDERED:
        bad = bad[-1:]
    return bad
