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
    assert "(FOLLOW: traced by a case, which does not exercise it): FOLLOW" in found["message"], found["message"]
    assert found["counterexample"] == {"orphans": ["FOLLOW"]}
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


def test_a_scenario_without_a_row_is_located_at_the_scenario_with_the_computed_row(tmp_path: Path) -> None:
    spec = copy_repaired(tmp_path)
    text = spec.read_text("utf-8")
    row = next(line for line in text.splitlines() if line.startswith("  row LRA:"))
    spec.write_text(text.replace(row + "\n", ""), "utf-8")
    found = _trace(spec)["trace/scenarios-tabled"]
    assert found["status"] == "violated"
    scenario_line = 1 + next(n for n, line in enumerate(text.splitlines()) if line.startswith("  scenario LRA "))
    assert found["location"].endswith(f"opportunist_repaired.spec:{scenario_line}:12"), found["location"]
    # the row the circuit computes is the committed (published) one, cell for cell
    cells = " ".join(row.split(":", 1)[1].split())
    assert f"row LRA: {cells}): LRA" in found["message"], (found["message"], cells)
    assert found["counterexample"] == {"orphans": ["LRA"]}
    assert _trace(copy_repaired(tmp_path / "clean"))["trace/scenarios-tabled"]["status"] == "proved"


def test_a_threshold_set_in_a_circuit_file_is_located_at_that_line(tmp_path: Path) -> None:
    import re

    spec = copy_repaired(tmp_path)
    circuit = tmp_path / "models" / "opportunist_repaired" / "circuit.bvm"
    text = circuit.read_text("utf-8")
    out = io.StringIO()
    assert main(["check", str(spec)], out=out, err=io.StringIO()) == 0, out.getvalue()  # the unmutated circuit
    line = 1 + next(n for n, row in enumerate(text.splitlines()) if row == "  set threshold 2 3")
    circuit.write_text(text.replace("  set threshold 2 3\n", "  set threshold 2 2\n"), "utf-8")
    out = io.StringIO()
    main(["check", str(spec), "--json"], out=out, err=io.StringIO())
    document = json.loads(out.getvalue())
    violated = [o for o in document["obligations"] if o["status"] == "violated"]
    assert violated and all(re.search(rf"circuit\.bvm:{line}:\d+$", o["location"]) for o in violated), \
        [(o["id"], o["location"]) for o in violated]
    assert [c["location"] for c in document["causes"]] == [violated[0]["location"]]


def _check(spec: Path) -> dict:  # type: ignore[type-arg]
    out = io.StringIO()
    main(["check", str(spec), "--only", "intent", "--only", "exhaustive", "--json"], out=out, err=io.StringIO())
    return json.loads(out.getvalue())


def test_an_exhaustive_gap_is_located_at_the_intent_that_was_narrowed(tmp_path: Path) -> None:
    spec = copy_repaired(tmp_path)
    text = spec.read_text("utf-8")
    clean = next(o for o in _check(spec)["obligations"] if o["id"] == "exhaustive")
    assert clean["status"] == "proved"
    claim = clean["location"]
    old = "{ sweep stays  action (L-,R-)  exercises CAUTIOUS }"
    assert text.count(old) == 1
    spec.write_text(text.replace(old, "{ window R|C|_ R|C|_ R|C|_ R|C|_  sweep stays  action (L-,R-)  exercises CAUTIOUS }"),
                    "utf-8")  # the intent staying narrowed: a mate staying in L is left unclassified
    narrowed = 1 + next(n for n, line in enumerate(text.splitlines()) if old in line)
    document = _check(spec)
    gap = next(o for o in document["obligations"] if o["id"] == "exhaustive")
    assert gap["status"] == "violated" and "stays in L" in gap["message"], gap["message"]
    assert gap["location"].split(":")[-2] == str(narrowed - 1) or gap["location"].split(":")[-2] == str(narrowed), \
        gap["location"]
    assert any("without its window line" in c["cause"] + c["change"] for c in document["causes"]), document["causes"]
    # deleted instead of narrowed: no single relaxation closes the gap, so it stays at the claim
    spec.write_text(text.replace(old, "{ window L L L L  trend rising  action (L-,R-)  exercises CAUTIOUS }"), "utf-8")
    deleted = next(o for o in _check(spec)["obligations"] if o["id"] == "exhaustive")
    assert deleted["status"] == "violated" and deleted["location"] == claim, deleted["location"]
    assert "stays in L" in deleted["message"]  # the kind of window left open, with an example
