"""Reference follower: how well can an omniscient controller meet the closed-loop contracts on the
fuzzed contract motions, and which body makes them attainable?

    nice -n 15 .venv/bin/python benchmarks/reference_follower.py [--examples N] [--seed S]
        [--bodies NAME,...] [--laws NAME,...] [--draw published|variant] [--horizon H] [--detail BODY:LAW]

The spec's contracts (spec/opportunist_repaired.spec: escape-faster, follow-slower, no-collision)
are judged by ``verifier.sim.contracts.judge`` on runs of ``verifier.sim.run.simulate_closed_loop``,
exactly as ``bvverify fuzz`` judges a design, but the controller is a *reference*: it knows the
mate's true position and velocity at each tick (never the script ahead, except the law marked
``clairvoyant``), it has the same body, the same four wheel actions and the same one tick of
latency (the action chosen at tick n sets the wheel speeds of tick n + 1).  It mirrors the loop's
kinematics (``advance``, ``apply_action``) to know its own pose.

Motions.  Per contract, ``--examples`` motions (default 150) drawn by Hypothesis with ``--seed``
(default 7) from the fuzzer's own strategies (``contract_motions`` for escape-faster and
follow-slower, ``mate_motions`` for no-collision), under ``without_local_constants`` like the
fuzzer.  By default they are drawn once with the published body (models/vehicles/opportunist.vehicle)
and its limits, so every body variant faces the same motions; ``--draw variant`` draws them with
each variant's body instead (what ``bvverify fuzz`` would draw for it).

Verdicts, per contract and motion: not exercised (skipped), pass, fail (counted per broken
guarantee), or beyond the body (a failure of escape-faster/clearance only that the flee witness,
``FleeWitness`` on the same body, fails too: ``beyond_the_body``).  ``all-3`` runs the three
contracts on every motion of the three sets (3N runs) and counts the motions with some failure that
is not beyond the body: a controller must satisfy every contract on every motion at once.

Control laws (all share one rule: back off on an approach or when closer than a margin --
``(L-,R-)`` for ``naive``, away from the mate for the others, forward if it is behind; they differ in
how they follow a retreat):

* ``naive``     -- the prototype's law (/tmp/design2/oracle.py, re-implemented): aim for 60 % of the
  mate's retreat speed, turn toward the mate when its bearing exceeds 25 deg and turn back when it
  is inside again (no prediction: the state at the current tick);
* ``level``     -- predicts the next tick (its own pose exactly, the mate at constant velocity) and
  follows at the highest speed level below the mate's retreat speed: the one of FORWARD/BACK whose
  next-tick speed toward the mate is the largest in [0, retreat speed) (from rest BACK reverses and
  FORWARD may overshoot: then the one nearer the retreat speed); turning as ``naive``;
* ``pulse``     -- ``level`` with turn pulses: a turn lasts one tick and the next tick ends it (the
  action that leaves equal wheel speeds: the mirrored turn, or FORWARD at top speed, where clipping
  makes the mirrored turn a turn the other way); a pulse is taken only when the bearing predicted
  two ticks ahead, driving straight, is beyond half the half field of view and the pulse brings it
  nearer the centre;
* ``gap``       -- ``pulse`` with the speed regulated on the contract's own figures: the controller
  keeps the sums over the episode's judged ticks (after settle 2) of retreat speed minus its own
  following speed -- the growth of the gap, the follow-slower margin times the ticks -- closes in
  at full speed during the settle ticks, then takes the faster level whenever that budget stays
  above GAP_LOW for two more ticks (a pulse keeps the speed), else the slower one, never reversing:
  the gap grows slowly and stays within range;
* ``mpc``       -- receding horizon: every sequence of ``--horizon`` actions (4 ** H, depth-first with
  pruning) is rolled out against the mate extrapolated at constant velocity and scored per tick on
  the guarantees: on a retreat, the mate out of view at the next tick start (1), the gap budget
  under MPC_GAP_LOW (MPC_GAP_WEIGHT per m), a negative following sum, the distance past the outer
  radius minus 0.3 m; on an approach, the speed toward the mate (escape as fast as possible); on
  neither, out of view (0.2), speed and closer than COMFORT; always, the sub-step clearance under
  BACK_OFF_MARGIN (steeply under 0.3 m).  The first action of the cheapest sequence is taken;
* ``mpc-clair`` -- ``mpc`` rolled out against the mate's true future (it reads the script ahead):
  an upper reference, not a causal controller.

Body variants (``--bodies``): ``published`` and changes of axle_length (``axle0.4``, ``axle0.6``),
speed_step (``step0.1``), field_of_view (``fov120``, ``fov180``), outer proximity radius (``R3``:
radii 0.5 1.0 3.0), combinations of them, and ``ticks`` (the published body with
``window_steps = ticks``, the prototype's reading of the window).  Turn quantum of one turn action
(change of yaw rate times one tick): 2 speed_step / axle_length rad, 86 deg for the published body.

How many episodes a contract exercises depends on the run (the episodes are cut by the mate's
velocity along the line to the vehicle, wherever the vehicle is), so the exercised counts of one
motion set differ a little between laws and bodies.

Prints one table row per body x law; ``--detail BODY:LAW`` lists the failures of one cell with their
episode figures and, per tick, the distance, the bearing and whether the mate was in view.
Deterministic for a given Hypothesis version.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

from hypothesis import HealthCheck, Phase, given, seed, settings

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from verifier.fuzz.runner import without_local_constants  # noqa: E402
from verifier.fuzz.strategies import contract_motions, limits_for, mate_motions  # noqa: E402
from verifier.lang.loader import load_spec  # noqa: E402
from verifier.model import CONTROL_TICK_S, Contract, WheelAction  # noqa: E402
from verifier.results import Status  # noqa: E402
from verifier.sim.contracts import ATTRIBUTABLE, EPISODE_THRESHOLD, Verdict, beyond_the_body, judge  # noqa: E402
from verifier.sim.mate import MatePath, parse_mate  # noqa: E402
from verifier.sim.run import Controller, Decision, FleeWitness, Trajectory, simulate_closed_loop  # noqa: E402
from verifier.sim.vehicle import Body, advance, apply_action, load_body  # noqa: E402

SPEC = ROOT / "spec" / "opportunist_repaired.spec"
BODY_FILE = ROOT / "models" / "vehicles" / "opportunist.vehicle"
DT = CONTROL_TICK_S

FORWARD, BACK, TURN_LEFT, TURN_RIGHT = "(L+,R+)", "(L-,R-)", "(L-,R+)", "(L+,R-)"
ACTIONS = (FORWARD, BACK, TURN_LEFT, TURN_RIGHT)
WHEEL = {a: WheelAction.parse(a) for a in ACTIONS}
DECISION = {a: Decision((), a, (a,), WHEEL[a]) for a in ACTIONS}

BACK_OFF_MARGIN = 0.45
"""m: every law backs off when the mate is (predicted) closer than this at the next tick."""
NAIVE_TURN_DEG = 25.0
NAIVE_SHARE = 0.6
GAP_LOW = 0.03
"""m: the gap budget (sum over the judged ticks of retreat speed minus following speed) ``gap`` keeps."""
MPC_GAP_LOW = 0.1
"""m: the gap budget ``mpc`` keeps (the constant-velocity prediction misses speed changes)."""
MPC_GAP_WEIGHT = 10.0
"""``mpc`` cost per m of budget under MPC_GAP_LOW; one tick with the mate out of view costs 1."""
COMFORT = 1.0
"""m: ``mpc`` keeps at least this far from a mate that neither approaches nor retreats."""
SUBSTEPS = (0.0, 0.25, 0.5, 0.75)
"""Sub-step offsets (share of a tick) at which views and clearance are predicted."""


# --------------------------------------------------------------------------------------------
# Body variants

def body_variants(published: Body) -> dict[str, Body]:
    r = dataclasses.replace
    deg = math.radians
    wide3 = (0.5, 1.0, 3.0)
    return {
        "published": published,
        "ticks": r(published, window_steps="ticks"),
        "axle0.4": r(published, axle_length=0.4),
        "axle0.6": r(published, axle_length=0.6),
        "step0.1": r(published, speed_step=0.1),
        "fov120": r(published, field_of_view=deg(120)),
        "fov180": r(published, field_of_view=deg(180)),
        "R3": r(published, proximity_radii=wide3),
        "axle0.4+fov120": r(published, axle_length=0.4, field_of_view=deg(120)),
        "axle0.4+fov120+R3": r(published, axle_length=0.4, field_of_view=deg(120), proximity_radii=wide3),
        "axle0.6+fov180+R3": r(published, axle_length=0.6, field_of_view=deg(180), proximity_radii=wide3),
    }


def describe(body: Body) -> str:
    quantum = math.degrees(2 * body.speed_step / body.axle_length * DT)
    return (f"axle {body.axle_length:g} m, step {body.speed_step:g} m/s, fov {math.degrees(body.field_of_view):g} deg, "
            f"radii {' '.join(f'{x:g}' for x in body.proximity_radii)} m, window {body.window_steps}; "
            f"turn quantum {quantum:.0f} deg")


# --------------------------------------------------------------------------------------------
# Motions, drawn like the fuzzer

def draw_motions(contract: Contract, body: Body, examples: int, seed_value: int) -> list[MatePath]:
    limits = limits_for(body)
    strategy = contract_motions(body, contract, limits) if contract.episode in ("approach", "retreat") \
        else mate_motions(body, limits)
    texts: list[str] = []

    @settings(max_examples=examples, database=None, deadline=None, suppress_health_check=list(HealthCheck),
              phases=[Phase.generate])
    @seed(seed_value)
    @given(strategy)
    def collect(text: str) -> None:
        texts.append(text)

    with without_local_constants():
        collect()
    return [parse_mate(text, f"{contract.id}#{k}") for k, text in enumerate(texts)]


# --------------------------------------------------------------------------------------------
# The reference controller

def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


@dataclasses.dataclass(slots=True)
class Look:
    """The mate seen from a pose at one tick start: distance, bearing (+ left), unit vector vehicle ->
    mate, and the mate's radial speed (+ away: ``mate_radial_speed`` of ``tick_figures``)."""

    distance: float
    bearing: float
    ex: float
    ey: float
    radial: float


def look(pose: tuple[float, float, float], mx: float, my: float, ux: float, uy: float) -> Look:
    dx, dy = mx - pose[0], my - pose[1]
    d = math.hypot(dx, dy) or 1e-9
    ex, ey = dx / d, dy / d
    return Look(d, _wrap(math.atan2(dy, dx) - pose[2]), ex, ey, ux * ex + uy * ey)


def toward(pose: tuple[float, float, float], v: float, seen: Look) -> float:
    """The vehicle's speed toward the mate (``-vehicle_radial_speed`` of ``tick_figures``)."""
    return v * (math.cos(pose[2]) * seen.ex + math.sin(pose[2]) * seen.ey)


class Reference:
    """A controller (``.stimulus``, ``.compiled``, ``decide``) that knows the mate's true state."""

    def __init__(self, law: Law, mate: MatePath, body: Body, base: Controller):
        self.law, self.mate, self.body = law, mate, body
        self.stimulus, self.compiled = base.stimulus, base.compiled
        self.pose = body.start
        self.left, self.right = body.initial_left, body.initial_right
        self.tick = 0
        self.threshold = EPISODE_THRESHOLD * body.max_speed
        self.half = 0.5 * body.field_of_view
        self.reach = body.proximity_radii[-1]
        # the current episode, as verifier.sim.contracts sees it: kind, ticks so far, judged sums
        self.kind: str | None = None
        self.position = -1
        self.gap = 0.0
        self.follow = 0.0

    # the mate, as this controller may know it -------------------------------------------------
    def mate_at(self, ahead: float) -> tuple[float, float, float, float]:
        """(x, y, ux, uy) ``ahead`` seconds after the current tick start: the true state now,
        extrapolated at constant velocity (or the script itself for a clairvoyant law)."""
        t = self.tick * DT
        if self.law.clairvoyant:
            x, y, _ = self.mate.pose_at(t + ahead)
            ux, uy = self.mate.velocity_at(t + ahead)
            return x, y, ux, uy
        x, y, _ = self.mate.pose_at(t)
        ux, uy = self.mate.velocity_at(t)
        return x + ahead * ux, y + ahead * uy, ux, uy

    def kind_of(self, radial: float) -> str | None:
        return "approach" if radial < -self.threshold else "retreat" if radial > self.threshold else None

    def in_view(self, pose: tuple[float, float, float], ahead: float) -> bool:
        """The mate in view from ``pose`` at some sub-step of the tick starting ``ahead`` s from now
        (the tick start only, for a body that reads the window across ticks)."""
        offsets = (0.0,) if self.body.window_steps == "ticks" else SUBSTEPS
        for offset in offsets:
            x, y, _, _ = self.mate_at(ahead + offset * DT)
            dx, dy = x - pose[0], y - pose[1]
            if math.hypot(dx, dy) <= self.reach and abs(_wrap(math.atan2(dy, dx) - pose[2])) <= self.half:
                return True
        return False

    # the loop --------------------------------------------------------------------------------
    def decide(self, track: tuple) -> Decision:
        mx, my, ux, uy = self.mate_at(0.0)
        now = look(self.pose, mx, my, ux, uy)
        kind = self.kind_of(now.radial)
        if kind == self.kind:
            self.position += 1
        else:
            self.kind, self.position, self.gap, self.follow = kind, 0, 0.0, 0.0
        if kind == "retreat" and self.position >= 2:  # judged after settle 2
            f = toward(self.pose, 0.5 * (self.left + self.right), now)
            self.gap += now.radial - f
            self.follow += f
        action = self.law.choose(self, now)
        self.pose = advance(self.pose, self.left, self.right, DT, self.body.axle_length)
        self.left, self.right = apply_action(self.left, self.right, WHEEL[action], self.body)
        self.tick += 1
        return DECISION[action]


# --------------------------------------------------------------------------------------------
# Control laws

class Law:
    name = "law"
    clairvoyant = False

    def choose(self, ctl: Reference, now: Look) -> str:
        raise NotImplementedError


def _after(ctl: Reference, action: str) -> tuple[float, float]:
    return apply_action(ctl.left, ctl.right, WHEEL[action], ctl.body)


def straighten(ctl: Reference, prefer: str) -> str:
    """The action that ends a turn: the one leaving equal wheel speeds (``prefer`` if it does; at top
    speed that is FORWARD, clipping makes the mirrored turn a turn the other way), else the one
    leaving the smallest difference."""
    def spin(action: str) -> float:
        left, right = _after(ctl, action)
        return abs(right - left)
    return min((prefer, *ACTIONS), key=lambda a: (round(spin(a), 9), a != prefer))


class Naive(Law):
    """The prototype's law (true state at the current tick, no prediction)."""

    name = "naive"

    def choose(self, ctl: Reference, now: Look) -> str:
        v, spin = 0.5 * (ctl.left + ctl.right), ctl.right - ctl.left
        if now.radial < -ctl.threshold or now.distance < BACK_OFF_MARGIN:
            return BACK
        if now.radial > ctl.threshold:
            turn = math.radians(NAIVE_TURN_DEG)
            if abs(now.bearing) > turn and spin * now.bearing <= 0:
                return TURN_LEFT if now.bearing > 0 else TURN_RIGHT
            if spin * now.bearing > 0 and abs(now.bearing) < turn:
                return TURN_RIGHT if spin > 0 else TURN_LEFT
            return FORWARD if v < NAIVE_SHARE * now.radial else BACK
        return BACK if v > 0 else FORWARD


class Level(Law):
    """Predicts the next tick (its pose is known exactly, the mate extrapolated) and follows at the
    highest speed level below the mate's retreat speed; turning as ``naive``."""

    name = "level"

    def next_tick(self, ctl: Reference) -> tuple[tuple[float, float, float], Look]:
        pose = advance(ctl.pose, ctl.left, ctl.right, DT, ctl.body.axle_length)
        mx, my, ux, uy = ctl.mate_at(DT)
        return pose, look(pose, mx, my, ux, uy)

    def back_off(self, ctl: Reference, nxt: Look) -> bool:
        return nxt.radial < -ctl.threshold or nxt.distance < BACK_OFF_MARGIN

    def speed(self, ctl: Reference, pose: tuple[float, float, float], nxt: Look) -> str:
        """FORWARD or BACK: the highest next-tick speed toward the mate in [0, retreat speed); if
        neither is (from rest BACK reverses, FORWARD overshoots), the one nearer the retreat speed."""
        options = []
        for action in (FORWARD, BACK):
            left, right = _after(ctl, action)
            options.append((toward(pose, 0.5 * (left + right), nxt), action))
        below = [(f, a) for f, a in options if 0 <= f < nxt.radial]
        if below:
            return max(below)[1]
        return min(options, key=lambda o: abs(o[0] - nxt.radial))[1]

    def turn(self, ctl: Reference, pose: tuple[float, float, float], nxt: Look) -> str | None:
        spin = ctl.right - ctl.left
        limit = math.radians(NAIVE_TURN_DEG)
        if abs(nxt.bearing) > limit and spin * nxt.bearing <= 0:
            return TURN_LEFT if nxt.bearing > 0 else TURN_RIGHT
        if spin * nxt.bearing > 0 and abs(nxt.bearing) < limit:
            return straighten(ctl, self.speed(ctl, pose, nxt))
        return None

    def neutral(self, ctl: Reference, pose: tuple[float, float, float], nxt: Look) -> str:
        v = 0.5 * (ctl.left + ctl.right)
        return self.turn(ctl, pose, nxt) or (BACK if v > 0 else FORWARD)

    def escape(self, ctl: Reference, pose: tuple[float, float, float], nxt: Look) -> str:
        """Backing off means moving away: BACK from a mate ahead, FORWARD from one behind."""
        return min((FORWARD, BACK), key=lambda a: (toward(pose, 0.5 * sum(_after(ctl, a)), nxt), a != BACK))

    def choose(self, ctl: Reference, now: Look) -> str:
        pose, nxt = self.next_tick(ctl)
        if self.back_off(ctl, nxt):
            return self.escape(ctl, pose, nxt)
        if nxt.radial > ctl.threshold:
            return self.turn(ctl, pose, nxt) or self.speed(ctl, pose, nxt)
        return self.neutral(ctl, pose, nxt)


class Pulse(Level):
    """``level`` with one-tick turn pulses: after a turn tick, the action that leaves equal wheel
    speeds (:func:`straighten`); a new pulse only when the bearing two ticks ahead, driving straight,
    is beyond half the half field of view and the pulse puts the mate nearer the centre."""

    name = "pulse"

    def bearing_after(self, ctl: Reference, pose: tuple[float, float, float], action: str) -> float:
        left, right = _after(ctl, action)
        later = advance(pose, left, right, DT, ctl.body.axle_length)
        mx, my, ux, uy = ctl.mate_at(2 * DT)
        return look(later, mx, my, ux, uy).bearing

    def turn(self, ctl: Reference, pose: tuple[float, float, float], nxt: Look) -> str | None:
        if abs(ctl.right - ctl.left) > 1e-9:  # turning: the counter-turn ends the pulse
            return straighten(ctl, self.speed(ctl, pose, nxt))
        straight = abs(self.bearing_after(ctl, pose, FORWARD))
        if straight <= 0.5 * ctl.half:
            return None
        side = TURN_LEFT if self.bearing_after(ctl, pose, FORWARD) > 0 else TURN_RIGHT
        return side if abs(self.bearing_after(ctl, pose, side)) < straight else None


class Gap(Pulse):
    """``pulse`` with the speed chosen on the gap budget: the faster level whenever, after the next
    tick and one more (a turn pulse keeps the speed) the sum over the judged ticks of (retreat speed -
    following speed) stays above GAP_LOW; a new pulse waits (slowing down) while the budget cannot
    pay for two more ticks at the current speed."""

    name = "gap"

    def turn(self, ctl: Reference, pose: tuple[float, float, float], nxt: Look) -> str | None:
        action = super().turn(ctl, pose, nxt)
        if action is None or abs(ctl.right - ctl.left) > 1e-9 or not (ctl.kind == "retreat" and ctl.position >= 1):
            return action
        f = toward(pose, 0.5 * (ctl.left + ctl.right), nxt)
        return action if ctl.gap + 2 * (nxt.radial - f) >= GAP_LOW else None

    def speed(self, ctl: Reference, pose: tuple[float, float, float], nxt: Look) -> str:
        fast, slow = (FORWARD, BACK)
        left, right = _after(ctl, fast)
        f = toward(pose, 0.5 * (left + right), nxt)
        judged_next = ctl.kind == "retreat" and ctl.position + 1 >= 2
        if nxt.distance < 2 * BACK_OFF_MARGIN and f > nxt.radial:
            return slow  # close enough: never gain on the mate here
        if not judged_next:
            return fast  # settle ticks: close in, they do not count
        if ctl.gap + 2 * (nxt.radial - f) >= GAP_LOW and ctl.follow + f > 0:  # two ticks: a pulse may follow
            return fast
        left, right = _after(ctl, slow)
        return slow if 0.5 * (left + right) >= 0 else fast  # never reverse while following: 0 <-> step


class Horizon(Law):
    """Receding horizon over every sequence of ``depth`` actions, scored on the guarantees."""

    def __init__(self, depth: int, clairvoyant: bool = False, gap_low: float = MPC_GAP_LOW, gap_weight: float = MPC_GAP_WEIGHT):
        self.depth = depth
        self.clairvoyant = clairvoyant
        self.name = "mpc-clair" if clairvoyant else "mpc"
        self.gap_low, self.gap_weight = gap_low, gap_weight

    def choose(self, ctl: Reference, now: Look) -> str:
        body = ctl.body
        axle = body.axle_length
        pose = advance(ctl.pose, ctl.left, ctl.right, DT, axle)  # the pose at the next tick, fixed
        mates = [ctl.mate_at(k * DT) for k in range(self.depth + 2)]
        views: dict[tuple[int, tuple[float, float, float]], bool] = {}
        reach = ctl.reach

        def view(k: int, at: tuple[float, float, float]) -> bool:
            key = (k, at)
            if key not in views:
                views[key] = ctl.in_view(at, k * DT)
            return views[key]

        def clearance(at: tuple[float, float, float], left: float, right: float, k: int) -> float:
            worst = math.inf
            for offset in SUBSTEPS:
                x, y, _ = advance(at, left, right, offset * DT, axle) if offset else at
                mx, my, _, _ = ctl.mate_at((k + offset) * DT)
                worst = min(worst, math.hypot(mx - x, my - y))
            return worst

        best: list = [math.inf, BACK]

        def search(k: int, at: tuple[float, float, float], left: float, right: float, kind: str | None, position: int,
                   gap: float, follow: float, cost: float, first: str | None) -> None:
            if cost >= best[0]:
                return
            if k > self.depth:
                best[0], best[1] = cost, first
                return
            mx, my, ux, uy = mates[k]
            seen = look(at, mx, my, ux, uy)
            tick_kind = ctl.kind_of(seen.radial)
            position = position + 1 if tick_kind == kind else 0
            for action in ACTIONS:
                l2, r2 = apply_action(left, right, WHEEL[action], body)
                f = toward(at, 0.5 * (l2 + r2), seen)
                c = cost
                g, fol = gap, follow
                near = seen.distance if seen.distance > 0.6 else clearance(at, l2, r2, k)
                if near < 0.3:
                    c += 20.0 * (0.3 - near) + 2.0
                elif near < BACK_OFF_MARGIN:
                    c += 2.0 * (BACK_OFF_MARGIN - near)
                later = advance(at, l2, r2, DT, axle)
                visible = view(k + 1, later)
                if tick_kind == "approach":
                    c += 2.0 * (f + body.max_speed) / (2 * body.max_speed)
                elif tick_kind == "retreat":
                    c += 0.0 if visible else (1.0 if position >= 1 else 0.3)
                    if position >= 2:
                        g, fol = gap + seen.radial - f, follow + f
                        c += self.gap_weight * max(0.0, self.gap_low - g) + 4.0 * max(0.0, -fol) + 0.5 * max(0.0, g - 0.25)
                    c += 1.0 * max(0.0, seen.distance - (reach - 0.3))
                else:  # neither: keep it in view, at rest, and not nearer than COMFORT (it may charge)
                    c += 0.0 if visible else 0.2
                    c += 0.2 * abs(0.5 * (l2 + r2)) / body.max_speed + 0.5 * max(0.0, COMFORT - seen.distance)
                search(k + 1, later, l2, r2, tick_kind, position, g, fol, c, first or action)

        search(1, pose, ctl.left, ctl.right, ctl.kind, ctl.position, ctl.gap, ctl.follow, 0.0, None)
        return best[1]


def make_laws(horizon: int) -> dict[str, Law]:
    return {"naive": Naive(), "level": Level(), "pulse": Pulse(), "gap": Gap(),
            "mpc": Horizon(horizon), "mpc-clair": Horizon(horizon, clairvoyant=True)}


# --------------------------------------------------------------------------------------------
# Evaluation

@dataclasses.dataclass
class Cell:
    exercised: int = 0
    passed: int = 0
    failed: int = 0
    beyond: int = 0
    broken: dict[str, int] = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class Failure:
    contract: str
    mate: MatePath
    verdict: Verdict
    trajectory: Trajectory


class Bench:
    def __init__(self, examples: int, seed_value: int, draw: str):
        self.vehicle = load_spec(str(SPEC))
        self.published = load_body(BODY_FILE)
        self.base = Controller(self.vehicle)
        self.witness = FleeWitness(self.base)
        self.examples, self.seed, self.draw = examples, seed_value, draw
        self._motions: dict[tuple[str, Body], list[MatePath]] = {}
        self._witness: dict[tuple[str, Body], Trajectory] = {}

    def motions(self, contract: Contract, body: Body) -> list[MatePath]:
        source = body if self.draw == "variant" else self.published
        key = (contract.id, source)
        if key not in self._motions:
            self._motions[key] = draw_motions(contract, source, self.examples, self.seed)
        return self._motions[key]

    def run(self, controller: object, mate: MatePath, body: Body) -> Trajectory:
        return simulate_closed_loop(self.vehicle, body, mate, max(mate.duration, DT), DT, controller=controller)

    def witness_run(self, mate: MatePath, body: Body) -> Trajectory:
        key = (mate.name, body)
        if key not in self._witness:
            self._witness[key] = self.run(self.witness, mate, body)
        return self._witness[key]

    def verdict(self, contract: Contract, trajectory: Trajectory, mate: MatePath, body: Body) -> str:
        """pass / fail / beyond / idle, judged as the fuzzer does."""
        verdict = judge(contract, trajectory, mate, body)
        if verdict.status is Status.UNKNOWN:
            return "idle"
        if verdict.status is Status.PROVED:
            return "pass"
        if set(verdict.broken) <= ATTRIBUTABLE and beyond_the_body(
                verdict, judge(contract, self.witness_run(mate, body), mate, body)):
            return "beyond"
        return "fail"

    def evaluate(self, body: Body, law: Law) -> tuple[dict[str, Cell], list[Failure], int]:
        """Per contract, its cell on its own motions; every failure (any contract, any set's motion),
        and the number of runs."""
        cells = {c.id: Cell() for c in self.vehicle.contracts}
        failures: list[Failure] = []
        total = 0
        for contract in self.vehicle.contracts:
            for mate in self.motions(contract, body):
                trajectory = self.run(Reference(law, mate, body, self.base), mate, body)
                total += 1
                for other in self.vehicle.contracts:
                    outcome = self.verdict(other, trajectory, mate, body)
                    if outcome == "fail":
                        failures.append(Failure(other.id, mate, judge(other, trajectory, mate, body), trajectory))
                    if other is not contract or outcome == "idle":
                        continue
                    cell = cells[contract.id]
                    if outcome == "beyond":
                        cell.beyond += 1
                        continue
                    cell.exercised += 1
                    if outcome == "pass":
                        cell.passed += 1
                        continue
                    cell.failed += 1
                    for name in failures[-1].verdict.broken:
                        cell.broken[name] = cell.broken.get(name, 0) + 1
        return cells, failures, total


SHORT = {"escape-faster": "esc", "follow-toward": "tow", "follow-slower": "slo", "in-view": "view", "clearance": "clr"}


def cell_text(cell: Cell) -> str:
    broken = " ".join(f"{SHORT.get(k, k)}{v}" for k, v in sorted(cell.broken.items()))
    return f"{cell.exercised}/{cell.passed}/{cell.failed}{f' ({broken})' if broken else ''}/{cell.beyond}"


def detail(bench: Bench, body: Body, law: Law, out: Callable[[str], None]) -> None:
    _, failures, _ = bench.evaluate(body, law)
    for failure in failures:
        mate, verdict, trajectory = failure.mate, failure.verdict, failure.trajectory
        episode = verdict.failure
        assert episode is not None
        first = mate.segments[0]
        out(f"  {failure.contract} on {mate.name}: {', '.join(verdict.broken)}; episode t {episode.start:g}-{episode.end:g} s "
            f"({episode.ticks} judged ticks), retreat {episode.mean_mate_radial_speed:.3f}, follow "
            f"{-episode.mean_vehicle_radial_speed:.3f} m/s, in view {episode.in_view_share:.0%}; "
            f"first segment {first.kind} {first.t1 - first.t0:.1f} s")
        rows = []
        for tick in trajectory.ticks[max(0, episode.first - 2):episode.last + 1]:
            mx, my = tick.mate[0], tick.mate[1]
            d = math.hypot(mx - tick.pose[0], my - tick.pose[1])
            b = math.degrees(_wrap(math.atan2(my - tick.pose[1], mx - tick.pose[0]) - tick.pose[2]))
            seen = "v" if any(s is not None for s, _ in tick.track) else "-"
            rows.append(f"{tick.time:g}:{d:.2f}m/{b:+.0f}{seen}")
        out("      " + " ".join(rows))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--examples", type=int, default=150, help="motions per contract (default 150)")
    parser.add_argument("--seed", type=int, default=7, help="Hypothesis seed (default 7)")
    parser.add_argument("--bodies", default="", help="comma-separated body variants (default: all)")
    parser.add_argument("--laws", default="", help="comma-separated control laws (default: all)")
    parser.add_argument("--draw", choices=("published", "variant"), default="published",
                        help="draw the motions with the published body (default) or with each variant")
    parser.add_argument("--horizon", type=int, default=3, help="mpc depth in ticks (default 3)")
    parser.add_argument("--detail", default="", help="BODY:LAW: list that cell's failures")
    args = parser.parse_args()
    bench = Bench(args.examples, args.seed, args.draw)
    variants = body_variants(bench.published)
    laws = make_laws(args.horizon)
    if args.detail:
        name, law_name = args.detail.split(":")
        print(f"{name} ({describe(variants[name])}), law {law_name}: failures")
        detail(bench, variants[name], laws[law_name], print)
        return
    chosen_bodies = [b for b in args.bodies.split(",") if b] or list(variants)
    chosen_laws = [x for x in args.laws.split(",") if x] or list(laws)
    for name in chosen_bodies + chosen_laws:
        if name not in variants and name not in laws:
            parser.error(f"unknown body or law {name!r}; bodies: {', '.join(variants)}; laws: {', '.join(laws)}")
    contracts = [c.id for c in bench.vehicle.contracts]
    print(f"{SPEC.relative_to(ROOT)}: {args.examples} motions per contract, seed {args.seed}, drawn with the "
          f"{'published' if args.draw == 'published' else 'variant'} body; mpc horizon {args.horizon}")
    print("cell = exercised/pass/fail (broken guarantees)/beyond the body; all-3 = motions (of 3N) failing some contract")
    for name in chosen_bodies:
        print(f"  {name}: {describe(variants[name])}")
    header = f"| body | law | {' | '.join(contracts)} | all-3 | s |"
    print(header)
    print("|" + "---|" * (header.count("|") - 1))
    for name in chosen_bodies:
        for law_name in chosen_laws:
            started = time.perf_counter()
            cells, failures, total = bench.evaluate(variants[name], laws[law_name])
            bad = len({f.mate.name for f in failures})
            seconds = time.perf_counter() - started
            print(f"| {name} | {law_name} | {' | '.join(cell_text(cells[c]) for c in contracts)} | {bad}/{total} "
                  f"| {seconds:.0f} |", flush=True)


if __name__ == "__main__":
    main()
