"""Provenance in every output (issue 13): bvverify and z3 versions, sha256 of the spec and of every
model file, in ``check --json``, the report (HTML, Markdown, JSON), SARIF and JUnit -- never a date,
so the outputs stay byte-identical."""

from __future__ import annotations

import hashlib
import io
import json
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path

import pytest

from verifier import __version__
from verifier.cli import main
from verifier.report.ci import rule_name

from conftest import MINI_SPEC

REPO = Path(__file__).resolve().parent.parent


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def check_json(*argv: str) -> dict:
    out = io.StringIO()
    main(["check", *argv, "--json"], out=out, err=io.StringIO())
    return json.loads(out.getvalue())


def test_check_json_names_the_versions_and_hashes_every_input(in_repo: Path) -> None:
    doc = check_json("spec/opportunist.spec", "--only", "trace")
    p = doc["provenance"]
    assert p["tool"] == "bvverify" and p["version"] == __version__ and p["z3"] == metadata.version("z3-solver")
    assert p["spec"] == {"path": "spec/opportunist.spec", "sha256": sha256(REPO / "spec/opportunist.spec")}
    models = {m["path"]: m for m in p["models"]}
    assert set(models) == {"models/stimulus/crossing.bvm", "models/opportunist/circuit.bvm", "models/mates/suspicious.mate",
                           "models/mates/following.mate", "models/mates/wandering.mate",
                           "models/vehicles/opportunist.vehicle"}
    for path, entry in models.items():
        assert entry["sha256"] == sha256(REPO / path)
    assert models["models/vehicles/opportunist.vehicle"]["role"] == "body"
    assert list(doc)[:5] == ["spec", "vehicle", "summary", "exit_code", "obligations"]  # the contract, extended only


def test_a_changed_model_file_changes_the_provenance_and_nothing_else(project: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(project)
    (project / "mini.spec").write_text(MINI_SPEC, "utf-8")
    first = check_json("mini.spec")
    assert first == check_json("mini.spec")  # no date, no duration
    stimulus = project / "models" / "stimulus" / "crossing.bvm"
    stimulus.write_text(stimulus.read_text("utf-8") + "\n\n", "utf-8")  # same model, other bytes
    second = check_json("mini.spec")
    assert first["provenance"]["models"][0]["sha256"] != second["provenance"]["models"][0]["sha256"]
    assert second["provenance"]["models"][0]["sha256"] == sha256(stimulus)
    assert {k: v for k, v in first.items() if k != "provenance"} == {k: v for k, v in second.items() if k != "provenance"}


def test_sarif_and_junit_carry_the_provenance(project: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(project)
    (project / "mini.spec").write_text(MINI_SPEC, "utf-8")
    code = main(["check", "mini.spec", "--sarif", "out.sarif", "--junit", "out.xml"], out=io.StringIO(), err=io.StringIO())
    assert code in (0, 1)
    run = json.loads((project / "out.sarif").read_text("utf-8"))["runs"][0]
    invocation = run["invocations"][0]
    assert invocation["executionSuccessful"] is True and invocation["exitCode"] == code
    assert invocation["properties"]["provenance"]["spec"]["sha256"] == sha256(project / "mini.spec")
    assert run["tool"]["extensions"] == [{"name": "z3", "version": metadata.version("z3-solver")}]
    assert [(a["location"]["uri"], a["hashes"]["sha-256"]) for a in run["artifacts"]] == [
        ("mini.spec", sha256(project / "mini.spec")),
        ("models/stimulus/crossing.bvm", sha256(project / "models/stimulus/crossing.bvm"))]
    suite = ET.parse(project / "out.xml").getroot().find("testsuite")
    assert suite is not None
    props = {p.get("name"): p.get("value") for p in suite.iter("property")}
    assert props["bvverify_version"] == __version__ and props["z3_version"] == metadata.version("z3-solver")
    assert props["sha256:mini.spec"] == sha256(project / "mini.spec")
    assert props["sha256:models/stimulus/crossing.bvm"] == sha256(project / "models/stimulus/crossing.bvm")
    # durations are not recorded (byte-identical output): every time attribute is "0"
    assert suite.get("time") == "0" and {c.get("time") for c in suite.iter("testcase")} == {"0"}
    first = (project / "out.xml").read_bytes(), (project / "out.sarif").read_bytes()
    main(["check", "mini.spec", "--sarif", "out.sarif", "--junit", "out.xml"], out=io.StringIO(), err=io.StringIO())
    assert first == ((project / "out.xml").read_bytes(), (project / "out.sarif").read_bytes())


def test_sarif_rule_names_are_pascal_case() -> None:
    assert rule_name("Published table") == "PublishedTable"
    assert rule_name("Intended action") == "IntendedAction"
    assert rule_name("Traceability") == "Traceability"


@pytest.mark.parametrize("folder", ["Opportunist", "OpportunistRepaired"])
def test_the_committed_reports_carry_the_provenance(folder: str) -> None:
    directory = REPO / "reports" / folder
    document = json.loads((directory / "report.json").read_text("utf-8"))
    p = document["provenance"]
    spec = REPO / p["spec"]["path"]
    html = (directory / "index.html").read_text("utf-8")
    markdown = (directory / "report.md").read_text("utf-8")
    for entry in [p["spec"], *p["models"]]:
        assert entry["sha256"] in html and entry["sha256"] in markdown
    assert f"bvverify {p['version']}, z3 {p['z3']}" in html and f"bvverify {p['version']}, z3 {p['z3']}" in markdown
    assert spec.is_file()



def test_the_z3_version_is_the_distributions_whether_or_not_z3_is_loaded(monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    import z3

    from verifier.obligations.provenance import z3_version

    assert "z3" in sys.modules and z3_version() == metadata.version("z3-solver") == z3.get_full_version()
    monkeypatch.delitem(sys.modules, "z3")
    assert z3_version() == metadata.version("z3-solver")
