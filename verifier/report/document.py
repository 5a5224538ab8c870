"""The JSON document of ``bvverify check --json`` (contract: DESIGN.md section 4; extend, never break)."""

from __future__ import annotations

import json
import math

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
    """Deterministic text: sorted keys are not used, insertion order is the contract's order.  The text is
    ``json.dumps(document, indent=2, ensure_ascii=False) + "\\n"``, byte for byte (tests/test_cli.py compares
    the two on random documents), written by :func:`_indented`: an indented document is written by json's
    pure-Python encoder, which took 1.8 s of the 45 MB document of a 10,000-neuron grid cell (issue 30)."""
    return _indented(document) + "\n"


def _float(value: float) -> str:
    """A float as json writes it (``allow_nan``: ``NaN``, ``Infinity``, ``-Infinity``)."""
    if value != value:
        return "NaN"
    if value in (math.inf, -math.inf):
        return "Infinity" if value > 0 else "-Infinity"
    return float.__repr__(value)


def _key(key: object) -> str:
    """A dict key as json writes it: a string, or a float, bool, None or int converted to one."""
    if isinstance(key, str):
        return key
    if isinstance(key, float):
        return _float(key)
    if key is True or key is False or key is None:
        return {True: "true", False: "false", None: "null"}[key]
    if isinstance(key, int):
        return int.__repr__(key)
    raise TypeError(f"keys must be str, int, float, bool or None, not {key.__class__.__name__}")


def _indented(document: object) -> str:
    """``json.dumps(document, indent=2, ensure_ascii=False)``: the same tests in the same order per value, one
    recursion appending to one list instead of json's nested generators."""
    parts: list[str] = []
    append = parts.append
    string = json.encoder.encode_basestring

    def write(value: object, newline: str) -> None:
        if isinstance(value, str):
            append(string(value))
        elif value is None:
            append("null")
        elif value is True:
            append("true")
        elif value is False:
            append("false")
        elif isinstance(value, int):
            append(int.__repr__(value))
        elif isinstance(value, float):
            append(_float(value))
        elif isinstance(value, (list, tuple)):
            if not value:
                append("[]")
                return
            inner = newline + "  "
            separator = "," + inner
            if all(type(item) is str for item in value):  # a list of names (a counterexample's spikes)
                append("[" + inner + separator.join(map(string, value)) + newline + "]")
                return
            append("[")
            for k, item in enumerate(value):
                append(separator if k else inner)
                write(item, inner)
            append(newline + "]")
        elif isinstance(value, dict):
            if not value:
                append("{}")
                return
            inner = newline + "  "
            separator = "," + inner
            if all(type(item) is int for item in value.values()) and all(type(key) is str for key in value):
                # a neuron's numbers by name (a counterexample's potentials per step): most of a large document
                append("{" + inner + separator.join([f"{string(key)}: {item!r}" for key, item in value.items()])
                       + newline + "}")
                return
            append("{")
            for k, (key, item) in enumerate(value.items()):
                append(separator if k else inner)
                append(string(_key(key)))
                append(": ")
                write(item, inner)
            append(newline + "}")
        else:
            raise TypeError(f"Object of type {value.__class__.__name__} is not JSON serializable")

    write(document, "\n")
    return "".join(parts)
