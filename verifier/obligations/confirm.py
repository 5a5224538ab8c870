"""``check --confirm``: every solver verdict re-derived by a second engine, and compared.

Two second engines, neither sharing decision code with z3:

* **Enumeration** (:mod:`verifier.obligations.enumerated`) runs the semantics on every window a claim is
  about.  A verdict is confirmed when both engines give the same status and the same facts behind
  it (the mismatching cells of a table, the failing tracks of a perception claim, the colliding
  scenario pairs and unreachable actions of realizability, the exercised cases of coverage).
  Counterexamples of domain-wide claims are not compared: z3 shows any failing window, enumeration
  the least one.
* **A second solver** (yices, :mod:`verifier.smt.smtlib`) for the obligations enumeration cannot
  re-derive (above :data:`verifier.concrete.batched.MAX_WINDOWS` windows or the work limit): each of the
  obligation's z3 queries is captured (:func:`capture_queries`, the same queries ``check`` asks,
  asked again), written as a self-contained SMT-LIB2 script, and answered by the second solver
  with the same time limit.  The verdict is confirmed when the second solver gives z3's answer,
  sat or unsat, on every query (the verdict is a function of those answers; every model z3 gives
  is replayed in the interpreter by :mod:`verifier.obligations.solver` as always).  ``bvverify export --smt2``
  writes the same scripts to a directory.

A disagreement is an internal error of bvverify (exit 4 on the command line).  A verdict no second
engine re-derives (too many windows and no second solver installed; a second-solver time limit,
``unknown`` or error; z3 itself left it, or one of its queries, unknown) is *not confirmed*, with the
reason; it is never counted as confirmed.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import z3

from verifier import __version__
from verifier.obligations import solver as smt_checks
from verifier import model as m
from verifier.counterexamples import Collisions, PerceptionFailure, TableMismatch, Unclassified
from verifier.results import SOLVER_KINDS, CheckReport, Obligation, Status
from verifier.smt import smtlib
from verifier.smt.steady import steady
from verifier.records import record

__all__ = ["CONFIRMABLE", "ENUMERATION", "INDEX", "Captured", "Confirmation", "ConfirmReport", "Query", "capture_queries",
           "compare_answers", "confirm_report", "confirmation_json", "render_confirmation", "smt2_files", "verdict_key"]

CONFIRMABLE = SOLVER_KINDS
"""The obligation kinds the second engines re-derive: every kind either engine decides (``trace`` needs no
solver; ``behaviour`` is a simulation, not a solver verdict; ``bound`` is z3's alone)."""
ENUMERATION = "enumerate"
INDEX = "index.json"
"""The file of an exported directory that maps each script to its obligation and z3's answer."""


@record
class Confirmation:
    """What the second engine said about one obligation.

    ``confirmed`` is True (same verdict), False (not re-derived, or the engines disagree; see
    ``disagreement``), or None for a kind no engine confirms."""

    id: str
    confirmed: bool | None
    note: str
    disagreement: bool = False
    first: str = ""
    """The first engine's verdict (a status; for a second-solver disagreement, z3's answer on the query)."""
    second: str = ""
    """The second engine's verdict (a status, or the second solver's answer), empty when it gave none."""
    engine: str = ""
    """Which second engine spoke: ``enumerate``, the second solver's name (``yices``), or empty."""


@record
class ConfirmReport:
    """One :class:`Confirmation` per obligation of a report, in the report's order; ``solver`` is the
    second solver's label (``yices 2.6.5``) when it was asked anything."""

    items: tuple[Confirmation, ...]
    solver: str = ""

    @property
    def disagreements(self) -> tuple[Confirmation, ...]:
        return tuple(c for c in self.items if c.disagreement)

    @property
    def unconfirmed(self) -> tuple[Confirmation, ...]:
        return tuple(c for c in self.items if c.confirmed is False and not c.disagreement)

    @property
    def confirmed(self) -> tuple[Confirmation, ...]:
        return tuple(c for c in self.items if c.confirmed)

    def by_engine(self) -> dict[str, int]:
        """How many verdicts each engine confirmed."""
        counts: dict[str, int] = {}
        for c in self.confirmed:
            counts[c.engine] = counts.get(c.engine, 0) + 1
        return counts


def verdict_key(o: Obligation) -> tuple[str, object]:
    """What two engines must agree on for ``o``: its status and the facts its verdict rests on."""
    facts: object = None
    match o.counterexample:
        case TableMismatch(mismatches=mismatches):
            facts = tuple((x.column, x.published, x.computed) for x in mismatches)
        case PerceptionFailure(failing_tracks=failing):
            facts = tuple(f.levels for f in failing)
        case Collisions(collisions=collisions, unreachable=unreachable):
            facts = (tuple(c.scenarios for c in collisions), tuple(u.action for u in unreachable))
        case Unclassified(kinds=kinds):
            facts = tuple((k.kind, k.count, k.example) for k in kinds)
    if o.kind == "coverage":
        exercised = (o.details or {}).get("exercised", {})
        assert isinstance(exercised, dict)
        facts = tuple(sorted((case, tuple(names)) for case, names in exercised.items()))
    return (o.status.value, facts)


def _describe(kind: str, key: tuple[Any, ...]) -> str:
    status, facts = key
    if not facts:
        return str(status)
    if kind == "table":
        return f"{status} (" + "; ".join(f"{c} published {p}, computed {v}" for c, p, v in facts) + ")"
    return f"{status} {facts}"


# The queries as SMT-LIB2 ---------------------------------------------------------------------------

@record
class Query:
    """One satisfiability query of an obligation, as z3 was asked it: ``number`` of ``count`` (in the
    order :mod:`verifier.obligations.solver` asks them), z3's answer, and the SMT-LIB2 script (:func:`smtlib.script`)."""

    obligation: str
    number: int
    count: int
    z3: str
    text: str

    @property
    def file(self) -> str:
        """The stable file name: the obligation id with ``/`` as ``.`` (other characters outside
        ASCII letters, digits and ``_`` as ``~hhhh``), then the query number."""
        stem = "".join(c if c.isascii() and (c.isalnum() or c == "_") else "." if c == "/" else f"~{ord(c):04x}"
                       for c in self.obligation)
        return f"{stem}.q{self.number:03d}.smt2"


@record
class Captured:
    """One obligation decided again by z3 with its queries recorded: the verdict of that run and the queries."""

    obligation: Obligation
    queries: tuple[Query, ...]


class _Recording(smt_checks._Query):
    """A query of :mod:`verifier.obligations.solver` that records what it asserts and z3's answer; everything
    else is the wrapped query's (only the public methods of ``_Query`` are used)."""

    def __init__(self, inner: smt_checks._Query, log: list[tuple[list[z3.BoolRef], z3.CheckSatResult]]):
        self._inner = inner
        self._log = log
        self._asserted: list[z3.BoolRef] = []

    def add(self, *constraints: z3.BoolRef) -> None:
        self._asserted.extend(constraints)
        self._inner.add(*constraints)

    def check(self) -> z3.CheckSatResult:
        status = self._inner.check()
        self._log.append((list(self._asserted), status))
        return status

    def model(self) -> z3.ModelRef:
        return self._inner.model()

    def least_model(self, choices: Sequence[Sequence[z3.BoolRef]]) -> z3.ModelRef:
        return self._inner.least_model(choices)  # choosing a counterexample, not a verdict: not recorded

    def reason_unknown(self) -> str:
        return self._inner.reason_unknown()


class _RecordingSession(smt_checks._Session):
    """A check session whose every verdict query is recorded into :attr:`log`."""

    def __init__(self, vehicle: m.Vehicle, options: smt_checks.SolverOptions):
        super().__init__(vehicle, options)
        self.log: list[tuple[list[z3.BoolRef], z3.CheckSatResult]] = []

    def solver(self) -> smt_checks._Query:
        return _Recording(super().solver(), self.log)

    def preprocessed_solver(self) -> smt_checks._Query:
        return _Recording(super().preprocessed_solver(), self.log)


def _one_each(vehicle: m.Vehicle, kind: str) -> Iterator[m.Vehicle]:
    """``vehicle`` cut down so that the check of ``kind`` yields one obligation per cut (the queries
    of a cut are that obligation's): a table row, a scenario, a situation, an intent; the whole vehicle
    for the kinds with one obligation; nothing for a claim the spec does not make."""
    claimed = {"robust": vehicle.robust is not None, "exhaustive": vehicle.exhaustive is not None}
    if not claimed.get(kind, True):
        return  # a claim the spec does not make has no obligation to cut
    if kind == "table":
        for table in vehicle.tables:
            for row in table.rows:
                yield dataclasses.replace(vehicle, tables=tuple(dataclasses.replace(t, rows=(row,) if t is table else ())
                                                                for t in vehicle.tables))
    elif kind in ("action", "perception", "robust"):
        for scenario in vehicle.scenarios:
            yield dataclasses.replace(vehicle, scenarios=(scenario,))
    elif kind == "situation":
        for situation in vehicle.situations:
            yield dataclasses.replace(vehicle, situations=(situation,))
    elif kind == "intent":
        for intent in vehicle.intents:
            yield dataclasses.replace(vehicle, intents=(intent,))
    else:
        yield vehicle


def _check(kind: str, vehicle: m.Vehicle, session: smt_checks._Session) -> list[Obligation]:
    options = session.options
    if kind == "table":
        return smt_checks.check_tables(vehicle, options, session)
    if kind == "action":
        return smt_checks.check_actions(vehicle, options, session)
    if kind == "perception":
        return smt_checks.check_perception(vehicle, options, session)
    if kind == "situation":
        return smt_checks.check_situations(vehicle, options, session)
    if kind == "determinism":
        return [smt_checks.check_determinism(vehicle, options, session)]
    if kind == "realizability":
        return [smt_checks.check_realizability(vehicle, options, session)]
    if kind == "coverage":
        return [smt_checks.check_coverage(vehicle, options, session)]
    if kind == "intent":
        return smt_checks.check_intents(vehicle, options, session)
    if kind == "robust":
        return smt_checks.check_robust(vehicle, options, session)
    if kind == "exhaustive":
        return smt_checks.check_exhaustive(vehicle, options, session)
    raise ValueError(f"not a solver obligation kind: {kind!r}")


def capture_queries(vehicle: m.Vehicle, timeout_s: float = 10.0, kinds: frozenset[str] | None = None) -> list[Captured]:
    """Every solver obligation of ``vehicle`` (or those of ``kinds``), in catalogue order, decided
    again by z3 exactly as ``check`` decides it (same queries, time limit and seed; one session, the
    cyclic collector paused), with each verdict query recorded as an SMT-LIB2 script."""
    if vehicle.stimulus is None:
        return []
    from verifier.results import KIND_ORDER

    ordered = [k for k in KIND_ORDER if k in CONFIRMABLE and (kinds is None or k in kinds)]
    captured: list[Captured] = []
    with steady():
        session = _RecordingSession(vehicle, smt_checks.SolverOptions(timeout_s=timeout_s))
        for kind in ordered:
            for cut in _one_each(vehicle, kind):
                session.log.clear()
                found = _check(kind, cut, session)
                assert len(found) == 1, f"{kind}: a cut of the vehicle gave {len(found)} obligations, not one"
                obligation = found[0]
                count = len(session.log)
                queries = []
                for number, (assertions, status) in enumerate(session.log, start=1):
                    word = smtlib.status_word(status)
                    comments = (f"bvverify {__version__}: obligation {obligation.id}, query {number} of {count}",
                                f"spec: {vehicle.file}",
                                f"z3 {z3.get_version_string()} answered {word}; the obligation is {obligation.status.value}")
                    queries.append(Query(obligation.id, number, count, word,
                                         smtlib.script(assertions, session.ctx, comments, word)))
                captured.append(Captured(obligation, tuple(queries)))
    return captured


def smt2_files(vehicle: m.Vehicle, captured: Sequence[Captured], timeout_s: float) -> dict[str, str]:
    """What ``bvverify export --smt2 DIR`` writes: one script per query, and :data:`INDEX` (JSON:
    every obligation with its verdict and files, every file with its obligation, query number and
    z3's answer)."""
    files: dict[str, str] = {}
    obligations, queries = [], []
    for item in captured:
        for q in item.queries:
            assert q.file not in files, f"two queries named {q.file}"
            files[q.file] = q.text
            queries.append({"file": q.file, "obligation": q.obligation, "query": q.number, "of": q.count, "z3": q.z3})
        obligations.append({"id": item.obligation.id, "kind": item.obligation.kind.value,
                            "status": item.obligation.status.value, "files": [q.file for q in item.queries]})
    index = {"tool": "bvverify", "version": __version__, "z3": z3.get_version_string(), "spec": vehicle.file,
             "vehicle": vehicle.name, "logic": smtlib.LOGIC, "timeout_s": timeout_s,
             "obligations": obligations, "queries": queries}
    files[INDEX] = json.dumps(index, indent=1, ensure_ascii=False) + "\n"
    return files


def compare_answers(queries: Sequence[Query], answers: Sequence[smtlib.Answer], name: str) -> tuple[bool | None, str, str, str]:
    """z3's answers on ``queries`` against the second solver's (``name``): ``(True, note, ...)`` when they
    agree on every query, ``(None, note, ...)`` when some query is undecided by either (not confirmed),
    ``(False, note, z3's answer, the other's)`` at the first query on which one says sat and the other
    unsat (a disagreement)."""
    for q, a in zip(queries, answers):
        if q.z3 in ("sat", "unsat") and a.status in ("sat", "unsat") and q.z3 != a.status:
            return False, (f"the solvers disagree on query {q.number} of {q.count} ({q.file}): z3 says {q.z3}, "
                           f"{name} says {a.status}"), q.z3, a.status
    for q, a in zip(queries, answers):
        if q.z3 not in ("sat", "unsat"):
            return None, f"z3 left query {q.number} of {q.count} ({q.file}) unknown; {name} says {a.status}", q.z3, a.status
        if a.status not in ("sat", "unsat"):
            return None, f"{name} gave no answer on query {q.number} of {q.count} ({q.file}): {a.detail}", q.z3, a.status
    if len(queries) == 1:
        return True, f"{name} agrees on its one query ({queries[0].z3})", "", ""
    sat = sum(1 for q in queries if q.z3 == "sat")
    return True, f"{name} agrees on all {len(queries)} queries ({sat} sat, {len(queries) - sat} unsat)", "", ""


# Confirming a report ------------------------------------------------------------------------------

def confirm_report(vehicle: m.Vehicle, report: CheckReport, engine_vehicle: m.Vehicle | None = None,
                   timeout_s: float = 10.0,
                   find_solver: Callable[[], smtlib.SecondSolver | None] | None = None) -> ConfirmReport:
    """Re-derive every confirmable verdict of ``report`` by enumeration, or by the second solver where
    enumeration cannot, and compare.

    ``engine_vehicle`` is what the second engines are run on (default ``vehicle``); the tests feed
    it a different circuit to show a disagreement is reported.  ``timeout_s`` is the time limit per
    query of z3 (asked again) and of the second solver; ``find_solver`` (default
    :func:`smtlib.find_solver`) locates the second solver."""
    from verifier.obligations.enumerated import Beyond, enumerate_circuit

    engine_vehicle = engine_vehicle or vehicle
    wanted = frozenset(o.kind for o in report.obligations if o.kind in CONFIRMABLE)
    second = {v.id: v for v in enumerate_circuit(engine_vehicle, wanted)} if wanted else {}
    beyond = [o for o in report.obligations if isinstance(second.get(o.id), Beyond) and o.status is not Status.UNKNOWN]
    by_solver, solver = _solver_confirmations(engine_vehicle, beyond, timeout_s, find_solver or smtlib.find_solver)
    items = []
    for o in report.obligations:
        if o.kind == "bound":
            items.append(Confirmation(o.id, False, "not confirmed: one engine decides an activity bound (enumeration "
                                      "over one window when it is enumerable, else z3; z3 alone with --activity), "
                                      "and --confirm does not run the other", first=o.status.value))
            continue
        if o.kind not in CONFIRMABLE:
            what = ("no second engine re-derives this kind (z3 alone decides it)" if o.kind == "bound"
                    else "not a solver verdict: nothing to confirm")
            items.append(Confirmation(o.id, None, what, first=o.status.value))
            continue
        other = second.get(o.id)
        if other is None:
            items.append(Confirmation(o.id, False, "the enumeration engine has no such obligation", True,
                                      o.status.value, "absent", ENUMERATION))
        elif isinstance(other, Beyond) and o.id in by_solver:
            items.append(by_solver[o.id])
        elif isinstance(other, Beyond):
            items.append(Confirmation(o.id, False, f"not confirmed: {other.reason}" + (
                "" if o.status is Status.UNKNOWN else _no_solver_note()), first=o.status.value))
        elif o.status is Status.UNKNOWN:
            items.append(Confirmation(o.id, False, f"not confirmed: z3 gave no verdict; enumeration says "
                                      f"{other.status.value}", first=o.status.value, second=other.status.value))
        elif verdict_key(o) == verdict_key(other):
            items.append(Confirmation(o.id, True, f"enumeration agrees: {o.status.value}", first=o.status.value,
                                      second=other.status.value, engine=ENUMERATION))
        else:
            items.append(Confirmation(o.id, False, f"the engines disagree: z3 says {_describe(o.kind, verdict_key(o))}, "
                                      f"enumeration says {_describe(o.kind, verdict_key(other))}", True,
                                      o.status.value, other.status.value, ENUMERATION))
    return ConfirmReport(tuple(items), solver.label if solver is not None and beyond else "")


def _no_solver_note() -> str:
    return (f"; and the second solver ({smtlib.BINARY}, PyPI {smtlib.DISTRIBUTION}) is not installed, so no "
            "second engine re-derived it")


def _solver_confirmations(vehicle: m.Vehicle, obligations: Sequence[Obligation], timeout_s: float,
                          find_solver: Callable[[], smtlib.SecondSolver | None]
                          ) -> tuple[dict[str, Confirmation], smtlib.SecondSolver | None]:
    """The second solver's confirmation of each of ``obligations`` (decided verdicts enumeration could
    not re-derive): their queries captured from z3 and answered by the second solver."""
    if not obligations:
        return {}, None
    solver = find_solver()
    if solver is None:
        return {}, None
    captured = {c.obligation.id: c for c in capture_queries(vehicle, timeout_s, frozenset(o.kind for o in obligations))}
    name = solver.name
    found: dict[str, Confirmation] = {}
    for o in obligations:
        item = captured.get(o.id)
        first = o.status.value
        if item is None:
            found[o.id] = Confirmation(o.id, False, f"z3, asked again for {name}, has no such obligation", True, first,
                                       "absent", name)
            continue
        again = item.obligation
        if verdict_key(again) != verdict_key(o):
            if Status.UNKNOWN in (again.status, o.status):
                found[o.id] = Confirmation(o.id, False, f"not confirmed: z3, asked again for {name}, gave no verdict",
                                           first=first, engine=name)
            else:
                found[o.id] = Confirmation(o.id, False, f"z3 asked again says {_describe(o.kind, verdict_key(again))}, "
                                           f"not {_describe(o.kind, verdict_key(o))}", True, first,
                                           again.status.value, "z3")
            continue
        if not item.queries:
            found[o.id] = Confirmation(o.id, False, f"not confirmed: decided without a solver query (from the logic's "
                                       f"structure), so there is nothing for {name} to re-solve", first=first)
            continue
        answers = [smtlib.solve(solver, q.text, timeout_s) for q in item.queries]
        agreed, note, z3_said, other_said = compare_answers(item.queries, answers, name)
        if agreed:
            found[o.id] = Confirmation(o.id, True, f"{note}: {first}", first=first, second=first, engine=name)
        elif agreed is None:
            found[o.id] = Confirmation(o.id, False, f"not confirmed: {note}", first=first, engine=name)
        else:
            found[o.id] = Confirmation(o.id, False, note, True, z3_said, other_said, name)
    return found, solver


def render_confirmation(confirmation: ConfirmReport, verbose: bool = False) -> str:
    """The text block ``check --confirm`` appends: every obligation with ``-v``, otherwise only the
    ones not confirmed, then a summary line naming the engine that confirmed each verdict."""
    lines = []
    for c in confirmation.items:
        if c.confirmed is None:
            continue
        if c.disagreement:
            lines.append(f"  {'DISAGREE':<13} {c.id:<30} {c.note}")
        elif not c.confirmed:
            lines.append(f"  {'NOT CONFIRMED':<13} {c.id:<30} {c.note}")
        elif verbose:
            lines.append(f"  {'confirmed':<13} {c.id:<30} {c.note}")
    engines = "enumeration engine" + (f"; {confirmation.solver} on the SMT-LIB2 queries" if confirmation.solver else "")
    total = sum(1 for c in confirmation.items if c.confirmed is not None)
    lines = ([f"confirm ({engines}):"] if lines else []) + lines
    counts = confirmation.by_engine()
    who = ", ".join(f"{n} by {'enumeration' if engine == ENUMERATION else engine}" for engine, n in sorted(
        counts.items(), key=lambda item: item[0] != ENUMERATION))
    lines.append(f"confirm summary: {len(confirmation.confirmed)} of {total} solver verdicts confirmed, "
                 f"{len(confirmation.unconfirmed)} not confirmed, {len(confirmation.disagreements)} disagreements"
                 + (f" ({who})" if who else ""))
    return "\n".join(lines) + "\n"


def confirmation_json(document: dict[str, Any], confirmation: ConfirmReport, exit_code: int) -> dict[str, Any]:
    """``document`` (a ``check --json`` document) with a ``confirmed``, ``confirmation`` and
    ``confirmed_by`` field per obligation, a top-level ``confirmation`` summary, and ``exit_code``
    set to ``exit_code``."""
    by_id = {c.id: c for c in confirmation.items}
    obligations = []
    for o in document["obligations"]:
        c = by_id[o["id"]]
        obligations.append({**o, "confirmed": c.confirmed, "confirmation": c.note,
                            "confirmed_by": c.engine if c.confirmed else None})
    summary = {
        "engine": ENUMERATION,
        "second_solver": confirmation.solver or None,
        "by_engine": confirmation.by_engine(),
        "confirmed": len(confirmation.confirmed),
        "not_confirmed": len(confirmation.unconfirmed),
        "disagreements": [{"id": c.id, "engine": c.engine, "first": c.first, "second": c.second,
                           **({"enumerate": c.second} if c.engine == ENUMERATION else {}), "message": c.note}
                          for c in confirmation.disagreements],
    }
    return {**document, "exit_code": exit_code, "obligations": obligations, "confirmation": summary}
