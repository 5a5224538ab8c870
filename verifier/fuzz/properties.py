"""Properties checked on one mate motion by closed-loop simulation, each traced to requirements.

Every property simulates the spec's circuit and wheel logic against the motion exactly as
``bvverify sim`` does (:func:`verifier.sim.run.simulate_closed_loop`, ``dt`` =
:data:`verifier.sim.behaviour.DEFAULT_DT`, duration = the motion's own length).

``perception`` (requirements of the scenarios: PERCEIVE, FOLLOW, CAUTIOUS, RETREAT).
A control window's perceived track is *clearly* of a scenario's class when
:func:`verifier.stimulus.classify_track` says so: the mate sweeps the sectors in the
class's order, one per step from step 1, with proximity levels following the class's
depth trend, and is out of view afterwards.  (With three sectors and three levels an
approaching or distancing window is exactly the stimulus model's track for that scenario;
a straight one may be at any constant level.)  The ``perception`` obligation of ``bvverify
check`` proves this property on every such track; here it is confirmed on geometric runs.
The property: in every clearly classified window, the wheel action the logic selects is
exactly the intended action of the spec's scenario with that motion (an ambiguous or empty
selection fails).  Windows that are not clearly classified are not checked; a motion with
none does not exercise the property.

``escape-faster`` (RETREAT) and ``follow-slower`` (FOLLOW, CAUTIOUS): the claims of
:mod:`verifier.sim.behaviour` on the motion's ``approach``/``retreat`` phases; exercised
when some episode meets the claim's premise.  Figure: the smallest margin ``mean mate
radial speed + mean vehicle radial speed`` over exercised episodes (> 0 holds).

``no-collision`` (RETREAT, CAUTIOUS): the vehicle-mate distance, sampled at every
sub-step of every tick (the vehicle on its exact arc), stays above ``radius`` (default
the axle length).  Every motion exercises it.  Figure: the minimum distance minus radius.

Beyond the body.  The three closed-loop properties ask something of the body too: a
vehicle that reacts one window late and changes a wheel's speed by ``speed_step`` per tick
cannot escape a mate that comes at it faster than it can accelerate, or that it cannot
see.  So a closed-loop failure counts against the design only if a *witness* meets the
property on the same motion: a controller with the same body, the same sensors and the
same one-tick latency that backs off, ``(L-,R-)``, whenever it sees the mate and keeps
its wheel speeds otherwise (:class:`verifier.sim.run.FleeWitness`).  When the witness fails too, the
motion is reported as *beyond the body* -- neither exercised nor passed, and counted
apart.  This under-approximates what some controller could do, so it excuses a little
more than strictly necessary; it never turns a failure into a pass.
"""

from __future__ import annotations

from verifier.fuzz.catalogue import PROPERTIES, REQUIREMENTS  # noqa: F401  (re-exported)

import math
from dataclasses import dataclass, field
from typing import Any

from verifier.model import Motion, Vehicle
from verifier.results import Status
from verifier.sim.behaviour import DEFAULT_DT, claims_on
from verifier.sim.mate import MatePath
from verifier.sim.perception import sample_offsets
from verifier.sim.run import Controller, FleeWitness, Trajectory, simulate_closed_loop
from verifier.sim.vehicle import Body, advance
from verifier.stimulus import Position, classify_track

__all__ = ["PROPERTIES", "REQUIREMENTS", "Context", "Outcome", "check", "classify"]

@dataclass(frozen=True, slots=True)
class Outcome:
    property: str
    exercised: bool
    failed: bool
    figure: float | None
    """Smaller is closer to failure (<= 0 fails for the numeric properties); None if not numeric."""
    message: str
    details: dict[str, Any] = field(default_factory=dict)


@dataclass
class Context:
    """What every check needs, built once per fuzz run."""

    vehicle: Vehicle
    body: Body
    radius: float
    dt: float = DEFAULT_DT
    scenarios: frozenset[str] | None = None
    """Check ``perception`` only for the classes of these scenario ids (None: every scenario)."""
    controller: Controller = field(init=False)
    intended: dict[Motion, str] = field(init=False)

    def __post_init__(self) -> None:
        self.controller = Controller(self.vehicle)
        self.witness = FleeWitness(self.controller)
        self.intended = {s.motion: str(s.action) for s in self.vehicle.scenarios
                         if self.scenarios is None or s.id in self.scenarios}
        self._last: dict[str, tuple[str, Trajectory]] = {}

    def _run(self, which: str, controller: Controller | FleeWitness, mate_path: MatePath, key: str) -> Trajectory:
        """The closed loop on ``mate_path`` with ``controller``; the last run of each is kept (keyed by ``key``)."""
        last = self._last.get(which)
        if last is not None and last[0] == key:
            return last[1]
        trajectory = simulate_closed_loop(self.vehicle, self.body, mate_path, max(mate_path.duration, self.dt),
                                          self.dt, controller=controller)
        self._last[which] = (key, trajectory)
        return trajectory

    def simulate(self, mate_path: MatePath, key: str) -> Trajectory:
        return self._run("design", self.controller, mate_path, key)

    def simulate_witness(self, mate_path: MatePath, key: str) -> Trajectory:
        """The same motion, closed by :class:`verifier.sim.run.FleeWitness` instead of the design."""
        return self._run("witness", self.witness, mate_path, key)


def classify(context: Context, track: tuple[Position, ...]) -> Motion | None:
    """The class of a clearly classified window (:func:`verifier.stimulus.classify_track`), else None."""
    return classify_track(context.controller.stimulus, track)


def _perception(context: Context, trajectory: Trajectory) -> Outcome:
    checked = 0
    for tick in trajectory.ticks:
        motion = classify(context, tick.track)
        if motion is None or motion not in context.intended:
            continue
        checked += 1
        expected = context.intended[motion]
        if tick.action != expected:
            track = " ".join(f"{s}{p}" if s else "-" for s, p in tick.track)
            outputs = "".join("1" if o else "0" for o in tick.outputs)
            return Outcome("perception", True, True, 0.0,
                           f"window at t = {tick.time:g} s is clearly {motion.horizontal.value} {motion.depth.value} "
                           f"(track {track}) but the logic gives {tick.action} (outputs {outputs}, candidates "
                           f"{', '.join(tick.candidates) or 'none'}), intended {expected}",
                           {"time": tick.time, "class": f"{motion.horizontal.value} {motion.depth.value}",
                            "track": track, "outputs": outputs, "action": tick.action, "intended": expected})
    if not checked:
        return Outcome("perception", False, False, None, "no clearly classified window")
    return Outcome("perception", True, False, float(checked),
                   f"{checked} clearly classified window(s), each gave its intended action", {"windows": checked})


def _claim(name: str, context: Context, trajectory: Trajectory, mate_path: MatePath) -> Outcome:
    obligations = [o for o in claims_on(context.vehicle, trajectory, mate_path) if o.subject == name]
    if not obligations or obligations[0].status is Status.UNKNOWN:
        return Outcome(name, False, False, None, obligations[0].message if obligations else "no such phase")
    obligation = obligations[0]
    words = ("approach", "escape") if name == "escape-faster" else ("retreat", "follow")
    worst: dict[str, Any] | None = None
    episodes = (obligation.details or {}).get("episodes", [])
    for episode in episodes:
        if not episode["premise_met"]:
            continue
        mate = episode[f"mean_mate_{words[0]}_speed"]
        vehicle = episode[f"mean_vehicle_{words[1]}_speed"]
        margin = vehicle - mate if name == "escape-faster" else mate - vehicle
        if worst is None or margin < worst["margin"]:
            worst = {"margin": margin, f"mate_{words[0]}_speed": mate, f"vehicle_{words[1]}_speed": vehicle,
                     "speed_ratio": vehicle / mate if mate else None, "from": episode["from"], "to": episode["to"]}
    assert worst is not None
    return Outcome(name, True, obligation.status is Status.VIOLATED, worst["margin"], obligation.message, worst)


def _no_collision(context: Context, trajectory: Trajectory, mate_path: MatePath) -> Outcome:
    offsets = sample_offsets(trajectory.dt, trajectory.window)
    axle = context.body.axle_length
    best = (math.inf, 0.0)
    for tick in trajectory.ticks:
        for offset in offsets:
            x, y, _ = advance(tick.pose, tick.left, tick.right, offset, axle) if offset else tick.pose
            mx, my, _ = mate_path.pose_at(tick.time + offset)
            distance = math.hypot(mx - x, my - y)
            if distance < best[0]:
                best = (distance, tick.time + offset)
    distance, when = best
    failed = distance <= context.radius
    return Outcome("no-collision", True, failed, distance - context.radius,
                   f"minimum vehicle-mate distance {distance:.3f} m at t = {when:g} s "
                   f"({'not above' if failed else 'above'} the radius {context.radius:g} m)",
                   {"min_distance": distance, "time": when, "radius": context.radius})


def _closed_loop(name: str, context: Context, trajectory: Trajectory, mate_path: MatePath) -> Outcome:
    if name in ("escape-faster", "follow-slower"):
        return _claim(name, context, trajectory, mate_path)
    return _no_collision(context, trajectory, mate_path)


def check(name: str, context: Context, mate_path: MatePath, key: str = "") -> Outcome:
    """Check property ``name`` (one of :data:`PROPERTIES`) on ``mate_path``."""
    key = key or repr(mate_path.segments)
    trajectory = context.simulate(mate_path, key)
    if name == "perception":
        return _perception(context, trajectory)
    if name not in ("escape-faster", "follow-slower", "no-collision"):
        raise ValueError(f"unknown property {name!r}")
    outcome = _closed_loop(name, context, trajectory, mate_path)
    if not outcome.failed:
        return outcome
    witness = _closed_loop(name, context, context.simulate_witness(mate_path, key), mate_path)
    if not witness.failed:
        return outcome
    return Outcome(name, False, False, None,
                   f"beyond the body: {outcome.message}; the flee witness (same body, sensors and latency, backing "
                   f"off whenever it sees the mate) fails too: {witness.message}",
                   {"beyond_body": True, "design": outcome.details, "witness": witness.details})
