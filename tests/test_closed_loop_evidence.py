"""check --closed-loop (issue 28, item 4): the proofs over classes of motions are their own kinds of evidence, kept
apart from the solver's window proofs and the simulated motions in the text summary, the JSON, SARIF and JUnit;
their motions are written beside (--trace-dir) and replay in `sim` to the same verdict.  Without the option the
outputs are unchanged (tests/test_check_schema.py: no headon or planar obligation by default)."""

from __future__ import annotations

import io
import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from checkjson import by_id, check_json
from verifier.cli import main
from verifier.results import EVIDENCE_TEXT

ROOT = Path(__file__).resolve().parent.parent


def _run(*argv: str) -> tuple[int, str]:
    out = io.StringIO()
    code = main(list(argv), out=out, err=io.StringIO())
    return code, out.getvalue()


@pytest.fixture(scope="module")
def published(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    tmp = tmp_path_factory.mktemp("closed_loop")
    here = Path.cwd()
    import os

    os.chdir(ROOT)
    try:
        code, document = check_json("spec/opportunist.spec", "--closed-loop", "--only", "headon", "--only", "planar",
                                    "--sarif", str(tmp / "c.sarif"), "--junit", str(tmp / "c.xml"),
                                    "--trace-dir", str(tmp / "traces"))
        _, text = _run("check", "spec/opportunist.spec", "--only", "headon", "--only", "planar")
    finally:
        os.chdir(here)
    return code, document, text, tmp


def test_the_proofs_are_their_own_kinds_of_evidence_in_every_output(published) -> None:  # type: ignore[no-untyped-def]
    code, document, text, tmp = published
    obligations = by_id(document)
    assert code == 1 and set(obligations) == {"headon/escape-faster", "headon/follow-slower", "headon/no-collision",
                                              "planar/no-collision"}
    assert {o["details"]["evidence"] for o in obligations.values()} == {"headon", "abstraction"}
    assert all(o["status"] == "violated" and o["counterexample"] for o in obligations.values())
    assert f"-- {EVIDENCE_TEXT['headon']}" in text and f"-- {EVIDENCE_TEXT['abstraction']}" in text
    assert "  solver " not in text  # --only: no window proof ran, and none is counted with these
    sarif = json.loads((tmp / "c.sarif").read_text("utf-8"))
    rules = {r["id"] for r in sarif["runs"][0]["tool"]["driver"]["rules"]}
    assert {"headon", "planar"} <= rules
    assert {r["properties"]["obligation"]: r["ruleId"] for r in sarif["runs"][0]["results"]} == \
        {oid: oid.split("/")[0] for oid in obligations}
    junit = ET.parse(tmp / "c.xml").getroot()
    assert {case.get("name") for case in junit.iter("testcase")} == set(obligations)


def test_each_proof_s_motion_is_written_and_replays_to_the_same_verdict(published, tmp_path: Path,  # type: ignore[no-untyped-def]
                                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    _, document, _, tmp = published
    monkeypatch.chdir(ROOT)
    for oid, obligation in by_id(document).items():
        saved = tmp / "traces" / f"{oid.replace('/', '__')}.mate"
        assert saved.read_text("utf-8") == obligation["details"]["mate"]
        _, replay = _run("sim", "spec/opportunist.spec", "--mate", str(saved), "-o", str(tmp_path / oid.replace("/", "_")))
        line = next(x for x in replay.splitlines() if f"behaviour/{obligation['subject']} " in x)
        assert line.split()[0] == "violated", (oid, line)
        assert obligation["counterexample"]["min_distance"] is not None
