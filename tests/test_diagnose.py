"""Locations at the cause (issue 12, item 4): a seeded mistake on one line of a copy of the repaired design
is reported at that line -- in the stimulus model, a sensor, a scenario's motion or the circuit file --
with the violation's own location kept as a note.  The unmutated spec has no cause, and a cause never
changes a verdict."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from checkjson import by_id, check_json, statuses  # noqa: E402
from conftest import MINI_SPEC, copy_repaired, drop_window_claims, edit_once  # noqa: E402
from verifier.obligations.diagnose import diagnose, failures, relocate
from verifier.lang.loader import load_spec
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
    assert set(cause["obligations"]) & ids <= (failures(vehicle, ids) or frozenset())
    # the intents and situations it explains as well (decided over the whole domain) hold with the edit undone
    beyond = set(cause["obligations"]) - ids
    assert beyond <= {oid for oid in newly if oid.startswith(("intent/", "situation/"))}
    if beyond:
        assert {oid: statuses(check_json(spec)[1])[oid] for oid in beyond} == dict.fromkeys(beyond, "proved")


def test_the_published_overlap_is_the_cause_of_the_ambiguous_actions() -> None:
    code, document = check_json(ROOT / "spec" / "opportunist.spec")
    determinism = by_id(document)["determinism"]
    (cause,) = document["causes"]
    assert cause["location"] == determinism["location"]
    assert cause["obligations"] == ["action/RLD", "action/LRD", "perception/RLD", "perception/LRD"]
    # perception/RLS fails without any ambiguity (the default drives forward): it is not explained
    assert by_id(document)["perception/RLS"]["notes"] == []


def test_a_cause_never_changes_a_verdict() -> None:
    from verifier.obligations.runner import run_checks

    vehicle = load_spec(ROOT / "spec" / "opportunist.spec")
    report = run_checks(vehicle)
    causes = diagnose(vehicle, report.obligations)
    moved = relocate(report.obligations, causes)
    assert [(o.id, o.status, o.message, o.counterexample) for o in moved] == \
        [(o.id, o.status, o.message, o.counterexample) for o in report.obligations]
    assert any(o.notes for o in moved) and all(o.status is Status.VIOLATED for o in moved if o.notes)


def test_too_large_an_edit_search_is_skipped_and_said(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import verifier.obligations.diagnose as diagnosis

    rel, old, new, _ = MISTAKES["synapse-weight"]
    spec = copy_repaired(tmp_path)
    edit_once(tmp_path / rel, old, new)
    vehicle = load_spec(spec)
    from verifier.obligations.runner import run_checks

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


# Rule 3, the logic's answer: issue 12's first mistake, `(A xor B)` written `(A or B)` in the (L-,R+) guard, makes
# 95 windows (93 of them reversals) give outputs 1101 and turn -- in the repaired design without its caution
# module (conftest.strip_caution; with it, E vetoes all 95: the next block).  That design's own intents are
# violated by its circuit already (note window_claims), so the copy here replaces them by one intent its
# circuit meets and the mistake breaks: a mate that jumps from R to L and comes back ahead backs it off.
# The intents below were written against the repaired circuit synthesized before issue 30 (which optimum of a
# layer synth keeps was z3's route then; it is the canonical one now): they pin the diagnoser on that circuit.
BEFORE_ISSUE_30 = Path(__file__).resolve().parent / "data" / "circuits" / "opportunist_repaired_before_issue30.bvm"
JUMP = '  intent jump "a mate that jumps from R to L, then is ahead" { window R L * C  action (L-,R-)  exercises RETREAT }\n'
GUARD = ("case (L-,R+) when not C and D and (A xor B)", "case (L-,R+) when not C and D and (A or B) ")


def _at(location: str, line: int) -> bool:
    """``location`` (FILE:LINE:COL) is in the copied spec, at ``line``."""
    where, at, _ = location.rsplit(":", 2)
    return where.endswith("spec/opportunist_repaired.spec") and at == str(line)


def _with_intent(tmp_path: Path, intent: str) -> Path:
    spec = copy_repaired(tmp_path, circuit=BEFORE_ISSUE_30, caution=False)
    drop_window_claims(spec)
    edit_once(spec, '  simulate "models/mates/suspicious.mate"\n', intent + '  simulate "models/mates/suspicious.mate"\n')
    return spec


@pytest.mark.parametrize("engine", ["smt", "enumerate"])
def test_a_wrong_guard_is_located_at_its_case_line_through_the_intent_it_breaks(tmp_path: Path, engine: str) -> None:
    spec = _with_intent(tmp_path, JUMP)
    code, document = check_json(spec, "--only", "intent", "--engine", engine)
    assert code == 0 and document["causes"] == [], "the unmutated copy meets the intent"
    edit_once(spec, *GUARD)
    code, document = check_json(spec, "--only", "intent", "--engine", engine)
    assert code == 1
    jump = by_id(document)["intent/jump"]
    assert jump["details"]["failing_outputs"] == [{"outputs": "1101", "needed_otherwise": None}]
    line = _line_of(spec, GUARD[1])
    assert _at(jump["location"], line), jump["location"]  # the changed line, not the intent's
    assert any("written at" in n and f":{_line_of(spec, 'intent jump')}:" in n for n in jump["notes"])
    (cause,) = document["causes"]
    assert cause["obligations"] == ["intent/jump"] and "outputs 1101" in cause["cause"]


def test_a_circuit_that_confuses_windows_is_not_blamed_on_the_logic(tmp_path: Path) -> None:
    # every window of * R C R that turns gives 0101, the outputs of RLS's own track, which needs the turn:
    # no answer of the logic to 0101 can satisfy both, so the violation stays at the intent
    spec = _with_intent(tmp_path, '  intent back "back and forth on the right" { window * R C R  action (L-,R-) '
                                  ' exercises RETREAT }\n')
    code, document = check_json(spec, "--only", "intent")
    back = by_id(document)["intent/back"]
    assert code == 1 and back["details"]["failing_outputs"] == [{"outputs": "0101", "needed_otherwise": None}]
    assert document["causes"] == [] and _at(back["location"], _line_of(spec, "intent back"))


def test_failing_states_some_track_needs_otherwise_give_no_answer_to_blame(tmp_path: Path) -> None:
    # without the caution module, rising windows turn through four output states; 0101 and 1001 are those of
    # RLS's and RLD's own tracks, which need the turn: the circuit confuses them, not the logic
    code, document = check_json(copy_repaired(tmp_path, circuit=BEFORE_ISSUE_30, caution=False), "--only", "intent")
    approach = by_id(document)["intent/approach"]
    assert approach["status"] == "violated" and document["causes"] == []
    assert [e["outputs"] for e in approach["details"]["failing_outputs"]] == ["0101", "1001", "1010", "1011"]


def test_failing_outputs_are_not_collected_while_a_track_is_answered_wrongly() -> None:
    # the published design: its table and actions fail, so rule 3 does not apply and no query is spent on it
    code, document = check_json(ROOT / "spec" / "opportunist.spec", "--only", "intent")
    approach = by_id(document)["intent/approach"]
    assert approach["status"] == "violated" and "failing_outputs" not in approach["details"]


@pytest.mark.parametrize("engine", ["smt", "enumerate"])
def test_a_turn_guard_without_its_veto_is_located_at_its_case_line(tmp_path: Path, engine: str) -> None:
    # the repaired design with `and not E` dropped from the (L-,R+) guard: the turn comes back on the windows
    # the caution module vetoes, through several output states (E true in each), all answered by that case
    spec = copy_repaired(tmp_path)
    edit_once(spec, "(A xor B) and not E  traces", "(A xor B)  traces")
    code, document = check_json(spec, "--only", "intent", "--engine", engine)
    assert code == 1
    failed = [o for o in document["obligations"] if o["status"] == "violated"]
    assert {o["id"] for o in failed} == {"intent/approach", "intent/staying", "intent/reversing", "intent/mixed"}
    line = _line_of(spec, "case (L-,R+) when not C and D and (A xor B)  traces")
    assert all(_at(o["location"], line) for o in failed), [o["location"] for o in failed]
    assert all(e["outputs"].endswith("1") for o in failed for e in o["details"]["failing_outputs"])  # E true
    (cause,) = document["causes"]
    assert "(L-,R-) instead of (L-,R+)" in cause["change"]


@pytest.mark.parametrize("engine", ["smt", "enumerate"])
def test_outputs_another_intent_needs_otherwise_are_not_blamed_on_the_logic(tmp_path: Path, engine: str) -> None:
    # with the wrong guard, the 27 windows R _ C R all turn (L-,R+), some through outputs 1101: an intent asking
    # for that turn there needs 1101 to turn, so jump's failing windows cannot be fixed by the logic alone
    spec = _with_intent(tmp_path, JUMP + '  intent hop "R, away, C, R" { window R _ C R  action (L-,R+)  exercises FOLLOW }\n')
    edit_once(spec, *GUARD)
    code, document = check_json(spec, "--only", "intent", "--engine", engine)
    jump = by_id(document)["intent/jump"]
    assert code == 1 and by_id(document)["intent/hop"]["status"] == "proved"
    assert jump["details"]["failing_outputs"] == [
        {"outputs": "1101", "needed_otherwise": {"obligation": "intent/hop", "window": "R1 _ C1 R1"}}]
    assert document["causes"] == [] and _at(jump["location"], _line_of(spec, "intent jump"))


def _zero_outputs() -> str:
    """conftest's MINI_SPEC with no output neuron (so no guarded case and no table), a scenario that drives
    on, and an intent asking to back off."""
    text = MINI_SPEC
    for old, new in (("action (L-,R+) exercises GO }", "action (L+,R+) exercises GO }\n"
                      '  intent jump "j" { window R R R R  action (L-,R-)  exercises GO }'),
                     ("  output A\n", ""), ("  case (L-,R+) when A traces GO\n", ""),
                     ("table T {\n  columns A\n  row RLD: 1\n}\n", "")):
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    return text


@pytest.mark.parametrize("engine", ["smt", "enumerate"])
def test_a_circuit_without_outputs_has_one_failing_state_and_no_case_to_blame(project: Path, engine: str) -> None:
    # (L-,R-) has no case: a case is missing, no line is wrong
    spec = project / "zero.spec"
    spec.write_text(_zero_outputs(), "utf-8")
    code, document = check_json(spec, "--only", "intent", "--engine", engine)
    jump = by_id(document)["intent/jump"]
    assert code == 1 and jump["status"] == "violated"
    assert jump["details"]["failing_outputs"] == [{"outputs": "", "needed_otherwise": None}]
    assert document["causes"] == []


def test_in_an_overlap_the_cause_is_the_guard_that_is_not_the_intents_own(tmp_path: Path) -> None:
    # both turn guards also hold on B, D, E without A and C: a mate in R at every step (E true, B D true)
    # selects both; the intent asks for (L+,R-), so the (L-,R+) guard is the one answering it wrongly
    spec = copy_repaired(tmp_path, circuit=BEFORE_ISSUE_30)
    drop_window_claims(spec)
    for old in ("(A xor B) and not E  traces", "A and not B and C and not E          traces"):
        edit_once(spec, old, old.replace("  traces", " or (B and D and E and not A and not C)  traces").replace(
            "          traces", " or (B and D and E and not A and not C)  traces"))
    edit_once(spec, '  simulate "models/mates/suspicious.mate"\n',
              '  intent right "R throughout" { window R R R R  action (L+,R-)  exercises FOLLOW }\n'
              '  simulate "models/mates/suspicious.mate"\n')
    code, document = check_json(spec, "--only", "intent")
    right = by_id(document)["intent/right"]
    assert code == 1 and right["status"] == "violated"
    (cause,) = document["causes"]  # its one failing state, 01011, is the logic's: at the other guard
    assert _at(cause["location"], _line_of(spec, "case (L-,R+)")), cause
    assert "(L+,R-) instead of (L-,R+)" in cause["change"]


def test_a_printed_aggregate_that_differs_does_not_silence_rule_3(tmp_path: Path) -> None:
    # Table 1's Σ misprinted (no track is answered wrongly: only the row's aggregate differs) and `and not E`
    # dropped: the intents are still located at the guard
    spec = copy_repaired(tmp_path)
    edit_once(spec, "row RLD: . 1 . 1 . . 1   1 . . 1 | 5", "row RLD: . 1 . 1 . . 1   1 . . 1 | 4")
    edit_once(spec, "(A xor B) and not E  traces", "(A xor B)  traces")
    code, document = check_json(spec, "--only", "intent", "--only", "table")
    assert by_id(document)["table/RLD"]["status"] == "violated"
    line = _line_of(spec, "case (L-,R+) when not C and D and (A xor B)  traces")
    intents = [o for o in document["obligations"] if o["kind"] == "intent" and o["status"] == "violated"]
    assert intents and all(_at(o["location"], line) for o in intents)


# Issue 27, item 6: a number set in a circuit file is located at its line, also when it is ten off, when the
# violations it causes are intents only, and when several numbers of one neuron would each undo it; a deleted
# synapse at the neuron it fed.  Each checks the unmutated spec too (test_the_unmutated_spec_has_no_cause).
CAUTION = "models/opportunist_repaired/caution.bvm"


@pytest.mark.parametrize(("threshold", "kinds", "equal"), [
    (95, {"intent"}, False),  # sixteen too low: only the intents' windows (rule 2b), a step of 10 and 5 away
    (115, {"action", "perception", "robust"}, False),  # four too high: a potential the neuron reaches
    (112, {"action", "perception", "robust"}, True),  # one too high: three weights into T undo it as well
])
def test_a_caution_threshold_is_located_at_its_set_line(tmp_path: Path, threshold: int, kinds: set[str],
                                                         equal: bool, baseline: dict[str, object]) -> None:
    spec = copy_repaired(tmp_path)
    caution = tmp_path / CAUTION
    edit_once(caution, "set threshold T 111", f"set threshold T {threshold}")
    line = _line_of(caution, f"set threshold T {threshold}")
    code, document = check_json(spec)
    assert code == 1
    before = statuses(baseline)
    newly = {o["id"]: o for o in document["obligations"] if o["status"] == "violated" and before[o["id"]] == "proved"}
    diagnosed = {oid: o for oid, o in newly.items() if o["kind"] in kinds}
    assert diagnosed and {o["kind"] for o in diagnosed.values()} == kinds
    for o in diagnosed.values():
        assert o["location"].endswith(f"{CAUTION}:{line}:19"), (o["id"], o["location"])
    (cause,) = document["causes"]
    assert set(cause["obligations"]) == set(diagnosed)
    assert f"threshold 111 instead of {threshold}" in cause["change"]
    assert ("any one of" in cause["change"] and "the numbers of neuron T" in cause["cause"]) is equal
    if equal:  # each equal edit is named with its line
        assert "excitatory weight 101 delay 3 instead of excitatory weight 100 delay 3" in cause["change"]
        assert f"{CAUTION}:{_line_of(caution, 'synapse PR  -> T ')}:3" in cause["change"]


@pytest.mark.parametrize("engine", ["smt", "enumerate"])
def test_a_deleted_synapse_is_located_where_its_target_neuron_is_set(tmp_path: Path, engine: str) -> None:
    # the published circuit without `synapse 5 -> B`: table B cells and actions break; the synth template allows
    # 5 -> B, so re-adding it is a candidate, located at B's threshold (the deleted line has no place)
    shutil.copytree(ROOT / "models", tmp_path / "models")
    (tmp_path / "spec").mkdir()
    spec = tmp_path / "spec" / "opportunist.spec"
    shutil.copy(ROOT / "spec" / "opportunist.spec", spec)
    _, before = check_json(spec, "--engine", engine)
    circuit = tmp_path / "models" / "opportunist" / "circuit.bvm"
    edit_once(circuit, "  synapse 5   -> B excitatory weight 1 delay 0\n", "")
    code, document = check_json(spec, "--engine", engine)
    assert code == 1
    line = _line_of(circuit, "set threshold B")
    assert all("circuit.bvm" not in c["location"] for c in before["causes"])
    (cause,) = [c for c in document["causes"] if "circuit.bvm" in c["location"]]
    assert cause["location"].endswith(f"models/opportunist/circuit.bvm:{line}:19")
    assert "a synapse 5 -> B excitatory weight 1 delay 0 added" in cause["change"]
    diagnosed = ("table", "action", "perception", "robust")
    newly = {o["id"] for o in document["obligations"] if o["status"] == "violated" and o["kind"] in diagnosed} - \
        {o["id"] for o in before["obligations"] if o["status"] == "violated"}
    assert newly and newly <= set(cause["obligations"])
