"""Properties checked on one mate motion by closed-loop simulation, each traced to requirements.

Every property simulates the spec's circuit and wheel logic against the motion exactly as
``bvverify sim`` does (:func:`verifier.sim.run.simulate_closed_loop`, ``dt`` = the body's
``control_tick`` as ``bvverify check`` uses it, duration = the motion's own length).

``perception`` (requirements of the scenarios: PERCEIVE, FOLLOW, CAUTIOUS, RETREAT).
A control window's perceived track is *clearly* of a scenario's class when
:func:`verifier.concrete.stimulus.classify_track` says so: the mate sweeps the sectors in the
class's order, one per step from step 1, with proximity levels following the class's
depth trend, and is out of view afterwards.  (With three sectors and three levels an
approaching or distancing window is exactly the stimulus model's track for that scenario;
a straight one may be at any constant level.)  The ``perception`` obligation of ``bvverify
check`` proves this property on every such track; here it is confirmed on geometric runs.
The property: in every clearly classified window, the wheel action the logic selects is
exactly the intended action of the spec's scenario with that motion (an ambiguous or empty
selection fails).  Windows that are not clearly classified are not checked; a motion with
none does not exercise the property.

Every other property is a ``contract`` of the spec (its id is the property's name), judged on
the closed-loop run by :mod:`verifier.sim.contracts` -- exactly the code ``bvverify check`` and
``bvverify sim`` use, so a saved counterexample replayed with ``bvverify sim SPEC --mate FILE``
gives the same figures and verdict.  The outcome's figure is the smallest guarantee margin over
the exercised episodes (<= 0 fails).  A run on which no episode meets the contract's
assumptions does not exercise it.

Beyond the body.  ``escape-faster`` and ``clearance`` ask something of the body too: a vehicle
that reacts one window late and changes a wheel's speed by ``speed_step`` per tick cannot escape
a mate that comes at it faster than it can accelerate, or that it cannot see.  So such a failure
counts against the design only if the flee witness (:class:`verifier.sim.run.FleeWitness`: same
body, sensors and latency, backs off whenever it sees the mate) does not break the same
guarantees on the same motion (:func:`verifier.sim.contracts.beyond_the_body`).  Otherwise the
motion is *beyond the body*: neither exercised nor passed, and counted apart.  A failure of
``follow-*`` or ``in-view`` is always the design's.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

from verifier.counterexamples import json_of
from verifier.model import Contract, Motion, Vehicle
from verifier.results import Status
from verifier.sim.contracts import ATTRIBUTABLE, beyond_the_body, judge, margin
from verifier.sim.search import witness_motions
from verifier.sim.mate import MatePath, parse_mate
from verifier.sim.run import Controller, FleeWitness, Trajectory, simulate_closed_loop
from verifier.sim.vehicle import Body
from verifier.concrete.stimulus import Position, classify_track
from verifier.notation import output_vector, track_text
from verifier.records import record

__all__ = ["PERCEPTION", "Context", "Outcome", "check_motion", "classify", "properties_of", "requirements_of"]

PERCEPTION = "perception"
PERCEPTION_REQUIREMENTS = ("PERCEIVE", "FOLLOW", "CAUTIOUS", "RETREAT")


def properties_of(vehicle: Vehicle) -> tuple[str, ...]:
    """The properties fuzzing checks on ``vehicle``: ``perception``, then its contracts in spec order."""
    return (PERCEPTION, *(c.id for c in vehicle.contracts))


def requirements_of(vehicle: Vehicle, name: str) -> tuple[str, ...]:
    """The requirements property ``name`` traces to."""
    if name == PERCEPTION:
        return PERCEPTION_REQUIREMENTS
    return next(c.requirements for c in vehicle.contracts if c.id == name)

@record
class Outcome:
    property: str
    exercised: bool
    failed: bool
    figure: float | None
    """Smaller is closer to failure (<= 0 fails for the numeric properties); None if not numeric."""
    message: str
    details: dict[str, object] = field(default_factory=dict)


@dataclass
class Context:
    """What every check needs, built once per fuzz run."""

    vehicle: Vehicle
    body: Body
    dt: float | None = None
    """The control tick; None: the body's ``control_tick`` (what ``check`` simulates with)."""
    scenarios: frozenset[str] | None = None
    """Check ``perception`` only for the classes of these scenario ids (None: every scenario)."""
    tick: float = field(init=False)
    """The control tick the runs use: ``dt``, or the body's ``control_tick``."""
    controller: Controller = field(init=False)
    intended: dict[Motion, str] = field(init=False)
    contracts: dict[str, Contract] = field(init=False)

    def __post_init__(self) -> None:
        self.tick = self.body.control_tick if self.dt is None else self.dt
        self.contracts = {c.id: c for c in self.vehicle.contracts}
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
        trajectory = simulate_closed_loop(self.vehicle, self.body, mate_path, max(mate_path.duration, self.tick),
                                          self.tick, controller=controller)
        self._last[which] = (key, trajectory)
        return trajectory

    def simulate(self, mate_path: MatePath, key: str) -> Trajectory:
        return self._run("design", self.controller, mate_path, key)

    def simulate_witness(self, mate_path: MatePath, key: str) -> Trajectory:
        """The same motion, closed by :class:`verifier.sim.run.FleeWitness` instead of the design."""
        return self._run("witness", self.witness, mate_path, key)


def classify(context: Context, track: tuple[Position, ...]) -> Motion | None:
    """The class of a clearly classified window (:func:`verifier.concrete.stimulus.classify_track`), else None."""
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
            track = track_text(tick.track)
            outputs = output_vector(tick.outputs)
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


def _contract(name: str, context: Context, trajectory: Trajectory, mate_path: MatePath, key: str,
              text: str | None = None) -> Outcome:
    contract = context.contracts[name]
    verdict = judge(contract, trajectory, mate_path, context.body)
    figure = margin(verdict)
    if verdict.status is Status.UNKNOWN:
        return Outcome(name, False, False, None, verdict.message, {"excluded_by": dict(verdict.excluded)})
    details: dict[str, object] = {"figures": list(verdict.figures), "exercised_episodes": len(verdict.exercised)}
    if verdict.status is Status.PROVED:
        return Outcome(name, True, False, figure, verdict.message, details)
    failure = verdict.counterexample(mate_path.name)
    details.update(failure.to_json() if failure is not None else {})
    if set(verdict.broken) <= ATTRIBUTABLE:
        motions = witness_motions(text, context.vehicle, context.body, context.witness) if text else iter(())
        next(motions, None)  # the motion itself: judged as mate_path, whose run is kept under key
        aimed = ((parse_mate(m, mate_path.name), " against the same adversary aimed at it") for m in motions)
        for path, against in itertools.chain([(mate_path, "")], aimed):
            witness = judge(contract, context.simulate_witness(path, key + against), path, context.body)
            if beyond_the_body(verdict, witness):
                return Outcome(name, False, False, None,
                               f"beyond the body: {verdict.message}; the flee witness (same body, sensors and latency, "
                               f"backing off whenever it sees the mate) fails too{against}: {witness.message}",
                               {"beyond_body": True, "design": details,
                                "witness": json_of(witness.counterexample(mate_path.name))})
    return Outcome(name, True, True, figure, verdict.message, details)


def check_motion(name: str, context: Context, mate_path: MatePath, key: str = "", text: str | None = None) -> Outcome:
    """Check property ``name`` (``perception`` or a contract id of the spec) on ``mate_path``; ``text``, the motion's
    ``.mate`` text, lets an adversary (:func:`verifier.sim.search.adversary_motion`) be aimed at the flee witness
    too."""
    key = key or repr(mate_path.segments)
    trajectory = context.simulate(mate_path, key)
    if name == "perception":
        return _perception(context, trajectory)
    if name not in context.contracts:
        raise ValueError(f"unknown property {name!r}")
    return _contract(name, context, trajectory, mate_path, key, text)
