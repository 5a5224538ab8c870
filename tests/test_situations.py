"""``situation``: a set of control windows beyond Table 1 on which the design must select an action.

The repaired spec declares one, ``frontal`` (the mate in the centre sector at every step, at
any distance: 81 windows).  Its obligation is one z3 query over the input domain; these tests
hold it against the concrete interpreter on every window, and against a seeded mistake (the
repaired circuit as synthesized before the situation existed).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from checkjson import by_id, check_json, statuses  # noqa: E402
from conftest import copy_repaired, drop_window_claims, edit_once  # noqa: E402
from test_cli import run  # noqa: E402
from verifier import model as m
from verifier.lang.loader import load_spec
from verifier.sim.run import Controller
from verifier.concrete.stimulus import situation_tracks

ROOT = Path(__file__).resolve().parent.parent
REPAIRED = ROOT / "spec" / "opportunist_repaired.spec"
NO_FRONTAL = ROOT / "tests" / "data" / "repaired_no_frontal_circuit.bvm"


def _interpreter_failures(vehicle: m.Vehicle, situation: m.Situation) -> list[tuple[tuple[str | None, int], ...]]:
    """The windows of ``situation`` on which the concrete circuit and logic do not give its action."""
    assert vehicle.stimulus is not None
    controller = Controller(vehicle)
    return [track for track in situation_tracks(vehicle.stimulus, situation)
            if controller.decide(track).action != str(situation.action)]


def test_the_repaired_spec_declares_the_frontal_situation() -> None:
    vehicle = load_spec(REPAIRED)
    (frontal,) = vehicle.situations
    assert frontal.id == "frontal" and frontal.pattern() == "C C C C" and str(frontal.action) == "(L-,R-)"
    assert frontal.requirements == ("RETREAT", "CAUTIOUS")
    assert vehicle.stimulus is not None
    tracks = situation_tracks(vehicle.stimulus, frontal)
    assert len(tracks) == 81 and len(set(tracks)) == 81
    assert all(sector == "C" and 1 <= level <= 3 for track in tracks for sector, level in track)


def test_window_steps_expand_as_written() -> None:
    stimulus = load_spec(REPAIRED).stimulus
    assert stimulus is not None
    steps = (m.SituationStep("R", 3), m.SituationStep("C", None), m.SituationStep(None, None), m.SituationStep(None, None))
    situation = m.Situation("x", "", steps, m.WheelAction("-", "-"), ())
    assert situation.pattern() == "R3 C _ _"
    assert situation_tracks(stimulus, situation) == tuple(
        (("R", 3), ("C", level), (None, 0), (None, 0)) for level in (1, 2, 3))


def test_frontal_is_proved_and_the_interpreter_agrees_on_all_81_windows() -> None:
    code, document = check_json(REPAIRED, "--only", "situation")
    assert statuses(document) == {"situation/frontal": "proved"}
    assert "81 track(s)" in by_id(document)["situation/frontal"]["message"]
    vehicle = load_spec(REPAIRED)
    assert _interpreter_failures(vehicle, vehicle.situations[0]) == []
    assert code == 0


def test_a_circuit_synthesized_without_the_situation_is_caught(tmp_path: Path) -> None:
    # seeded mistake: the circuit that reproduces Table 1 and every clearly classified window, but
    # was synthesized before `require situations`
    spec = copy_repaired(tmp_path, NO_FRONTAL, caution=False)  # the module would veto its turns (next test)
    code, document = check_json(spec, "--only", "table", "--only", "perception", "--only", "situation")
    s = statuses(document)
    assert all(v == "proved" for k, v in s.items() if k != "situation/frontal"), s
    assert s["situation/frontal"] == "violated"
    cex = by_id(document)["situation/frontal"]["counterexample"]
    track = tuple((step["mate"]["sector"], step["mate"]["proximity"]) for step in cex["steps"])
    assert {sector for sector, _ in track} == {"C"}
    assert cex["selected"] != ["(L-,R-)"] and cex["intended"] == "(L-,R-)"
    vehicle = load_spec(spec)
    failures = _interpreter_failures(vehicle, vehicle.situations[0])
    assert track in failures  # the solver's window is one the interpreter fails on too
    assert code == 1


def test_the_caution_module_vetoes_the_turns_of_a_circuit_synthesized_without_the_situation(tmp_path: Path) -> None:
    # the same circuit in the whole repaired design: E is true on every window C C C C (the mate stays in C),
    # so the logic backs off whatever A-D say -- the situation holds twice over, by the module and by the
    # committed circuit
    spec = copy_repaired(tmp_path, NO_FRONTAL)
    code, document = check_json(spec, "--only", "situation", "--only", "intent")
    assert code == 0 and set(statuses(document).values()) == {"proved"}


def test_a_situation_asking_for_another_action_is_violated(tmp_path: Path) -> None:
    spec = copy_repaired(tmp_path)
    drop_window_claims(spec)  # the seeded mistake would contradict the approach intent (exit 2)
    edit_once(spec, "{ window C C C C  action (L-,R-)", "{ window C C C C  action (L-,R+)")
    code, document = check_json(spec, "--only", "situation")
    assert statuses(document) == {"situation/frontal": "violated"}
    assert "should yield (L-,R+), but on C" in by_id(document)["situation/frontal"]["message"]
    assert code == 1


def test_a_situation_whose_action_no_case_produces_is_violated(tmp_path: Path) -> None:
    spec = copy_repaired(tmp_path)
    drop_window_claims(spec)  # the seeded mistake would contradict the approach intent (exit 2)
    edit_once(spec, "{ window C C C C  action (L-,R-)", "{ window C C C C  action (L+,R+)")
    code, document = check_json(spec, "--only", "situation")
    assert "no case of the logic produces (L+,R+)" in by_id(document)["situation/frontal"]["message"]
    assert code == 1


def test_situations_exercise_requirements_in_the_trace(tmp_path: Path) -> None:
    from verifier.obligations.trace import build_graph

    graph = build_graph(load_spec(REPAIRED))
    assert graph.has_edge("situation:frontal", "requirement:RETREAT")
    assert graph.has_edge("case:otherwise", "situation:frontal")  # (L-,R-) is the repaired default
    # a situation with no exercises is an orphan the trace names
    spec = copy_repaired(tmp_path)
    edit_once(spec, "action (L-,R-)  exercises RETREAT, CAUTIOUS }", "action (L-,R-) }")
    _, document = check_json(spec, "--only", "trace")
    assert by_id(document)["trace/scenarios-traced"]["status"] == "violated"
    assert "frontal" in by_id(document)["trace/scenarios-traced"]["message"]


@pytest.mark.parametrize(("window", "other"), [
    ("R2 C2 L2 _", "scenario RLS's own track"),          # Table 1's own input for RLS needs (L-,R+)
    ("L1 C1 R1 _", "a clearly classified LRS track"),    # the same crossing at the far level
])
def test_synth_rejects_a_situation_that_contradicts_a_scenario(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                               window: str, other: str) -> None:
    spec = copy_repaired(tmp_path)
    edit_once(spec, "{ window C C C C  action (L-,R-)", f"{{ window {window}  action (L-,R-)")
    monkeypatch.chdir(tmp_path)
    code, out, err = run("synth", "spec/opportunist_repaired.spec", "-o", "models/out.bvm")
    assert code == 2, out + err
    assert f"situation frontal's window {window} is {other}, which needs" in err
    assert "spec/opportunist_repaired.spec:" in err and "Traceback" not in err
    assert not (tmp_path / "models" / "out.bvm").exists()


def _stimulus(sectors: tuple[str, ...], window: int = 4, top: int = 3) -> m.Stimulus:
    return m.Stimulus("s", window, sectors, (), top)


@pytest.mark.parametrize(("name", "sectors", "expected"), [
    ("C", ("R", "C", "L"), ("C", None)),
    ("C3", ("R", "C", "L"), ("C", 3)),
    ("_", ("R", "C", "L"), (None, None)),
    ("S12", ("S1", "S2"), ("S1", 2)),         # a sector name ending in digits still takes a level
    ("S1", ("S1", "S2"), ("S1", None)),
    ("C3", ("C", "C3"), "ambiguous"),          # sector C3, or sector C at level 3: refused
    ("C0", ("R", "C", "L"), "outside 1..3"),
    ("c", ("R", "C", "L"), "neither"),
    ("A", (), "has no sectors"),               # found by the grammar fuzzer: an empty stimulus block
])
def test_window_steps_are_read_one_way_only(name: str, sectors: tuple[str, ...], expected: object) -> None:
    from verifier.lang.parser import Named
    from verifier.lang.resolve import _situation_step

    step, problem = _situation_step(Named(name, None), _stimulus(sectors))
    if isinstance(expected, tuple):
        assert step is not None and (step.sector, step.level) == expected and problem == ""
    else:
        assert step is None and isinstance(expected, str) and expected in problem


def test_a_situations_size_is_counted_not_enumerated() -> None:
    from verifier.concrete.stimulus import situation_size

    wide = m.Situation("w", "", tuple(m.SituationStep("C", None) for _ in range(64)), m.WheelAction("-", "-"), ())
    assert situation_size(_stimulus(("R", "C", "L"), 64, 1000), wide) == 1000 ** 64  # no enumeration needed
    frontal = load_spec(REPAIRED).situations[0]
    stimulus = load_spec(REPAIRED).stimulus
    assert stimulus is not None
    assert situation_size(stimulus, frontal) == len(situation_tracks(stimulus, frontal)) == 81


def test_synth_refuses_a_situation_too_large_to_enumerate(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    spec = copy_repaired(tmp_path)
    drop_window_claims(spec)  # the seeded mistake would contradict the approach intent (exit 2)
    stimulus = tmp_path / "models" / "stimulus" / "crossing.bvm"
    edit_once(stimulus, "window 4", "window 8")
    edit_once(spec, "{ window C C C C  action", "{ window C C C C C C C C  action")  # 3^8 = 6561 windows
    monkeypatch.chdir(tmp_path)
    code, out, err = run("synth", "spec/opportunist_repaired.spec", "-o", "models/out.bvm")
    assert code == 2, out + err
    assert "situation frontal stands for 6561 windows" in err and "Traceback" not in err


@pytest.mark.parametrize("engine", ["smt", "enumerate"])  # the enumeration engine once ran zero windows here:
def test_a_situation_on_a_circuit_without_sensors_gets_a_verdict(tmp_path: Path, engine: str) -> None:  # vacuous
    shutil.copytree(ROOT / "models", tmp_path / "models")
    spec = tmp_path / "mini.spec"
    spec.write_text('''vehicle Mini
import "models/stimulus/crossing.bvm"
behaviour {
  requirement GO "go"
  situation ahead { window C C C C  action (L-,R-)  exercises GO }
}
partitions { partition p realizes GO }
circuit {
  neuron A in p threshold 1
  output A
}
actuation exclusive {
  case (L-,R+) when A traces GO
  otherwise (L-,R-) traces GO
}
''', "utf-8")
    code, document = check_json(spec, "--only", "situation")
    assert statuses(document) == {"situation/ahead": "proved"}  # silent outputs: the otherwise action
    assert code == 0
    edit_once(spec, "action (L-,R-)  exercises", "action (L-,R+)  exercises")
    code, document = check_json(spec, "--only", "situation")
    assert statuses(document) == {"situation/ahead": "violated"}
    assert "outputs 0 select (L-,R-)" in by_id(document)["situation/ahead"]["message"]
    assert code == 1


def test_synth_needs_a_case_for_a_situations_action(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    spec = copy_repaired(tmp_path)
    drop_window_claims(spec)  # the seeded mistake would contradict the approach intent (exit 2)
    edit_once(spec, "{ window C C C C  action (L-,R-)", "{ window C C C C  action (L+,R+)")
    monkeypatch.chdir(tmp_path)
    code, out, err = run("synth", "spec/opportunist_repaired.spec", "-o", "models/out.bvm")
    assert code == 2, out + err
    assert "require situations: no case of the logic produces situation frontal's intended action (L+,R+)" in err
    assert not (tmp_path / "models" / "out.bvm").exists()
