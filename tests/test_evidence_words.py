"""Issue 27, item 1: one status word per obligation in every output, and no simulation result called proved.

For both Opportunist specs, built once with their committed fuzz documents: the text of ``check``, its JSON,
SARIF and JUnit, and the report's report.json, index.html and report.md give every obligation the same
status word; a ``behaviour/*`` or ``statistical/*`` obligation is never ``proved`` (it ``holds`` on its
evidence at best)."""

from __future__ import annotations

import io
import json
from html import escape
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from verifier.cli import main
from verifier.report.html import anchor

ROOT = Path(__file__).resolve().parent.parent


def _run(*argv: str) -> tuple[int, str]:
    out = io.StringIO()
    code = main(list(argv), out=out, err=io.StringIO())
    return code, out.getvalue()


def _words(spec: str, tmp: Path) -> dict[str, dict[str, str]]:
    """Per output, obligation id -> status word."""
    words: dict[str, dict[str, str]] = {}
    _, text = _run("check", spec)
    words["text"] = {m[1]: m[0].lower() for m in re.findall(r"^  (proved|holds|expected|VIOLATED|UNKNOWN) +(\S+[^:\s]) ",
                                                             text, re.M)}  # not the summary's "expected  ID: reason"
    _, document = _run("check", spec, "--json", "--sarif", str(tmp / "c.sarif"), "--junit", str(tmp / "c.xml"))
    words["json"] = {o["id"]: o["status"] for o in json.loads(document)["obligations"]}
    sarif = json.loads((tmp / "c.sarif").read_text("utf-8"))
    words["sarif"] = {r["properties"]["obligation"]: r["properties"]["status"] for r in sarif["runs"][0]["results"]}
    junit = ET.parse(tmp / "c.xml").getroot()
    words["junit"] = {case.get("name", ""): prop.get("value", "") for case in junit.iter("testcase")
                      for prop in case.iter("property") if prop.get("name") == "verdict"}
    out = tmp / "report"
    _run("report", spec, "-o", str(out), "--fuzz", f"reports/fuzz/{Path(spec).stem}.json")
    words["report.json"] = {o["id"]: o["status"] for o in json.loads((out / "report.json").read_text("utf-8"))["obligations"]}
    html = (out / "index.html").read_text("utf-8")
    words["_html_text"] = {"": html}
    by_anchor = {anchor(oid): oid for oid in words["json"]}
    words["html"] = {by_anchor[a]: w for a, w in re.findall(r'<tr id="([^"]+)"[^>]*><td><span class="badge (\w+)">', html)}
    markdown = (out / "report.md").read_text("utf-8")
    words["md"] = {oid: w.strip("*").lower() for w, oid in re.findall(r"^\| ([*\w]+) \| `([^`]+)` \|", markdown, re.M)
                   if oid in words["json"]}
    return words


@pytest.mark.parametrize("spec", ["spec/opportunist.spec", "spec/opportunist_repaired.spec"])
def test_every_output_gives_each_obligation_the_same_word(spec: str, tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    words = _words(spec, tmp_path)
    reference = words["json"]
    html = words.pop("_html_text")[""]
    assert len(reference) > 40
    for output, found in words.items():
        assert found == reference, output
    for oid, word in reference.items():
        if oid.startswith(("behaviour/", "statistical/")):
            assert word != "proved", oid
    if spec.endswith("repaired.spec"):
        assert reference["behaviour/no-collision"] == "holds"  # held on the simulated motions: a pass, not a proof

    # item 2: every fuzz failure is in the report, with its motion and the command that replays it
    fuzz = json.loads((ROOT / "reports" / "fuzz" / f"{Path(spec).stem}.json").read_text("utf-8"))
    failures = [p["failure"] for p in fuzz["properties"] if p["failure"]]
    assert failures
    for failure in failures:
        assert (ROOT / failure["saved"]).is_file(), failure["saved"]  # replayable from the repository
        assert escape(f"bvverify sim {spec} --mate {failure['saved']} -o replay/") in html
        assert escape(failure["message"], quote=False) in html
        for line in failure["motion"].splitlines():
            assert escape(line, quote=False) in html, line
