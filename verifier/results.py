"""Verdicts are values: every obligation ends proved, violated (with a counterexample) or unknown."""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import field, replace

from verifier.counterexamples import Counterexample, StaleExpectation
from verifier.errors import Diagnostic
from verifier.model import Expectation, Span
from verifier.records import record


@record
class InputFile:
    """One file a verdict depends on: ``role`` is ``spec``, ``import`` (a model the spec imports),
    ``mate`` (a mate motion of a ``simulate`` line) or ``body`` (the simulated vehicle body)."""

    path: str
    role: str
    sha256: str


@record
class Provenance:
    """The tool's version, the z3 version it links, and every input file with its hash (spec first)."""

    tool_version: str
    z3_version: str
    files: tuple[InputFile, ...]

    @property
    def spec(self) -> InputFile:
        return self.files[0]

    def to_json(self) -> dict[str, object]:
        """The ``provenance`` object of ``check --json`` and ``report.json``."""
        return {"tool": "bvverify", "version": self.tool_version, "z3": self.z3_version,
                "spec": {"path": self.spec.path, "sha256": self.spec.sha256},
                "models": [{"path": f.path, "role": f.role, "sha256": f.sha256} for f in self.files[1:]]}


class Status(enum.Enum):
    """Ordered from best to worst by what the exit code makes of them; ``unknown`` is never a pass.

    ``expected`` is a violation declared in the spec with its reason (``expect violated "..."``) and still
    found: neither a pass nor a failure (exit 0 by itself, but never counted as proved).  An expectation that
    no longer holds (the claim now proved or unknown) is ``violated`` (:mod:`verifier.results`)."""

    PROVED = "proved"
    HOLDS = "holds"
    """A closed-loop claim that held on the evidence that decided it (the simulated motions of the spec, or a
    statistical estimate over sampled motions): a pass for the exit code, never called proved (only a
    solver or the structure checks prove)."""
    EXPECTED = "expected"
    UNKNOWN = "unknown"
    VIOLATED = "violated"

    @property
    def passed(self) -> bool:
        """Proved, or held on its evidence: what the outputs list as holding (never ``expected`` or ``unknown``)."""
        return self in (Status.PROVED, Status.HOLDS)


@record
class Obligation:
    """One proof obligation and its verdict.

    ``counterexample`` is a value of :mod:`verifier.counterexamples` (its ``to_json()`` is the JSON
    contract's ``counterexample``), so renderers never need the solver.
    """

    id: str
    kind: Kind
    subject: str
    status: Status
    message: str
    counterexample: Counterexample | None = None
    span: Span | None = field(default=None, compare=False)
    requirements: tuple[str, ...] = ()
    details: Mapping[str, object] | None = None
    notes: tuple[str, ...] = ()
    """The rest of the chain when the violation is located at its cause (:mod:`verifier.obligations.diagnose`)."""
    expectation: Expectation | None = None
    """The expected finding the spec declares on the claim, if any (:mod:`verifier.results`): the status
    says how it fared (``expected``: still found; ``violated`` with a
    :class:`verifier.counterexamples.StaleExpectation`: stale; otherwise not judged by this decider)."""


@record
class Cause:
    """A line that can be wrong and the violations a change of it removes."""

    span: Span | None
    what: str
    """What is on that line, e.g. ``the stimulus model's sector order``."""
    change: str
    """The edit that removes the violations, e.g. ``sectors R C L instead of L C R``."""
    explains: tuple[str, ...]
    """Ids of the violated obligations this cause explains, in report order."""

    def to_json(self) -> dict[str, object]:
        return {"location": str(self.span) if self.span else None, "cause": self.what, "change": self.change,
                "obligations": list(self.explains)}

    def text(self) -> str:
        return f"{self.what}: {self.change}"


EVIDENCE = {"trace": "structure", "behaviour": "simulation", "headon": "headon", "planar": "abstraction",
            "statistical": "statistical"}
"""What backs a verdict of each kind: ``solver`` (proved over every input the stimulus model allows,
the default), ``structure`` (the spec's links, checked exhaustively), ``simulation`` (the simulated
motions of the spec only -- evidence, never a proof over all motions), ``headon`` (z3 over every head-on mate
motion of a class: bounded to a horizon, or unbounded by k-induction), ``abstraction`` (reachability over a finite
abstraction of every planar mate motion of a class, every horizon), ``statistical`` (an estimate over a declared
distribution of sampled motions at a declared confidence -- statistical evidence, never a proof)."""
EVIDENCE_TEXT = {"solver": "proved over all inputs", "structure": "checked over the whole spec",
                 "simulation": "shown on the simulated motions (evidence, not a proof)",
                 "headon": "proved over every head-on mate motion of a class (bounded to H ticks, or unbounded)",
                 "abstraction": "proved over every planar mate motion of a class (by a finite abstraction)",
                 "statistical": "estimated on sampled motions at a declared confidence (statistical evidence, not a proof)"}
EVIDENCE_ORDER = ("structure", "solver", "headon", "abstraction", "simulation", "statistical")


def evidence_of(kind: str) -> str:
    """``solver``, ``structure``, ``simulation`` or ``statistical`` (:data:`EVIDENCE`)."""
    return EVIDENCE.get(kind, "solver")


class ExitCode(enum.IntEnum):
    """bvverify's exit codes, the one place they are defined (README, *Exit codes*; each command's epilog)."""

    OK = 0
    """every obligation proved, held or expected as declared"""
    VIOLATED = 1
    """some obligation violated (synth: no circuit exists within the limits)"""
    USAGE = 2
    """the spec or the command line is wrong"""
    UNKNOWN = 3
    """nothing violated, but some obligation is unknown"""
    INTERNAL = 4
    """a bug in bvverify, never a verdict"""


class Kind(enum.StrEnum):
    """The kinds of obligation, in the order ``check`` runs and reports them; ``--only`` choices, SARIF
    rules and report sections are derived from this enum (a member is its string, so JSON is unchanged)."""

    TRACE = "trace"
    TABLE = "table"
    ACTION = "action"
    PERCEPTION = "perception"
    SITUATION = "situation"
    DETERMINISM = "determinism"
    REALIZABILITY = "realizability"
    COVERAGE = "coverage"
    INTENT = "intent"
    EXHAUSTIVE = "exhaustive"
    ROBUST = "robust"
    BOUND = "bound"
    BEHAVIOUR = "behaviour"
    HEADON = "headon"
    PLANAR = "planar"
    STATISTICAL = "statistical"

    @property
    def heading(self) -> str:
        """A human title, e.g. ``Published table`` (``str.title`` is taken)."""
        return _KIND_TEXT[self][0]

    @property
    def description(self) -> str:
        return _KIND_TEXT[self][1]

    @property
    def solver(self) -> bool:
        """Decided by a solver (or the enumeration engine) over the input domain."""
        return self not in (Kind.TRACE, Kind.BEHAVIOUR, Kind.HEADON, Kind.PLANAR, Kind.STATISTICAL)


_KIND_TEXT = {
    Kind.TRACE: ("Traceability", "Every requirement, partition, neuron, case and scenario is linked across the four phases."),
    Kind.TABLE: ("Published table", "Every published cell of the table equals the final potential the circuit computes."),
    Kind.ACTION: ("Intended action", "Each scenario yields exactly its intended wheel action."),
    Kind.PERCEPTION: ("Perception", "Every clearly classified window of a scenario's motion class, at any distance the "
                      "class allows, yields the scenario's intended action."),
    Kind.SITUATION: ("Situation", "Every window a declared situation stands for yields the situation's intended action."),
    Kind.DETERMINISM: ("Determinism", "No reachable output state satisfies two guards of an exclusive logic at once."),
    Kind.REALIZABILITY: ("Realizability", "Scenarios needing different actions give different outputs, and every "
                         "intended action is reachable."),
    Kind.COVERAGE: ("Coverage", "Every guarded case of the logic is selected by some scenario."),
    Kind.INTENT: ("Intent", "Every window a declared intent pattern matches, over the whole input domain, yields the "
                  "intent's action."),
    Kind.EXHAUSTIVE: ("Exhaustiveness", "Every window with the mate in view is of one of the six motion classes (in "
                      "their general meaning) or matched by a declared intent or situation."),
    Kind.ROBUST: ("Mate speed", "Every scenario's class, crossed at any mate speed in the declared range (a slower "
                  "mate dwells in a sector, a faster one skips sectors), yields the scenario's action."),
    Kind.BOUND: ("Activity bounds", "No run of the declared length, on any input the stimulus model allows, exceeds "
                 "a declared limit on spikes per step, spikes per neuron or total potential (epileptic activity)."),
    Kind.BEHAVIOUR: ("Behaviour", "The vehicle's simulated behaviour meets its requirement."),
    Kind.HEADON: ("Head-on proof", "A closed-loop contract holds for every mate motion on the vehicle's heading line "
                  "of a class, up to a horizon or for every horizon (z3; check --closed-loop)."),
    Kind.PLANAR: ("Planar proof", "No-collision holds for every planar mate motion of a class, for every horizon "
                  "(reachability over a finite abstraction; check --closed-loop)."),
    Kind.STATISTICAL: ("Statistical guarantee", "A contract holds with at least the declared probability over its "
                       "declared distribution of sampled motions, at the declared confidence (statistical model "
                       "checking: evidence, not a proof)."),
}
KIND_ORDER = tuple(k.value for k in Kind)
SOLVER_KINDS = frozenset(k.value for k in Kind if k.solver and k is not Kind.BOUND)
"""The kinds either engine decides (:mod:`verifier.obligations.engines`); ``bound`` is decided by z3 alone, over runs of
many windows (:mod:`verifier.obligations.bounds`)."""


SPEC_WIDE = frozenset({Kind.DETERMINISM, Kind.REALIZABILITY, Kind.COVERAGE})
"""The kinds with one obligation per spec, whose id is the kind alone."""


def obligation_id(kind: Kind, subject: str = "", table: str | None = None) -> str:
    """The id of an obligation, made here only: ``kind/subject`` (``table/SCENARIO``, ``behaviour/CONTRACT``,
    ...), the kind alone for the :data:`SPEC_WIDE` kinds, and ``table/TABLE/SCENARIO`` for a row of one of
    several tables (``table`` given only then)."""
    if kind in SPEC_WIDE:
        return kind.value
    return f"{kind.value}/{table}/{subject}" if table is not None else f"{kind.value}/{subject}"


def table_row_id(tables: int, table: str, scenario: str) -> str:
    """The id of the ``table`` obligation of ``scenario``'s row in table ``table`` of a spec with ``tables`` tables."""
    return obligation_id(Kind.TABLE, scenario, table if tables > 1 else None)


@record
class CheckReport:
    """Every obligation's verdict for one spec; ``provenance`` says what they were computed from."""

    spec: str
    vehicle: str
    obligations: tuple[Obligation, ...]
    seconds: float = field(default=0.0, compare=False)
    provenance: Provenance | None = field(default=None, compare=False)
    warnings: tuple[Diagnostic, ...] = ()
    """Located warnings (e.g. a mate script's phase tag that contradicts the geometry); never change a verdict."""
    causes: tuple[Cause, ...] = ()
    """Lines that, changed, remove groups of violations (:mod:`verifier.obligations.diagnose`); never change a verdict."""

    def count(self, status: Status) -> int:
        return sum(1 for o in self.obligations if o.status is status)

    def by_evidence(self) -> dict[str, dict[str, int]]:
        """Counts per status for each kind of evidence present (solver, structure, simulation)."""
        result: dict[str, dict[str, int]] = {}
        for o in self.obligations:
            counts = result.setdefault(evidence_of(o.kind), {s.value: 0 for s in Status})
            counts[o.status.value] += 1
        return {k: result[k] for k in EVIDENCE_ORDER if k in result}

    def expected(self) -> tuple[Obligation, ...]:
        """The obligations whose declared expected finding still holds (status ``expected``)."""
        return tuple(o for o in self.obligations if o.status is Status.EXPECTED)

    def declares_expectations(self) -> bool:
        """Whether some obligation carries an expectation of the spec (judged here or not)."""
        return any(o.expectation is not None for o in self.obligations)

    @property
    def exit_code(self) -> ExitCode:
        """0 all proved, held or expected; 1 some violated (a stale expectation included); 3 nothing violated but
        something unknown."""
        if self.count(Status.VIOLATED):
            return ExitCode.VIOLATED
        if self.count(Status.UNKNOWN):
            return ExitCode.UNKNOWN
        return ExitCode.OK


# Expected findings: a verdict judged against the expectation the spec declares on its claim.
#
# A contract may say ``expect violated [on check|fuzz] "reason"`` (spec/SEMANTICS.md, *Expected findings*):
# the claim is known to be violated, for that reason.  Each decider in the expectation's scope judges it:
#
# * the decider finds the claim **violated**: the expectation still holds, the verdict becomes ``expected``
#   (neither a pass nor a failure; the evidence, the counterexample, is kept);
# * the decider finds it **proved or unknown**: the expectation is *stale* -- a violation of the expectation,
#   with a :class:`~verifier.counterexamples.StaleExpectation` saying what was expected and what was found;
# * a decider **outside** the scope gives its verdict unchanged; the obligation still carries the
#   expectation, so every renderer can say that another decider judges it.
#
# ``check`` judges with :func:`judge` on each ``behaviour`` obligation; ``fuzz`` applies the same rule to a
# property's outcome (:func:`fuzz_status`).

FUZZ_EXPECTED = "expected"
"""``fuzz --json``'s status of a property whose expected finding was found again."""
FUZZ_STALE = "stale"
"""``fuzz --json``'s status of a property whose expected finding was not found by this run."""


def stale_message(expectation: Expectation, decider: str, found: str, message: str) -> str:
    """What a stale expectation says: what was declared, and what the decider found instead."""
    where = "check's simulated motions" if decider == "check" else "fuzzing"
    return (f"stale expectation: the spec expects this contract violated ({expectation.reason}), but {where} "
            f"now find {'that it holds' if found == 'holds' else f'it {found}'}: {message}; if the design changed, "
            f"remove or update the expect line")


def judge_expectation(obligation: Obligation, expectation: Expectation | None, decider: str = "check") -> Obligation:
    """``obligation`` judged against ``expectation`` by ``decider`` (module docstring)."""
    if expectation is None:
        return obligation
    if not expectation.judged_by(decider):
        return replace(obligation, expectation=expectation)
    if obligation.status is Status.VIOLATED:
        return replace(obligation, status=Status.EXPECTED, expectation=expectation)
    found = obligation.status.value
    stale = StaleExpectation(expectation.verdict, found, expectation.reason, decider, obligation.message)
    return replace(obligation, status=Status.VIOLATED, expectation=expectation, counterexample=stale,
                   message=stale_message(expectation, decider, found, obligation.message))


def fuzz_status(expectation: Expectation | None, failed: bool) -> str:
    """A fuzzed property's status: ``failed``/``passed`` without an expectation fuzz judges;
    ``expected`` (found again) or ``stale`` (not found by this run) with one."""
    if expectation is None or not expectation.judged_by("fuzz"):
        return "failed" if failed else "passed"
    return FUZZ_EXPECTED if failed else FUZZ_STALE
