"""Seeded mistakes: one textual mutation of the published Opportunist design, and the checker must notice.

Each test copies ``spec/opportunist.spec`` and its two model files into ``tmp_path``
(the loader resolves ``import "models/..."`` against the nearest ancestor that has a
``models/`` directory), applies exactly one edit, runs ``bvverify check --json --confirm`` (every
z3 verdict re-derived by the enumeration engine, which must agree) through
:func:`verifier.cli.main`, and asserts a specific obligation changes status.  The
unmutated baseline must have the opposite status for that obligation, so no test can
pass vacuously; for table obligations the expected mismatches are also recomputed
independently with the concrete interpreter.
"""

from __future__ import annotations

import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest


from checkjson import by_id, check_json, statuses  # noqa: E402
from verifier.lang.loader import load_spec
from verifier.concrete.semantics import run_circuit
from verifier.concrete.stimulus import scenario_inputs

ROOT = Path(__file__).resolve().parent.parent
SPEC = "spec/opportunist.spec"
CIRCUIT = "models/opportunist/circuit.bvm"
STIMULUS = "models/stimulus/crossing.bvm"
FILES = (SPEC, CIRCUIT, STIMULUS, "models/vehicles/opportunist.vehicle", "models/mates/suspicious.mate",
         "models/mates/following.mate", "models/mates/wandering.mate")
SCENARIOS = ("RLD", "RLS", "RLA", "LRD", "LRS", "LRA")


def copy_design(directory: Path) -> Path:
    for rel in FILES:
        target = directory / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(ROOT / rel, target)
    return directory / SPEC


def mutate(directory: Path, rel: str, old: str, new: str) -> None:
    """Replace the one occurrence of ``old`` in ``rel`` by ``new`` (fails if not exactly one)."""
    path = directory / rel
    text = path.read_text("utf-8")
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times in {rel}"
    path.write_text(text.replace(old, new), "utf-8")


def confirmed_check(spec: Path) -> tuple[int, dict[str, Any]]:
    """`check --json --confirm`: every solver verdict must also be re-derived by the enumeration engine."""
    code, document = check_json(spec, "--confirm")
    assert document["confirmation"]["disagreements"] == []
    unconfirmed = [o["id"] for o in document["obligations"] if o["confirmed"] is False]
    assert unconfirmed == [], unconfirmed
    return code, document


def mutated(tmp_path: Path, rel: str, old: str, new: str) -> tuple[int, dict[str, Any]]:
    spec = copy_design(tmp_path)
    mutate(tmp_path, rel, old, new)
    return confirmed_check(spec)


def independent_table_mismatches(spec: Path) -> dict[str, list[tuple[str, int, int]]]:
    """Scenario -> [(column, published, computed)] recomputed with the interpreter, not the solver."""
    vehicle = load_spec(spec)
    assert vehicle.stimulus is not None
    (table,) = vehicle.tables
    result: dict[str, list[tuple[str, int, int]]] = {}
    for row in table.rows:
        motion = vehicle.scenario(row.scenario).motion
        run = run_circuit(vehicle.circuit, scenario_inputs(vehicle.stimulus, vehicle.circuit, motion), vehicle.stimulus.window)
        wrong = [(c.column, c.value, run.final[c.column]) for c in row.cells if run.final[c.column] != c.value]
        (sigma,) = row.aggregates
        total = sum(run.final[c] for c in table.columns)
        if total != sigma.value:
            wrong.append(("Σ", sigma.value, total))
        result[row.scenario] = wrong
    return result


def mismatches(obligation: Mapping[str, Any]) -> list[tuple[str, int, int]]:
    assert obligation["counterexample"] is not None
    return [(x["column"], x["published"], x["computed"]) for x in obligation["counterexample"]["mismatches"]]


def assert_tables_agree_with_interpreter(spec: Path, document: Mapping[str, Any]) -> None:
    """Every table/* verdict is what the interpreter says, and a violation lists exactly the wrong cells."""
    expected = independent_table_mismatches(spec)
    obligations = by_id(document)
    for scenario, wrong in expected.items():
        o = obligations[f"table/{scenario}"]
        assert o["status"] == ("violated" if wrong else "proved"), (scenario, o["message"])
        if wrong:
            assert mismatches(o) == wrong


@pytest.fixture(scope="module")
def baseline(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    directory = tmp_path_factory.mktemp("baseline")
    spec = copy_design(directory)
    code, document = confirmed_check(spec)
    assert code == 1
    assert_tables_agree_with_interpreter(spec, document)
    return document


def test_the_copied_baseline_has_the_published_verdicts(baseline: dict[str, Any]) -> None:
    s = statuses(baseline)
    violated = {k for k, v in s.items() if v == "violated"}
    assert violated == {"table/RLA", "table/LRA", "action/RLD", "action/LRD", "determinism", "realizability",
                        "perception/RLD", "perception/RLS", "perception/LRD", "perception/LRS",
                        "behaviour/escape-faster", "behaviour/follow-slower", "behaviour/no-collision",
                        "intent/approach", "exhaustive", *(f"robust/{s}" for s in ("RLD", "RLS", "RLA", "LRD", "LRS",
                                                                                 "LRA"))}
    assert all(v in ("proved", "violated") for k, v in s.items() if not k.startswith("behaviour/"))


# (a) one synapse's sign flipped -------------------------------------------------------------------


def test_flipping_the_sign_of_5_to_B_breaks_table_RLS(tmp_path: Path, baseline: dict[str, Any]) -> None:
    old = "synapse 5   -> B excitatory weight 1 delay 0"
    code, document = mutated(tmp_path, CIRCUIT, old, old.replace("excitatory", "inhibitory"))
    assert statuses(baseline)["table/RLS"] == "proved"
    o = by_id(document)["table/RLS"]
    assert o["status"] == "violated"
    # B can no longer be excited at all, so its published 1 in RLS is lost (and Σ drops by one)
    assert mismatches(o) == [("B", 1, 0), ("Σ", 6, 5)]
    assert "B published 1, computed 0" in o["message"]
    assert code == 1
    assert_tables_agree_with_interpreter(tmp_path / SPEC, document)
    # RLA publishes B = 2: it was wrong only in Σ, now B is wrong too
    assert ("B", 2, 0) in mismatches(by_id(document)["table/RLA"])
    assert [c for c, _, _ in mismatches(by_id(baseline)["table/RLA"])] == ["Σ"]


def test_flipping_an_inhibitory_synapse_breaks_the_tables_it_feeds(tmp_path: Path, baseline: dict[str, Any]) -> None:
    old = "synapse bC  -> 3 inhibitory weight 1 delay 1"
    code, document = mutated(tmp_path, CIRCUIT, old, old.replace("inhibitory", "excitatory"))
    for scenario in ("RLD", "RLS", "LRD", "LRS"):
        assert statuses(baseline)[f"table/{scenario}"] == "proved"
        assert statuses(document)[f"table/{scenario}"] == "violated"
    assert ("3", 0, 2) in mismatches(by_id(document)["table/RLD"])
    assert_tables_agree_with_interpreter(tmp_path / SPEC, document)


# (b) one threshold changed ------------------------------------------------------------------------


def test_lowering_the_threshold_of_B_breaks_table_RLS(tmp_path: Path, baseline: dict[str, Any]) -> None:
    code, document = mutated(tmp_path, CIRCUIT, "  set threshold B 3\n", "  set threshold B 1\n")
    assert statuses(baseline)["table/RLS"] == "proved"
    o = by_id(document)["table/RLS"]
    assert o["status"] == "violated"
    # with threshold 1 every input to B fires and resets it: its residue is 0 wherever Table 1 prints more
    assert mismatches(o) == [("B", 1, 0), ("Σ", 6, 5)]
    assert code == 1
    assert_tables_agree_with_interpreter(tmp_path / SPEC, document)


def test_raising_the_threshold_of_4_breaks_the_distancing_rows(tmp_path: Path, baseline: dict[str, Any]) -> None:
    code, document = mutated(tmp_path, CIRCUIT, "  set threshold 4 1\n", "  set threshold 4 2\n")
    for scenario in ("RLD", "LRD", "LRS"):
        assert statuses(baseline)[f"table/{scenario}"] == "proved"
        assert statuses(document)[f"table/{scenario}"] == "violated"
    assert_tables_agree_with_interpreter(tmp_path / SPEC, document)


# (c) a negation dropped from a guard --------------------------------------------------------------


def test_dropping_not_from_the_follow_guard_breaks_action_RLS(tmp_path: Path, baseline: dict[str, Any]) -> None:
    code, document = mutated(tmp_path, SPEC, "case (L-,R+) when not C and D and (A xor B)", "case (L-,R+) when C and D and (A xor B)")
    assert statuses(baseline)["action/RLS"] == "proved"
    o = by_id(document)["action/RLS"]
    assert o["status"] == "violated"
    # RLS gives A/B/C/D = 0101: with C required the guard fails and nothing else holds
    assert o["counterexample"]["outputs"] == {"A": False, "B": True, "C": False, "D": True}
    assert o["counterexample"]["guards_holding"] == []
    assert o["counterexample"]["selected"] == ["(L+,R+)"]
    assert "0101 select (L+,R+)" in o["message"]
    # the circuit is untouched, so every table verdict is unchanged
    assert {k: v for k, v in statuses(document).items() if k.startswith("table/")} == {
        k: v for k, v in statuses(baseline).items() if k.startswith("table/")
    }
    # the mathematics of the mutated logic: C D (A xor B) and A not-B (C xor D) cannot both hold
    # (C and D and (C xor D) is false), nor can either with A B C, so the logic is now exclusive
    assert statuses(baseline)["determinism"] == "violated"
    assert statuses(document)["determinism"] == "proved"
    # 1001 now satisfies only (L+,R-): LRD is right, RLD selects the wrong turn
    assert statuses(document)["action/LRD"] == "proved"
    rld = by_id(document)["action/RLD"]
    assert rld["status"] == "violated" and rld["counterexample"]["selected"] == ["(L+,R-)"]
    # no scenario selects (L-,R+) any more
    assert statuses(baseline)["coverage"] == "proved"
    cov = by_id(document)["coverage"]
    assert cov["status"] == "violated" and cov["counterexample"]["dead"] == ["(L-,R+)"]
    assert code == 1


# (d) an intended action swapped ---------------------------------------------------------------------


def test_swapping_the_intended_action_of_RLS(tmp_path: Path, baseline: dict[str, Any]) -> None:
    code, document = mutated(
        tmp_path, SPEC, "motion right_to_left straight    action (L-,R+)", "motion right_to_left straight    action (L+,R-)"
    )
    assert statuses(baseline)["action/RLS"] == "proved"
    o = by_id(document)["action/RLS"]
    assert o["status"] == "violated"
    assert o["counterexample"]["intended"] == "(L+,R-)"
    assert o["counterexample"]["selected"] == ["(L-,R+)"]
    assert "RLS should yield (L+,R-)" in o["message"]
    # Only the behaviour changed: the circuit, the logic and hence the reachable output states did not.
    # Determinism is a property of the logic over reachable states: still violated at 1001.
    det = by_id(document)["determinism"]
    assert det["status"] == "violated"
    assert det["counterexample"]["outputs"] == {"A": True, "B": False, "C": False, "D": True}
    # Realizability: RLS (0101) now needs (L+,R-) like LRD/LRS and unlike RLD/RLA/LRA, but its outputs
    # differ from every scenario needing another action, so the only collision is still RLD/LRD.
    real = by_id(document)["realizability"]
    assert real["status"] == "violated"
    assert [c["scenarios"] for c in real["counterexample"]["collisions"]] == [["RLD", "LRD"]]
    assert real["counterexample"]["unreachable"] == []
    # coverage is about guards selected by scenarios, not about intended actions: unchanged
    assert statuses(document)["coverage"] == "proved"
    changed = {k for k in statuses(baseline) if statuses(baseline)[k] != statuses(document)[k]}
    assert changed == {"action/RLS"}
    assert code == 1


def test_swapping_RLD_and_LRD_intended_actions_keeps_the_collision(tmp_path: Path) -> None:
    spec = copy_design(tmp_path)
    mutate(tmp_path, SPEC, "motion right_to_left distancing  action (L-,R+)", "motion right_to_left distancing  action (L+,R-)")
    mutate(tmp_path, SPEC, "motion left_to_right distancing  action (L+,R-)", "motion left_to_right distancing  action (L-,R+)")
    _, document = confirmed_check(spec)
    # both still give 1001, which satisfies both turns at once: still ambiguous, still colliding
    assert statuses(document)["action/RLD"] == "violated"
    assert statuses(document)["action/LRD"] == "violated"
    real = by_id(document)["realizability"]
    assert real["status"] == "violated"
    assert [c["scenarios"] for c in real["counterexample"]["collisions"]] == [["RLD", "LRD"]]


def test_giving_RLD_and_LRD_the_same_action_removes_the_collision(tmp_path: Path, baseline: dict[str, Any]) -> None:
    code, document = mutated(
        tmp_path, SPEC, "motion left_to_right distancing  action (L+,R-)", "motion left_to_right distancing  action (L-,R+)"
    )
    # realizability asks only that scenarios needing *different* actions are told apart
    assert statuses(baseline)["realizability"] == "violated"
    assert statuses(document)["realizability"] == "proved"
    # but the logic is still ambiguous on 1001
    assert statuses(document)["determinism"] == "violated"
    assert statuses(document)["action/LRD"] == "violated"


# (e) a published table cell changed -----------------------------------------------------------------


def test_changing_a_published_cell_names_the_cell_and_both_values(tmp_path: Path, baseline: dict[str, Any]) -> None:
    row = "row RLD: . 1 . 1 . . 1   1 . . 1 | 5"
    code, document = mutated(tmp_path, SPEC, row, "row RLD: . 1 . 1 . . 3   1 . . 1 | 5")
    assert statuses(baseline)["table/RLD"] == "proved"
    o = by_id(document)["table/RLD"]
    assert o["status"] == "violated"
    # column 7 published 3, computed 1; Σ is computed from the circuit (5) so it still agrees
    assert mismatches(o) == [("7", 3, 1)]
    assert o["message"] == "RLD: 7 published 3, computed 1"
    # the location is the edited cell itself
    file, line, column = o["location"].rsplit(":", 2)
    text = (tmp_path / SPEC).read_text("utf-8").splitlines()[int(line) - 1]
    assert text.lstrip().startswith("row RLD:")
    assert text[int(column) - 1] == "3"
    assert o["counterexample"]["mismatches"][0]["at"] == o["location"]
    # nothing else about the tables changed
    for scenario in SCENARIOS:
        if scenario != "RLD":
            assert statuses(document)[f"table/{scenario}"] == statuses(baseline)[f"table/{scenario}"]
    assert_tables_agree_with_interpreter(tmp_path / SPEC, document)


def test_changing_a_blank_cell_of_an_output(tmp_path: Path, baseline: dict[str, Any]) -> None:
    code, document = mutated(tmp_path, SPEC, "row LRS: . . 1 1 . 1 .   1 . 1 . | 5", "row LRS: . . 1 1 . 1 .   1 2 1 . | 5")
    assert statuses(baseline)["table/LRS"] == "proved"
    o = by_id(document)["table/LRS"]
    assert o["status"] == "violated"
    assert mismatches(o) == [("B", 2, 0)]
    assert "B published 2, computed 0" in o["message"]


# (f) the Σ of RLD changed ---------------------------------------------------------------------------


def test_changing_sigma_of_RLD_breaks_table_RLD(tmp_path: Path, baseline: dict[str, Any]) -> None:
    code, document = mutated(tmp_path, SPEC, "row RLD: . 1 . 1 . . 1   1 . . 1 | 5", "row RLD: . 1 . 1 . . 1   1 . . 1 | 6")
    assert statuses(baseline)["table/RLD"] == "proved"
    o = by_id(document)["table/RLD"]
    assert o["status"] == "violated"
    assert mismatches(o) == [("Σ", 6, 5)]
    assert o["message"] == "RLD: Σ published 6, computed 5"
    file, line, column = o["location"].rsplit(":", 2)
    text = (tmp_path / SPEC).read_text("utf-8").splitlines()[int(line) - 1]
    assert text[int(column) - 1] == "6"
    assert code == 1


def test_correcting_sigma_of_RLA_proves_table_RLA(tmp_path: Path, baseline: dict[str, Any]) -> None:
    code, document = mutated(tmp_path, SPEC, "row RLA: 2 1 . . 2 1 1   1 2 1 1 | 6", "row RLA: 2 1 . . 2 1 1   1 2 1 1 | 12")
    assert statuses(baseline)["table/RLA"] == "violated"
    assert statuses(document)["table/RLA"] == "proved"
    assert statuses(document)["table/LRA"] == "violated"
