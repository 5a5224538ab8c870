"""bvverify headon: no-collision over every head-on mate motion of a class (verifier/sim/headon.py).

The verdicts are held to the simulator from outside the encoding: the published design's counterexample
replays (through `sim`) to the same violation; no sampled head-on motion of the class breaks the proved
repaired design within the horizon; the class's bounds matter (a closer start is violated); a design that
turns on a head-on window is unknown, never proved."""

from __future__ import annotations

import io
import math
import random
from pathlib import Path

import pytest

from verifier import api
from verifier.cli import main
from verifier.results import Status
from verifier.sim.behaviour import default_body_path
from verifier.sim.contracts import samples
from verifier.sim.headon import headon_no_collision
from verifier.sim.mate import parse_mate
from verifier.sim.run import simulate_closed_loop
from verifier.sim.vehicle import load_body

ROOT = Path(__file__).resolve().parent.parent
HORIZON = 12


def _run(*argv: str) -> tuple[int, str]:
    out = io.StringIO()
    code = main(list(argv), out=out, err=io.StringIO())
    return code, out.getvalue()


@pytest.fixture(scope="module")
def repaired():  # type: ignore[no-untyped-def]
    vehicle = api.load(ROOT / "spec" / "opportunist_repaired.spec")
    return vehicle, load_body(default_body_path(vehicle))


def _contract(vehicle):  # type: ignore[no-untyped-def]
    return next(c for c in vehicle.contracts if c.id == "no-collision")


def test_the_published_design_is_violated_and_its_counterexample_replays(tmp_path: Path,
                                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    saved = tmp_path / "headon.mate"
    code, out = _run("headon", "spec/opportunist.spec", "--horizon", "8", "--save", str(saved))
    assert code == 1 and "VIOLATED  headon/no-collision" in out, out
    code, replay = _run("sim", "spec/opportunist.spec", "--mate", str(saved), "-o", str(tmp_path / "sim"))
    line = next(line for line in replay.splitlines() if "behaviour/no-collision" in line)
    assert line.split()[0] == "violated", line
    assert line.split("clearance: ", 1)[1] in out  # the same closest approach, to the printed precision


def test_the_repaired_design_is_proved_and_no_sampled_motion_breaks_it(repaired) -> None:  # type: ignore[no-untyped-def]
    vehicle, body = repaired
    result = headon_no_collision(vehicle, body, _contract(vehicle), HORIZON, (1.0, 2.0), 0.3)
    assert result.status is Status.PROVED, result.message
    assert result.windows == 256 and f"{HORIZON} ticks" in result.message
    rng = random.Random(5)
    closest = math.inf
    for k in range(40):  # independent of the encoding: the simulator on sampled motions of the class
        speeds = [rng.choice([-0.3, -0.3, 0.3, rng.uniform(-0.3, 0.3)]) for _ in range(HORIZON)]
        text = [f"start 0 {rng.uniform(1.0, 1.4):.6f} 90"]
        facing = 1
        for w in speeds:
            if (1 if w >= 0 else -1) != facing:
                text.append("turn 180")
                facing = -facing
            text.append(f"line {abs(w):.6f} speed {abs(w):.6f}" if abs(w) > 1e-9 else "pause 1")
        mate = parse_mate("\n".join(text) + "\n", f"sample{k}")
        trajectory = simulate_closed_loop(vehicle, body, mate, float(HORIZON), body.control_tick)
        closest = min(closest, min(s.distance for s in samples(trajectory, mate, body.axle_length)))
    assert closest > 0.2, closest  # consistent with the proof
    assert closest < 0.8  # and the samples did press it (from 1.0-1.4 m the closest any design allows is about 0.55 m)


def test_the_class_bounds_matter(repaired) -> None:  # type: ignore[no-untyped-def]
    vehicle, body = repaired
    near = headon_no_collision(vehicle, body, _contract(vehicle), 6, (0.3, 2.0), 0.3)
    assert near.status is Status.VIOLATED and near.mate is not None, near.message  # too close for any body
    slow = headon_no_collision(vehicle, body, _contract(vehicle), 6, (0.3, 2.0), 0.05)
    assert slow.status is Status.PROVED, slow.message  # a slow mate is escaped from 0.3 m


def test_a_design_that_turns_on_a_head_on_window_is_unknown_not_proved(repaired) -> None:  # type: ignore[no-untyped-def]
    import dataclasses

    from verifier.model import WheelAction

    base, body = repaired
    cases = tuple(dataclasses.replace(c, action=WheelAction("+", "-")) if c.guard is None else c
                  for c in base.actuation.cases)  # seeing nothing, it turns (the mate retreated out of range)
    vehicle = dataclasses.replace(base, actuation=dataclasses.replace(base.actuation, cases=cases))
    result = headon_no_collision(vehicle, body, _contract(vehicle), 8, (1.0, 2.0), 0.3)
    assert result.status is Status.UNKNOWN and "turns" in result.message, result.message
    assert result.mate is not None  # the motion that takes the loop off the line


def test_a_circuit_that_reads_the_tick_context_is_not_decided(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    code, out = _run("headon", "spec/opportunist_follower.spec", "--horizon", "4")
    assert code == 3 and "UNKNOWN" in out and "not decided" in out, out


@pytest.mark.parametrize(("argv", "message"), [
    (["--horizon", "0"], "--horizon must be 1..200"),
    (["--start", "2..1"], "--start wants 0 < LO <= HI"),
    (["--start", "x"], "--start wants LO..HI"),
    (["--speed", "nan"], "--speed must be 0..1000"),
    (["--contract", "escape-faster"], "no contract 'escape-faster' with a clearance guarantee"),
])
def test_bad_options_are_usage_errors(argv: list[str], message: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    err = io.StringIO()
    assert main(["headon", "spec/opportunist_repaired.spec", *argv], out=io.StringIO(), err=err) == 2
    assert message in err.getvalue() and "Traceback" not in err.getvalue()
