"""CI formats for ``bvverify check --junit FILE`` and ``--sarif FILE``.

JUnit XML: one ``<testsuite>`` (inside ``<testsuites>``), one ``<testcase>`` per obligation;
a violated obligation has a ``<failure>``, an unknown one an ``<error>`` (so a CI never counts
it as a pass).  SARIF 2.1.0: one run, tool driver ``bvverify`` with one rule per obligation
kind, one result per obligation: ``kind: fail`` (level ``error``) for violated, ``kind: fail``
(level ``warning``) for unknown, ``kind: pass`` (level ``none``) for proved, each located at the
obligation's span.  Both are deterministic (no timestamps, no durations) and written atomically.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path, PurePosixPath
from typing import Any
from urllib.parse import quote

from verifier import model as m
from verifier.results import KIND_ORDER, CheckReport, Obligation, Status

SARIF_SCHEMA = "https://json.schemastore.org/sarif-2.1.0.json"

RULES = {
    "trace": ("Traceability", "Every requirement, partition, neuron, case and scenario is linked across the four phases."),
    "table": ("Published table", "Every published cell of the table equals the final potential the circuit computes."),
    "action": ("Intended action", "Each scenario yields exactly its intended wheel action."),
    "perception": ("Perception", "Every clearly classified window of a scenario's motion class, at any distance the "
                   "class allows, yields the scenario's intended action."),
    "situation": ("Situation", "Every window a declared situation stands for yields the situation's intended action."),
    "determinism": ("Determinism", "No reachable output state satisfies two guards of an exclusive logic at once."),
    "realizability": ("Realizability", "Scenarios needing different actions give different outputs, and every intended "
                      "action is reachable."),
    "coverage": ("Coverage", "Every guarded case of the logic is selected by some scenario."),
    "behaviour": ("Behaviour", "The vehicle's simulated behaviour meets its requirement."),
}


def _text(report: CheckReport, o: Obligation) -> str:
    from verifier.render_text import render_counterexample

    lines = [o.message]
    if o.span is not None:
        lines.append(f"at {o.span}")
    if o.counterexample:
        lines.extend(render_counterexample(o.counterexample, indent="  "))
    return "\n".join(lines) + "\n"


def junit_xml(report: CheckReport) -> str:
    counts = {s: report.count(s) for s in Status}
    suites = ET.Element("testsuites", {"name": "bvverify", "tests": str(len(report.obligations)),
                                       "failures": str(counts[Status.VIOLATED]), "errors": str(counts[Status.UNKNOWN])})
    suite = ET.SubElement(suites, "testsuite", {
        "name": f"bvverify check {report.spec}", "tests": str(len(report.obligations)),
        "failures": str(counts[Status.VIOLATED]), "errors": str(counts[Status.UNKNOWN]), "skipped": "0"})
    props = ET.SubElement(suite, "properties")
    ET.SubElement(props, "property", {"name": "vehicle", "value": report.vehicle})
    ET.SubElement(props, "property", {"name": "spec", "value": report.spec})
    for o in report.obligations:
        attrs = {"name": o.id, "classname": f"bvverify.{report.vehicle}.{o.kind}"}
        if o.span is not None:
            attrs["file"] = o.span.file
            attrs["line"] = str(o.span.line)
        case = ET.SubElement(suite, "testcase", attrs)
        if o.status is Status.VIOLATED:
            failure = ET.SubElement(case, "failure", {"message": o.message, "type": "violated"})
            failure.text = _text(report, o)
        elif o.status is Status.UNKNOWN:
            error = ET.SubElement(case, "error", {"message": f"unknown (not a pass): {o.message}", "type": "unknown"})
            error.text = _text(report, o)
    ET.indent(suites, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(suites, encoding="unicode") + "\n"


def write_junit(report: CheckReport, path: str | Path) -> None:
    from verifier.files import write_atomically

    write_atomically(Path(path), junit_xml(report))


def _uri(file: str) -> dict[str, str]:
    path = PurePosixPath(Path(file).as_posix())
    if path.is_absolute():
        return {"uri": "file://" + quote(str(path))}
    return {"uri": quote(str(path)), "uriBaseId": "%SRCROOT%"}


def _location(o: Obligation, vehicle: m.Vehicle) -> dict[str, Any]:
    span = o.span or vehicle.span
    if span is None:
        return {"physicalLocation": {"artifactLocation": _uri(vehicle.file), "region": {"startLine": 1}}}
    region: dict[str, int] = {"startLine": max(1, span.line), "startColumn": max(1, span.column)}
    if span.end_line and span.end_line >= span.line:
        region["endLine"] = span.end_line
        if span.end_column and (span.end_line > span.line or span.end_column > span.column):
            region["endColumn"] = span.end_column
    return {"physicalLocation": {"artifactLocation": _uri(span.file), "region": region}}


def sarif(report: CheckReport, vehicle: m.Vehicle, include_passes: bool = True) -> dict[str, Any]:
    kinds = [k for k in KIND_ORDER] + sorted({o.kind for o in report.obligations} - set(KIND_ORDER))
    rules = []
    for kind in kinds:
        name, text = RULES.get(kind, (kind.capitalize(), f"bvverify obligations of kind {kind}."))
        rules.append({"id": kind, "name": name.replace(" ", ""), "shortDescription": {"text": name},
                      "fullDescription": {"text": text}, "defaultConfiguration": {"level": "error"}})
    index = {k: i for i, k in enumerate(kinds)}
    results = []
    for o in report.obligations:
        if o.status is Status.PROVED and not include_passes:
            continue
        if o.status is Status.VIOLATED:
            extra = {"kind": "fail", "level": "error"}
            text = o.message
        elif o.status is Status.UNKNOWN:
            extra = {"kind": "fail", "level": "warning"}
            text = f"unknown (no verdict, not a pass): {o.message}"
        else:
            extra = {"kind": "pass", "level": "none"}
            text = o.message
        result: dict[str, Any] = {"ruleId": o.kind, "ruleIndex": index[o.kind], **extra,
                  "message": {"text": f"{o.id}: {text}"}, "locations": [_location(o, vehicle)],
                  "partialFingerprints": {"obligation/v1": f"{report.vehicle}/{o.id}"},
                  "properties": {"obligation": o.id, "subject": o.subject, "status": o.status.value,
                                 "requirements": list(o.requirements)}}
        if o.counterexample is not None:
            result["properties"]["counterexample"] = o.counterexample
        results.append(result)
    from verifier import __version__ as version

    return {
        "$schema": SARIF_SCHEMA,
        "version": "2.1.0",
        "runs": [{
            "tool": {"driver": {"name": "bvverify", "version": version, "rules": rules}},
            "originalUriBaseIds": {"%SRCROOT%": {"description": {"text": "the directory bvverify was run in"}}},
            "columnKind": "unicodeCodePoints",
            "results": results,
            "properties": {"vehicle": report.vehicle, "spec": report.spec, "exit_code": report.exit_code},
        }],
    }


def write_sarif(report: CheckReport, vehicle: m.Vehicle, path: str | Path) -> None:
    from verifier.files import write_atomically

    write_atomically(Path(path), json.dumps(sarif(report, vehicle), indent=2, ensure_ascii=False) + "\n")
