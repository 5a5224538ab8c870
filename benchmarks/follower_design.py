"""A finite follower over the approved perception extension: range rate, proprioception, counters.

    nice -n 10 .venv/bin/python benchmarks/follower_design.py [--examples N] [--seeds 1,2] [--laws gap,mpc]
        [--assumptions spec|seconds] [--detail] [--figures-only]

The design (benchmarks/results/follower_design.md) decides per control tick from

* the paper's window: W = 4 sub-step samples of the mate's bearing sector (R, C, L or out of view) and
  proximity level (1 far .. 3 near), seen from the pose at the tick's start (verifier.sim.perception);
* a range-rate (looming) reading: (d_n - d_{n-1}) / dt between the two last tick starts, quantised by
  ``rate_edges`` into 5 levels (0 approaching fast, 1 approaching, 2 still, 3 receding, 4 receding fast),
  nothing when the mate is out of view at either tick start;
* its own wheel-speed levels (left / speed_step, right / speed_step);
* a few saturating counters and bits updated from Boolean features of the above,

and acts with the four wheel actions.  The closed loop below mirrors verifier/sim/run.py
(``simulate_closed_loop``: latched window, one tick of latency, exact arcs with ``advance``) with the
proposed body keys: a control tick ``control_tick`` other than 1 s and wheels clipped to
``[-max_backward, max_forward]``.  Runs are judged by ``verifier.sim.contracts.judge`` (the trajectory
carries its own ``dt``), and a failure of escape-faster / clearance only is *beyond the body* when the
flee witness (same body, sensors, latency; backs off whenever the mate is in view, keeps its speeds
otherwise) fails it too on the same motion, as the fuzzer counts.

Motions: the fuzzer's own strategies (benchmarks/reference_follower.py ``draw_motions``), drawn with the
published body.  The candidate body keeps the published geometry and speed scale (axle, field of view,
radii, max_speed = the contracts' and the mate limits' scale), so these are exactly the motions
``bvverify fuzz`` would draw for it, and the omniscient laws ``gap`` and ``mpc`` run on the same motions
on the published body (1 s tick, +-0.15 m/s steps) in the same run.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from verifier.model import Contract, WheelAction  # noqa: E402
from verifier.results import Status  # noqa: E402
from verifier.sim.contracts import ATTRIBUTABLE, beyond_the_body, judge, tick_figures  # noqa: E402
from verifier.sim.mate import MatePath, load_mate, parse_mate  # noqa: E402
from verifier.sim.perception import make_perception, perceive, sample_offsets  # noqa: E402
from verifier.sim.run import Tick, Trajectory  # noqa: E402
from verifier.sim.vehicle import Body, advance  # noqa: E402

import reference_follower as rf  # noqa: E402

FWD, BACK, TL, TR = "(L+,R+)", "(L-,R-)", "(L-,R+)", "(L+,R-)"
WHEEL = {a: WheelAction.parse(a) for a in (FWD, BACK, TL, TR)}
RATE_NAMES = ("approaching fast", "approaching", "still", "receding", "receding fast")


# --------------------------------------------------------------------------------------------
# The body: the published geometry, plus the proposed keys

@dataclasses.dataclass(frozen=True)
class Extension:
    """The proposed body keys beyond verifier.sim.vehicle.Body."""

    max_forward: float
    max_backward: float
    control_tick: float
    rate_edges: tuple[float, float, float, float]


def candidate(published: Body, step: float = 0.075, tick: float = 0.25, forward: float = 0.3, backward: float = 0.3,
              edges: tuple[float, float, float, float] = (-0.25, 0.0, 0.04, 0.25)) -> tuple[Body, Extension]:
    return dataclasses.replace(published, speed_step=step), Extension(forward, backward, tick, edges)


def apply(left: float, right: float, action: str, body: Body, ext: Extension) -> tuple[float, float]:
    """Each wheel +-speed_step, clipped to [-max_backward, max_forward] (verifier.sim.vehicle.apply_action
    with asymmetric limits)."""
    wheel = WHEEL[action]
    step = body.speed_step
    left += step if wheel.left == "+" else -step
    right += step if wheel.right == "+" else -step
    lo, hi = -ext.max_backward, ext.max_forward
    return min(hi, max(lo, left)), min(hi, max(lo, right))


def rate_level(rate: float, edges: tuple[float, ...]) -> int:
    return sum(1 for e in edges if rate >= e)


@dataclasses.dataclass(frozen=True, slots=True)
class Reading:
    track: tuple  # W positions (sector, level) or (None, 0)
    rate: int | None  # 0..4 (RATE_NAMES) or None
    left: int  # wheel levels: speed / speed_step
    right: int


# --------------------------------------------------------------------------------------------
# The closed loop (verifier/sim/run.py simulate_closed_loop, with the extension)

def simulate(controller, mate: MatePath, body: Body, ext: Extension, vehicle) -> Trajectory:
    dt = ext.control_tick
    perception = make_perception(body, vehicle.stimulus)
    window = perception.window
    duration = max(mate.duration, dt)
    count = max(1, math.ceil(duration / dt - 1e-9))
    offsets = sample_offsets(dt, window)
    times = [n * dt + o for n in range(count) for o in offsets]
    poses, phases = mate.samples(times)
    pose, left, right = body.start, body.initial_left, body.initial_right
    step, axle = body.speed_step, body.axle_length
    controller.reset()
    ticks = []
    previous: float | None = None  # distance at the previous tick start, if the mate was in view there
    for n in range(count):
        base = n * window
        track = tuple(perceive(perception, pose, p[0], p[1]) for p in poses[base:base + window])
        mx, my = poses[base][0], poses[base][1]
        distance = math.hypot(mx - pose[0], my - pose[1])
        here = distance if track[0][0] is not None else None
        rate = rate_level((here - previous) / dt, ext.rate_edges) if here is not None and previous is not None else None
        previous = here
        reading = Reading(track, rate, round(left / step), round(right / step))
        action = controller.decide(reading)
        ticks.append(Tick(n * dt, pose, poses[base], left, right, phases[base], track, (), action or "none",
                          (action,) if action else ()))
        pose = advance(pose, left, right, dt, axle)
        if action is not None:
            left, right = apply(left, right, action, body, ext)
    end = count * dt
    return Trajectory(vehicle.name, body.name, mate.name, dt, window, (), tuple(ticks), end, pose, mate.pose_at(end))


class Flee:
    """The flee witness on the candidate body: (L-,R-) whenever the mate is in view, else keep speeds."""

    def reset(self) -> None:
        pass

    def decide(self, r: Reading) -> str | None:
        return BACK if any(s is not None for s, _ in r.track) else None


# --------------------------------------------------------------------------------------------
# The design: features, counters, cases

class Design:
    """Boolean features of one reading each, saturating counters, prioritised guard -> action cases."""

    def __init__(self, **params):
        # CHASE_SIDE=1: the lost-far chase (3c-3e) also when last seen at a side (compile_follower.py, change 5)
        # L_HOLD < L_MAX, CREEP=1: lost while backing, creep back after L_HOLD ticks (benchmarks/follower_variants.py)
        p = dict(T_UP=2, T_MAX=4, TOP=4, BOTTOM=4, L_MAX=12, CHASE_SIDE=0, CREEP=0)
        p.update(params)
        p.setdefault("L_HOLD", p["L_MAX"])  # lost while backing: full speed below L_HOLD, creeping up to L_MAX
        self.p = p
        self.used: dict[str, int] = {}
        self.reset()

    def reset(self) -> None:
        self.T = 0  # threat: evidence that the mate itself approaches
        self.L = 0  # ticks since the mate was last in view (saturating)
        self.lastL = False
        self.lastR = False
        self.lastFar = False
        self.chase = False  # the mate was last seen with no threat
        self.hold = False  # which way the next 'hold' wiggles
        self.pace = False  # which speed change the next 'hold' of a turn takes

    def features(self, r: Reading) -> dict[str, bool]:
        sectors = [s for s, _ in r.track if s is not None]
        levels = [lv for s, lv in r.track if s is not None]
        v2 = r.left + r.right  # twice the forward speed level
        rate = r.rate
        return {
            "seen": bool(sectors),
            "inL": "L" in sectors, "inC": "C" in sectors, "inR": "R" in sectors,
            "near": any(lv >= 3 for lv in levels),
            "mid": any(lv >= 2 for lv in levels),
            "rNone": rate is None,
            "rAF": rate is not None and rate <= 0,
            "rA": rate is not None and rate <= 1,
            "rR": rate is not None and rate >= 3,
            "rRF": rate is not None and rate >= 4,
            "v>=1": v2 >= 2, "v>=2": v2 >= 4, "v>=3": v2 >= 6, "v>=4": v2 >= 8,
            "v<=0": v2 <= 0, "v<=-1": v2 <= -2, "v<=-2": v2 <= -3, "v<=-4": v2 <= -8, "v<=-3": v2 <= -6,
            "turnL": r.right > r.left, "turnR": r.left > r.right,
        }

    def decide(self, r: Reading) -> str:
        f = self.features(r)
        p = self.p
        # counters ---------------------------------------------------------------------------
        threat = (f["rA"] and f["v<=0"]) or (f["rAF"] and not f["v>=2"]) or (f["v<=-3"] and f["seen"] and not f["rRF"]
                                                                                and not f["rNone"])
        self.T = min(p["T_MAX"], self.T + p["T_UP"]) if threat else max(0, self.T - 1)
        if f["rRF"] and f["v<=-3"]:
            self.T = 0  # backing at >= 0.225 m/s and the gap still grows >= 0.25 m/s: the mate no longer approaches
        self.L = 0 if f["seen"] else min(p["L_MAX"], self.L + 1)
        action, case = self.cases(f)
        guarded = self.guard(action, r)
        if guarded != action:
            action, case = guarded, case + " [limit guard]"
        self.used[case] = self.used.get(case, 0) + 1
        if f["seen"]:
            self.lastL, self.lastR = f["inL"] and not f["inC"], f["inR"] and not f["inC"]
            self.lastFar = not f["mid"]
            self.chase = self.T == 0
        return action

    def guard(self, action: str, r: Reading) -> str:
        """Wheel logic at the limits: an action that would clip one wheel only (leaving the wheels an odd
        number of levels apart, a turn no action can end away from the limits) is replaced -- a speed
        change by the turn that brings the wheels together, a turn by the speed change away from the limit."""
        top, bottom = self.p["TOP"], -self.p["BOTTOM"]
        w = WHEEL[action]
        nl = r.left + (1 if w.left == "+" else -1)
        nr = r.right + (1 if w.right == "+" else -1)
        clip_l = nl > top or nl < bottom
        clip_r = nr > top or nr < bottom
        if clip_l == clip_r:
            return action
        if action in (FWD, BACK):
            return TR if r.right > r.left else TL
        return BACK if max(r.left, r.right) >= top else FWD

    def hold_action(self, f, side: str | None = None) -> str:
        """The 'no change' of four actions that each change something: keep a turn toward ``side``
        by alternating the speed (FWD, BACK), end any other turn, and wiggle when straight."""
        if (side == "L" and f["turnL"]) or (side == "R" and f["turnR"]):
            self.pace = not self.pace
            return FWD if self.pace else BACK
        if f["turnL"]:
            return TR
        if f["turnR"]:
            return TL
        if f["v<=-4"]:
            return BACK  # both wheels at the backward limit: (L-,R-) changes nothing
        self.hold = not self.hold
        return TL if self.hold else TR

    def cases(self, f) -> tuple[str, str]:
        if self.T >= 1:
            return BACK, "1 threat>=1 -> BACK"
        if f["near"] and not f["rR"]:
            return BACK, "2 near & not receding -> BACK"
        if not f["seen"]:
            if f["v<=-1"] and self.L < self.p["L_HOLD"]:
                return self.hold_action(f), "3 lost while backing -> hold straight"
            if f["v<=-1"] and self.L < self.p["L_MAX"] and not f["v<=-2"]:
                return self.hold_action(f), "3a lost while backing slowly -> keep creeping back"
            if f["v<=-1"]:
                return FWD, "3b lost long while backing -> slow down"
            if self.lastFar and self.chase and (self.p["CHASE_SIDE"] or not (self.lastL or self.lastR)):
                if f["turnL"]:
                    return TR, "3c lost far, turning -> straighten"
                if f["turnR"]:
                    return TL, "3c lost far, turning -> straighten"
                if not f["v>=3"]:
                    return FWD, "3d lost far -> FWD"
                return self.hold_action(f), "3e lost far, fast -> hold"
            if self.lastL and not f["turnL"]:
                return TL, "3 lost left -> TL"
            if self.lastR and not f["turnR"]:
                return TR, "4 lost right -> TR"
            if not self.lastL and not self.lastR and f["v>=1"] and not f["v>=2"]:
                return FWD, "5 lost ahead, following slowly -> FWD"
            return self.hold_action(f, "L" if self.lastL else "R" if self.lastR else None), "6 lost -> hold"
        if f["inL"] and not f["inC"] and not f["turnL"]:
            return TL, "7 in L -> TL"
        if f["inR"] and not f["inC"] and not f["turnR"]:
            return TR, "8 in R -> TR"
        if f["rA"] and f["v>=1"]:
            return BACK, "8b approaching while moving toward -> BACK"
        if f["inC"] and f["turnL"]:
            return TR, "9 centred, turning -> straighten"
        if f["inC"] and f["turnR"]:
            return TL, "9 centred, turning -> straighten"
        if f["rNone"] and not f["mid"] and not f["v>=1"] and not (self.p["CREEP"] and f["v<=-1"]):
            return FWD, "10a no rate, far -> FWD"
        if f["rNone"] or f["rA"]:
            return BACK, "10 no rate or approaching -> BACK"
        if f["rR"] and not f["v>=3"]:
            return FWD, "11 receding -> FWD"
        if f["rR"] and not f["mid"] and not f["v>=4"]:
            return FWD, "11b receding far -> FWD"
        side = None if f["inC"] else "L" if f["inL"] else "R" if f["inR"] else None
        return self.hold_action(f, side), "13 otherwise -> hold"


# --------------------------------------------------------------------------------------------
# Contracts and judging

def scaled(contract: Contract, dt: float) -> Contract:
    """The contract with its tick counts (ticks, settle) converted to the same seconds at tick dt."""
    clauses = []
    for c in contract.assumptions:
        if c.name in ("ticks", "settle") and c.value is not None:
            c = dataclasses.replace(c, value=float(round(c.value / dt)))
        clauses.append(c)
    return dataclasses.replace(contract, assumptions=tuple(clauses))


@dataclasses.dataclass
class Cell:
    exercised: int = 0
    passed: int = 0
    failed: int = 0
    beyond: int = 0
    broken: dict = dataclasses.field(default_factory=dict)


def outcome(contract, trajectory, mate, body, witness) -> tuple[str, object]:
    verdict = judge(contract, trajectory, mate, body)
    if verdict.status is Status.UNKNOWN:
        return "idle", verdict
    if verdict.status is Status.PROVED:
        return "pass", verdict
    if set(verdict.broken) <= ATTRIBUTABLE and beyond_the_body(verdict, judge(contract, witness(), mate, body)):
        return "beyond", verdict
    return "fail", verdict


def evaluate_design(design, motions, contracts, body, ext, vehicle):
    """Per contract its cell on its own motions, and every failure of any contract on any motion set."""
    cells = {c.id: Cell() for c in contracts}
    failures = []
    for contract in contracts:
        for mate in motions[contract.id]:
            trajectory = simulate(design, mate, body, ext, vehicle)
            cache: list = []

            def witness(cache: list = cache, mate=mate) -> Trajectory:
                if not cache:
                    cache.append(simulate(Flee(), mate, body, ext, vehicle))
                return cache[0]

            for other in contracts:
                result, verdict = outcome(other, trajectory, mate, body, witness)
                if result == "fail":
                    failures.append((other.id, mate, verdict, trajectory))
                if other is not contract or result == "idle":
                    continue
                cell = cells[contract.id]
                if result == "beyond":
                    cell.beyond += 1
                    continue
                cell.exercised += 1
                if result == "pass":
                    cell.passed += 1
                else:
                    cell.failed += 1
                    for name in verdict.broken:
                        cell.broken[name] = cell.broken.get(name, 0) + 1
    return cells, failures


def cell_text(cell: Cell) -> str:
    broken = " ".join(f"{rf.SHORT.get(k, k)}{v}" for k, v in sorted(cell.broken.items()))
    return f"{cell.exercised}/{cell.passed}/{cell.failed}{f' ({broken})' if broken else ''}/{cell.beyond}"


def show_failure(cid, mate, verdict, trajectory, out=print) -> None:
    e = verdict.failure
    out(f"  {cid} on {mate.name}: {', '.join(verdict.broken)}; episode t {e.start:g}-{e.end:g} s ({e.ticks} judged ticks), "
        f"mate radial {e.mean_mate_radial_speed:.3f}, vehicle radial {e.mean_vehicle_radial_speed:.3f} m/s, "
        f"in view {e.in_view_share:.0%}, min distance {e.min_distance:.3f}")
    rows = []
    for tick in trajectory.ticks[max(0, e.first - 4):e.last + 1:2]:
        mx, my = tick.mate[0], tick.mate[1]
        d = math.hypot(mx - tick.pose[0], my - tick.pose[1])
        b = math.degrees(rf._wrap(math.atan2(my - tick.pose[1], mx - tick.pose[0]) - tick.pose[2]))
        seen = "v" if any(s is not None for s, _ in tick.track) else "-"
        rows.append(f"{tick.time:g}:{d:.2f}/{b:+.0f}{seen}{0.5 * (tick.left + tick.right):+.2f}")
    out("      " + " ".join(rows))


# --------------------------------------------------------------------------------------------
# Fig. 6 and the written motions

WRITTEN = {
    "slow-straight-retreat": "start 0 0.8 90\nline 3 speed 0.12 phase retreat\npause 3\n",
    "arc-retreat": "start 0 0.8 90\narc 2.0 80 speed 0.15 phase retreat\npause 3\n",
    "side-approach": "start 1.0 1.0 -135\nline 1.2 speed 0.2 phase approach\npause 3\n",
    "approach-then-retreat": "start 0 1.4 -90\nline 0.8 speed 0.2 phase approach\nturn 180\n"
                             "line 2.0 speed 0.18 phase retreat\npause 3\n",
    "circling-at-1p5m": "start 1.5 0 90\narc 1.5 360 speed 0.2\n",
    "fast-crossing": "start 1.2 0.9 180\nline 2.4 speed 0.6 phase crossing\npause 3\n",
}


def episode_figures(trajectory: Trajectory, mate: MatePath, body: Body) -> list[str]:
    rows = tick_figures(trajectory, mate)
    seen = [any(s is not None for s, _ in t.track) for t in trajectory.ticks]
    threshold = 0.1 * body.max_speed
    out = []
    n = 0
    while n < len(rows):
        r = rows[n]["mate_radial_speed"]
        kind = "approach" if r < -threshold else "retreat" if r > threshold else None
        m = n
        while m + 1 < len(rows):
            r2 = rows[m + 1]["mate_radial_speed"]
            k2 = "approach" if r2 < -threshold else "retreat" if r2 > threshold else None
            if k2 != kind:
                break
            m += 1
        if kind is not None and m - n + 1 >= 4:
            part = rows[n:m + 1]
            actions: dict[str, int] = {}
            for row in part:
                actions[row["action"]] = actions.get(row["action"], 0) + 1
            mate_r = sum(x["mate_radial_speed"] for x in part) / len(part)
            veh = -sum(x["vehicle_radial_speed"] for x in part) / len(part)
            share = sum(seen[n:m + 1]) / len(part)
            dmin = min(x["distance"] for x in part)
            words = (f"follows at {veh:.3f}" if kind == "retreat" else f"escapes at {-veh:.3f}")
            out.append(f"{kind} {trajectory.ticks[n].time:g}-{trajectory.ticks[m].time + trajectory.dt:g} s "
                       f"({len(part)} ticks): mate {'retreats' if kind == 'retreat' else 'approaches'} at "
                       f"{abs(mate_r):.3f} m/s, vehicle {words} m/s, in view {share:.0%}, min distance {dmin:.2f} m; "
                       f"actions " + ", ".join(f"{a} {c}" for a, c in sorted(actions.items())))
        n = m + 1
    return out


def figure_runs(design, body, ext, vehicle, contracts, out=print) -> None:
    mates = [load_mate(ROOT / "models" / "mates" / f) for f in ("suspicious.mate", "following.mate", "wandering.mate")]
    mates += [parse_mate(text, name) for name, text in WRITTEN.items()]
    for mate in mates:
        trajectory = simulate(design, mate, body, ext, vehicle)
        cache: list = []

        def witness(cache: list = cache, mate=mate) -> Trajectory:
            if not cache:
                cache.append(simulate(Flee(), mate, body, ext, vehicle))
            return cache[0]

        verdicts = []
        for c in contracts:
            result, verdict = outcome(c, trajectory, mate, body, witness)
            verdicts.append(f"{c.id} {result}")
        samples = rf.judge.__globals__["samples"](trajectory, mate, body.axle_length)
        dmin = min(s.distance for s in samples)
        out(f"{mate.name}: {', '.join(verdicts)}; min distance {dmin:.2f} m")
        for line in episode_figures(trajectory, mate, body):
            out("    " + line)


# --------------------------------------------------------------------------------------------

def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--examples", type=int, default=150)
    parser.add_argument("--seeds", default="1,2")
    parser.add_argument("--laws", default="gap,mpc", help="omniscient laws to run beside (published body)")
    parser.add_argument("--assumptions", choices=("spec", "seconds"), default="seconds")
    parser.add_argument("--detail", action="store_true")
    parser.add_argument("--figures-only", action="store_true")
    parser.add_argument("--param", action="append", default=[], help="NAME=VALUE design parameter")
    args = parser.parse_args()
    params = {k: int(v) for k, v in (x.split("=") for x in args.param)}
    bench = rf.Bench(args.examples, 7, "published")
    vehicle = bench.vehicle
    body, ext = candidate(bench.published)
    contracts = [scaled(c, ext.control_tick) if args.assumptions == "seconds" else c for c in vehicle.contracts]
    design = Design(**params)
    print(f"candidate body: axle {body.axle_length:g} m, step {body.speed_step:g} m/s per {ext.control_tick:g} s tick, "
          f"wheels in [-{ext.max_backward:g}, {ext.max_forward:g}] m/s, max_speed (contract scale) {body.max_speed:g}, "
          f"rate edges {' '.join(f'{e:g}' for e in ext.rate_edges)} m/s; assumptions: {args.assumptions} "
          f"({'; '.join(c.id + ': ' + ', '.join(a.text() for a in c.assumptions) for c in contracts if c.assumptions)})")
    figure_runs(design, body, ext, vehicle, contracts)
    if args.figures_only:
        return
    ids = [c.id for c in vehicle.contracts]
    print(f"| seed | controller | {' | '.join(ids)} | all-3 | s |")
    print("|---|---|" + "---|" * (len(ids) + 2))
    for seed_value in [int(s) for s in args.seeds.split(",") if s]:
        bench = rf.Bench(args.examples, seed_value, "published")
        motions = {c.id: bench.motions(c, bench.published) for c in vehicle.contracts}
        started = time.perf_counter()
        cells, failures = evaluate_design(design, motions, contracts, body, ext, vehicle)
        bad = len({m.name for _, m, _, _ in failures})
        print(f"| {seed_value} | design | {' | '.join(cell_text(cells[c]) for c in ids)} | {bad}/{3 * args.examples} "
              f"| {time.perf_counter() - started:.0f} |", flush=True)
        if args.detail:
            for failure in failures:
                show_failure(*failure)
        laws = rf.make_laws(3)
        for name in [x for x in args.laws.split(",") if x]:
            started = time.perf_counter()
            lcells, lfailures, total = bench.evaluate(bench.published, laws[name])
            bad = len({f.mate.name for f in lfailures})
            print(f"| {seed_value} | {name} (published body) | {' | '.join(rf.cell_text(lcells[c]) for c in ids)} | "
                  f"{bad}/{total} | {time.perf_counter() - started:.0f} |", flush=True)
    print("cases used:", dict(sorted(design.used.items())))


if __name__ == "__main__":
    main()
