"""The planar class's seeded adversarial search (verifier/sim/search.py), for a circuit the planar abstraction does
not cover: the follower, which reads the tick context.

The follower's no-collision is refuted over the default class (anywhere around, 0.4..2 m, 0.3 m/s): the motion found
is a motion of the class (its start and every segment's speed checked here, not trusted), the flee witness keeps the
clearance on it, and ``sim`` replays it to the same verdict and the same closest approach, to the millimetre.  A class
in which no motion can break the clearance (a mate that never moves) ends ``unknown``, never ``proved``."""

from __future__ import annotations

import io
import math
import re
from pathlib import Path

import pytest

from verifier import api
from verifier.cli import main
from verifier.results import Status
from verifier.sim.behaviour import default_body_path
from verifier.sim.contracts import judge, samples
from verifier.sim.mate import load_mate
from verifier.sim.planar import PlanarClass
from verifier.sim.planar_paths import prove_planar
from verifier.sim.run import Controller, FleeWitness, simulate_closed_loop
from verifier.sim.mate import parse_mate
from verifier.sim.search import find_counterexample, planar_motions
from verifier.sim.vehicle import load_body

ROOT = Path(__file__).resolve().parent.parent
SPEC = "spec/opportunist_follower.spec"
def load_mate_text(text: str):  # type: ignore[no-untyped-def]
    return parse_mate(text, "motion")


CLOSEST = re.compile(r"the closest approach is ([0-9.]+) m at t = ([0-9.]+) s")


def _run(*argv: str) -> tuple[int, str]:
    out = io.StringIO()
    code = main(list(argv), out=out, err=io.StringIO())
    return code, out.getvalue()


def _load():  # type: ignore[no-untyped-def]
    vehicle = api.load(ROOT / SPEC)
    body = load_body(default_body_path(vehicle))
    return vehicle, body, next(c for c in vehicle.contracts if c.id == "no-collision")


def _speeds(text: str) -> list[float]:
    return [float(m.group(1)) for m in re.finditer(r"^line \S+ speed (\S+)$", text, re.M)]


@pytest.fixture(scope="module")
def refuted(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, str, Path]:
    saved = tmp_path_factory.mktemp("planar-search")
    code, out = _run("planar", str(ROOT / SPEC), "--save-dir", str(saved))
    return code, out, saved / "planar-no-collision.mate"


def test_the_followers_no_collision_is_refuted_by_a_motion_of_the_class(refuted: tuple[int, str, Path]) -> None:
    code, out, saved = refuted
    assert code == 1 and "VIOLATED  planar/no-collision" in out and "adversarial motions" in out, out
    assert "not by the abstraction" in out  # it says how it was decided
    vehicle, body, contract = _load()
    mate = load_mate(saved)
    x0, y0, heading = body.start
    sx, sy, _ = mate.pose_at(0.0)
    assert 0.4 <= math.hypot(sx - x0, sy - y0) <= 2.0  # anywhere around: any bearing is in the class
    speeds = _speeds(saved.read_text("utf-8"))
    assert speeds and max(speeds) <= 0.3  # within the class's speed bound, read from the file itself
    witness = simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick,
                                   controller=FleeWitness(Controller(vehicle)))
    kept = judge(contract, witness, mate, body)
    assert kept.status not in (Status.VIOLATED, Status.UNKNOWN) and not kept.broken  # attributable to the design
    # how often the mate was in view before contact, counted here from the design's own run
    run = simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick)
    closest = min(samples(run, mate, body.axle_length), key=lambda sample: sample.distance)
    ticks = run.ticks[max(0, closest.tick - 7):closest.tick + 1]
    seen = sum(1 for tick in ticks if any(sector is not None for sector, _ in tick.track))
    assert f"in view on {seen} of the {len(ticks)} ticks up to its closest approach" in out, out


def test_sim_replays_the_counterexample_to_the_millimetre(refuted: tuple[int, str, Path], tmp_path: Path) -> None:
    _, out, saved = refuted
    code, replay = _run("sim", str(ROOT / SPEC), "--mate", str(saved), "-o", str(tmp_path / "sim"))
    assert code == 1 and "violated  behaviour/no-collision" in replay, replay
    found, replayed = CLOSEST.search(out), CLOSEST.search(replay)
    assert found and replayed and found.groups() == replayed.groups(), (out, replay)
    assert float(found.group(1)) < 0.2


def test_the_search_is_seeded() -> None:
    vehicle, body, _ = _load()
    klass = PlanarClass((0.4, 2.0), math.pi, 0.3)
    first = list(planar_motions(vehicle, body, klass, "seed a", motions=3, seconds=3.0))
    assert first == list(planar_motions(vehicle, body, klass, "seed a", motions=3, seconds=3.0))
    assert first != list(planar_motions(vehicle, body, klass, "seed b", motions=3, seconds=3.0))
    assert all(max(_speeds(text), default=0.0) <= 0.3 for text in first)


def test_every_motion_is_within_a_speed_bound_that_is_no_decimal() -> None:
    vehicle, body, _ = _load()
    odd = PlanarClass((0.4, 2.0), math.radians(30), 0.1234567)
    texts = list(planar_motions(vehicle, body, odd, "odd bound", motions=6, seconds=4.0))
    assert all(_speeds(text) and max(_speeds(text)) <= 0.1234567 for text in texts)
    for text in texts:  # the start, too, is in the class
        sx, sy, _ = load_mate_text(text).pose_at(0.0)
        x0, y0, heading = body.start
        bearing = (math.atan2(sy - y0, sx - x0) - heading + math.pi) % (2 * math.pi) - math.pi
        assert 0.4 <= math.hypot(sx - x0, sy - y0) <= 2.0 and abs(bearing) <= math.radians(30) + 1e-9


def test_a_pursuer_faster_than_the_body_is_beyond_the_body_until_the_witness_escapes_it_too() -> None:
    # at 0.9 m/s (three times the body's reverse) the adversaries aimed at the flee witness catch it too: those are
    # beyond the body, not the design's fault; a search that judged the witness only on the motion aimed at the
    # design would blame the design on the first of them
    vehicle, body, contract = _load()
    fast = PlanarClass((0.4, 2.0), math.pi, 0.9)
    found = find_counterexample(vehicle, body, contract, planar_motions(vehicle, body, fast, "fast", motions=6),
                                "fast")
    assert found.mate is None and found.beyond == 6 and found.exercised == 6, found


def test_a_search_that_finds_nothing_is_unknown_never_proved() -> None:
    vehicle, body, contract = _load()
    still = PlanarClass((0.4, 2.0), math.pi, 0.0)  # the mate never moves: the follower keeps clear of it
    result = prove_planar(vehicle, body, contract, still, searches=4)
    assert result.status is Status.UNKNOWN and result.searched == 4, result.message
    assert "found no counterexample" in result.message and "a search is not a proof" in result.message


def test_fuzz_aims_adversaries_at_the_vehicle_and_finds_the_collision(tmp_path: Path) -> None:
    import warnings

    from hypothesis.errors import HypothesisWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code, out = _run("fuzz", str(ROOT / SPEC), "--examples", "50", "--seed", "1", "--property", "no-collision",
                         "--save", str(tmp_path / "found"))
    assert not [w for w in caught if issubclass(w.category, HypothesisWarning)]  # no vehicle-sized repr
    assert code == 1 and "FAILED  no-collision" in out and "adversaries aimed at the vehicle" in out, out
    saved = tmp_path / "found" / "no-collision-seed1.mate"
    assert max(_speeds(saved.read_text("utf-8"))) <= 0.3
    code, replay = _run("sim", str(ROOT / SPEC), "--mate", str(saved), "-o", str(tmp_path / "sim"))
    found, replayed = CLOSEST.search(out), CLOSEST.search(replay)
    assert code == 1 and found and replayed and found.groups() == replayed.groups(), (out, replay)


def test_a_dead_zone_is_searched_never_abstracted(tmp_path: Path) -> None:
    import dataclasses

    from verifier.sim.planar import Abstraction

    vehicle = api.load(ROOT / "spec" / "opportunist_repaired.spec")
    body = dataclasses.replace(load_body(default_body_path(vehicle)), min_range=0.45)
    contract = next(c for c in vehicle.contracts if c.id == "no-collision")
    slow = PlanarClass((0.4, 2.0), math.radians(45), 0.1)  # proved for every horizon without the dead zone
    result = prove_planar(vehicle, body, contract, slow, searches=4)
    assert result.status is not Status.PROVED and "dead zone" in result.message and result.searched, result.message
    with pytest.raises(ValueError, match="dead zone"):
        Abstraction(vehicle, body, slow, 0.2)


@pytest.mark.parametrize(("spec", "by_ticks"), [("opportunist_follower.spec", False), ("opportunist.spec", False),
                                                ("opportunist.spec", True)])
def test_a_resumed_run_gives_the_ticks_of_a_run_from_the_start(spec: str, by_ticks: bool) -> None:
    # what the adversary relies on when it re-aims: going on from a run's state is the same as running from the start
    import dataclasses

    vehicle = api.load(ROOT / "spec" / spec)
    body = load_body(default_body_path(vehicle))
    if by_ticks:
        body = dataclasses.replace(body, window_steps="ticks")
    mate = load_mate(ROOT / "models" / "mates" / "following.mate")
    whole = simulate_closed_loop(vehicle, body, mate, 30.0, body.control_tick)
    cut = 37 if body.control_tick < 1 else 9
    first = simulate_closed_loop(vehicle, body, mate, cut * body.control_tick, body.control_tick)
    rest = simulate_closed_loop(vehicle, body, mate, 30.0, body.control_tick, resume=first.state)
    assert first.state is not None and first.state.tick == cut
    assert [*first.ticks, *rest.ticks] == list(whole.ticks)
    assert rest.state == whole.state and rest.end_pose == whole.end_pose
