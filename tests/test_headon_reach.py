"""The head-on exploration with the mate symbolic (verifier/sim/headon_reach.py): it covers every concrete run,
it refutes only with a motion the simulator fails, it proves only when nothing was dropped, and it agrees with the
exact z3 encoding where both apply."""

from __future__ import annotations

import dataclasses
import io
import math
import random
import re
from fractions import Fraction
from pathlib import Path

import pytest

from verifier import api
from verifier.cli import main
from verifier.model import WheelAction
from verifier.results import Status
from verifier.sim import headon_reach
from verifier.sim.behaviour import default_body_path
from verifier.sim.contracts import samples
from verifier.sim.headon import HeadOnClass, prove_headon
from verifier.sim.headon_reach import reach_clearance
from verifier.sim.mate import line_mate_text, parse_mate
from verifier.sim.run import simulate_closed_loop
from verifier.sim.vehicle import Body, load_body, rate_level, wheel_level

ROOT = Path(__file__).resolve().parent.parent
CLOSEST = re.compile(r"the closest approach is ([0-9.]+) m at t = ([0-9.]+) s")


def _spec(name: str):  # type: ignore[no-untyped-def]
    vehicle = api.load(ROOT / "spec" / name)
    return vehicle, load_body(default_body_path(vehicle))


def _no_collision(vehicle):  # type: ignore[no-untyped-def]
    return next(c for c in vehicle.contracts if c.id == "no-collision")


def test_the_followers_no_collision_is_refuted_over_the_head_on_class_and_sim_replays_it(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    vehicle, body = _spec("opportunist_follower.spec")
    klass = HeadOnClass((1.0, 2.0), 0.3, 30)
    result = prove_headon(vehicle, body, _no_collision(vehicle), klass)
    assert result.status is Status.VIOLATED and "mate symbolic" in result.message and result.mate, result.message
    assert result.method == "exploration"  # its own evidence, apart from the exact encoding's and a search's
    header = next(line for line in result.mate.splitlines() if "per tick" in line)
    start = float(re.search(r"starts (\S+) m ahead", header).group(1))  # type: ignore[union-attr]
    speeds = [float(w) for w in header.split(":")[-1].split()]
    assert 1.0 <= start <= 2.0 and len(speeds) <= 30 and max(map(abs, speeds)) <= 0.3  # a motion of the class
    closest = CLOSEST.search(result.message)
    assert closest is not None and float(closest.group(1)) <= 0.2
    (tmp_path / "found.mate").write_text(result.mate, "utf-8")
    monkeypatch.chdir(ROOT)
    out = io.StringIO()
    main(["sim", "spec/opportunist_follower.spec", "--mate", str(tmp_path / "found.mate"), "-o", str(tmp_path / "run")],
         out=out, err=io.StringIO())
    replayed = next(line for line in out.getvalue().splitlines() if "behaviour/no-collision" in line)
    assert replayed.split()[0] == "violated"
    assert CLOSEST.search(replayed).groups() == closest.groups()  # type: ignore[union-attr]  # the same, to the mm
    assert prove_headon(vehicle, body, _no_collision(vehicle), klass).mate == result.mate  # deterministic


def _line_position(body: Body, point: tuple[float, float]) -> tuple[float, float]:
    """A point in the line's frame: along the start heading, and to its left."""
    x0, y0, heading = body.start
    dx, dy = point[0] - x0, point[1] - y0
    return dx * math.cos(heading) + dy * math.sin(heading), -dx * math.sin(heading) + dy * math.cos(heading)


@pytest.mark.parametrize(("start", "speed", "horizon"), [((1.0, 2.0), 0.3, 5), ((1.2, 1.2), 0.02, 7)])
def test_every_concrete_head_on_run_of_the_follower_is_a_path_of_the_exploration(
        start: tuple[float, float], speed: float, horizon: int) -> None:
    # the second class is narrow (one start, a slow mate), so its gaps are too: a wrong step of the vehicle or of
    # the mate's image would leave a concrete run outside them
    vehicle, body = _spec("opportunist_follower.spec")
    layers: dict[int, dict] = {}  # type: ignore[type-arg]
    result = reach_clearance(vehicle, body, _no_collision(vehicle), start, speed, horizon, beam=10**6,
                             observe=lambda n, kept, dropped: layers.__setitem__(n, kept))
    assert result.status == "proved" and result.dropped == 0, result  # nothing within the clearance so soon
    rng = random.Random(7)
    dt = body.control_tick
    covered = 0
    top = round(speed * 10000)
    for _ in range(300):
        d0 = Fraction(rng.randint(round(start[0] * 10000), round(start[1] * 10000)), 10000)
        speeds = [Fraction(rng.randint(-top, top), 10000) for _ in range(horizon)]
        if rng.random() < 0.5:  # some stretches at a constant speed, some at the class's extremes
            speeds = [speeds[0]] * 2 + [Fraction(top, 10000) * rng.choice((-1, 1))] * (horizon - 2)
        mate = parse_mate(line_mate_text(body, d0, speeds, "sampled"), "sampled")
        run = simulate_closed_loop(vehicle, body, mate, mate.duration, dt)
        turns = 0
        previous: float | None = None
        for n, tick in enumerate(run.ticks):
            along, lateral = _line_position(body, (tick.pose[0], tick.pose[1]))
            mate_along, _ = _line_position(body, (tick.mate[0], tick.mate[1]))
            distance = math.hypot(tick.mate[0] - tick.pose[0], tick.mate[1] - tick.pose[1])
            rate = None if previous is None else rate_level(body, (distance - previous) / dt)
            left, right = wheel_level(body, tick.left), wheel_level(body, tick.right)
            assert tick.context is not None
            gap = mate_along - along
            matches = [gaps for key, gaps in layers[n].items()
                       if key[:4] == (left, right, tick.context.carried, turns) and key[5] == rate
                       and abs(key[4] - lateral) <= 1e-9]
            assert any(low - 1e-6 <= gap <= high + 1e-6 for gaps in matches for low, high in gaps), (n, d0, speeds)
            covered += 1
            previous = distance if tick.track[0][0] is not None else None
            turns += right - left
    assert covered == 300 * horizon


def _concrete_states(body: Body, run):  # type: ignore[no-untyped-def]
    """Per tick of a simulated head-on run: the exploration's key fields and the gap."""
    dt = body.control_tick
    turns = 0
    previous: float | None = None
    for tick in run.ticks:
        along, lateral = _line_position(body, (tick.pose[0], tick.pose[1]))
        mate_along, _ = _line_position(body, (tick.mate[0], tick.mate[1]))
        distance = math.hypot(tick.mate[0] - tick.pose[0], tick.mate[1] - tick.pose[1])
        rate = None if previous is None else rate_level(body, (distance - previous) / dt)
        left, right = wheel_level(body, tick.left), wheel_level(body, tick.right)
        yield (left, right, tick.context.carried, turns), rate, lateral, mate_along - along
        previous = distance if tick.track[0][0] is not None else None
        turns += right - left


def _holds(states, fields, rate, lateral, gap) -> bool:  # type: ignore[no-untyped-def]
    return any(key[:4] == fields and key[5] == rate and abs(key[4] - lateral) <= 1e-9
               and any(low - 1e-6 <= gap <= high + 1e-6 for low, high in gaps) for key, gaps in states.items())


def test_deep_concrete_runs_stay_inside_the_kept_or_the_dropped_states() -> None:
    # with the beam, to the depth of the follower's counterexample: a concrete run is in a kept state at every tick
    # until it enters a dropped one (then nothing more is claimed for it); never outside both
    vehicle, body = _spec("opportunist_follower.spec")
    horizon = 12
    kept: dict[int, dict] = {}  # type: ignore[type-arg]
    dropped: dict[int, dict] = {}  # type: ignore[type-arg]

    def observe(n, states, lost):  # type: ignore[no-untyped-def]
        kept[n], dropped[n] = states, lost

    reach_clearance(vehicle, body, _no_collision(vehicle), (1.0, 2.0), 0.3, horizon, observe=observe)
    rng = random.Random(11)
    checked = deepest = 0
    for _ in range(150):
        d0 = Fraction(rng.randint(10000, 20000), 10000)
        lure, charge = rng.randint(1, 6), rng.randint(1, 6)  # a retreat, a charge, then anything
        speeds = ([Fraction(rng.randint(0, 3000), 10000)] * lure + [Fraction(-3, 10)] * charge +
                  [Fraction(rng.randint(-3000, 3000), 10000) for _ in range(horizon)])[:horizon]
        mate = parse_mate(line_mate_text(body, d0, speeds, "sampled"), "sampled")
        run = simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick)
        for n, (fields, rate, lateral, gap) in enumerate(_concrete_states(body, run)):
            if _holds(kept[n], fields, rate, lateral, gap):
                checked += 1
                deepest = max(deepest, n)
                continue
            assert _holds(dropped[n], fields, rate, lateral, gap), (n, d0, speeds)
            break
    assert checked > 600 and deepest >= 8, (checked, deepest)  # 1066 ticks checked, down to tick 9


def test_it_agrees_with_the_exact_encoding_where_both_apply() -> None:
    repaired, body = _spec("opportunist_repaired.spec")
    klass = HeadOnClass((1.0, 2.0), 0.3, 30)
    exact = prove_headon(repaired, body, _no_collision(repaired), klass)
    reach = reach_clearance(repaired, body, _no_collision(repaired), klass.start, klass.speed, klass.horizon)
    assert exact.status is Status.PROVED and reach.status == "proved" and reach.dropped == 0, reach
    published, body = _spec("opportunist.spec")
    exact = prove_headon(published, body, _no_collision(published), klass)
    reach = reach_clearance(published, body, _no_collision(published), klass.start, klass.speed, klass.horizon)
    assert exact.status is Status.VIOLATED and reach.status == "violated" and reach.mate, reach


def test_a_seeded_mistake_that_drives_forward_on_every_window_is_refuted() -> None:
    repaired, body = _spec("opportunist_repaired.spec")
    forward = tuple(dataclasses.replace(c, action=WheelAction("+", "+")) for c in repaired.actuation.cases)
    vehicle = dataclasses.replace(repaired, actuation=dataclasses.replace(repaired.actuation, cases=forward))
    reach = reach_clearance(vehicle, body, _no_collision(vehicle), (1.0, 2.0), 0.3, 30)
    assert reach.status == "violated" and reach.mate is not None
    assert "clearance" in reach.message and float(CLOSEST.search(reach.message).group(1)) <= 0.2  # type: ignore[union-attr]


def test_a_mate_faster_than_the_body_can_reverse_is_beyond_the_body_not_a_violation() -> None:
    repaired, body = _spec("opportunist_repaired.spec")
    reach = reach_clearance(repaired, body, _no_collision(repaired), (1.0, 2.0), 0.6, 30)
    assert reach.status == "unknown" and "beyond the body" in reach.message, reach


def test_an_abstract_violation_no_motion_realises_is_spurious_never_a_violation(monkeypatch: pytest.MonkeyPatch) -> None:
    repaired, body = _spec("opportunist_repaired.spec")
    # every window "may break" the clearance: the traced motions keep clear in the simulator, so each is spurious
    monkeypatch.setattr(headon_reach._Explorer, "breaks",
                        lambda self, key, poly, steps=None: [(0, [(min(g for g, _ in poly), 0.0)])])
    reach = reach_clearance(repaired, body, _no_collision(repaired), (1.0, 2.0), 0.3, 6)
    assert reach.status == "unknown" and reach.spurious > 0 and "spurious" in reach.message, reach
    assert reach.mate is None


def test_a_dropped_state_forbids_a_proof() -> None:
    vehicle, body = _spec("opportunist_follower.spec")
    reach = reach_clearance(vehicle, body, _no_collision(vehicle), (1.0, 2.0), 0.3, 4, beam=50)
    assert reach.status == "unknown" and reach.dropped > 0 and "dropped" in reach.message, reach
    assert max(reach.states) <= 50


def test_the_closest_approach_of_a_traced_motion_is_the_simulators(tmp_path: Path) -> None:
    vehicle, body = _spec("opportunist.spec")
    reach = reach_clearance(vehicle, body, _no_collision(vehicle), (1.0, 2.0), 0.3, 10)
    assert reach.mate is not None
    mate = parse_mate(reach.mate, "traced")
    run = simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick)
    closest = min(s.distance for s in samples(run, mate, body.axle_length))
    assert f"{closest:.3f} m" in reach.message


def test_a_contract_whose_episodes_cannot_fit_in_the_horizon_is_vacuous_not_searched() -> None:
    vehicle, body = _spec("opportunist_follower.spec")
    follow = next(c for c in vehicle.contracts if c.id == "follow-slower")  # ticks >= 32
    result = prove_headon(vehicle, body, follow, HeadOnClass((1.0, 2.0), 0.3, 30))
    assert result.status is Status.UNKNOWN and result.message.startswith("vacuous: an episode it judges lasts at "
                                                                         "least 32 ticks"), result.message
    assert result.method == "none"
