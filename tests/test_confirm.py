"""`bvverify check --confirm`: every z3 verdict re-derived by the enumeration engine.

Agreement on both specs (the seeded-mistake specs run with --confirm in test_seeded_mistakes.py);
a confirming engine fed a different circuit than the one z3 checked reports the disagreement as an
internal error (exit 4); above the enumeration limit, --confirm says what it could not confirm.
"""

from __future__ import annotations

import dataclasses
import io
import json
from pathlib import Path
from typing import Any

import pytest

from checkjson import by_id, check_json
from verifier import enumerate as en
from verifier import enumerate_checks
from verifier import model as m
from verifier.check import run_checks
from verifier.cli import main
from verifier.confirm import CONFIRMABLE, confirm_report
from verifier.loader import load_spec

ROOT = Path(__file__).resolve().parent.parent
PUBLISHED = ROOT / "spec" / "opportunist.spec"
REPAIRED = ROOT / "spec" / "opportunist_repaired.spec"


def run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def assert_all_confirmed(document: dict[str, Any]) -> None:
    for o in document["obligations"]:
        if o["kind"] in CONFIRMABLE:
            assert o["confirmed"] is True, (o["id"], o["confirmation"])
        else:
            assert o["confirmed"] is None, o["id"]
    assert document["confirmation"]["disagreements"] == []
    assert document["confirmation"]["confirmed"] == sum(1 for o in document["obligations"] if o["kind"] in CONFIRMABLE)


@pytest.mark.parametrize(("spec", "expected_exit"), [(PUBLISHED, 1), (REPAIRED, 1)])
def test_confirm_agrees_on_both_specs(spec: Path, expected_exit: int) -> None:
    code, document = check_json(spec, "--confirm")
    assert code == expected_exit
    assert_all_confirmed(document)
    # the verdicts are those of a plain check: --confirm only adds fields
    _, plain = check_json(spec)
    assert [(o["id"], o["status"], o["message"]) for o in plain["obligations"]] == \
        [(o["id"], o["status"], o["message"]) for o in document["obligations"]]


def test_confirm_in_text_mode_lists_every_confirmed_obligation_with_v() -> None:
    code, out, err = run("check", str(PUBLISHED), "--confirm", "-v")
    assert code == 1 and err == ""
    assert "  confirmed     table/RLA                      enumeration agrees: violated" in out
    assert "  confirmed     determinism                    enumeration agrees: violated" in out
    assert "confirm summary: 21 of 21 solver verdicts confirmed, 0 not confirmed, 0 disagreements" in out
    code, out, _ = run("check", str(PUBLISHED), "--confirm")
    assert "  confirmed " not in out and "confirm summary: 21 of 21" in out


def _changed_circuit(vehicle: m.Vehicle) -> m.Vehicle:
    """The vehicle with neuron B's threshold lowered to 1 (as in the seeded mistake that breaks table/RLS)."""
    neurons = tuple(dataclasses.replace(n, threshold=1) if n.id == "B" else n for n in vehicle.circuit.neurons)
    return dataclasses.replace(vehicle, circuit=dataclasses.replace(vehicle.circuit, neurons=neurons))


def test_a_confirming_engine_fed_another_circuit_disagrees() -> None:
    vehicle = load_spec(PUBLISHED)
    report = run_checks(vehicle)
    confirmation = confirm_report(vehicle, report, engine_vehicle=_changed_circuit(vehicle))
    disagreeing = {c.id: c for c in confirmation.disagreements}
    assert "table/RLS" in disagreeing
    note = disagreeing["table/RLS"].note
    assert note.startswith("the engines disagree: z3 says proved, enumeration says violated")
    assert note.endswith("violated (B published 1, computed 0; Σ published 6, computed 5)")  # the cells, both values
    # and the same circuit agrees everywhere
    assert confirm_report(vehicle, report).disagreements == ()


def test_a_disagreement_is_an_internal_error_with_exit_4(monkeypatch: pytest.MonkeyPatch) -> None:
    real = enumerate_checks.enumerate_circuit
    monkeypatch.setattr(enumerate_checks, "enumerate_circuit",
                        lambda vehicle, kinds=None: real(_changed_circuit(vehicle), kinds))
    code, out, err = run("check", str(PUBLISHED), "--confirm")
    assert code == 4
    assert "bvverify: internal error: the two engines disagree on table/RLS: " in err
    assert "z3 says proved, enumeration says violated" in err
    assert "DISAGREE      table/RLS" in out
    assert "Traceback" not in err
    code, out, err = run("check", str(PUBLISHED), "--confirm", "--json")
    assert code == 4
    document = json.loads(out)
    assert document["exit_code"] == 4
    assert by_id(document)["table/RLS"]["confirmed"] is False
    assert [d["id"] for d in document["confirmation"]["disagreements"]][:1] == ["table/RLS"]
    assert document["confirmation"]["disagreements"][0]["first"] == "proved"
    assert document["confirmation"]["disagreements"][0]["enumerate"] == "violated"


def test_above_the_limit_confirm_says_what_it_could_not_confirm(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(en, "MAX_WINDOWS", 9999)  # the domain has 10^4 windows; the repaired situation 81
    code, document = check_json(REPAIRED, "--confirm")
    assert code == 1  # its closed loop is violated; nothing disagrees, nothing is pretended
    obligations = by_id(document)
    for oid in ("determinism",):
        assert obligations[oid]["confirmed"] is False
        assert obligations[oid]["confirmation"] == "not confirmed: 10000 windows, above the enumeration limit of 9999"
    # realizability's reachability is witnessed by tracks already run: no domain needed
    assert obligations["realizability"]["confirmed"] is True
    assert obligations["situation/frontal"]["confirmed"] is True
    assert obligations["table/RLD"]["confirmed"] is True
    assert document["confirmation"]["not_confirmed"] == 1
    code, out, _ = run("check", str(REPAIRED), "--confirm")
    assert "NOT CONFIRMED determinism                    not confirmed: 10000 windows" in out
    assert "confirm summary: 21 of 22 solver verdicts confirmed, 1 not confirmed, 0 disagreements" in out


def test_an_unknown_z3_verdict_is_not_confirmed(monkeypatch: pytest.MonkeyPatch) -> None:
    import z3

    monkeypatch.setattr(z3.Solver, "check", lambda self, *a: z3.unknown)
    code, document = check_json(REPAIRED, "--confirm", "--only", "action")
    assert code == 3
    for o in document["obligations"]:
        assert o["confirmed"] is False
        assert o["confirmation"] == "not confirmed: z3 gave no verdict; enumeration says proved"


def test_confirm_needs_the_smt_engine() -> None:
    code, _, err = run("check", str(PUBLISHED), "--confirm", "--engine", "enumerate")
    assert code == 2 and "--confirm re-derives z3's verdicts by enumeration" in err
