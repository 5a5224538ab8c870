"""Seeded mistakes in the closed loop (issue 28's acceptance), each on a copy of the repaired spec, each found by the
proofs over classes of motions with a motion `sim` replays to the same verdict.  The unmutated spec's verdict is
the other way, so no test passes vacuously.

* An escape slower than the mate's: the logic keeps its wheel speeds where it backed off (no ``otherwise``): the
  head-on escape-faster, *beyond the body* on the original, is violated (the flee witness escapes).  A body whose
  reverse is slower than the mate's assumed speed is, rightly, beyond the body: no design on it escapes.
* A design that drives forward on a centred rising window (``otherwise (L+,R+)``): the head-on no-collision,
  proved for every horizon on the original, is violated.
* A sensor blind below 0.5 m (the body's ``min_range``, a dead zone): on the repaired design, which backs off
  whatever it sees, that changes no head-on verdict (checked), so the mistake is seeded in the follower, which
  chases the mate it has just lost: its head-on no-collision, undecided by the search on the original, is refuted
  at H = 40 by a motion ``sim`` replays to the same closest approach.  A radius can also blind a vehicle *beyond* a
  distance; on the repaired design that changes nothing either (checked)."""

from __future__ import annotations

import io
import math
import re
import shutil
from pathlib import Path

import pytest

from verifier import api
from verifier.cli import main
from verifier.results import Status
from verifier.sim.headon import HeadOnClass, prove_headon
from verifier.sim.mate import parse_mate
from verifier.sim.run import simulate_closed_loop
from verifier.sim.vehicle import load_body

ROOT = Path(__file__).resolve().parent.parent
SPEC = "spec/opportunist_repaired.spec"
KLASS = HeadOnClass((1.0, 2.0), 0.3, 10)


def _copy(directory: Path, edit_spec: tuple[str, str] | None = None, edit_body: tuple[str, str] | None = None) -> Path:
    shutil.copytree(ROOT / "models", directory / "models")
    (directory / "spec").mkdir()
    target = directory / SPEC
    text = (ROOT / SPEC).read_text("utf-8")
    if edit_spec is not None:
        assert edit_spec[0] in text
        text = text.replace(edit_spec[0], edit_spec[1])
    target.write_text(text, "utf-8")
    if edit_body is not None:
        body = directory / "models" / "vehicles" / "opportunist.vehicle"
        old = body.read_text("utf-8")
        assert re.search(edit_body[0], old, re.M)
        body.write_text(re.sub(edit_body[0], edit_body[1], old, flags=re.M), "utf-8")
    return target


def _headon(spec: Path, contract: str):  # type: ignore[no-untyped-def]
    vehicle = api.load(spec)
    body = load_body(spec.parent.parent / "models" / "vehicles" / "opportunist.vehicle")
    return prove_headon(vehicle, body, next(c for c in vehicle.contracts if c.id == contract), KLASS, induction=6)


def _replays_to(spec: Path, mate: str, contract: str, tmp: Path) -> str:
    saved = tmp / "motion.mate"
    saved.write_text(mate, "utf-8")
    out = io.StringIO()
    main(["sim", str(spec), "--mate", str(saved), "-o", str(tmp / "sim")], out=out, err=io.StringIO())
    return next(x for x in out.getvalue().splitlines() if f"behaviour/{contract} " in x).split()[0]


def test_an_escape_slower_than_the_mate_s_is_refuted(tmp_path: Path) -> None:
    original = _headon(_copy(tmp_path / "original"), "escape-faster")
    assert original.status is Status.UNKNOWN and "beyond the body" in original.message
    keeping = _copy(tmp_path / "keeping", ("  otherwise (L-,R-)                                  traces RETREAT, CAUTIOUS\n", ""))
    result = _headon(keeping, "escape-faster")
    assert result.status is Status.VIOLATED and result.mate is not None, result.message
    assert _replays_to(keeping, result.mate, "escape-faster", tmp_path) == "violated"


def test_a_body_slower_than_the_mate_is_beyond_the_body_not_the_design_s_fault(tmp_path: Path) -> None:
    slow = _copy(tmp_path / "slow", edit_body=(r"^max_speed    = 0\.30", "max_speed    = 0.30\nmax_backward = 0.10"))
    result = _headon(slow, "escape-faster")
    assert result.status is Status.UNKNOWN and "beyond the body" in result.message, result.message


def test_driving_forward_on_a_centred_rising_window_is_refuted(tmp_path: Path) -> None:
    original = _headon(_copy(tmp_path / "original"), "no-collision")
    assert original.status is Status.PROVED and original.extent == "unbounded"
    forward = _copy(tmp_path / "forward", ("otherwise (L-,R-)", "otherwise (L+,R+)"))
    result = _headon(forward, "no-collision")
    assert result.status is Status.VIOLATED and result.mate is not None, result.message
    assert _replays_to(forward, result.mate, "no-collision", tmp_path) == "violated"


@pytest.mark.parametrize("radii", ["0.1 0.25 0.5"])
def test_a_vehicle_blind_beyond_half_a_metre_that_backs_off_anyway_keeps_its_head_on_verdicts(radii: str,
                                                                                         tmp_path: Path) -> None:
    blind = _copy(tmp_path / "blind", edit_body=(r"^proximity_radii = .*$", f"proximity_radii = {radii}"))
    result = _headon(blind, "no-collision")
    assert result.status is Status.PROVED, result.message  # it backs off seeing nothing, too


FOLLOWER = "spec/opportunist_follower.spec"


def _follower(directory: Path, dead_zone: float | None = None) -> Path:
    shutil.copytree(ROOT / "models", directory / "models")
    (directory / "spec").mkdir()
    target = directory / FOLLOWER
    shutil.copy(ROOT / FOLLOWER, target)
    if dead_zone is not None:
        body = directory / "models" / "vehicles" / "follower.vehicle"
        body.write_text(body.read_text("utf-8") + f"min_range = {dead_zone:g}\n", "utf-8")
    return target


def _follower_headon(spec: Path):  # type: ignore[no-untyped-def]
    vehicle = api.load(spec)
    body = load_body(spec.parent.parent / "models" / "vehicles" / "follower.vehicle")
    contract = next(c for c in vehicle.contracts if c.id == "no-collision")
    return prove_headon(vehicle, body, contract, HeadOnClass((1.0, 2.0), 0.3, 40))


def test_a_sensor_blind_below_half_a_metre_is_refuted_on_the_follower(tmp_path: Path) -> None:
    # the follower itself fails no-collision over this class (tests/test_headon_reach.py), so the seeded mistake is
    # shown by what its counterexample does: the mate comes within 0.5 m and is not seen there, the dead zone's work
    blind = _follower(tmp_path / "blind", dead_zone=0.5)
    result = _follower_headon(blind)
    assert result.status is Status.VIOLATED and result.mate is not None, result.message
    assert "dead zone" in result.message
    vehicle = api.load(blind)
    body = load_body(blind.parent.parent / "models" / "vehicles" / "follower.vehicle")
    mate = parse_mate(result.mate, "blind")
    run = simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick)
    unseen_near = [t for t in run.ticks if math.hypot(t.mate[0] - t.pose[0], t.mate[1] - t.pose[1]) < 0.5
                   and t.track[0][0] is None]
    assert unseen_near, "the counterexample never puts the mate in the dead zone"
    saved = tmp_path / "motion.mate"
    saved.write_text(result.mate, "utf-8")
    out = io.StringIO()
    main(["sim", str(blind), "--mate", str(saved), "-o", str(tmp_path / "sim")], out=out, err=io.StringIO())
    line = next(x for x in out.getvalue().splitlines() if "behaviour/no-collision " in x)
    closest = re.compile(r"the closest approach is ([0-9.]+) m at t = ([0-9.]+) s")
    assert line.split()[0] == "violated"
    assert closest.search(line).groups() == closest.search(result.message).groups(), (line, result.message)  # type: ignore[union-attr]


def test_a_dead_zone_must_lie_inside_the_nearest_radius(tmp_path: Path) -> None:
    bad = _follower(tmp_path / "bad", dead_zone=0.6)  # the nearest radius is 0.5 m
    err = io.StringIO()
    assert main(["check", str(bad)], out=io.StringIO(), err=err) == 2
    assert re.search(r"follower\.vehicle:\d+:\d+: error: min_range 0\.6 must be >= 0 and at most the nearest "
                     r"proximity radius \(0\.5 m\)", err.getvalue()), err.getvalue()
    assert "Traceback" not in err.getvalue()


def test_a_dead_zone_is_proved_only_by_the_exploration_that_models_it(tmp_path: Path) -> None:
    # the exact encoding does not model a dead zone; the exploration with the mate symbolic does (its perception is
    # the simulator's), and a 5 cm dead zone is far inside the 0.2 m clearance, so the repaired design keeps clear
    blind = _copy(tmp_path / "blind", edit_body=(r"^proximity_radii = .*$", "\\g<0>\nmin_range = 0.05"))
    result = _headon(blind, "no-collision")  # proved for every horizon without the dead zone
    assert "dead zone" in result.message and "bounded model checking" not in result.message, result.message
    assert result.status is Status.PROVED and "mate symbolic" in result.message and result.extent == "bounded", \
        result.message
    vehicle = api.load(blind)
    body = load_body(blind.parent.parent / "models" / "vehicles" / "opportunist.vehicle")
    assert body.min_range == 0.05
    from verifier.sim.perception import in_view, make_perception, perceive
    perception = make_perception(body, vehicle.stimulus)  # type: ignore[arg-type]
    x0, y0, heading = body.start
    near = (x0 + 0.04 * math.cos(heading), y0 + 0.04 * math.sin(heading))
    clear = (x0 + 0.06 * math.cos(heading), y0 + 0.06 * math.sin(heading))
    assert perceive(perception, body.start, *near) == (None, 0) and not in_view(body, body.start, *near)
    assert perceive(perception, body.start, *clear)[0] is not None and in_view(body, body.start, *clear)
