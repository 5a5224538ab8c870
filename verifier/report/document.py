"""The JSON document of ``bvverify check --json`` (contract: DESIGN.md section 4; extend, never break)."""

from __future__ import annotations

import json

from verifier.counterexamples import json_of
from verifier.results import CheckReport, Obligation, Status


def obligation_json(o: Obligation) -> dict[str, object]:
    return {
        "id": o.id,
        "kind": o.kind,
        "subject": o.subject,
        "status": o.status.value,
        "message": o.message,
        "counterexample": json_of(o.counterexample),
        "location": str(o.span) if o.span else None,
        "requirements": list(o.requirements),
        "details": o.details,
        # where a violation is located at its cause (verifier/obligations/diagnose.py): the rest of the chain
        "notes": list(o.notes),
        # the expected finding the spec declares on the claim (expect violated ...), and how it fared here
        "expectation": expectation_json(o),
    }


def expectation_json(o: Obligation) -> dict[str, object] | None:
    """``{"verdict", "reason", "scopes", "location", "outcome"}``; ``outcome`` is ``holds`` (status
    ``expected``), ``stale`` (status ``violated``: the claim is now proved or unknown) or ``not judged`` (the
    expectation is for another decider: the status is check's own verdict)."""
    e = o.expectation
    if e is None:
        return None
    outcome = ("holds" if o.status is Status.EXPECTED else "not judged" if not e.judged_by("check") else "stale")
    return {"verdict": e.verdict, "reason": e.reason, "scopes": list(e.scopes),
            "location": str(e.span) if e.span else None, "outcome": outcome}


def report_json(report: CheckReport) -> dict[str, object]:
    return {
        "spec": report.spec,
        "vehicle": report.vehicle,
        "summary": {s.value: report.count(s) for s in (Status.PROVED, Status.HOLDS, Status.VIOLATED, Status.UNKNOWN,
                                                        Status.EXPECTED)},
        "exit_code": report.exit_code,
        "obligations": [obligation_json(o) for o in report.obligations],
        # tool and z3 versions, sha256 of the spec and of every model file (no date: byte-identical output)
        "provenance": report.provenance.to_json() if report.provenance is not None else None,
        # located warnings (e.g. a mate script's phase tag that contradicts the geometry); never a verdict
        "warnings": [{"message": w.message, "location": str(w.span) if w.span else None, "notes": list(w.notes)}
                     for w in report.warnings],
        # lines that, changed, remove groups of violations (verifier/obligations/diagnose.py); never a verdict
        "causes": [c.to_json() for c in report.causes],
    }


def schema() -> dict[str, object]:
    """The JSON Schema (2020-12) of the document, shipped in the package as ``verifier/check.schema.json``."""
    from importlib.resources import files

    loaded: dict[str, object] = json.loads(files("verifier").joinpath("check.schema.json").read_text("utf-8"))
    return loaded


def dumps(document: dict[str, object]) -> str:
    """Deterministic text: sorted keys are not used, insertion order is the contract's order."""
    return json.dumps(document, indent=2, ensure_ascii=False) + "\n"
