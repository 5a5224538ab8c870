"""The trace rules as spec/README.md writes them out, on seeded mistakes (issue 27, item 7)."""

from __future__ import annotations

import io
import json
from pathlib import Path

from conftest import copy_repaired

from verifier.cli import main


def _trace(spec: Path) -> dict[str, dict]:  # type: ignore[type-arg]
    out = io.StringIO()
    main(["check", str(spec), "--only", "trace", "--json"], out=out, err=io.StringIO())
    return {o["id"]: o for o in json.loads(out.getvalue())["obligations"]}


def test_a_requirement_only_a_case_traces_is_not_exercised(tmp_path: Path) -> None:
    spec = copy_repaired(tmp_path)
    assert _trace(spec)["trace/requirements-exercised"]["status"] == "proved"
    text = spec.read_text("utf-8")
    # FOLLOW: traced by the two turning cases, exercised by the four distancing and straight scenarios only
    assert text.count("PERCEIVE, FOLLOW, CAUTIOUS }") == 2 and text.count("PERCEIVE, FOLLOW }") == 2
    spec.write_text(text.replace("PERCEIVE, FOLLOW, CAUTIOUS }", "PERCEIVE, CAUTIOUS }")
                    .replace("PERCEIVE, FOLLOW }", "PERCEIVE }"), "utf-8")
    found = _trace(spec)["trace/requirements-exercised"]
    assert found["status"] == "violated", found  # before issue 27 a case's tracing counted, and this passed
    assert "FOLLOW (traced by a case, but no scenario, situation or intent exercises it)" in found["message"]
    # a requirement neither traced nor exercised
    spec.write_text(text.replace("exercises PERCEIVE, ", "exercises "), "utf-8")
    found = _trace(spec)["trace/requirements-exercised"]
    assert found["status"] == "violated" and found["message"].endswith(": PERCEIVE"), found


def test_an_intent_exercises_a_requirement(tmp_path: Path) -> None:
    # RETREAT: exercised by RLA, LRA, the situation frontal and the intent approach; left to the intent alone
    spec = copy_repaired(tmp_path)
    text = spec.read_text("utf-8")
    text = text.replace("exercises PERCEIVE, RETREAT }", "exercises PERCEIVE }")
    text = text.replace("{ window C C C C  action (L-,R-)  exercises RETREAT, CAUTIOUS }",
                        "{ window C C C C  action (L-,R-)  exercises CAUTIOUS }")
    spec.write_text(text, "utf-8")
    assert _trace(spec)["trace/requirements-exercised"]["status"] == "proved"
    spec.write_text(text.replace("{ trend rising  action (L-,R-)  exercises RETREAT }",
                                 "{ trend rising  action (L-,R-)  exercises CAUTIOUS }"), "utf-8")
    assert _trace(spec)["trace/requirements-exercised"]["status"] == "violated"
