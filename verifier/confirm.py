"""``check --confirm``: every solver verdict re-derived by the enumeration engine, and compared.

The enumeration engine (:mod:`verifier.enumerate_checks`) shares no decision code with z3: it runs
the semantics on every window a claim is about.  A verdict is *confirmed* when both engines give the
same status and the same facts behind it (the mismatching cells of a table, the failing tracks of a
perception claim, the colliding scenario pairs and unreachable actions of realizability, the
exercised cases of coverage).  Counterexamples of domain-wide claims are not compared: z3 shows any
failing window, enumeration the least one.  A disagreement is an internal error of bvverify (exit 4
on the command line).  A verdict the enumeration engine cannot re-derive (too many windows) or that
z3 left unknown is *not confirmed*, with the reason; it is never counted as confirmed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from verifier import model as m
from verifier.results import CheckReport, Obligation, Status

__all__ = ["CONFIRMABLE", "Confirmation", "ConfirmReport", "confirm_report", "confirmation_json", "render_confirmation",
           "verdict_key"]

CONFIRMABLE = frozenset({"table", "action", "perception", "situation", "determinism", "realizability", "coverage"})
"""The obligation kinds the enumeration engine re-derives (``trace`` needs no solver; ``behaviour``
is a simulation, not a solver verdict)."""


@dataclass(frozen=True, slots=True)
class Confirmation:
    """What the second engine said about one obligation.

    ``confirmed`` is True (same verdict), False (not re-derived, or the engines disagree; see
    ``disagreement``), or None for a kind the engine does not confirm."""

    id: str
    confirmed: bool | None
    note: str
    disagreement: bool = False
    first: str = ""
    """The first engine's verdict (a status)."""
    second: str = ""
    """The enumeration engine's verdict (a status), empty when it gave none."""


@dataclass(frozen=True, slots=True)
class ConfirmReport:
    """One :class:`Confirmation` per obligation of a report, in the report's order."""

    items: tuple[Confirmation, ...]

    @property
    def disagreements(self) -> tuple[Confirmation, ...]:
        return tuple(c for c in self.items if c.disagreement)

    @property
    def unconfirmed(self) -> tuple[Confirmation, ...]:
        return tuple(c for c in self.items if c.confirmed is False and not c.disagreement)

    @property
    def confirmed(self) -> tuple[Confirmation, ...]:
        return tuple(c for c in self.items if c.confirmed)


def verdict_key(o: Obligation) -> tuple[Any, ...]:
    """What two engines must agree on for ``o``: its status and the facts its verdict rests on."""
    cex = o.counterexample or {}
    facts: Any = None
    if o.kind == "table":
        facts = tuple((x["column"], x["published"], x["computed"]) for x in cex.get("mismatches", []))
    elif o.kind == "perception":
        facts = tuple(f["levels"] for f in cex.get("failing_tracks", []))
    elif o.kind == "realizability":
        facts = (tuple(tuple(c["scenarios"]) for c in cex.get("collisions", [])),
                 tuple(u["action"] for u in cex.get("unreachable", [])))
    elif o.kind == "coverage":
        exercised = (o.details or {}).get("exercised", {})
        facts = tuple(sorted((case, tuple(names)) for case, names in exercised.items()))
    return (o.status.value, facts)


def _describe(kind: str, key: tuple[Any, ...]) -> str:
    status, facts = key
    if not facts:
        return status
    if kind == "table":
        return f"{status} (" + "; ".join(f"{c} published {p}, computed {v}" for c, p, v in facts) + ")"
    return f"{status} {facts}"


def confirm_report(vehicle: m.Vehicle, report: CheckReport, engine_vehicle: m.Vehicle | None = None) -> ConfirmReport:
    """Re-derive every confirmable verdict of ``report`` by enumeration and compare.

    ``engine_vehicle`` is what the enumeration engine is run on (default ``vehicle``); the tests
    feed it a different circuit to show a disagreement is reported."""
    from verifier.enumerate_checks import Beyond, enumerate_circuit

    wanted = frozenset(o.kind for o in report.obligations if o.kind in CONFIRMABLE)
    second = {v.id: v for v in enumerate_circuit(engine_vehicle or vehicle, wanted)} if wanted else {}
    items = []
    for o in report.obligations:
        if o.kind == "bound":
            items.append(Confirmation(o.id, False, "not confirmed: the enumeration engine does not decide activity "
                                      "bounds (runs of many windows; z3 alone)", first=o.status.value))
            continue
        if o.kind not in CONFIRMABLE:
            items.append(Confirmation(o.id, None, "not a solver verdict: nothing to confirm", first=o.status.value))
            continue
        other = second.get(o.id)
        if other is None:
            items.append(Confirmation(o.id, False, "the enumeration engine has no such obligation", True,
                                      o.status.value, "absent"))
        elif isinstance(other, Beyond):
            items.append(Confirmation(o.id, False, f"not confirmed: {other.reason}", first=o.status.value))
        elif o.status is Status.UNKNOWN:
            items.append(Confirmation(o.id, False, f"not confirmed: z3 gave no verdict; enumeration says "
                                      f"{other.status.value}", first=o.status.value, second=other.status.value))
        elif verdict_key(o) == verdict_key(other):
            items.append(Confirmation(o.id, True, f"enumeration agrees: {o.status.value}", first=o.status.value,
                                      second=other.status.value))
        else:
            items.append(Confirmation(o.id, False, f"the engines disagree: z3 says {_describe(o.kind, verdict_key(o))}, "
                                      f"enumeration says {_describe(o.kind, verdict_key(other))}", True,
                                      o.status.value, other.status.value))
    return ConfirmReport(tuple(items))


def render_confirmation(confirmation: ConfirmReport, verbose: bool = False) -> str:
    """The text block ``check --confirm`` appends: every obligation with ``-v``, otherwise only the
    ones not confirmed, then a summary line."""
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
    total = sum(1 for c in confirmation.items if c.confirmed is not None)
    lines = (["confirm (enumeration engine):"] if lines else []) + lines
    lines.append(f"confirm summary: {len(confirmation.confirmed)} of {total} solver verdicts confirmed, "
                 f"{len(confirmation.unconfirmed)} not confirmed, {len(confirmation.disagreements)} disagreements")
    return "\n".join(lines) + "\n"


def confirmation_json(document: dict[str, Any], confirmation: ConfirmReport, exit_code: int) -> dict[str, Any]:
    """``document`` (a ``check --json`` document) with a ``confirmed`` and a ``confirmation`` field per
    obligation, a top-level ``confirmation`` summary, and ``exit_code`` set to ``exit_code``."""
    by_id = {c.id: c for c in confirmation.items}
    obligations = []
    for o in document["obligations"]:
        c = by_id[o["id"]]
        obligations.append({**o, "confirmed": c.confirmed, "confirmation": c.note})
    summary = {
        "engine": "enumerate",
        "confirmed": len(confirmation.confirmed),
        "not_confirmed": len(confirmation.unconfirmed),
        "disagreements": [{"id": c.id, "first": c.first, "enumerate": c.second, "message": c.note}
                          for c in confirmation.disagreements],
    }
    return {**document, "exit_code": exit_code, "obligations": obligations, "confirmation": summary}
