"""Issue 11's acceptance motions, judged from ``trajectory.csv`` and ``samples.csv`` alone (not from the
tool's own verdicts): on a mate retreating slowly straight ahead, one retreating along an arc, one
approaching from a side sector, and one approaching and retreating in turn, a vehicle that really
follows moves toward the retreating mate on average, more slowly than it, keeps it in view on most
ticks, increases the gap to an approaching one, and keeps clear.

The committed repaired design does not follow: it backs off on every tick (note closed_loop in
spec/opportunist_repaired.spec; benchmarks/window_designs.py and benchmarks/reference_follower.py say
what a design would need).  So its test on the three motions with a retreat is a strict expected failure
-- it turns into an error the day a design passes it, and must then become a plain test; the side
approach it has passed since its caution module makes it back off there (note repair_caution).  The figures themselves are tested on
trajectories whose answers are known.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import pytest

from verifier.cli import main

ROOT = Path(__file__).resolve().parent.parent
MATES = ROOT / "tests" / "data" / "mates"
AXLE = 0.20  # models/vehicles/opportunist.vehicle
THRESHOLD = 0.03  # m/s: 0.1 x max_speed, the episode threshold of spec/SEMANTICS.md


@dataclass(frozen=True)
class Figures:
    retreat_ticks: int
    mean_following: float  # the vehicle's speed toward the mate over the retreating ticks (m/s)
    mean_retreat: float  # the mate's speed away from the vehicle over the same ticks
    in_view_share: float  # retreating ticks with the mate in view at some step of the window
    approach_gap_change: float  # distance at the end of the approaching ticks minus at their start (m)
    approach_ticks: int
    min_distance: float  # over every sub-step sample


def figures(trajectory_csv: str, samples_csv: str) -> Figures:
    rows = list(csv.DictReader(io.StringIO(trajectory_csv)))
    retreat: list[tuple[float, float, bool]] = []
    approach: list[float] = []
    for now, nxt in zip(rows, rows[1:]):
        px, py, mx, my = (float(now[k]) for k in ("x", "y", "mate_x", "mate_y"))
        qx, qy, nx, ny = (float(nxt[k]) for k in ("x", "y", "mate_x", "mate_y"))
        distance = math.hypot(mx - px, my - py)
        ex, ey = (mx - px) / distance, (my - py) / distance
        mate_radial = (nx - mx) * ex + (ny - my) * ey  # per 1 s tick
        toward = (qx - px) * ex + (qy - py) * ey
        seen = any(step != "_" for step in now["track"].split())
        if mate_radial > THRESHOLD:
            retreat.append((toward, mate_radial, seen))
        elif mate_radial < -THRESHOLD:
            approach.append(distance)
            approach.append(math.hypot(nx - qx, ny - qy))
    samples = list(csv.DictReader(io.StringIO(samples_csv)))
    column = next(k for k in samples[0] if "distance" in k)
    n = len(retreat) or 1
    return Figures(len(retreat), sum(r[0] for r in retreat) / n, sum(r[1] for r in retreat) / n,
                   sum(r[2] for r in retreat) / n, (approach[-1] - approach[0]) if approach else 0.0,
                   len(approach) // 2, min(float(s[column]) for s in samples))


def follows(f: Figures) -> bool:
    return f.retreat_ticks == 0 or (0 < f.mean_following < f.mean_retreat and f.in_view_share > 0.5)


def _simulate(spec: str, mate: Path, out: Path) -> Figures:
    code = main(["sim", spec, "--mate", str(mate), "-o", str(out)], out=io.StringIO(), err=io.StringIO())
    assert code in (0, 1, 3), code  # 3: some claim not exercised on this motion
    return figures((out / "trajectory.csv").read_text("utf-8"), (out / "samples.csv").read_text("utf-8"))


MOTIONS = ["slow-retreat", "arc-retreat", "side-approach", "approach-and-retreat"]


_NEVER_FOLLOWS = pytest.mark.xfail(strict=True, raises=AssertionError,
                                   reason="issue 11: the repaired design never follows a retreating mate (it reverses)")


@pytest.mark.parametrize("motion", [
    pytest.param("slow-retreat", marks=_NEVER_FOLLOWS), pytest.param("arc-retreat", marks=_NEVER_FOLLOWS),
    "side-approach",  # since the caution module (note repair_caution) it backs off from it instead of turning
    pytest.param("approach-and-retreat", marks=_NEVER_FOLLOWS)])
def test_the_repaired_vehicle_follows_backs_off_and_keeps_clear(motion: str, tmp_path: Path) -> None:
    f = _simulate(str(ROOT / "spec" / "opportunist_repaired.spec"), MATES / f"{motion}.mate", tmp_path)
    assert f.min_distance > AXLE, f
    if f.approach_ticks:
        assert f.approach_gap_change > 0, f
    assert follows(f), f


def test_the_motions_exercise_what_they_are_for(tmp_path: Path) -> None:
    # each written motion has the episodes its name promises, whatever the vehicle does
    got = {m: _simulate(str(ROOT / "spec" / "opportunist_repaired.spec"), MATES / f"{m}.mate", tmp_path / m)
           for m in MOTIONS}
    assert got["slow-retreat"].retreat_ticks >= 8 and got["arc-retreat"].retreat_ticks >= 8
    assert got["side-approach"].approach_ticks >= 4 and got["side-approach"].retreat_ticks <= 2
    assert got["approach-and-retreat"].retreat_ticks >= 8 and got["approach-and-retreat"].approach_ticks >= 3


def _csv(ticks: list[tuple[float, float, float, float, str]]) -> tuple[str, str]:
    head = "tick,time,x,y,heading_deg,mate_x,mate_y,mate_heading_deg,phase,left,right,track,outputs,action,candidates\n"
    rows = [f"{n},{n}.0,{x},{y},90,{mx},{my},90,,0,0,{track},0000,a,a" for n, (x, y, mx, my, track) in enumerate(ticks)]
    samples = "tick,step,time,x,y,heading_deg,mate_x,mate_y,distance\n" + "".join(
        f"{n},0,{n}.0,{x},{y},90,{mx},{my},{math.hypot(mx - x, my - y)}\n" for n, (x, y, mx, my, _) in enumerate(ticks))
    return head + "\n".join(rows) + "\n", samples


def test_the_figures_on_known_trajectories() -> None:
    seen = "C2 C2 C2 C2"
    # the mate walks away at 0.12 m/s, the vehicle follows at 0.10 m/s: it follows, more slowly
    slower = _csv([(0, 0.1 * n, 0, 0.8 + 0.12 * n, seen) for n in range(10)])
    f = figures(*slower)
    assert f.retreat_ticks == 9 and math.isclose(f.mean_following, 0.10) and math.isclose(f.mean_retreat, 0.12)
    assert follows(f) and math.isclose(f.min_distance, 0.8)
    # the vehicle backs away at 0.3 m/s: not following
    assert not follows(figures(*_csv([(0, -0.3 * n, 0, 0.8 + 0.12 * n, seen) for n in range(10)])))
    # it follows faster than the mate: not following more slowly
    assert not follows(figures(*_csv([(0, 0.2 * n, 0, 2.0 + 0.12 * n, seen) for n in range(10)])))
    # the mate out of view on most ticks: not kept in view
    assert not follows(figures(*_csv([(0, 0.1 * n, 0, 0.8 + 0.12 * n, seen if n < 3 else "_ _ _ _")
                                      for n in range(10)])))
    # an approaching mate and a vehicle that escapes faster: the gap grows
    escape = figures(*_csv([(0, -0.2 * n, 0, 1.5 - 0.1 * n, seen) for n in range(6)]))
    assert escape.approach_ticks == 5 and math.isclose(escape.approach_gap_change, 0.5)
