"""CI formats for ``bvverify check --junit FILE`` and ``--sarif FILE``.

JUnit XML: one ``<testsuite>`` (inside ``<testsuites>``), one ``<testcase>`` per obligation;
each carries ``<properties><property name="verdict" value="STATUS"/>`` (the status word of every other
output); a violated obligation has a ``<failure>``, an unknown one an ``<error>`` (so a CI never counts
it as a pass).  The suite's ``<properties>`` carry the provenance (bvverify and z3 versions,
sha256 of the spec and of every model file).  SARIF 2.1.0: one run, tool driver ``bvverify``
(z3 as an extension) with one rule per obligation kind, one result per obligation: ``kind: fail``
(level ``error``) for violated, ``kind: open`` (level ``none``, as SARIF requires for a kind other
than ``fail``) for unknown -- "could not determine", never a pass --, ``kind: pass`` (level
``none``) for proved and for holds (a closed-loop claim that held on simulated or sampled motions: its
message says "holds on its evidence, not proved"; JUnit: a ``<system-out>`` saying so), each located at
the obligation's span; an expected finding (status ``expected``:
a violation the spec declares with ``expect violated "reason"``, still found) is ``kind: fail`` with
``suppressions: [{"kind": "inSource", "status": "accepted", "justification": reason}]`` located at the
``expect`` line, and a JUnit ``<skipped message="expected finding: reason">``; ``artifacts`` hash every input file
and ``invocations`` record the exit code and the provenance.

Both are deterministic and written atomically: no timestamps, and no measured durations -- every
``time`` attribute of the JUnit file is ``"0"`` (CI readers expect the attribute; a measured
duration would make two runs on the same input differ).
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path, PurePosixPath
from typing import Any
from urllib.parse import quote

from verifier import model as m
from verifier.counterexamples import run_of
from verifier.report.traces import sarif_code_flow
from verifier.sim.traces import closed_loop_trace, sarif_ticks
from verifier.results import CheckReport, Kind, Obligation, Status

SARIF_SCHEMA = "https://json.schemastore.org/sarif-2.1.0.json"

def rule_name(title: str) -> str:
    """A SARIF rule name in PascalCase: ``Published table`` -> ``PublishedTable``."""
    return "".join(word[:1].upper() + word[1:] for word in title.replace("-", " ").split())


def provenance_properties(report: CheckReport) -> list[tuple[str, str]]:
    """The provenance as name/value pairs (JUnit properties): versions, then ``sha256:PATH`` per input file."""
    p = report.provenance
    if p is None:
        return []
    return [("bvverify_version", p.tool_version), ("z3_version", p.z3_version),
            *((f"sha256:{f.path}", f.sha256) for f in p.files)]


def _text(report: CheckReport, o: Obligation) -> str:
    from verifier.report.terminal import render_counterexample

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
    suites.set("time", "0")
    suite = ET.SubElement(suites, "testsuite", {
        "name": f"bvverify check {report.spec}", "tests": str(len(report.obligations)),
        "failures": str(counts[Status.VIOLATED]), "errors": str(counts[Status.UNKNOWN]),
        "skipped": str(counts[Status.EXPECTED]), "time": "0"})
    props = ET.SubElement(suite, "properties")
    ET.SubElement(props, "property", {"name": "vehicle", "value": report.vehicle})
    ET.SubElement(props, "property", {"name": "spec", "value": report.spec})
    for name, value in provenance_properties(report):
        ET.SubElement(props, "property", {"name": name, "value": value})
    for o in report.obligations:
        attrs = {"name": o.id, "classname": f"bvverify.{report.vehicle}.{o.kind}", "time": "0"}
        if o.span is not None:
            attrs["file"] = o.span.file
            attrs["line"] = str(o.span.line)
        case = ET.SubElement(suite, "testcase", attrs)
        ET.SubElement(ET.SubElement(case, "properties"), "property", {"name": "verdict", "value": o.status.value})
        if o.status is Status.HOLDS:  # a pass, but on evidence (simulated or sampled motions), never a proof
            ET.SubElement(case, "system-out").text = f"holds on its evidence, not proved: {o.message}"
        if o.status is Status.VIOLATED:
            failure = ET.SubElement(case, "failure", {"message": o.message, "type": "violated"})
            failure.text = _text(report, o)
        elif o.status is Status.UNKNOWN:
            error = ET.SubElement(case, "error", {"message": f"unknown (not a pass): {o.message}", "type": "unknown"})
            error.text = _text(report, o)
        elif o.status is Status.EXPECTED and o.expectation is not None:
            skipped = ET.SubElement(case, "skipped", {"message": f"expected finding: {o.expectation.reason}"})
            skipped.text = _text(report, o)
    ET.indent(suites, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(suites, encoding="unicode") + "\n"


def write_junit(report: CheckReport, path: str | Path) -> None:
    from verifier.lang.files import write_atomically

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
    kinds = list(Kind)
    rules = []
    for kind in kinds:
        name, text = kind.heading, kind.description
        rules.append({"id": kind, "name": rule_name(name), "shortDescription": {"text": name},
                      "fullDescription": {"text": text}, "defaultConfiguration": {"level": "error"}})
    index = {k: i for i, k in enumerate(kinds)}
    results = []
    for o in report.obligations:
        if o.status.passed and not include_passes:
            continue
        if o.status is Status.VIOLATED:
            extra = {"kind": "fail", "level": "error"}
            text = o.message
        elif o.status is Status.UNKNOWN:
            extra = {"kind": "open", "level": "none"}  # SARIF: could not determine; level none for kind != fail
            text = f"unknown (no verdict, not a pass): {o.message}"
        elif o.status is Status.EXPECTED:
            extra = {"kind": "fail", "level": "error"}  # still a violation, suppressed in the spec with its reason
            text = f"expected finding, still as stated: {o.message}"
        elif o.status is Status.HOLDS:
            extra = {"kind": "pass", "level": "none"}
            text = f"holds on its evidence, not proved: {o.message}"
        else:
            extra = {"kind": "pass", "level": "none"}
            text = o.message
        result: dict[str, Any] = {"ruleId": o.kind, "ruleIndex": index[o.kind], **extra,
                  "message": {"text": f"{o.id}: {text}"}, "locations": [_location(o, vehicle)],
                  "partialFingerprints": {"obligation/v1": f"{report.vehicle}/{o.id}"},
                  "properties": {"obligation": o.id, "subject": o.subject, "status": o.status.value,
                                 "requirements": list(o.requirements)}}
        if o.expectation is not None:
            from verifier.report.document import expectation_json

            result["properties"]["expectation"] = expectation_json(o)
            if o.status is Status.EXPECTED:
                suppression: dict[str, Any] = {"kind": "inSource", "status": "accepted",
                                               "justification": o.expectation.reason}
                if o.expectation.span is not None:
                    suppression["location"] = _location(replace(o, span=o.expectation.span), vehicle)
                result["suppressions"] = [suppression]
        if o.counterexample is not None:
            result["properties"]["counterexample"] = o.counterexample.to_json()
            window = run_of(o.counterexample)
            if o.status is Status.VIOLATED and window is not None:
                result["codeFlows"] = [sarif_code_flow(window, _location(o, vehicle))]
            trace = closed_loop_trace(vehicle, o) if o.kind == Kind.BEHAVIOUR else None
            if trace is not None:  # a violated contract's run, simulated again as check simulated it
                result["codeFlows"] = [sarif_ticks(trace, _location(o, vehicle))]
        results.append(result)
    from verifier.obligations.provenance import tool_version, z3_version

    version = report.provenance.tool_version if report.provenance is not None else tool_version()
    z3 = report.provenance.z3_version if report.provenance is not None else z3_version()
    invocation: dict[str, Any] = {"executionSuccessful": True, "exitCode": report.exit_code}
    run: dict[str, Any] = {
        "tool": {"driver": {"name": "bvverify", "version": version, "semanticVersion": version,
                            "rules": rules},
                 "extensions": [{"name": "z3", "version": z3}]},
        "invocations": [invocation],
        "originalUriBaseIds": {"%SRCROOT%": {"description": {"text": "the directory bvverify was run in"}}},
        "columnKind": "unicodeCodePoints",
    }
    if report.provenance is not None:
        invocation["properties"] = {"provenance": report.provenance.to_json()}
        run["artifacts"] = [{"location": _uri(f.path), "roles": ["analysisTarget"] + (["referencedOnCommandLine"]
                             if f.role == "spec" else []), "hashes": {"sha-256": f.sha256},
                             "properties": {"role": f.role}} for f in report.provenance.files]
    run["results"] = results
    run["properties"] = {"vehicle": report.vehicle, "spec": report.spec, "exit_code": report.exit_code}
    return {"$schema": SARIF_SCHEMA, "version": "2.1.0", "runs": [run]}


def write_sarif(report: CheckReport, vehicle: m.Vehicle, path: str | Path) -> None:
    from verifier.lang.files import write_atomically

    write_atomically(Path(path), json.dumps(sarif(report, vehicle), indent=2, ensure_ascii=False) + "\n")
