"""Both engines (`check --engine smt` and `--engine enumerate`) on the specs of the tests: the same verdicts.

The specs: both Opportunist specs; the repaired spec with each circuit in tests/data; the seeded
mistakes of test_seeded_mistakes.py; the hand-made determinism vehicles of test_obligations.py;
the situation edits of test_situations.py; conftest's MINI_SPEC.  Claims about explicit tracks
(table, action, perception, realizability, coverage) must come out identical, message and
counterexample included; claims over many windows (determinism, situation) must have the same
status, and enumeration's counterexample must be the lexicographically least failing window.
``auto`` must give the verdicts of one of the two on every obligation.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from checkjson import check_json
from conftest import MINI_SPEC, copy_repaired, drop_window_claims, edit_once
from test_obligations import tiny_spec
from test_seeded_mistakes import CIRCUIT, SPEC, copy_design, mutate
from verifier.concrete import logic
from verifier.concrete.batched import track_of_codes, window_codes
from verifier.results import Obligation
from verifier.lang.loader import load_spec
from verifier.concrete.semantics import output_values, run_circuit
from verifier.concrete.stimulus import sensor_inputs

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
EXACT = {"table", "action", "perception", "realizability", "coverage", "trace"}


def _published(tmp: Path) -> Path:
    return ROOT / "spec" / "opportunist.spec"


def _repaired(tmp: Path) -> Path:
    return ROOT / "spec" / "opportunist_repaired.spec"


def _with_circuit(name: str) -> Callable[[Path], Path]:
    return lambda tmp: copy_repaired(tmp, DATA / name)


def _seeded(rel: str, old: str, new: str) -> Callable[[Path], Path]:
    def build(tmp: Path) -> Path:
        spec = copy_design(tmp)
        mutate(tmp, rel, old, new)
        return spec
    return build


def _tiny(mode: str, cases: list[str]) -> Callable[[Path], Path]:
    return lambda tmp: tiny_spec(tmp, mode, cases)


def _situation(old: str, new: str) -> Callable[[Path], Path]:
    def build(tmp: Path) -> Path:
        spec = copy_repaired(tmp)
        drop_window_claims(spec)  # a situation's other action contradicts the approach intent (exit 2)
        edit_once(spec, old, new)
        return spec
    return build


def _mini(tmp: Path) -> Path:
    (tmp / "models" / "stimulus").mkdir(parents=True)
    (tmp / "models" / "stimulus" / "crossing.bvm").write_text((ROOT / "models/stimulus/crossing.bvm").read_text("utf-8"))
    (tmp / "mini.spec").write_text(MINI_SPEC, "utf-8")
    return tmp / "mini.spec"


SPECS: dict[str, Callable[[Path], Path]] = {
    "published": _published,
    "repaired": _repaired,
    "mini": _mini,
    **{f"repaired+{p.stem}": _with_circuit(p.name) for p in sorted(DATA.glob("*.bvm"))},
    "seeded:sign-5-B": _seeded(CIRCUIT, "synapse 5   -> B excitatory weight 1 delay 0",
                               "synapse 5   -> B inhibitory weight 1 delay 0"),
    "seeded:threshold-B": _seeded(CIRCUIT, "  set threshold B 3\n", "  set threshold B 1\n"),
    "seeded:threshold-4": _seeded(CIRCUIT, "  set threshold 4 1\n", "  set threshold 4 2\n"),
    "seeded:guard": _seeded(SPEC, "case (L-,R+) when not C and D and (A xor B)", "case (L-,R+) when C and D and (A xor B)"),
    "seeded:same-action": _seeded(SPEC, "motion left_to_right distancing  action (L+,R-)",
                                  "motion left_to_right distancing  action (L-,R+)"),
    "seeded:sigma": _seeded(SPEC, "row RLA: 2 1 . . 2 1 1   1 2 1 1 | 6", "row RLA: 2 1 . . 2 1 1   1 2 1 1 | 12"),
    "tiny:exclusive-total": _tiny("exclusive", ["case (L-,R-) when A and not B", "case (L-,R+) when B",
                                                "case (L+,R+) when not A and not B"]),
    "tiny:overlap": _tiny("exclusive", ["case (L-,R-) when A", "case (L-,R+) when B", "otherwise (L+,R+)"]),
    "tiny:ordered": _tiny("ordered", ["case (L-,R-) when A", "case (L-,R+) when A or B", "otherwise (L+,R+)"]),
    "tiny:ordered-gap": _tiny("ordered", ["case (L-,R-) when A and B", "case (L-,R+) when A"]),
    "tiny:exclusive-gap": _tiny("exclusive", ["case (L-,R-) when A and not B", "case (L-,R+) when B"]),
    "tiny:single": _tiny("exclusive", ["case (L-,R-) when A", "otherwise (L+,R+)"]),
    "situation:other-action": _situation("{ window C C C C  action (L-,R-)", "{ window C C C C  action (L-,R+)"),
    "situation:no-case": _situation("{ window C C C C  action (L-,R-)", "{ window C C C C  action (L+,R+)"),
    "situation:fixed-level": _situation("{ window C C C C  action (L-,R-)", "{ window C3 C _ _  action (L-,R+)"),
}


def _least_failing(spec: Path, oid: str) -> tuple[Any, ...]:
    """By the interpreter, window by window in lexicographic order: the first window failing ``oid``."""
    vehicle = load_spec(spec)
    stimulus = vehicle.stimulus
    assert stimulus is not None
    total = (1 + len(stimulus.sectors) * stimulus.max_intensity) ** stimulus.window
    situation = next((s for s in vehicle.situations if f"situation/{s.id}" == oid), None)
    case = next((c for c in vehicle.actuation.cases if situation is not None and c.action == situation.action), None)
    for row in window_codes(stimulus, 0, total):
        track = track_of_codes(stimulus, row)
        if situation is not None and not all(
                p[0] is None if step.sector is None else p[0] == step.sector and step.level in (None, p[1])
                for step, p in zip(situation.steps, track)):
            continue
        run = run_circuit(vehicle.circuit, sensor_inputs(stimulus, vehicle.circuit, track), stimulus.window)
        values = logic.output_map(vehicle.circuit.outputs, output_values(vehicle.circuit, run))
        selected = logic.select(vehicle.actuation, values)
        holding = logic.holding_cases(vehicle.actuation, values)
        if situation is not None:
            failing = case is None or list(selected) != [case]
        else:
            failing = len(holding) > 1 or not selected
        if failing:
            return track
    raise AssertionError(f"no failing window for {oid}")


@pytest.mark.parametrize("name", list(SPECS))
def test_both_engines_give_the_same_verdicts(name: str, tmp_path: Path) -> None:
    spec = SPECS[name](tmp_path)
    smt_code, smt = check_json(spec, "--engine", "smt")
    enum_code, enum = check_json(spec, "--engine", "enumerate")
    auto_code, auto = check_json(spec, "--engine", "auto")
    assert smt_code == enum_code == auto_code
    assert [o["id"] for o in smt["obligations"]] == [o["id"] for o in enum["obligations"]] == \
        [o["id"] for o in auto["obligations"]]
    for a, b, c in zip(smt["obligations"], enum["obligations"], auto["obligations"]):
        assert a["status"] == b["status"] == c["status"], a["id"]
        assert c in (a, b), a["id"]
        if a["kind"] in EXACT:
            assert a == b, a["id"]
        elif b["status"] == "violated" and b["kind"] in ("determinism", "situation"):
            shown = tuple((None, 0) if s["mate"] is None else (s["mate"]["sector"], s["mate"]["proximity"])
                          for s in b["counterexample"]["steps"])
            assert shown == _least_failing(spec, b["id"]), b["id"]


def test_the_engines_were_compared_on_violations_of_every_kind(tmp_path: Path) -> None:
    """The comparison above is not vacuous: among the specs, every kind is violated somewhere."""
    violated = set()
    for name, build in SPECS.items():
        directory = tmp_path / name.replace(":", "_").replace("+", "_")
        directory.mkdir()
        _, document = check_json(build(directory), "--engine", "enumerate", "--only", "table", "--only", "action",
                                 "--only", "perception", "--only", "situation", "--only", "determinism",
                                 "--only", "realizability", "--only", "coverage")
        violated |= {o["kind"] for o in document["obligations"] if o["status"] == "violated"}
    assert violated == {"table", "action", "perception", "situation", "determinism", "realizability", "coverage"}


def test_auto_lets_enumeration_decide_what_z3_leaves_unknown(monkeypatch: pytest.MonkeyPatch) -> None:
    from verifier.obligations import solver
    from verifier.obligations.runner import run_checks
    from verifier.results import Status

    vehicle = load_spec(ROOT / "spec" / "opportunist.spec")
    smt = {o.id: o for o in run_checks(vehicle, engine="smt").obligations}
    real = solver.check_circuit_smt

    def timing_out(vehicle, options, kinds=None):  # type: ignore[no-untyped-def]
        return [o if o.kind != "determinism" else Obligation(id=o.id, kind=o.kind, subject=o.subject, status=Status.UNKNOWN,
                                                              message="no verdict: timeout", span=o.span)
                for o in real(vehicle, options, kinds)]

    monkeypatch.setattr(solver, "check_circuit_smt", timing_out)
    assert {o.id: o.status for o in run_checks(vehicle, engine="smt").obligations}["determinism"] is Status.UNKNOWN
    auto = {o.id: o for o in run_checks(vehicle, engine="auto").obligations}
    assert auto["determinism"].status is Status.VIOLATED is smt["determinism"].status  # decided by enumeration
    assert all(auto[oid] == o for oid, o in smt.items() if o.kind != "determinism")  # the rest is z3's, as is


SILENT_SPEC = """\
vehicle Silent
import "models/stimulus/crossing.bvm"
behaviour {
  requirement GO "go toward the mate"
  requirement BACK "back off"
  scenario RLD { motion right_to_left distancing action (L-,R+) exercises GO }
  scenario LRA { motion left_to_right approaching action (L-,R-) exercises BACK }
}
partitions {
  partition p realizes GO, BACK
}
circuit {
  sensor bR bearing R
  neuron A in p threshold 1
  neuron B in p threshold 1
  synapse bR -> A excitatory weight 1 delay 0
  synapse bR -> B inhibitory weight 1 delay 0
  output A, B
}
actuation exclusive {
  case (L-,R+) when A and not B traces GO
  case (L-,R-) when B traces BACK
  otherwise (L+,R+) traces GO
}
table T {
  columns A B
  row RLD: 1 .
  row LRA: 1 .
}
"""


def test_an_action_that_needs_an_output_no_input_makes_true_is_unreachable_without_a_query(
        project: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from verifier.obligations import solver
    from verifier.obligations.runner import run_checks

    spec = project / "silent.spec"
    spec.write_text(SILENT_SPEC, "utf-8")
    vehicle = load_spec(spec)

    def no_query(self):  # type: ignore[no-untyped-def]
        raise AssertionError("the reachability of (L-,R-) went to the solver")

    monkeypatch.setattr(solver._Preprocessed, "check", no_query)
    (smt,) = run_checks(vehicle, kinds=frozenset({"realizability"})).obligations
    monkeypatch.undo()
    (enumerated,) = run_checks(vehicle, kinds=frozenset({"realizability"}), engine="enumerate").obligations
    assert smt.status.value == enumerated.status.value == "violated"
    assert "(L-,R-)" in smt.message and "no input the stimulus model allows selects it" in smt.message
