"""``@record`` (verifier/records.py) behaves as ``@dataclass(frozen=True, slots=True)`` does."""

from __future__ import annotations

import dataclasses
from dataclasses import field

import pytest

from verifier.records import record


def _pair(order: bool = False) -> tuple[type, type]:
    def body() -> dict[str, object]:
        return {"__annotations__": {"a": "int", "b": "str", "hidden": "tuple[int, ...]", "items": "tuple[int, ...]"},
                "b": "x", "hidden": field(default=(), compare=False, repr=False), "items": field(default_factory=tuple)}
    ours = record(order=True)(type("P", (), body())) if order else record(type("P", (), body()))
    theirs = dataclasses.dataclass(frozen=True, slots=True, order=order)(type("P", (), body()))
    return ours, theirs


@pytest.mark.parametrize("args,kwargs", [((1,), {}), ((2, "y"), {}), ((3,), {"hidden": (1, 2)}), ((4, "z", (5,), (6,)), {})])
def test_the_methods_agree_with_dataclass(args: tuple[object, ...], kwargs: dict[str, object]) -> None:
    ours, theirs = _pair()
    x, y = ours(*args, **kwargs), theirs(*args, **kwargs)
    assert repr(x) == repr(y)
    assert [f.name for f in dataclasses.fields(x)] == [f.name for f in dataclasses.fields(y)]
    assert ours.__slots__ == theirs.__slots__ and not hasattr(x, "__dict__")
    assert x == ours(*args, **kwargs) and x != y  # a record equals only its own class's instances
    assert x == dataclasses.replace(x, hidden=(9,))  # compare=False fields are left out of ==
    assert x != dataclasses.replace(x, a=99) and dataclasses.replace(x, a=99).a == 99
    assert hash(x) == hash(y) == hash(dataclasses.replace(x, hidden=(7,)))


def test_frozen_defaults_and_order() -> None:
    ours, theirs = _pair(order=True)
    x = ours(1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        x.a = 2  # type: ignore[attr-defined]
    with pytest.raises(dataclasses.FrozenInstanceError):
        del x.a  # type: ignore[attr-defined]
    fresh = record(type("F", (), {"__annotations__": {"xs": "list[int]"}, "xs": field(default_factory=list)}))
    made = [fresh(), fresh()]
    assert made[0].xs == [] and made[0].xs is not made[1].xs  # a fresh default per instance
    with pytest.raises(TypeError):
        ours()  # a field without a default is required
    values = [(2, "a"), (1, "b"), (1, "a")]
    assert [(p.a, p.b) for p in sorted(ours(*v) for v in values)] == [(p.a, p.b) for p in sorted(theirs(*v) for v in values)]
    assert (ours(1) < ours(2)) and ours(1) <= ours(1) and ours(2) >= ours(1) and not ours(2) < ours(1)
    with pytest.raises(TypeError):
        assert ours(1) < theirs(2)


def test_copies_and_pickles_like_a_frozen_slotted_dataclass() -> None:
    import copy
    import pickle

    from verifier.model import Span

    span = Span("spec.spec", 3, 4)
    assert copy.copy(span) == copy.deepcopy(span) == pickle.loads(pickle.dumps(span)) == span
    assert span.__getstate__()[:3] == ["spec.spec", 3, 4]  # type: ignore[attr-defined]


def test_what_a_record_cannot_mean_is_refused() -> None:
    with pytest.raises(TypeError, match="supports"):
        record(type("Q", (), {"__annotations__": {"a": "int"}, "a": field(default=0, init=False)}))
    with pytest.raises(TypeError, match="__post_init__"):
        record(type("Q", (), {"__annotations__": {"a": "int"}, "__post_init__": lambda self: None}))


def test_init_has_the_dataclass_signature_and_errors() -> None:
    """``__init__`` is shared code renamed per record (issue 30): its signature, its defaults (a fresh factory value
    per instance, even for a field between two others) and its errors for wrong arguments are the dataclass's."""
    import inspect

    def body() -> dict[str, object]:
        return {"__annotations__": {"a": "int", "xs": "list[int]", "b": "str", "c": "int"},
                "xs": field(default_factory=list), "b": "x", "c": field(default=3, compare=False)}

    ours = record(type("R", (), body()))
    theirs = dataclasses.dataclass(frozen=True, slots=True)(type("R", (), body()))
    def parameters(cls: type) -> list[tuple[str, object]]:
        return [(q.name, q.default) for q in inspect.signature(cls).parameters.values()]

    factory = next(d for n, d in parameters(theirs) if n == "xs")  # dataclasses' sentinel for a factory
    assert parameters(ours) == [(n, dataclasses.MISSING if d is factory else d) for n, d in parameters(theirs)]
    made = [ours(1), ours(1)]
    assert made[0].xs == [] and made[0].xs is not made[1].xs and (made[0].b, made[0].c) == ("x", 3)
    assert ours(1, [2], "y", 4).xs == [2] and ours(a=1, c=5).c == 5
    for args, kwargs in [((), {}), ((1, [], "y", 4, 5), {}), ((1,), {"d": 2}), ((1,), {"a": 2})]:
        with pytest.raises(TypeError) as mine:
            ours(*args, **kwargs)
        with pytest.raises(TypeError) as dataclass_s:
            theirs(*args, **kwargs)
        assert str(mine.value) == str(dataclass_s.value)
    with pytest.raises(TypeError, match="non-default argument 'b' follows default argument"):
        record(type("Q", (), {"__annotations__": {"a": "int", "b": "int"}, "a": 0}))
