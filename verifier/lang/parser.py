"""Spec text -> raw declarations, with located syntax errors.

The grammar lives in ``grammar.lark`` (package data).  This module only builds
declarations; references between them are checked in :mod:`verifier.lang.resolve`.
"""

from __future__ import annotations

import functools
import importlib.resources
import re
from dataclasses import field
from collections.abc import Sequence
from typing import NamedTuple, TypeVar

import lark
from lark import Token, Transformer, v_args
from lark.tree import Meta

from verifier import limits
from verifier import model as m
from verifier.errors import Diagnostic, SpecError
from verifier.lang.lexing import terminalwise
from verifier.model import Span
from verifier.records import record

MAX_SOURCE_BYTES = limits.SOURCE_BYTES
MAX_NUMBER_DIGITS = limits.NUMBER_DIGITS
MAX_DECIMAL_CHARS = 16  # significant digits of a contract's decimal numbers, e.g. 0.3
"""A number with more significant digits than this is an error (every limit is far below it)."""
MAX_GUARD_DEPTH = limits.GUARD_DEPTH
"""How deeply a guard may nest (each ``not`` and each further ``and``/``xor``/``or`` operand is one operator deep).
Guards are walked recursively downstream; this keeps every walk far from Python's recursion limit."""
MAX_GUARD_NAMES = limits.GUARD_NAMES


# Raw declarations: what one file says, before names are resolved. ------------


@record
class Named:
    """A name as written, with its location."""

    name: str
    span: Span | None = field(default=None, compare=False)


@record
class VehicleDecl:
    name: str
    span: Span | None = field(default=None, compare=False)


@record
class ImportDecl:
    path: str
    span: Span | None = field(default=None, compare=False)


@record
class ScenarioDecl:
    id: str
    motions: tuple[tuple[m.Motion, Span | None], ...]
    actions: tuple[tuple[m.WheelAction, Span | None], ...]
    exercises: tuple[Named, ...]
    span: Span | None = field(default=None, compare=False)


@record
class SituationDecl:
    id: str
    text: str
    windows: tuple[tuple[tuple[Named, ...], Span | None], ...]
    """Each ``window`` line: its step tokens as written (resolved against the stimulus model)."""
    actions: tuple[tuple[m.WheelAction, Span | None], ...]
    exercises: tuple[Named, ...]
    span: Span | None = field(default=None, compare=False)


@record
class RobustDecl:
    low: Named
    high: Named
    """The two speeds as written (``1/3``, ``2``, ``0.5``), resolved to fractions."""
    span: Span | None = field(default=None, compare=False)


@record
class IntentDecl:
    id: str
    text: str
    windows: tuple[tuple[tuple[Named, ...], Span | None], ...]
    """Each ``window`` line: its step tokens as written (resolved against the stimulus model)."""
    trends: tuple[Named, ...]
    sweeps: tuple[Named, ...]
    actions: tuple[tuple[m.WheelAction, Span | None], ...]
    exercises: tuple[Named, ...]
    span: Span | None = field(default=None, compare=False)
    loomings: tuple[Named, ...] = ()
    """Each ``looming`` line: ``LEVEL|LEVEL|_`` as written."""


@record
class StatisticalOption:
    """One ``confidence C``, ``samples N`` or ``seed S`` of a statistical guarantee, as written."""

    name: str
    value: float
    span: Span | None = field(default=None, compare=False)


@record
class ExpectDecl:
    """``expect VERDICT [on SCOPE] "reason" ...`` in a contract, as written (checked by :mod:`verifier.lang.resolve`)."""

    verdict: Named
    scope: Named | None
    reason: str
    span: Span | None = field(default=None, compare=False)


@record
class StatisticalDecl:
    """A contract's ``probability >= P ...`` line, as written (checked by :mod:`verifier.lang.resolve`)."""

    op: str
    probability: float
    options: tuple[StatisticalOption, ...]
    span: Span | None = field(default=None, compare=False)
    """At the keyword ``probability``."""
    value_span: Span | None = field(default=None, compare=False)
    """At the number P."""


@record
class ContractDecl:
    id: str
    text: str
    episodes: tuple[Named, ...]
    assumptions: tuple[m.ContractClause, ...]
    guarantees: tuple[m.ContractClause, ...]
    exercises: tuple[Named, ...]
    span: Span | None = field(default=None, compare=False)
    statistical: tuple[StatisticalDecl, ...] = ()
    expectations: tuple[ExpectDecl, ...] = ()


@record
class BehaviourDecl:
    requirements: tuple[m.Requirement, ...]
    scenarios: tuple[ScenarioDecl, ...]
    simulations: tuple[ImportDecl, ...]
    situations: tuple[SituationDecl, ...] = ()
    contracts: tuple[ContractDecl, ...] = ()
    intents: tuple[IntentDecl, ...] = ()
    exhaustive: tuple[m.ExhaustiveClaim, ...] = ()
    robust: tuple[RobustDecl, ...] = ()
    span: Span | None = field(default=None, compare=False)


@record
class PartitionDecl:
    id: str
    parent: Named | None
    realizes: tuple[Named, ...]
    span: Span | None = field(default=None, compare=False)


@record
class PartitionsDecl:
    partitions: tuple[PartitionDecl, ...]
    span: Span | None = field(default=None, compare=False)


@record
class SensorDecl:
    id: str
    kind: m.SensorKind
    sector: Named | None
    span: Span | None = field(default=None, compare=False)
    arguments: tuple[Named, ...] = ()
    """Every name after the kind (``sector`` is the first of them)."""


@record
class NeuronDecl:
    id: str
    partition: Named | None
    threshold: tuple[int, Span | None] | None
    span: Span | None = field(default=None, compare=False)
    carry: tuple[int, Span | None] | None = None


@record
class ThresholdDecl:
    neuron: Named
    value: int
    value_span: Span | None = field(default=None, compare=False)
    span: Span | None = field(default=None, compare=False)


@record
class SynapseDecl:
    source: Named
    target: Named
    kind: m.SynapseKind
    magnitude: int
    delay: int
    magnitude_span: Span | None = field(default=None, compare=False)
    delay_span: Span | None = field(default=None, compare=False)
    span: Span | None = field(default=None, compare=False)


@record
class OutputDecl:
    neurons: tuple[Named, ...]
    span: Span | None = field(default=None, compare=False)


@record
class ReadoutDecl:
    level: int
    span: Span | None = field(default=None, compare=False)


CircuitItem = SensorDecl | NeuronDecl | ThresholdDecl | SynapseDecl | OutputDecl | ReadoutDecl


@record
class CircuitDecl:
    items: tuple[CircuitItem, ...]
    span: Span | None = field(default=None, compare=False)


@record
class CaseDecl:
    action: m.WheelAction
    guard: m.Expr | None
    traces: tuple[Named, ...]
    span: Span | None = field(default=None, compare=False)


@record
class ActuationDecl:
    mode: m.ActuationMode
    cases: tuple[CaseDecl, ...]
    span: Span | None = field(default=None, compare=False)


@record
class CellDecl:
    value: int
    blank: bool
    span: Span | None = field(default=None, compare=False)


@record
class RowDecl:
    scenario: Named
    cells: tuple[CellDecl, ...]
    aggregates: tuple[CellDecl, ...]
    span: Span | None = field(default=None, compare=False)


@record
class AggregateDecl:
    id: str
    meaning: str
    function: str
    columns: tuple[Named, ...]  # empty: all columns
    span: Span | None = field(default=None, compare=False)


@record
class TableDecl:
    id: str
    title: str
    columns: tuple[tuple[Named, ...], ...]  # one entry per `columns` line
    aggregates: tuple[AggregateDecl, ...]
    rows: tuple[RowDecl, ...]
    span: Span | None = field(default=None, compare=False)


@record
class StimulusDecl:
    id: str
    windows: tuple[tuple[int, Span | None], ...]
    sectors: tuple[tuple[Named, ...], ...]
    proximity: tuple[tuple[m.Depth, tuple[int, ...], Span | None], ...]
    intensities: tuple[tuple[int, Span | None], ...]
    span: Span | None = field(default=None, compare=False)
    rates: tuple[tuple[tuple[Named, ...], Span | None], ...] = ()
    wheels: tuple[tuple[int, int, Span | None], ...] = ()
    looming: tuple[tuple[m.Depth, tuple[Named, ...], Span | None], ...] = ()


@record
class RangeDecl:
    param: str  # thresholds | weights | delays
    low: int
    high: int
    span: Span | None = field(default=None, compare=False)


@record
class AllowDecl:
    sources: tuple[Named, ...]
    targets: tuple[Named, ...]
    delays: tuple[int, int] | None
    span: Span | None = field(default=None, compare=False)


@record
class SynthDecl:
    ranges: tuple[RangeDecl, ...]
    allows: tuple[AllowDecl, ...]
    outputs: tuple[tuple[str, Span | None], ...]
    span: Span | None = field(default=None, compare=False)
    requires: tuple[RequireDecl, ...] = ()
    excludes: tuple[Named, ...] = ()
    """Groups whose neurons synthesis leaves out (``exclude``), every line's names in order."""


@record
class _Excluded:
    """One ``exclude`` line of a synth block, while the block is assembled."""

    names: tuple[Named, ...]


@record
class RequireDecl:
    name: str
    span: Span | None = field(default=None, compare=False)


@record
class BoundLimitDecl:
    """``QUANTITY CMP N`` as written (the quantity and the comparison are checked in :mod:`verifier.lang.resolve`)."""

    quantity: Named
    op: Named
    limit: int
    limit_span: Span | None = field(default=None, compare=False)


@record
class BoundsDecl:
    limits: tuple[BoundLimitDecl, ...]
    steps: tuple[tuple[int, Span | None], ...]
    """Each ``steps N`` line (more than one is an error)."""
    span: Span | None = field(default=None, compare=False)


Declaration = (
    VehicleDecl | m.Note | ImportDecl | BehaviourDecl | PartitionsDecl | CircuitDecl
    | ActuationDecl | TableDecl | StimulusDecl | SynthDecl | BoundsDecl
)


# The items of a block as the transformer builds them: each its own type, so that a block picks its
# items by type (:func:`_all`).  Each is the tuple the declaration above stores, or wraps one value.


class _Motion(NamedTuple):
    motion: m.Motion
    span: Span | None


class _Action(NamedTuple):
    action: m.WheelAction
    span: Span | None


class _Window(NamedTuple):
    """A situation's or an intent's window: its steps as written."""

    steps: tuple[Named, ...]
    span: Span | None


class _Exercises(NamedTuple):
    names: tuple[Named, ...]


class _Trend(NamedTuple):
    name: Named


class _Sweep(NamedTuple):
    name: Named


class _Episode(NamedTuple):
    name: Named


class _Assume(NamedTuple):
    clause: m.ContractClause


class _Guarantee(NamedTuple):
    clause: m.ContractClause


class _Within(NamedTuple):
    name: Named


class _Realizes(NamedTuple):
    names: tuple[Named, ...]


class _Traces(NamedTuple):
    names: tuple[Named, ...]


class _Columns(NamedTuple):
    names: tuple[Named, ...]


class _Aggregate(NamedTuple):
    decl: AggregateDecl


class _Row(NamedTuple):
    decl: RowDecl


class _Steps(NamedTuple):
    """A stimulus model's ``window N``."""

    value: int
    span: Span | None


class _Sectors(NamedTuple):
    names: tuple[Named, ...]


class _Proximity(NamedTuple):
    depth: m.Depth
    levels: tuple[int, ...]
    span: Span | None


class _Intensity(NamedTuple):
    value: int
    span: Span | None


class _Rates(NamedTuple):
    names: tuple[Named, ...]
    span: Span | None


class _Wheels(NamedTuple):
    low: int
    high: int
    span: Span | None


class _Looms(NamedTuple):
    name: Named


class _Looming(NamedTuple):
    depth: m.Depth
    names: tuple[Named, ...]
    span: Span | None


class _Carry(NamedTuple):
    value: int
    span: Span | None


_Clause = tuple[str | None, float, float | None]
"""A contract clause's comparison as written: ``(operator or None, value, upper end or None)``."""

_T = TypeVar("_T")


def _all(items: Sequence[object], kind: type[_T]) -> tuple[_T, ...]:
    """The items of type ``kind``, in order."""
    return tuple(item for item in items if isinstance(item, kind))


def _token(value: object) -> Token:
    """A child the grammar makes a token (a name, a keyword, a number)."""
    assert isinstance(value, Token), value
    return value


@record
class ParsedFile:
    file: str
    text: str
    declarations: tuple[Declaration, ...]


# The parser ---------------------------------------------------------------------


@functools.cache
def _parser() -> lark.Lark:
    grammar = importlib.resources.files("verifier.lang").joinpath("grammar.lark").read_text("utf-8")
    # cache=True keeps the built LALR tables in the temp directory, keyed by a hash of the
    # grammar and lark version: it saves ~40 ms of every start-up and never affects results.
    parser = lark.Lark(grammar, parser="lalr", propagate_positions=True, maybe_placeholders=False, cache=True)
    terminalwise(parser)  # its scanners compiled terminal by terminal: the same tokens, 25 ms less per start-up
    return parser


def _block(children: Sequence[object]) -> tuple[Token, str, list[object]]:
    """A named block's name token, its description (the quoted strings after the name, joined) and its
    items (everything else)."""
    texts = [_unquote(str(c)) for c in children[1:] if isinstance(c, Token)]
    return _token(children[0]), " ".join(texts), [c for c in children[1:] if not isinstance(c, Token)]


def _unquote(token: str) -> str:
    body = token[1:-1]
    if "\\" not in body:  # no escape: the loop below would copy it as it is (a note's text, 0.3 ms a string)
        return " ".join(body.split())
    out: list[str] = []
    i = 0
    while i < len(body):
        ch = body[i]
        if ch == "\\" and i + 1 < len(body):
            nxt = body[i + 1]
            out.append({"n": "\n", "t": "\t"}.get(nxt, nxt))
            i += 2
            continue
        out.append(ch)
        i += 1
    return " ".join("".join(out).split())


class _Builder(Transformer[Token, tuple[Declaration, ...]]):
    """Turns the lark tree into declarations; spans come from token positions."""

    def __init__(self, file: str):
        super().__init__()
        self.file = file

    # helpers
    def _span_of(self, meta: Meta) -> Span | None:
        if getattr(meta, "empty", True):
            return None
        return Span(self.file, meta.line, meta.column, meta.end_line, meta.end_column)

    def _tok(self, token: Token) -> Span:
        return Span(
            self.file,
            token.line or 0,
            token.column or 0,
            token.end_line or token.line or 0,
            token.end_column or token.column or 0,
        )

    def _named(self, token: Token) -> Named:
        return Named(str(token), self._tok(token))

    def _int(self, token: Token) -> int:
        text = str(token)
        digits = text.lstrip("-").lstrip("0")
        if len(digits) > MAX_NUMBER_DIGITS:
            raise SpecError([Diagnostic(self._tok(token), f"number {text[:MAX_NUMBER_DIGITS]}... has {len(digits)} "
                                        f"digits; numbers may have at most {MAX_NUMBER_DIGITS}")])
        # the leading zeros go first: Python refuses to convert a string of more than 4,300 digits
        return -int(digits or "0") if text.startswith("-") else int(digits or "0")

    # terminals-ish
    def ref(self, children: list[Token]) -> Token:
        return children[0]

    def id_list(self, children: list[Token]) -> tuple[Named, ...]:
        return tuple(self._named(t) for t in children)

    @v_args(meta=True)
    def vehicle(self, meta: Meta, children: list[Token]) -> VehicleDecl:
        return VehicleDecl(str(children[0]), self._span_of(meta))

    @v_args(meta=True)
    def note(self, meta: Meta, children: list[Token]) -> m.Note:
        text = " ".join(_unquote(str(t)) for t in children[1:])
        return m.Note(str(children[0]), text, self._span_of(meta))

    @v_args(meta=True)
    def import_(self, meta: Meta, children: list[Token]) -> ImportDecl:
        return ImportDecl(_unquote(str(children[0])), self._tok(children[0]))

    # behaviour
    def simulate(self, children: list[Token]) -> ImportDecl:
        return ImportDecl(_unquote(str(children[0])), self._tok(children[0]))

    @v_args(meta=True)
    def requirement(self, meta: Meta, children: list[Token]) -> m.Requirement:
        text = " ".join(_unquote(str(t)) for t in children[1:])
        return m.Requirement(str(children[0]), text, self._tok(children[0]))

    @v_args(meta=True)
    def motion(self, meta: Meta, children: list[Token]) -> _Motion:
        return _Motion(m.Motion(m.Horizontal(str(children[0])), m.Depth(str(children[1]))), self._span_of(meta))

    @v_args(meta=True)
    def action(self, meta: Meta, children: list[Token]) -> _Action:
        return _Action(m.WheelAction.parse(str(children[0])), self._tok(children[0]))

    def exercises(self, children: list[tuple[Named, ...]]) -> _Exercises:
        return _Exercises(children[0])

    @v_args(meta=True)
    def scenario(self, meta: Meta, children: list[object]) -> ScenarioDecl:
        name = _token(children[0])
        items = children[1:]
        return ScenarioDecl(
            id=str(name),
            motions=_all(items, _Motion),
            actions=_all(items, _Action),
            exercises=tuple(n for e in _all(items, _Exercises) for n in e.names),
            span=self._tok(name),
        )

    @v_args(meta=True)
    def situation_window(self, meta: Meta, children: list[Token]) -> _Window:
        return _Window(tuple(self._named(t) for t in children), self._span_of(meta))

    @v_args(meta=True)
    def situation(self, meta: Meta, children: list[object]) -> SituationDecl:
        name, text, items = _block(children)
        return SituationDecl(
            id=str(name),
            text=text,
            windows=_all(items, _Window),
            actions=_all(items, _Action),
            exercises=tuple(n for e in _all(items, _Exercises) for n in e.names),
            span=self._tok(name),
        )

    @v_args(meta=True)
    def robust(self, meta: Meta, children: list[Token]) -> RobustDecl:
        return RobustDecl(self._named(children[0]), self._named(children[1]), self._span_of(meta))

    @v_args(meta=True)
    def exhaustive(self, meta: Meta, children: list[Token]) -> m.ExhaustiveClaim:
        return m.ExhaustiveClaim(" ".join(_unquote(str(c)) for c in children), self._span_of(meta))

    @v_args(meta=True)
    def intent_window(self, meta: Meta, children: list[Token]) -> _Window:
        return _Window(tuple(self._named(t) for t in children), self._span_of(meta))

    def intent_trend(self, children: list[Token]) -> _Trend:
        return _Trend(self._named(children[0]))

    def intent_sweep(self, children: list[Token]) -> _Sweep:
        return _Sweep(self._named(children[0]))

    def intent_looming(self, children: list[Token]) -> _Looms:
        return _Looms(self._named(children[0]))

    @v_args(meta=True)
    def intent(self, meta: Meta, children: list[object]) -> IntentDecl:
        name, text, items = _block(children)
        return IntentDecl(
            id=str(name),
            text=text,
            windows=_all(items, _Window),
            trends=tuple(t.name for t in _all(items, _Trend)),
            sweeps=tuple(t.name for t in _all(items, _Sweep)),
            actions=_all(items, _Action),
            exercises=tuple(n for e in _all(items, _Exercises) for n in e.names),
            span=self._tok(name),
            loomings=tuple(t.name for t in _all(items, _Looms)),
        )

    def clause_compare(self, children: list[Token]) -> tuple[str, float, None]:
        return (str(children[0]), self._number(children[1]), None)

    def clause_value(self, children: list[Token]) -> tuple[None, float, None]:
        return (None, self._number(children[0]), None)

    def clause_range(self, children: list[Token]) -> tuple[None, float, float]:
        return (None, self._number(children[0]), self._number(children[1]))

    def _number(self, token: Token) -> float:
        text = str(token)
        whole, _, fraction = text.partition(".")
        digits = len(whole.lstrip("0")) + len(fraction.rstrip("0"))  # significant digits: 0000.000 is 0
        if digits > MAX_DECIMAL_CHARS:
            raise SpecError([Diagnostic(self._tok(token), f"number with {digits} significant digits: at most "
                                        f"{MAX_DECIMAL_CHARS} are accepted")])
        return float(text)

    def _clause(self, children: Sequence[Token | _Clause]) -> m.ContractClause:
        name = _token(children[0])
        span = self._tok(name)
        if len(children) == 1:
            return m.ContractClause(str(name), span=span)
        comparison = children[1]
        assert isinstance(comparison, tuple)
        op, value, high = comparison
        return m.ContractClause(str(name), op, value, high, span)

    def assume(self, children: list[Token | _Clause]) -> _Assume:
        return _Assume(self._clause(children))

    def guarantee(self, children: list[Token | _Clause]) -> _Guarantee:
        return _Guarantee(self._clause(children))

    def contract_episode(self, children: list[Token]) -> _Episode:
        return _Episode(self._named(children[0]))

    def contract_expect(self, children: list[Token]) -> ExpectDecl:
        verdict, rest = children[0], children[1:]
        scope = rest[0] if rest and rest[0].type != "STRING" else None
        reason = " ".join(_unquote(str(t)) for t in rest if t.type == "STRING")
        return ExpectDecl(self._named(verdict), self._named(scope) if scope is not None else None, reason,
                          self._tok(verdict))

    @v_args(meta=True)
    def statistical(self, meta: Meta, children: list[Token | StatisticalOption]) -> StatisticalDecl:
        op, value = _token(children[0]), _token(children[1])
        options = tuple(c for c in children[2:] if isinstance(c, StatisticalOption))
        return StatisticalDecl(str(op), self._number(value), options,
                               self._span_of(meta), self._tok(value))

    def _option(self, name: str, token: Token, whole: bool) -> StatisticalOption:
        return StatisticalOption(name, float(self._int(token)) if whole else self._number(token), self._tok(token))

    def statistical_confidence(self, children: list[Token]) -> StatisticalOption:
        return self._option("confidence", children[0], whole=False)

    def statistical_samples(self, children: list[Token]) -> StatisticalOption:
        return self._option("samples", children[0], whole=True)

    def statistical_seed(self, children: list[Token]) -> StatisticalOption:
        return self._option("seed", children[0], whole=True)

    @v_args(meta=True)
    def contract(self, meta: Meta, children: list[object]) -> ContractDecl:
        name, text, items = _block(children)
        return ContractDecl(
            id=str(name),
            text=text,
            episodes=tuple(e.name for e in _all(items, _Episode)),
            assumptions=tuple(a.clause for a in _all(items, _Assume)),
            guarantees=tuple(g.clause for g in _all(items, _Guarantee)),
            exercises=tuple(n for e in _all(items, _Exercises) for n in e.names),
            span=self._tok(name),
            statistical=_all(items, StatisticalDecl),
            expectations=_all(items, ExpectDecl),
        )

    @v_args(meta=True)
    def behaviour(self, meta: Meta, children: list[object]) -> BehaviourDecl:
        return BehaviourDecl(
            tuple(c for c in children if isinstance(c, m.Requirement)),
            tuple(c for c in children if isinstance(c, ScenarioDecl)),
            tuple(c for c in children if isinstance(c, ImportDecl)),
            tuple(c for c in children if isinstance(c, SituationDecl)),
            tuple(c for c in children if isinstance(c, ContractDecl)),
            tuple(c for c in children if isinstance(c, IntentDecl)),
            tuple(c for c in children if isinstance(c, m.ExhaustiveClaim)),
            tuple(c for c in children if isinstance(c, RobustDecl)),
            span=self._span_of(meta),
        )

    # partitions
    def within(self, children: list[Token]) -> _Within:
        return _Within(self._named(children[0]))

    def realizes(self, children: list[tuple[Named, ...]]) -> _Realizes:
        return _Realizes(children[0])

    @v_args(meta=True)
    def partition(self, meta: Meta, children: list[object]) -> PartitionDecl:
        name = _token(children[0])
        parent = next((w.name for w in _all(children, _Within)), None)
        realizes = next((r.names for r in _all(children, _Realizes)), ())
        return PartitionDecl(str(name), parent, realizes, self._tok(name))

    @v_args(meta=True)
    def partitions(self, meta: Meta, children: list[PartitionDecl]) -> PartitionsDecl:
        return PartitionsDecl(tuple(children), self._span_of(meta))

    # circuit
    @v_args(meta=True)
    def sensor(self, meta: Meta, children: list[Token]) -> SensorDecl:
        arguments = tuple(self._named(t) for t in children[2:])
        sector = arguments[0] if arguments else None
        return SensorDecl(str(children[0]), m.SensorKind(str(children[1])), sector, self._tok(children[0]), arguments)

    @v_args(meta=True)
    def neuron(self, meta: Meta, children: list[Token]) -> NeuronDecl:
        name = children[0]
        partition: Named | None = None
        threshold: tuple[int, Span | None] | None = None
        carry: tuple[int, Span | None] | None = None
        for token in children[1:]:
            if isinstance(token, _Carry):
                carry = (token.value, token.span)
            elif token.type == "ID":
                partition = self._named(token)
            else:
                threshold = (self._int(token), self._tok(token))
        return NeuronDecl(str(name), partition, threshold, self._tok(name), carry)

    def carry(self, children: list[Token]) -> _Carry:
        return _Carry(self._int(children[0]), self._tok(children[0]))

    @v_args(meta=True)
    def threshold(self, meta: Meta, children: list[Token]) -> ThresholdDecl:
        return ThresholdDecl(
            self._named(children[0]), self._int(children[1]), self._tok(children[1]), self._span_of(meta)
        )

    @v_args(meta=True)
    def synapse(self, meta: Meta, children: list[Token]) -> SynapseDecl:
        source, target, kind, magnitude, delay = children
        return SynapseDecl(
            self._named(source),
            self._named(target),
            m.SynapseKind(str(kind)),
            self._int(magnitude),
            self._int(delay),
            self._tok(magnitude),
            self._tok(delay),
            self._span_of(meta),
        )

    @v_args(meta=True)
    def output(self, meta: Meta, children: list[Token]) -> OutputDecl:
        return OutputDecl(tuple(self._named(t) for t in children), self._span_of(meta))

    @v_args(meta=True)
    def readout(self, meta: Meta, children: list[Token]) -> ReadoutDecl:
        return ReadoutDecl(self._int(children[0]), self._tok(children[0]))

    @v_args(meta=True)
    def circuit(self, meta: Meta, children: list[CircuitItem]) -> CircuitDecl:
        return CircuitDecl(tuple(children), self._span_of(meta))

    # actuation
    def traces(self, children: list[tuple[Named, ...]]) -> _Traces:
        return _Traces(children[0])

    @v_args(meta=True)
    def case(self, meta: Meta, children: list[object]) -> CaseDecl:
        action, guard = _token(children[0]), children[1]
        assert isinstance(guard, m.Expr)
        traces = next((t.names for t in _all(children, _Traces)), ())
        return CaseDecl(m.WheelAction.parse(str(action)), guard, traces, self._tok(action))

    @v_args(meta=True)
    def otherwise(self, meta: Meta, children: list[object]) -> CaseDecl:
        action = _token(children[0])
        traces = next((t.names for t in _all(children, _Traces)), ())
        return CaseDecl(m.WheelAction.parse(str(action)), None, traces, self._tok(action))

    @v_args(meta=True)
    def actuation(self, meta: Meta, children: list[object]) -> ActuationDecl:
        return ActuationDecl(m.ActuationMode(str(_token(children[0]))), _all(children[1:], CaseDecl), self._span_of(meta))

    def guard_ref(self, children: list[Token]) -> m.Ref:
        return m.Ref(str(children[0]), self._tok(children[0]))

    @v_args(meta=True)
    def not_(self, meta: Meta, children: list[m.Expr]) -> m.Not:
        return m.Not(children[0], self._span_of(meta))

    def _fold(self, op: str, meta: Meta, children: list[m.Expr]) -> m.Expr:
        result = children[0]
        for operand in children[1:]:
            result = m.BinOp(op, result, operand, self._span_of(meta))
        return result

    @v_args(meta=True)
    def and_expr(self, meta: Meta, children: list[m.Expr]) -> m.Expr:
        return self._fold("and", meta, children)

    @v_args(meta=True)
    def or_expr(self, meta: Meta, children: list[m.Expr]) -> m.Expr:
        return self._fold("or", meta, children)

    @v_args(meta=True)
    def xor_expr(self, meta: Meta, children: list[m.Expr]) -> m.Expr:
        return self._fold("xor", meta, children)

    # tables
    def columns(self, children: list[Token]) -> _Columns:
        return _Columns(tuple(self._named(t) for t in children))

    def agg_all(self, children: list[Token]) -> tuple[Named, ...]:
        return ()

    def agg_cols(self, children: list[Token]) -> tuple[Named, ...]:
        return tuple(self._named(t) for t in children)

    @v_args(meta=True)
    def aggregate(self, meta: Meta, children: list[object]) -> _Aggregate:
        name, meaning, function, cols = children
        assert isinstance(cols, tuple)
        return _Aggregate(AggregateDecl(str(name), _unquote(str(meaning)), str(function), _all(cols, Named),
                                        self._tok(_token(name))))

    def cell(self, children: list[Token]) -> CellDecl:
        token = children[0]
        if token.type == "BLANK":
            return CellDecl(0, True, self._tok(token))
        return CellDecl(self._int(token), False, self._tok(token))

    @v_args(meta=True)
    def row(self, meta: Meta, children: list[Token | CellDecl]) -> _Row:
        name = _token(children[0])
        cells: list[CellDecl] = []
        aggregates: list[CellDecl] = []
        target = cells
        for child in children[1:]:
            if isinstance(child, CellDecl):
                target.append(child)
            elif child.type == "BAR":
                target = aggregates
        return _Row(RowDecl(self._named(name), tuple(cells), tuple(aggregates), self._tok(name)))

    @v_args(meta=True)
    def table(self, meta: Meta, children: list[object]) -> TableDecl:
        name = _token(children[0])
        rest = children[1:]
        title = ""
        if rest and isinstance(rest[0], Token):
            title = _unquote(str(rest[0]))
            rest = rest[1:]
        return TableDecl(
            str(name),
            title,
            tuple(c.names for c in _all(rest, _Columns)),
            tuple(a.decl for a in _all(rest, _Aggregate)),
            tuple(r.decl for r in _all(rest, _Row)),
            self._tok(name),
        )

    # stimulus
    @v_args(meta=True)
    def window(self, meta: Meta, children: list[Token]) -> _Steps:
        return _Steps(self._int(children[0]), self._tok(children[0]))

    def sectors(self, children: list[Token]) -> _Sectors:
        return _Sectors(tuple(self._named(t) for t in children))

    @v_args(meta=True)
    def proximity(self, meta: Meta, children: list[Token]) -> _Proximity:
        levels = tuple(self._int(t) for t in children[1:])
        return _Proximity(m.Depth(str(children[0])), levels, self._span_of(meta))

    def intensity(self, children: list[Token]) -> _Intensity:
        return _Intensity(self._int(children[0]), self._tok(children[0]))

    @v_args(meta=True)
    def rates(self, meta: Meta, children: list[Token]) -> _Rates:
        return _Rates(tuple(self._named(t) for t in children), self._span_of(meta))

    @v_args(meta=True)
    def looming(self, meta: Meta, children: list[Token]) -> _Looming:
        return _Looming(m.Depth(str(children[0])), tuple(self._named(t) for t in children[1:]), self._span_of(meta))

    @v_args(meta=True)
    def wheels(self, meta: Meta, children: list[Token]) -> _Wheels:
        return _Wheels(self._int(children[0]), self._int(children[1]), self._span_of(meta))

    @v_args(meta=True)
    def stimulus(self, meta: Meta, children: list[object]) -> StimulusDecl:
        name = _token(children[0])
        items = children[1:]
        return StimulusDecl(
            str(name),
            _all(items, _Steps),
            tuple(s.names for s in _all(items, _Sectors)),
            _all(items, _Proximity),
            _all(items, _Intensity),
            self._tok(name),
            _all(items, _Rates),
            _all(items, _Wheels),
            _all(items, _Looming),
        )

    # synth
    @v_args(meta=True)
    def synth_range(self, meta: Meta, children: list[Token]) -> RangeDecl:
        return RangeDecl(str(children[0]), self._int(children[1]), self._int(children[2]), self._span_of(meta))

    @v_args(meta=True)
    def allow(self, meta: Meta, children: list[tuple[Named, ...] | Token]) -> AllowDecl:
        sources, targets = children[0], children[1]
        assert isinstance(sources, tuple) and isinstance(targets, tuple)
        delays = (self._int(_token(children[2])), self._int(_token(children[3]))) if len(children) > 2 else None
        return AllowDecl(_all(sources, Named), _all(targets, Named), delays, self._span_of(meta))

    def synth_output(self, children: list[Token]) -> tuple[str, Span]:
        return (_unquote(str(children[0])), self._tok(children[0]))

    def synth_require(self, children: list[Token]) -> RequireDecl:
        return RequireDecl(str(children[0]), self._tok(children[0]))

    def synth_exclude(self, children: list[tuple[Named, ...]]) -> _Excluded:
        return _Excluded(children[0])

    @v_args(meta=True)
    def synth(self, meta: Meta,
              children: list[RangeDecl | AllowDecl | tuple[str, Span] | RequireDecl | _Excluded]) -> SynthDecl:
        return SynthDecl(
            _all(children, RangeDecl),
            _all(children, AllowDecl),
            tuple(c for c in children if isinstance(c, tuple)),
            self._span_of(meta),
            _all(children, RequireDecl),
            tuple(name for c in _all(children, _Excluded) for name in c.names),
        )

    # activity bounds
    def bound_limit(self, children: list[Token]) -> BoundLimitDecl:
        quantity, op, limit = children
        return BoundLimitDecl(self._named(quantity), self._named(op), self._int(limit), self._tok(limit))

    def bound_steps(self, children: list[Token]) -> tuple[int, Span]:
        return (self._int(children[0]), self._tok(children[0]))

    @v_args(meta=True)
    def bounds(self, meta: Meta, children: list[BoundLimitDecl | tuple[int, Span]]) -> BoundsDecl:
        return BoundsDecl(_all(children, BoundLimitDecl), tuple(c for c in children if isinstance(c, tuple)),
                          self._span_of(meta))

    def start(self, children: list[Declaration]) -> tuple[Declaration, ...]:
        return tuple(children)


_TERMINAL_NAMES = {
    "ID": "a name",
    "INT": "a number",
    "STRING": 'a quoted string ("...")',
    "WHEEL": "a wheel action such as (L-,R+)",
    "HDIR": "right_to_left or left_to_right",
    "DEPTH": "approaching, straight or distancing",
    "SENSOR_KIND": "bearing or range",
    "SYNAPSE_KIND": "excitatory or inhibitory",
    "ACT_MODE": "exclusive or ordered",
    "AGG_FN": "sum or count_nonzero",
    "SYNTH_PARAM": "thresholds, weights or delays",
    "BLANK": "'.' (a blank cell)",
    "BAR": "'|'",
    "$END": "end of file",
}


def _describe_expected(expected: set[str]) -> str:
    parser = _parser()
    patterns = {t.name: t.pattern for t in parser.terminals}
    names: list[str] = []
    for name in sorted(expected):
        if name in _TERMINAL_NAMES:
            names.append(_TERMINAL_NAMES[name])
        elif name in patterns and isinstance(patterns[name], lark.lexer.PatternStr):
            names.append(f"'{patterns[name].value}'")
        else:
            names.append(name.lower())
    names = sorted(set(names))
    if len(names) > 6:
        return "one of " + ", ".join(names[:6]) + ", ..."
    if len(names) == 1:
        return names[0]
    return "one of " + ", ".join(names)


def _syntax_hints(token_text: str, expected: set[str]) -> tuple[str, ...]:
    hints: list[str] = []
    if "WHEEL" in expected:
        hints.append("a wheel action is written (L+,R-): a sign for the left wheel, then for the right")
    if token_text.startswith('"') and not token_text.endswith('"'):
        hints.append("a string is missing its closing quote")
    if expected & _top_level_starts() and token_text in _BLOCK_STATEMENTS:
        hints.append(f"{token_text!r} starts a statement of a {_BLOCK_STATEMENTS[token_text]} block: is the block's "
                     "opening line above it missing?")
    return tuple(hints)


_BLOCK_STATEMENTS = {"set": "circuit", "synapse": "circuit", "sensor": "circuit", "neuron": "circuit",
                     "output": "circuit", "readout": "circuit", "window": "stimulus", "sectors": "stimulus",
                     "proximity": "stimulus", "intensity": "stimulus", "case": "actuation", "row": "table",
                     "columns": "table", "requirement": "behaviour", "scenario": "behaviour",
                     "partition": "partitions"}
"""The first words of statements that only a block holds, and the block."""


def _end_position(text: str) -> tuple[int, int]:
    """Line and column just after the last character that is not a line break (lark counts lines by \\n)."""
    lines = text.rstrip("\r\n").split("\n")
    return len(lines), len(lines[-1].rstrip("\r")) + 1


_GUARD_OPERATORS = {"and_expr", "xor_expr", "or_expr"}
_NO_GUARD_BELOW = frozenset({"synapse", "neuron", "sensor", "threshold", "output", "row", "columns"})
"""Statements no guard can be part of (no rule below them in grammar.lark reaches ``expr``; tests/test_parser.py
checks it on the grammar): their subtrees are not walked for guards.  They are most lines of a large circuit or
table, and walking them was a tenth of its parse (issue 30)."""


def _check_guard_depth(tree: lark.Tree, file: str, text: str) -> None:
    """Reject guards nested deeper than MAX_GUARD_DEPTH or naming more than MAX_GUARD_NAMES outputs,
    before the (recursive) transformer sees them.

    The depth is that of the expression built from the tree: ``not`` adds one level, and a chain of
    k operands of one binary operator (folded to the left) adds k - 1.  Computed without recursion.
    """
    measured: dict[int, tuple[int, int]] = {}  # id(node) -> (depth, names) of the guard below it
    stack: list[tuple[lark.Tree, bool]] = [(tree, False)]
    while stack:
        node, children_done = stack.pop()
        subtrees = [c for c in node.children if isinstance(c, lark.Tree) and c.data not in _NO_GUARD_BELOW]
        if not children_done:
            stack.append((node, True))
            stack.extend((c, False) for c in subtrees)
            continue
        inner = [measured.pop(id(c), (0, 0)) for c in subtrees]
        names = sum(n for _, n in inner)
        if node.data == "guard_ref":
            value = (0, 1)
        elif node.data == "not_":
            value = (1 + max((d for d, _ in inner), default=0), names)
        elif node.data in _GUARD_OPERATORS:
            depth = inner[0][0] if inner else 0
            for operand, _ in inner[1:]:
                depth = 1 + max(depth, operand)
            value = (depth, names)
        else:  # no part of a guard: report a whole guard that is too big, at its start
            value = (0, 0)
            for child, (child_depth, child_names) in zip(subtrees, inner, strict=True):
                _guard_within_limits(child, child_depth, child_names, file, text)
        measured[id(node)] = value


def _guard_within_limits(guard: lark.Tree, depth: int, names: int, file: str, text: str) -> None:
    meta = guard.meta
    span = Span(file, meta.line, meta.column) if not getattr(meta, "empty", True) else None
    if depth > MAX_GUARD_DEPTH:
        raise SpecError([Diagnostic(span, f"the guard is nested too deeply (more than {MAX_GUARD_DEPTH} "
                                    "operators deep)", ("split the logic into simpler cases",))], {file: text})
    if names > MAX_GUARD_NAMES:
        raise SpecError([Diagnostic(span, f"the guard names {names} outputs; a guard may name at most "
                                    f"{MAX_GUARD_NAMES}", ("split the logic into simpler cases",))], {file: text})


@functools.cache
def _top_level_starts() -> frozenset[str]:
    """The terminals a top-level declaration may begin with (what the parser expects at the start of a file)."""
    try:
        _parser().parse("}")
    except lark.exceptions.UnexpectedToken as error:
        return frozenset(error.expected)
    return frozenset()


def _unfinished_line(error: lark.exceptions.UnexpectedToken, file: str,
                     expected: set[str]) -> tuple[Span, str | None] | None:
    """Where an unfinished statement stops, when the token that does not fit begins a later line.

    The grammar ignores line ends, so ``synapse bR`` followed by a line ``synapse 1 -> 2 ...`` is
    refused at the second ``synapse``; but when neither a ``}`` nor the end of the file could come
    next (the parser is inside a statement, not between two), the statement was cut short on the
    line of the last thing read, and that is the line to fix: just after it.  (At the top level,
    between two declarations, the parser expects the keyword of one, not the end of the file.)
    Returns that place and, when the statement read the first words of the token's line as its own,
    the first of them; None otherwise."""
    token = error.token
    if ({"RBRACE", "$END"} | _top_level_starts()) & expected or not token.line:
        return None
    stack = getattr(getattr(error, "state", None), "value_stack", None) or []
    last = stack[-1] if stack else None
    if isinstance(last, lark.Token):
        end = (last.end_line, last.end_column)
    elif isinstance(last, lark.Tree) and not getattr(last.meta, "empty", True):
        end = (last.meta.end_line, last.meta.end_column)
    else:
        return None
    if not end[0] or not end[1]:
        return None
    if end[0] < token.line:
        return Span(file, end[0], end[1]), None
    # The statement may instead have read the first words of the token's line as its own, when the
    # first of them is a keyword read as a name (`set threshold` cut short, then `set threshold 3 3`:
    # the second `set` is taken for the neuron): it was cut short on the line before those words.
    swallowed = 0
    for value in reversed(stack):
        start = _first_token(value)
        if start is None or start.line != token.line:
            break
        swallowed += 1
    first = _first_token(stack[-swallowed]) if swallowed else None
    below = stack[-swallowed - 1] if swallowed and len(stack) > swallowed else None
    if (first is None or first.type != "ID" or str(first) not in _keywords() or not isinstance(below, lark.Token)
            or below.type == "LBRACE" or not below.end_line or below.end_line >= token.line or not below.end_column):
        return None
    return Span(file, below.end_line, below.end_column), str(first)


def _first_token(value: object) -> lark.Token | None:
    """The first token of a parser stack value (a token, or the first token under a tree)."""
    while isinstance(value, lark.Tree):
        value = next((child for child in value.children if child is not None), None)
    return value if isinstance(value, lark.Token) else None


@functools.cache
def _keywords() -> frozenset[str]:
    """The grammar's keywords (its literal words), which a name spelled the same may have been meant as."""
    return frozenset(str(t.pattern.value) for t in _parser().terminals
                     if isinstance(t.pattern, lark.lexer.PatternStr) and str(t.pattern.value).isidentifier())


_TOKEN = re.compile(r'(?:#[^\n]*)|("[^"\\]*(?:\\.[^"\\]*)*"|[^\W\d]\w*|\d+|[^\s\w])')


def count_tokens(text: str) -> int:
    """The tokens of ``text`` as :data:`verifier.limits.TOTAL_TOKENS` counts them: each string, word (a letter or
    ``_`` then letters, digits, ``_``), run of digits and other mark that is not a space, outside comments: about as
    many as the grammar's lexer makes (more where one of its tokens has several marks, such as ``->`` or
    ``(L+,R-)``), counted by a regular expression (about 10 ms per 100 KB) before the parse whose cost they bound."""
    found = _TOKEN.findall(text)
    return len(found) - found.count("")


def parse_text(text: str, file: str) -> ParsedFile:
    """Parse one file's text into declarations, or raise :class:`SpecError`."""
    if len(text.encode("utf-8", errors="replace")) > MAX_SOURCE_BYTES:
        raise SpecError(
            [Diagnostic(Span(file, 1, 1), f"file is larger than the limit of {MAX_SOURCE_BYTES} bytes")],
            {file: text},
        )
    try:
        tree = _parser().parse(text)
    except lark.exceptions.UnexpectedCharacters as error:
        position = error.pos_in_stream or 0
        char = text[position] if position < len(text) else ""
        notes: tuple[str, ...] = ()
        message = f"unexpected character {char!r}"
        if char == '"':
            message = "unterminated string"
            notes = ("a string is missing its closing quote",)
        raise SpecError([Diagnostic(Span(file, error.line, error.column), message, notes)], {file: text}) from None
    except lark.exceptions.UnexpectedToken as error:
        token = error.token
        expected = set(error.expected)
        if token.type == "$END":
            span = Span(file, *_end_position(text))
            got = "end of file"
        else:
            span = Span(file, token.line or 1, token.column or 1, token.end_line or 0, token.end_column or 0)
            got = repr(str(token))
        message = f"unexpected {got}; expected {_describe_expected(expected)}"
        unfinished = _unfinished_line(error, file, expected)
        if unfinished is not None:  # the line before is the one that is wrong: it stops short
            span, word = unfinished
            read = f" (its {word!r} was read as part of this line's statement)" if word is not None else ""
            message = (f"unexpected {got} on line {token.line}{read}; expected {_describe_expected(expected)} "
                       "at the end of this line")
        hints = _syntax_hints(str(token), expected)
        raise SpecError([Diagnostic(span, message, hints)], {file: text}) from None
    except lark.exceptions.UnexpectedEOF as error:
        message = f"unexpected end of file; expected {_describe_expected(set(error.expected))}"
        raise SpecError([Diagnostic(Span(file, *_end_position(text)), message)], {file: text}) from None
    _check_guard_depth(tree, file, text)
    try:
        declarations = _Builder(file).transform(tree)
    except lark.exceptions.VisitError as error:
        if isinstance(error.orig_exc, SpecError):
            raise SpecError(error.orig_exc.diagnostics, {file: text}) from None
        raise
    return ParsedFile(file, text, declarations)
