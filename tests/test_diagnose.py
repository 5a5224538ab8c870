"""Locations at the cause (issue 12, item 4): a seeded mistake on one line of a copy of the repaired design
is reported at that line -- in the stimulus model, a sensor, a scenario's motion or the circuit file --
with the violation's own location kept as a note.  The unmutated spec has no cause, and a cause never
changes a verdict."""

from __future__ import annotations

from pathlib import Path

import pytest

from checkjson import by_id, check_json, statuses  # noqa: E402
from conftest import copy_repaired, edit_once  # noqa: E402
from verifier.diagnose import diagnose, failures, relocate
from verifier.loader import load_spec
from verifier.results import Status

ROOT = Path(__file__).resolve().parent.parent

MISTAKES = {
    # name: (file, old text, new text, the kind of cause)
    "sector-order": ("models/stimulus/crossing.bvm", "sectors R C L", "sectors L C R", "sector order"),
    "sensor-sector": ("spec/opportunist_repaired.spec", "sensor bR bearing R", "sensor bR bearing L", "bearing sensor bR"),
    "scenario-motion": ("spec/opportunist_repaired.spec", "scenario RLD { motion right_to_left distancing",
                        "scenario RLD { motion right_to_left straight", "scenario RLD"),
    "synapse-weight": ("models/opportunist_repaired/circuit.bvm", "synapse bL  -> 2 excitatory weight 3 delay 0",
                       "synapse bL  -> 2 excitatory weight 2 delay 0", "synapse bL -> 2"),
}


def _line_of(path: Path, text: str) -> int:
    return next(n for n, line in enumerate(path.read_text("utf-8").splitlines(), start=1) if text in line)


@pytest.fixture(scope="module")
def baseline() -> dict[str, object]:
    code, document = check_json(ROOT / "spec" / "opportunist_repaired.spec")
    return document


def test_the_unmutated_spec_has_no_cause(baseline: dict[str, object]) -> None:
    assert baseline["causes"] == []
    assert all(o["notes"] == [] for o in baseline["obligations"])  # type: ignore[attr-defined]


@pytest.mark.parametrize("name", sorted(MISTAKES))
def test_a_seeded_mistake_is_located_at_the_changed_line(name: str, tmp_path: Path,
                                                         baseline: dict[str, object]) -> None:
    rel, old, new, what = MISTAKES[name]
    spec = copy_repaired(tmp_path)
    edited = tmp_path / rel
    edit_once(edited, old, new)
    line = _line_of(edited, new)
    code, document = check_json(spec)
    assert code == 1
    before, after = statuses(baseline), statuses(document)
    newly = {oid for oid, status in after.items() if status == "violated" and before[oid] == "proved"}
    assert newly, "the mistake must break something"
    (cause,) = document["causes"]
    assert cause["location"].endswith(f"{rel}:{line}:{cause['location'].rsplit(':', 1)[1]}"), cause
    assert what in cause["cause"]
    assert set(cause["obligations"]) <= newly  # it explains only what the mistake broke
    obligations = by_id(document)
    for oid in cause["obligations"]:
        o = obligations[oid]
        assert o["location"] == cause["location"]
        assert any(note.startswith("the claim is written at ") for note in o["notes"])
    # re-deciding the explained obligations with the edit undone removes them, and breaks nothing
    vehicle = load_spec(spec)
    edit_once(edited, new, old)
    repaired = load_spec(spec)
    ids = frozenset(o["id"] for o in document["obligations"] if o["kind"] in ("table", "action", "perception", "robust"))
    assert not (failures(repaired, ids) or frozenset()) & set(cause["obligations"])
    assert set(cause["obligations"]) <= (failures(vehicle, ids) or frozenset())


def test_the_published_overlap_is_the_cause_of_the_ambiguous_actions() -> None:
    code, document = check_json(ROOT / "spec" / "opportunist.spec")
    determinism = by_id(document)["determinism"]
    (cause,) = document["causes"]
    assert cause["location"] == determinism["location"]
    assert cause["obligations"] == ["action/RLD", "action/LRD", "perception/RLD", "perception/LRD"]
    # perception/RLS fails without any ambiguity (the default drives forward): it is not explained
    assert by_id(document)["perception/RLS"]["notes"] == []


def test_a_cause_never_changes_a_verdict() -> None:
    from verifier.check import run_checks

    vehicle = load_spec(ROOT / "spec" / "opportunist.spec")
    report = run_checks(vehicle)
    causes = diagnose(vehicle, report.obligations)
    moved = relocate(report.obligations, causes)
    assert [(o.id, o.status, o.message, o.counterexample) for o in moved] == \
        [(o.id, o.status, o.message, o.counterexample) for o in report.obligations]
    assert any(o.notes for o in moved) and all(o.status is Status.VIOLATED for o in moved if o.notes)


def test_too_large_an_edit_search_is_skipped_and_said(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import verifier.diagnose as diagnosis

    rel, old, new, _ = MISTAKES["synapse-weight"]
    spec = copy_repaired(tmp_path)
    edit_once(tmp_path / rel, old, new)
    vehicle = load_spec(spec)
    from verifier.check import run_checks

    report = run_checks(vehicle)
    assert report.causes and not report.warnings  # within the bound: searched and found
    monkeypatch.setattr(diagnosis, "EDIT_WORK", 0)
    skipped: list[str] = []
    assert diagnosis.diagnose(vehicle, report.obligations, skipped) == ()
    (reason,) = skipped
    assert "single-line edits" in reason and "EDIT_WORK" in reason
    report = run_checks(vehicle)
    assert not report.causes
    (warning,) = report.warnings
    assert warning.severity == "warning" and "not searched" in warning.message
