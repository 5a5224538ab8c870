"""The wheel logic's compiled guards (verifier.concrete.logic) agree with the tree walk that defines them."""

from __future__ import annotations

import itertools
import random
from pathlib import Path

from verifier import api
from verifier.concrete import logic
from verifier import model as m

ROOT = Path(__file__).resolve().parent.parent


def _action(text: str) -> m.WheelAction:
    return m.WheelAction(text[2], text[5])


def test_compiled_guards_agree_with_the_tree_walk_on_every_spec() -> None:
    rng = random.Random(7)
    for name in ("opportunist", "opportunist_repaired", "opportunist_follower"):
        vehicle = api.load(ROOT / "spec" / f"{name}.spec")
        outputs = vehicle.circuit.outputs
        for _ in range(300):
            values = {o: rng.random() < 0.5 for o in outputs}
            walked = tuple(c for c in vehicle.actuation.cases
                           if c.guard is not None and logic.evaluate(c.guard, values))
            assert logic.holding_cases(vehicle.actuation, values) == walked, name


def test_xor_not_and_or_on_every_assignment() -> None:
    a, b, c = m.Ref("a"), m.Ref("b"), m.Ref("c")
    guard = m.BinOp("or", m.BinOp("xor", a, m.Not(b)), m.BinOp("and", m.Not(a), c))
    actuation = m.Actuation(m.ActuationMode.ORDERED, (m.Case(_action("(L+,R-)"), guard, ()),
                                                      m.Case(_action("(L+,R+)"), None, ())))
    for bits in itertools.product((False, True), repeat=3):
        values = dict(zip("abc", bits))
        expected = (bits[0] != (not bits[1])) or ((not bits[0]) and bits[2])
        assert bool(logic.holding_cases(actuation, values)) == expected, bits


def test_a_guard_nested_beyond_pythons_parser_falls_back_to_the_tree_walk() -> None:
    guard: m.Expr = m.Ref("x")
    for _ in range(400):  # far deeper than the language allows, and than Python's parser nests
        guard = m.Not(m.Not(guard))
    actuation = m.Actuation(m.ActuationMode.EXCLUSIVE, (m.Case(_action("(L-,R-)"), guard, ()),))
    assert logic.holding_cases(actuation, {"x": True}) == actuation.cases
    assert logic.holding_cases(actuation, {"x": False}) == ()


def test_a_changed_actuation_is_compiled_again() -> None:
    x = m.Ref("x")
    first = m.Actuation(m.ActuationMode.EXCLUSIVE, (m.Case(_action("(L-,R-)"), x, ()),))
    second = m.Actuation(m.ActuationMode.EXCLUSIVE, (m.Case(_action("(L-,R-)"), m.Not(x), ()),))
    assert logic.holding_cases(first, {"x": True}) == first.cases
    assert logic.holding_cases(second, {"x": True}) == ()
