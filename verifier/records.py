"""``@record``: a frozen, slotted dataclass whose methods are compiled in one go.

``@record`` means ``@dataclass(frozen=True, slots=True)``, and ``@record(order=True)`` adds
``order=True``: the same fields, ``__init__``, ``__repr__``, ``__eq__``, ``__hash__``, comparisons and
frozenness, and ``dataclasses.fields`` and ``dataclasses.replace`` work on it.  What differs is the cost
of making the class.  Python 3.11's dataclasses compiles every generated method from its own source
text (six for a frozen class) and, for a class without a docstring, computes its signature with
``inspect``: about 0.5 ms a class, and the 130 record types a ``bvverify check`` imports spent about
60 ms in it, a third of the run beyond the import of z3, lark and networkx (issue 16).  Here
``dataclasses.dataclass`` only collects the fields and makes the slotted class; ``__init__`` is the code
compiled once per shape of fields (how many, which with a ``default_factory``), renamed to the fields' names,
and the other methods are closures over the fields' names.

Only what the records use is supported: defaults, ``default_factory``, ``repr=False`` and
``compare=False``.  Anything else (``init=False``, ``kw_only``, ``hash=``, ``InitVar``, ``__post_init__``)
is refused when the class is made, so a record can never silently mean something else than the
dataclass it replaces (tests/test_records.py compares the two).
"""

from __future__ import annotations

import dataclasses
import functools
import operator
import types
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
    """``__init__`` (its signature is the fields'), made from the code compiled once per shape of fields
    (:func:`_init_code`); the others are closures over the fields' names, so that no source text is compiled
    per record."""
    env: dict[str, object] = {"MISSING": MISSING, "_set": object.__setattr__}
    defaults: list[object] = []
    for i, f in enumerate(fields):
        if f.default is not MISSING:
            defaults.append(f.default)
        elif f.default_factory is not MISSING:
            env[f"_factory_{i}"] = f.default_factory
            defaults.append(MISSING)
        elif defaults:  # what compiling ``def __init__(self, a=..., b)`` refuses
            raise TypeError(f"non-default argument {f.name!r} follows default argument")
    names = tuple(f.name for f in fields)
    template = _init_code(tuple(f.default is MISSING and f.default_factory is not MISSING for f in fields))
    placeholders = {_placeholder(i): name for i, name in enumerate(names)}
    code = template.replace(co_varnames=("self", *names),
                            co_consts=tuple(placeholders.get(c, c) if type(c) is str else c for c in template.co_consts))
    init = types.FunctionType(code, env, "__init__", tuple(defaults) or None)
    key = _key([f.name for f in fields if f.compare])
    shown = [(f.name, operator.attrgetter(f.name)) for f in fields if f.repr]

    def __repr__(self: object) -> str:
        return f"{self.__class__.__qualname__}({', '.join(f'{n}={get(self)!r}' for n, get in shown)})"

    def __eq__(self: object, other: object) -> bool:
        return key(self) == key(other) if other.__class__ is self.__class__ else NotImplemented

    def __hash__(self: object) -> int:
        return hash(key(self))

    made: dict[str, Callable[..., object]] = {
        "__init__": init, "__repr__": __repr__, "__eq__": __eq__, "__hash__": __hash__,
        "__setattr__": _frozen_setattr, "__delattr__": _frozen_delattr,
        "__getstate__": _getstate, "__setstate__": _setstate}
    if order:
        for name, op in (("__lt__", operator.lt), ("__le__", operator.le), ("__gt__", operator.gt), ("__ge__", operator.ge)):
            made[name] = _comparison(key, op)
    return made


def _placeholder(index: int) -> str:
    return f"_field{index}_"


@functools.cache
def _init_code(factories: tuple[bool, ...]) -> types.CodeType:
    """The code of ``__init__`` for fields named by :func:`_placeholder` (``factories``: which have a
    ``default_factory``, called when the argument is left out); :func:`_methods` renames its arguments and the
    names it sets.  Compiling one ``__init__`` per record cost 0.1 ms each, 14 ms of ``check`` (issue 30); the
    Opportunist's records have a few dozen shapes."""
    body = []
    for i, factory in enumerate(factories):
        name = _placeholder(i)
        value = f"_factory_{i}() if {name} is MISSING else {name}" if factory else name
        body.append(f"  _set(self, {name!r}, {value})")
    params = "".join(f", {_placeholder(i)}" for i in range(len(factories)))
    namespace: dict[str, Callable[..., object]] = {}
    exec("\n".join([f"def __init__(self{params}):", *(body or ["  pass"])]), {}, namespace)  # noqa: S102
    return namespace["__init__"].__code__


def _comparison(key: Callable[[object], tuple[object, ...]],
                op: Callable[[Any, Any], bool]) -> Callable[[object, object], bool]:
    def compare(self: object, other: object) -> bool:
        return op(key(self), key(other)) if other.__class__ is self.__class__ else NotImplemented
    return compare
