"""Which extension would let a finite design follow (issue 11): a radial-motion reading and one tick of memory.

``tests/test_closed_loop_limits.py`` proves that no design of the paper's family (the action a function
of the current window) meets the contracts on three motions, and ``benchmarks/window_designs.py`` that
reading the window across ticks still leaves maps found by local search far from the acceptance on
fuzzed motions: inside one proximity bin an approach and a retreat read the same, and with no memory a
design cannot pace itself below the mate's speed.  This benchmark asks whether the two things that
analysis names are enough, for a design that a circuit could still realize (finitely many keys, one
action each):

* **a radial-motion reading**: per tick, whether the mate in view moves toward the vehicle, away from it,
  or neither (its own velocity along the line of sight beyond 0.1 max_speed, the threshold that defines
  the contracts' episodes) -- what a Doppler-like or looming sensor compensated for the vehicle's own
  motion would give; nothing when the mate is out of view;
* **the vehicle's own wheel speeds**, as wheel encoders give them: each of the five levels -0.3 .. 0.3 m/s
  the speed steps of the four actions accumulate (25 states).  (A first version remembered only the
  previous action; it cannot tell at which speed level an alternation runs, and drifted into reversing.)

Keys: where the mate is (sector and level in view; the last sector and level seen, when lost; never seen),
the radial reading and the wheel speeds: 19 x 3 x 25 = 1425 keys over the four wheel actions.  The
search is the hill climb of window_designs.py (same weights, same training and held-out motions drawn the
fuzzer's way inside each contract's assumptions, the same written motions), from an obvious start: back
off when the mate approaches or is near; when it moves away, or stands far, creep toward it (target wheel
speeds of a quarter of max_speed, steering to its sector: the action nearest the target alternates between
two speed levels); standing at the middle distance, hold still; lost, turn to where it was last seen, or
creep on when it was last seen far ahead.  Each key's action is the one that brings the wheel speeds
nearest the target.
The closed loop is the committed body's (one window within each tick), judged by ``verifier.sim.contracts``
as ``check`` and ``fuzz`` judge it.  A heuristic search: the figures are what this family achieved, not
what it cannot.

    python benchmarks/radial_designs.py [--motions 100] [--iterations 1500] [--seed 7] [--holdout 1 2]
                                        [--holdout-motions 200]
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Hashable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from verifier.model import WheelAction  # noqa: E402
from verifier.results import Status  # noqa: E402
from verifier.sim.contracts import judge  # noqa: E402
from verifier.sim.mate import MatePath  # noqa: E402
from verifier.sim.perception import make_perception, perceive, sample_offsets  # noqa: E402
from verifier.sim.run import Tick, Trajectory  # noqa: E402
from verifier.sim.vehicle import advance, apply_action, load_body  # noqa: E402
from verifier.concrete.stimulus import Position  # noqa: E402
from window_designs import (  # noqa: E402
    ACTIONS, BACK, CONTRACTS, FWD, LEFT, RIGHT, VEHICLE, WEIGHT, Item, arguments, hill_climb, motions, tally)

BODY = load_body(ROOT / "models" / "vehicles" / "opportunist.vehicle")  # the committed body: window within a tick
RADIAL = ("toward", "away", "still")
WHERE: list[Hashable] = [("blind",)] + [(kind, sector, level) for kind in ("in", "lost")
                                        for sector in "RCL" for level in (1, 2, 3)]
SPEEDS = (-2, -1, 0, 1, 2)  # wheel speed in steps of speed_step
KEYS = [(where, radial, (left, right)) for where in WHERE for radial in RADIAL for left in SPEEDS for right in SPEEDS]


def _motion(left: float, right: float) -> tuple[int, int]:
    return round(left / BODY.speed_step), round(right / BODY.speed_step)


def _radial(mate: MatePath, t: float, pose: tuple[float, float, float], seen: bool) -> str:
    if not seen:
        return "still"  # nothing is read out of view
    mx, my = mate.pose_at(t)[:2]
    dx, dy = mx - pose[0], my - pose[1]
    distance = math.hypot(dx, dy) or 1.0
    ux, uy = mate.velocity_at(t)
    r = (ux * dx + uy * dy) / distance
    threshold = 0.1 * BODY.max_speed
    return "toward" if r < -threshold else "away" if r > threshold else "still"


def run(table: dict[Hashable, str], mate: MatePath, used: set[Hashable]) -> Trajectory:
    """The closed loop of :func:`verifier.sim.run.simulate_closed_loop` (same perception, latency and
    kinematics), the action taken from ``table`` by the tick's key."""
    assert VEHICLE.stimulus is not None
    perception = make_perception(BODY, VEHICLE.stimulus)
    dt, count = 1.0, max(1, math.ceil(max(mate.duration, 1.0) - 1e-9))
    pose, left, right = BODY.start, BODY.initial_left, BODY.initial_right
    last: tuple[str, int] | None = None
    ticks: list[Tick] = []
    for n in range(count):
        t = n * dt
        track: tuple[Position, ...] = tuple(perceive(perception, pose, *mate.pose_at(t + o)[:2])
                                            for o in sample_offsets(dt, perception.window))
        seen = [p for p in track if p[0] is not None]
        if seen:
            last = (str(seen[-1][0]), seen[-1][1])
        where: Hashable = ("in", *last) if seen and last else ("lost", *last) if last else ("blind",)
        key = (where, _radial(mate, t, pose, bool(seen)), _motion(left, right))
        used.add(key)
        action = table.get(key, BACK)
        ticks.append(Tick(t, pose, mate.pose_at(t), left, right, None, track, (), action, (action,)))
        pose = advance(pose, left, right, dt, BODY.axle_length)
        left, right = apply_action(left, right, WheelAction.parse(action), BODY)
    end = count * dt
    return Trajectory(VEHICLE.name, BODY.name, mate.name, dt, perception.window, (), tuple(ticks), end, pose,
                      mate.pose_at(end))


def start(key: Hashable) -> str:
    """The obvious design (module docstring)."""
    assert isinstance(key, tuple)
    where, radial, (left, right) = key
    creep, turn = 0.5, 0.5  # in speed steps: a quarter of max_speed, and the steering difference
    target: tuple[float, float] = (0.0, 0.0)
    if where[0] == "lost":
        _, sector, level = where
        if sector == "L":
            target = (-turn, turn)
        elif sector == "R":
            target = (turn, -turn)
        elif level == 1:
            target = (creep, creep)
    elif where[0] == "in":
        _, sector, level = where
        steer = {"L": (-turn, turn), "R": (turn, -turn), "C": (0.0, 0.0)}[sector]
        if radial == "toward" or level == 3:
            target = (-2.0, -2.0)
        elif radial == "away" or level == 1:
            target = (creep + steer[0], creep + steer[1])
        else:
            target = steer
    moves = {FWD: (1, 1), BACK: (-1, -1), LEFT: (-1, 1), RIGHT: (1, -1)}

    def after(action: str) -> tuple[int, int]:
        dl, dr = moves[action]
        return max(-2, min(2, left + dl)), max(-2, min(2, right + dr))

    return min(ACTIONS, key=lambda a: ((after(a)[0] - target[0]) ** 2 + (after(a)[1] - target[1]) ** 2,
                                       ACTIONS.index(a)))


def score(table: dict[Hashable, str], item: Item) -> tuple[int, set[Hashable], dict[str, Status]]:
    used: set[Hashable] = set()
    trajectory = run(table, item.mate, used)
    verdicts = {cid: judge(CONTRACTS[cid], trajectory, item.mate, BODY).status for cid in item.contracts}
    bad = sum(WEIGHT[cid] for cid, status in verdicts.items() if status is Status.VIOLATED)
    if item.name in ("fig6", "slow-retreat", "arc-retreat") and verdicts.get("follow-slower") is Status.UNKNOWN:
        bad += WEIGHT["follow-slower"]
    return bad, used, verdicts


def main(argv: list[str] | None = None) -> int:
    args = arguments(__doc__.split("\n\n")[0], argv)
    print(f"body: {BODY.file or BODY.name} (window within each tick); contracts of spec/opportunist_repaired.spec; "
          "cell = violated/exercised of drawn")
    training = motions(args.motions, args.seed, written=True)
    held = {at: motions(args.holdout_motions, at, written=False) for at in args.holdout}
    table: dict[Hashable, str] = {key: start(key) for key in KEYS}
    print(f"start design: training (seed {args.seed}): {tally(score, table, training)}")
    began = time.perf_counter()
    table = hill_climb(score, table, list(KEYS), training, args.iterations, args.seed)
    print(f"radial+memory: {len(KEYS)} keys, {args.iterations} steps on seed {args.seed} "
          f"({time.perf_counter() - began:.0f} s)")
    print(f"  training (seed {args.seed}): {tally(score, table, training)}")
    for at, items in held.items():
        print(f"  held out (seed {at}): {tally(score, table, items)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
