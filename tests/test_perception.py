"""The ``perception`` obligation: each scenario's motion class at every distance it allows.

The clearly classified tracks are enumerated from the stimulus model; every verdict is
cross-checked against the concrete interpreter and the wheel logic, never trusted.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from verifier.concrete import logic
from verifier.lang.loader import load_spec
from verifier.model import Depth, Horizontal, Motion, Vehicle
from verifier.concrete.semantics import output_values, run_circuit
from verifier.concrete.stimulus import class_tracks, classify_track, mate_track, sensor_inputs

from checkjson import by_id, check_json, statuses  # noqa: E402
from conftest import copy_repaired  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PUBLISHED = ROOT / "spec" / "opportunist.spec"
REPAIRED = ROOT / "spec" / "opportunist_repaired.spec"
TABLE_ONLY = ROOT / "tests" / "data" / "repaired_table_only_circuit.bvm"


@pytest.fixture(scope="module")
def vehicle() -> Vehicle:
    return load_spec(PUBLISHED)


def test_class_tracks_of_the_crossing_model(vehicle: Vehicle) -> None:
    stimulus = vehicle.stimulus
    assert stimulus is not None
    rl_straight = class_tracks(stimulus, Motion(Horizontal.RIGHT_TO_LEFT, Depth.STRAIGHT))
    assert rl_straight == tuple(((("R", k), ("C", k), ("L", k), (None, 0))) for k in (1, 2, 3))
    lr_approach = class_tracks(stimulus, Motion(Horizontal.LEFT_TO_RIGHT, Depth.APPROACHING))
    assert lr_approach == ((("L", 1), ("C", 2), ("R", 3), (None, 0)),)
    total = 0
    for scenario in vehicle.scenarios:
        tracks = class_tracks(stimulus, scenario.motion)
        assert mate_track(stimulus, scenario.motion) in tracks  # the table's own track is one of them
        assert all(classify_track(stimulus, t) == scenario.motion for t in tracks)
        total += len(tracks)
    assert total == 10


@pytest.mark.parametrize("track", [
    (("R", 2), ("C", 2), ("L", 2), ("L", 2)),      # still in view at step 4
    ((None, 0), ("R", 2), ("C", 2), ("L", 2)),     # starts at step 2
    (("R", 2), ("C", 3), ("L", 2), (None, 0)),     # levels not monotone
    (("R", 1), ("L", 1), ("C", 1), (None, 0)),     # sectors out of order
    (("C", 2), ("C", 2), ("C", 2), (None, 0)),     # no sweep
    (("R", 2), ("C", 2), (None, 0)),               # shorter than the window
])
def test_tracks_that_are_not_clearly_classified(vehicle: Vehicle, track: tuple) -> None:
    assert vehicle.stimulus is not None
    assert classify_track(vehicle.stimulus, track) is None


def _interpreter_failures(vehicle: Vehicle) -> dict[str, list[str]]:
    """Scenario -> proximity levels of the class tracks on which the logic does not select exactly its action."""
    stimulus = vehicle.stimulus
    assert stimulus is not None
    failures: dict[str, list[str]] = {}
    for scenario in vehicle.scenarios:
        for track in class_tracks(stimulus, scenario.motion):
            run = run_circuit(vehicle.circuit, sensor_inputs(stimulus, vehicle.circuit, track), stimulus.window)
            values = logic.output_map(vehicle.circuit.outputs, output_values(vehicle.circuit, run))
            if [str(c.action) for c in logic.select(vehicle.actuation, values)] != [str(scenario.action)]:
                failures.setdefault(scenario.id, []).append(" ".join(str(level) for s, level in track if s))
    return failures


def _check(spec: Path) -> tuple[int, dict]:
    return check_json(spec, "--only", "perception")


def test_published_perception_matches_the_interpreter(vehicle: Vehicle) -> None:
    code, document = _check(PUBLISHED)
    failures = _interpreter_failures(vehicle)
    assert failures == {"RLD": ["3 2 1"], "RLS": ["1 1 1", "3 3 3"], "LRD": ["3 2 1"], "LRS": ["1 1 1", "3 3 3"]}
    obligations = by_id(document)
    for scenario in vehicle.scenarios:
        o = obligations[f"perception/{scenario.id}"]
        assert o["kind"] == "perception" and o["subject"] == scenario.id
        if scenario.id in failures:
            assert o["status"] == "violated"
            cex = o["counterexample"]
            assert [t["levels"] for t in cex["failing_tracks"]] == failures[scenario.id]
            assert cex["intended"] == str(scenario.action)
            assert cex["steps"], "the first failing track is shown step by step"
        else:
            assert o["status"] == "proved"
    assert code == 1


def test_repaired_perception_is_proved_and_the_interpreter_agrees() -> None:
    code, document = _check(REPAIRED)
    assert set(statuses(document).values()) == {"proved"} and len(statuses(document)) == 6
    assert _interpreter_failures(load_spec(REPAIRED)) == {}
    assert code == 0


def test_a_circuit_that_only_fits_the_table_is_caught(tmp_path: Path) -> None:
    # seeded mistake: the repaired design's circuit as synthesized from the table alone
    spec = copy_repaired(tmp_path, TABLE_ONLY)
    code, document = check_json(spec, "--only", "table", "--only", "action", "--only", "perception")
    s = statuses(document)
    assert all(v == "proved" for k, v in s.items() if not k.startswith("perception/")), s
    assert s["perception/RLS"] == "violated"
    cex = by_id(document)["perception/RLS"]["counterexample"]
    assert cex["failing_tracks"][0]["levels"] == "1 1 1"
    assert "outputs 00000 select (L-,R-)" in cex["failing_tracks"][0]["why"]  # the repaired default (E too)
    assert _interpreter_failures(load_spec(spec)).keys() == {k.split("/")[1] for k, v in s.items() if v == "violated"}
    assert code == 1
