"""bvverify headon: the closed-loop contracts over every head-on mate motion of a class (verifier/sim/headon.py).

The verdicts are held to the simulator from outside the encoding: each of the published design's three
counterexamples replays (through `sim`) to the same verdict and the same figure; no sampled head-on motion of
the class breaks the repaired design's proved clearance; the class's bounds matter; the unbounded proof is
k-induction's (its base and step are both needed); a design that turns on a head-on window, a circuit that
reads the tick context and a contract no motion of the class exercises are unknown, never proved; a circuit that
reads the tick context is refuted only by a searched motion of the class that sim replays."""

from __future__ import annotations

import dataclasses
import io
import math
import random
import re
from pathlib import Path

import pytest

from verifier import api
from verifier.cli import main
from verifier.model import ContractClause, WheelAction
from verifier.results import Status
from verifier.sim.behaviour import default_body_path
from verifier.sim.contracts import samples
from verifier.sim.headon import HeadOnClass, prove_headon
from verifier.sim.mate import parse_mate
from verifier.sim.run import simulate_closed_loop
from verifier.sim.vehicle import load_body

ROOT = Path(__file__).resolve().parent.parent


def _run(*argv: str) -> tuple[int, str]:
    out = io.StringIO()
    code = main(list(argv), out=out, err=io.StringIO())
    return code, out.getvalue()


@pytest.fixture(scope="module")
def repaired():  # type: ignore[no-untyped-def]
    vehicle = api.load(ROOT / "spec" / "opportunist_repaired.spec")
    return vehicle, load_body(default_body_path(vehicle))


def _contract(vehicle, name="no-collision"):  # type: ignore[no-untyped-def]
    return next(c for c in vehicle.contracts if c.id == name)


def _numbers(text: str) -> list[float]:
    return [abs(float(x)) for x in re.findall(r"[-+]?\d+\.\d{3}", text)]


def test_the_published_design_is_refuted_on_every_contract_and_each_counterexample_replays(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    saved = tmp_path / "motions"
    code, out = _run("headon", "spec/opportunist.spec", "--horizon", "12", "--save-dir", str(saved))
    assert code == 1 and "summary: 0 proved (0 unbounded), 3 violated, 0 unknown" in out, out
    for contract in ("escape-faster", "follow-slower", "no-collision"):
        line = next(x for x in out.splitlines() if f"headon/{contract} " in x)
        assert line.split()[0] == "VIOLATED", line
        code, replay = _run("sim", "spec/opportunist.spec", "--mate", str(saved / f"headon-{contract}.mate"),
                            "-o", str(tmp_path / contract))
        verdict = next(x for x in replay.splitlines() if f"behaviour/{contract} " in x)
        assert verdict.split()[0] == "violated", verdict
        z3_figures = _numbers(line.split("(z3)")[0].split("ticks:")[-1])
        simulated = _numbers(verdict.split(":", 1)[1])
        # the simulator's figures (the mate's and the vehicle's mean speeds, or the closest approach) are z3's
        assert simulated and all(any(abs(s - z) < 0.0015 for z in z3_figures) for s in simulated[:2]), \
            (line, verdict)


def test_the_repaired_design_keeps_its_clearance_for_every_horizon_and_no_sampled_motion_breaks_it(
        repaired) -> None:  # type: ignore[no-untyped-def]
    vehicle, body = repaired
    horizon = 30
    result = prove_headon(vehicle, body, _contract(vehicle), HeadOnClass((1.0, 2.0), 0.3, horizon), induction=10)
    assert result.status is Status.PROVED and result.extent == "unbounded", result.message
    assert result.induction is not None and 1 <= result.induction <= 10 and "induction closes" in result.message
    assert result.windows == 256
    rng = random.Random(5)
    closest = math.inf
    for k in range(30):  # independent of the encoding: the simulator on sampled motions of the class
        speeds = [rng.choice([-0.3, -0.3, 0.3, rng.uniform(-0.3, 0.3)]) for _ in range(horizon)]
        text = [f"start 0 {rng.uniform(1.0, 1.4):.6f} 90"]
        facing = 1
        for w in speeds:
            if (1 if w >= 0 else -1) != facing:
                text.append("turn 180")
                facing = -facing
            text.append(f"line {abs(w):.6f} speed {abs(w):.6f}" if abs(w) > 1e-9 else "pause 1")
        mate = parse_mate("\n".join(text) + "\n", f"sample{k}")
        trajectory = simulate_closed_loop(vehicle, body, mate, float(horizon), body.control_tick)
        closest = min(closest, min(s.distance for s in samples(trajectory, mate, body.axle_length)))
    assert closest > 0.2, closest  # consistent with the proof
    assert closest < 0.8  # and the samples did press it (from 1.0-1.4 m the closest any design allows is about 0.55 m)


def test_without_induction_the_same_proof_is_bounded(repaired) -> None:  # type: ignore[no-untyped-def]
    vehicle, body = repaired
    result = prove_headon(vehicle, body, _contract(vehicle), HeadOnClass((1.0, 2.0), 0.3, 6), induction=0)
    assert result.status is Status.PROVED and result.extent == "bounded", result.message
    assert "nothing is claimed after tick 6" in result.message


def test_the_unbounded_proof_is_the_induction_s_and_longer_horizons_agree(repaired) -> None:  # type: ignore[no-untyped-def]
    vehicle, body = repaired
    klass = HeadOnClass((1.0, 2.0), 0.3, 8)
    deep = prove_headon(vehicle, body, _contract(vehicle), klass, induction=7)
    assert deep.status is Status.PROVED and deep.extent == "unbounded" and deep.induction is not None, deep.message
    k = deep.induction
    assert k > 1  # the repaired body needs a few ticks of history to be back at full reverse speed
    shallow = prove_headon(vehicle, body, _contract(vehicle), klass, induction=k - 1)
    assert shallow.status is Status.PROVED and shallow.extent == "bounded", shallow.message
    assert f"did not close for k <= {k - 1}" in shallow.message
    longer = prove_headon(vehicle, body, _contract(vehicle), HeadOnClass((1.0, 2.0), 0.3, 40), induction=0)
    assert longer.status is Status.PROVED, longer.message  # what the induction claims beyond tick 8, checked to 40


def test_the_class_bounds_matter(repaired) -> None:  # type: ignore[no-untyped-def]
    vehicle, body = repaired
    near = prove_headon(vehicle, body, _contract(vehicle), HeadOnClass((0.3, 2.0), 0.3, 6), induction=0)
    # too close for any body: the flee witness collides too, so it is the body's limit, never a pass
    assert near.status is Status.UNKNOWN and "beyond the body" in near.message and near.mate is not None, near.message
    slow = prove_headon(vehicle, body, _contract(vehicle), HeadOnClass((0.3, 2.0), 0.05, 6), induction=4)
    assert slow.status is Status.PROVED, slow.message  # a slow mate is escaped from 0.3 m


def test_the_repaired_escape_is_beyond_the_body_and_its_following_is_refuted(repaired) -> None:  # type: ignore[no-untyped-def]
    vehicle, body = repaired
    klass = HeadOnClass((1.0, 2.0), 0.3, 10)
    escape = prove_headon(vehicle, body, _contract(vehicle, "escape-faster"), klass)
    assert escape.status is Status.UNKNOWN and "beyond the body" in escape.message, escape.message
    follow = prove_headon(vehicle, body, _contract(vehicle, "follow-slower"), klass)
    assert follow.status is Status.VIOLATED and "retreat episode" in follow.message, follow.message
    assert follow.mate is not None and "the simulator agrees" in follow.message


def test_a_contract_no_motion_of_the_class_exercises_is_not_proved(repaired) -> None:  # type: ignore[no-untyped-def]
    vehicle, body = repaired
    contract = _contract(vehicle, "escape-faster")
    assumptions = tuple(ContractClause("speed", value=0.9, high=1.0) if c.name == "speed" else c
                        for c in contract.assumptions)
    fast = dataclasses.replace(contract, assumptions=assumptions)
    result = prove_headon(vehicle, body, fast, HeadOnClass((1.0, 2.0), 0.2, 8))  # no mate of the class is that fast
    assert result.status is Status.UNKNOWN and "vacuous" in result.message, result.message


def test_a_design_that_turns_on_a_head_on_window_is_unknown_not_proved(repaired) -> None:  # type: ignore[no-untyped-def]
    base, body = repaired
    cases = tuple(dataclasses.replace(c, action=WheelAction("+", "-")) if c.guard is None else c
                  for c in base.actuation.cases)  # seeing nothing, it turns (the mate retreated out of range)
    vehicle = dataclasses.replace(base, actuation=dataclasses.replace(base.actuation, cases=cases))
    result = prove_headon(vehicle, body, _contract(vehicle), HeadOnClass((1.0, 2.0), 0.3, 8))
    assert result.status is Status.UNKNOWN and "turns" in result.message, result.message
    assert result.mate is not None  # the motion that takes the loop off the line


def test_the_follower_reads_the_tick_context_and_turns_on_the_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    code, out = _run("headon", "spec/opportunist_follower.spec", "--horizon", "8", "--contract", "no-collision")
    assert code == 3 and "UNKNOWN" in out and "not decided" in out and "tick context" in out, out
    vehicle = api.load(ROOT / "spec" / "opportunist_follower.spec")
    body = load_body(default_body_path(vehicle))
    result = prove_headon(vehicle, body, _contract(vehicle), HeadOnClass((1.0, 2.0), 0.3, 8))
    assert result.mate is not None
    mate = parse_mate(result.mate, "still")
    trajectory = simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick)
    assert any(t.left != t.right for t in trajectory.ticks)  # the motion given does take it off the line


def test_the_followers_escape_faster_is_refuted_by_a_searched_motion_of_the_class_that_sim_replays(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # not by the exact encoding (the follower reads the tick context): by a seeded search, judged by the simulator
    monkeypatch.chdir(ROOT)
    vehicle = api.load(ROOT / "spec" / "opportunist_follower.spec")
    body = load_body(default_body_path(vehicle))
    klass = HeadOnClass((1.0, 2.0), 0.3, 30)
    result = prove_headon(vehicle, body, _contract(vehicle, "escape-faster"), klass)
    assert result.status is Status.VIOLATED and "seeded search" in result.message and result.mate, result.message
    header = next(line for line in result.mate.splitlines() if "per tick" in line)
    start = float(re.search(r"starts (\S+) m ahead", header).group(1))  # type: ignore[union-attr]
    speeds = [float(w) for w in header.split(":")[-1].split()]
    assert 1.0 <= start <= 2.0 and len(speeds) == 30 and max(map(abs, speeds)) <= 0.3  # a motion of the class
    (tmp_path / "found.mate").write_text(result.mate)
    code, out = _run("sim", "spec/opportunist_follower.spec", "--mate", str(tmp_path / "found.mate"),
                     "-o", str(tmp_path / "run"))
    replayed = next(line for line in out.splitlines() if "behaviour/escape-faster" in line)
    assert "violated" in replayed and replayed.split("fails on the simulated motion found")[1] in result.message, out
    again = prove_headon(vehicle, body, _contract(vehicle, "escape-faster"), klass)
    assert again.mate == result.mate  # seeded: the same motion every run


def test_a_search_that_finds_nothing_says_how_many_motions_exercised_the_contract() -> None:
    # within 8 ticks the exploration keeps the 500 most dangerous states a tick and meets no collision, which is no
    # proof once states were dropped; the seeded search then finds nothing either (at 30 ticks both refute it:
    # tests/test_headon_reach.py)
    vehicle = api.load(ROOT / "spec" / "opportunist_follower.spec")
    body = load_body(default_body_path(vehicle))
    result = prove_headon(vehicle, body, _contract(vehicle), HeadOnClass((1.0, 2.0), 0.3, 8))
    assert result.status is Status.UNKNOWN and "found no counterexample" in result.message, result.message
    assert "is not a proof" in result.message and "dropped" in result.message, result.message
    exercised = int(re.search(r"; (\d+) of them exercised it", result.message).group(1))  # type: ignore[union-attr]
    assert exercised > 0


@pytest.mark.parametrize(("argv", "message"), [
    (["--horizon", "0"], "--horizon must be 1..200"),
    (["--induction", "31"], "--induction must be 0..30"),
    (["--start", "2..1"], "--start wants 0 < LO <= HI"),
    (["--start", "x"], "--start wants LO..HI"),
    (["--speed", "nan"], "--speed must be 0..1000"),
    (["--contract", "nope"], "no contract 'nope'"),
])
def test_bad_options_are_usage_errors(argv: list[str], message: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    err = io.StringIO()
    assert main(["headon", "spec/opportunist_repaired.spec", *argv], out=io.StringIO(), err=err) == 2
    assert message in err.getvalue() and "Traceback" not in err.getvalue()
