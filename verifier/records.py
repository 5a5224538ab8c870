"""``@record``: a frozen, slotted dataclass whose methods are compiled in one go.

``@record`` means ``@dataclass(frozen=True, slots=True)``, and ``@record(order=True)`` adds
``order=True``: the same fields, ``__init__``, ``__repr__``, ``__eq__``, ``__hash__``, comparisons and
frozenness, and ``dataclasses.fields`` and ``dataclasses.replace`` work on it.  What differs is the cost
of making the class.  Python 3.11's dataclasses compiles every generated method from its own source
text (six for a frozen class) and, for a class without a docstring, computes its signature with
``inspect``: about 0.5 ms a class, and the 130 record types a ``bvverify check`` imports spent about
60 ms in it, a third of the run beyond the import of z3, lark and networkx (issue 16).  Here
``dataclasses.dataclass`` only collects the fields and makes the slotted class; only ``__init__`` is
compiled, and the other methods are closures over the fields' names.

Only what the records use is supported: defaults, ``default_factory``, ``repr=False`` and
``compare=False``.  Anything else (``init=False``, ``kw_only``, ``hash=``, ``InitVar``, ``__post_init__``)
is refused when the class is made, so a record can never silently mean something else than the
dataclass it replaces (tests/test_records.py compares the two).
"""

from __future__ import annotations

import dataclasses
import operator
import typing
from collections.abc import Callable
from dataclasses import MISSING, FrozenInstanceError
from typing import Any

_T = typing.TypeVar("_T")


@typing.overload
def record(cls: type[_T], /) -> type[_T]: ...
@typing.overload
def record(*, order: bool = False) -> Callable[[type[_T]], type[_T]]: ...


@typing.dataclass_transform(frozen_default=True, field_specifiers=(dataclasses.field,))
def record(cls: type[_T] | None = None, /, *, order: bool = False) -> type[_T] | Callable[[type[_T]], type[_T]]:
    """Make ``cls`` a frozen, slotted dataclass (see the module's docstring)."""
    if cls is None:
        return lambda c: _make(c, order)
    return _make(cls, order)


def _make(cls: type[_T], order: bool) -> type[_T]:
    if "__post_init__" in cls.__dict__:
        raise TypeError(f"{cls.__name__}: @record does not call __post_init__; use @dataclass")
    doc = cls.__doc__
    cls.__doc__ = "-"  # else dataclass computes a signature to write there (with inspect: slow)
    made: type[_T] = dataclasses.dataclass(cls, init=False, repr=False, eq=False, slots=True)
    made.__doc__ = doc
    fields = dataclasses.fields(made)  # type: ignore[arg-type]
    for f in fields:
        if not f.init or f.kw_only is True or f.hash is not None:
            raise TypeError(f"{cls.__name__}.{f.name}: @record supports default, default_factory, "
                            "repr and compare only; use @dataclass")
    for name, method in _methods(fields, order).items():
        if method not in (_frozen_setattr, _frozen_delattr, _getstate, _setstate):
            method.__qualname__ = f"{made.__qualname__}.{name}"
        setattr(made, name, method)
    return made


def _frozen_setattr(self: object, name: str, value: object) -> None:
    raise FrozenInstanceError(f"cannot assign to field {name!r}")


def _frozen_delattr(self: object, name: str) -> None:
    raise FrozenInstanceError(f"cannot delete field {name!r}")


def _getstate(self: object) -> list[object]:
    """As dataclasses gives a frozen slotted class: the fields' values (copy and pickle use it)."""
    return [getattr(self, f.name) for f in dataclasses.fields(self)]  # type: ignore[arg-type]


def _setstate(self: object, state: list[object]) -> None:
    for f, value in zip(dataclasses.fields(self), state):  # type: ignore[arg-type]
        object.__setattr__(self, f.name, value)


def _key(names: list[str]) -> Callable[[object], tuple[object, ...]]:
    """The tuple of the named attributes, as dataclasses compares and hashes them."""
    if len(names) >= 2:
        return operator.attrgetter(*names)
    if names:
        one = operator.attrgetter(names[0])
        return lambda obj: (one(obj),)
    return lambda obj: ()


def _methods(fields: tuple[dataclasses.Field[object], ...], order: bool) -> dict[str, Callable[..., object]]:
    """``__init__`` compiled from a source text (its signature is the fields'); the others are closures
    over the fields' names, so that no other source text is compiled."""
    env: dict[str, object] = {"MISSING": MISSING, "_set": object.__setattr__}
    params, body = [], []
    for f in fields:
        if f.default is not MISSING:
            env[f"_default_{f.name}"] = f.default
            params.append(f"{f.name}=_default_{f.name}")
            body.append(f"  _set(self, {f.name!r}, {f.name})")
        elif f.default_factory is not MISSING:
            env[f"_factory_{f.name}"] = f.default_factory
            params.append(f"{f.name}=MISSING")
            body.append(f"  _set(self, {f.name!r}, _factory_{f.name}() if {f.name} is MISSING else {f.name})")
        else:
            params.append(f.name)
            body.append(f"  _set(self, {f.name!r}, {f.name})")
    namespace: dict[str, Callable[..., object]] = {}
    exec("\n".join([f"def __init__(self, {', '.join(params)}):", *(body or ["  pass"])]), env, namespace)  # noqa: S102
    key = _key([f.name for f in fields if f.compare])
    shown = [(f.name, operator.attrgetter(f.name)) for f in fields if f.repr]

    def __repr__(self: object) -> str:
        return f"{self.__class__.__qualname__}({', '.join(f'{n}={get(self)!r}' for n, get in shown)})"

    def __eq__(self: object, other: object) -> bool:
        return key(self) == key(other) if other.__class__ is self.__class__ else NotImplemented

    def __hash__(self: object) -> int:
        return hash(key(self))

    made: dict[str, Callable[..., object]] = {
        "__init__": namespace["__init__"], "__repr__": __repr__, "__eq__": __eq__, "__hash__": __hash__,
        "__setattr__": _frozen_setattr, "__delattr__": _frozen_delattr,
        "__getstate__": _getstate, "__setstate__": _setstate}
    if order:
        for name, op in (("__lt__", operator.lt), ("__le__", operator.le), ("__gt__", operator.gt), ("__ge__", operator.ge)):
            made[name] = _comparison(key, op)
    return made


def _comparison(key: Callable[[object], tuple[object, ...]],
                op: Callable[[Any, Any], bool]) -> Callable[[object, object], bool]:
    def compare(self: object, other: object) -> bool:
        return op(key(self), key(other)) if other.__class__ is self.__class__ else NotImplemented
    return compare
