"""Assumptions describe the world, never the vehicle (issue 26, item 4).

A contract's episodes and its assumption figures are read on the mate's own motion against the
vehicle's start pose (spec/SEMANTICS.md, *Closed-loop contracts*), so no motion of the vehicle can
make an episode appear, vanish or leave the assumptions.  Here a vehicle that stays still, one that
spins in place and one that drives straight away from the mate (fixed controllers: always no action,
always (L-,R+), always (L-,R-)) run against the same mate motions, and every contract of both
committed specs finds the same episodes, with the same assumption figures and the same exclusions.
Before this rule, the spinning vehicle turned start-in-view off and the fleeing one moved the episodes.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from verifier.lang.loader import load_spec
from verifier.model import WheelAction
from verifier.sim.contracts import Verdict, judge, samples
from verifier.sim.mate import load_mate, parse_mate
from verifier.sim.perception import in_view, make_perception, perceive
from verifier.sim.run import NONE, Controller, Decision, Trajectory, simulate_closed_loop
from verifier.sim.vehicle import Body, load_body
from verifier.concrete.stimulus import Position

ROOT = Path(__file__).resolve().parents[1]
SPECS = ("spec/opportunist.spec", "spec/opportunist_repaired.spec")
BODY = ROOT / "models" / "vehicles" / "opportunist.vehicle"
# a straight approach from ahead, a stop, and a straight retreat: one episode of each kind near the start
HEAD_ON = """start 0 1.6 270
line 1.0 speed 0.2 phase approach
pause 1
turn 180
line 1.8 speed 0.2 phase retreat
pause 2
"""


class Fixed:
    """A controller that selects one wheel action on every window (or none: the speeds are kept)."""

    def __init__(self, controller: Controller, action: str | None):
        self.stimulus = controller.stimulus
        self.compiled = controller.compiled
        off = (False,) * len(controller.compiled.outputs)
        wheel = WheelAction.parse(action) if action is not None else None
        self._decision = Decision(off, action or NONE, (action,) if action else (), wheel)

    def decide(self, track: tuple[Position, ...]) -> Decision:
        return self._decision


def _runs(spec: str, mate_text: str | None, mate_file: str | None) -> tuple[object, Body, object, dict[str, Trajectory]]:
    vehicle = load_spec(ROOT / spec)
    body = load_body(BODY)
    mate = load_mate(ROOT / mate_file) if mate_file else parse_mate(mate_text or "", "head_on.mate")
    controller = Controller(vehicle)
    runs = {name: simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick,
                                       controller=Fixed(controller, action))  # type: ignore[arg-type]
            for name, action in (("still", None), ("spin", "(L-,R+)"), ("away", "(L-,R-)"))}
    return vehicle, body, mate, runs


def _assumption_view(verdict: Verdict) -> tuple[object, ...]:
    """What the assumptions decided: each episode's span, which were exercised, what excluded the others."""
    return (tuple((e.kind, e.first, e.last) for e in verdict.episodes),
            tuple((e.first, e.last) for e in verdict.exercised),
            tuple(sorted(verdict.excluded.items())))


MOTIONS = [(None, "models/mates/suspicious.mate"), (None, "models/mates/following.mate"),
           (None, "models/mates/wandering.mate"), (HEAD_ON, None)]


@pytest.mark.parametrize("spec", SPECS)
@pytest.mark.parametrize(("mate_text", "mate_file"), MOTIONS)
def test_spinning_or_driving_away_never_moves_an_episode_out_of_the_assumptions(
        spec: str, mate_text: str | None, mate_file: str | None) -> None:
    vehicle, body, mate, runs = _runs(spec, mate_text, mate_file)
    still, spin, away = runs["still"], runs["spin"], runs["away"]
    # the three vehicles really move differently: the spinner turns on the spot, the other drives off
    assert spin.end_pose[:2] == still.end_pose[:2] == body.start[:2] and spin.end_pose[2] != body.start[2]
    assert away.end_pose[1] < body.start[1] - 1.0
    verdicts = {(contract.id, name): judge(contract, run, mate, body)  # type: ignore[arg-type]
                for contract in vehicle.contracts for name, run in runs.items()}  # type: ignore[attr-defined]
    ids = [contract.id for contract in vehicle.contracts]  # type: ignore[attr-defined]
    for name in ("spin", "away"):
        assert [_assumption_view(verdicts[c, name]) for c in ids] == \
            [_assumption_view(verdicts[c, "still"]) for c in ids], name
    for name in ("spin", "away"):
        assert [(e.start_in_view, e.mean_mate_speed) for c in ids for e in verdicts[c, name].episodes] == \
            [(e.start_in_view, e.mean_mate_speed) for c in ids for e in verdicts[c, "still"].episodes], name


def test_the_head_on_motion_has_an_exercised_episode_of_each_kind() -> None:
    """The motion above is not vacuous: each speed contract is exercised on it (the stay-still vehicle
    fails the guarantees, as it should)."""
    vehicle, body, mate, runs = _runs("spec/opportunist_repaired.spec", HEAD_ON, None)
    for contract in vehicle.contracts:  # type: ignore[attr-defined]
        verdict = judge(contract, runs["still"], mate, body)  # type: ignore[arg-type]
        assert verdict.exercised, contract.id


def test_in_view_from_a_body_agrees_with_perceive() -> None:
    vehicle = load_spec(ROOT / SPECS[1])
    body = load_body(BODY)
    assert vehicle.stimulus is not None
    perception = make_perception(body, vehicle.stimulus)
    pose = (0.3, -0.2, 1.1)
    for i in range(-30, 31):
        for j in range(-30, 31):
            x, y = 0.3 + i * 0.08, -0.2 + j * 0.08
            assert in_view(body, pose, x, y) == (perceive(perception, pose, x, y)[0] is not None), (x, y)


def test_start_in_view_is_judged_from_the_start_pose_whatever_the_heading() -> None:
    """The spinning vehicle sees the mate on some ticks and not on others; the reference does not turn."""
    from verifier.sim.contracts import reference_in_view

    _, body, mate, runs = _runs(SPECS[1], HEAD_ON, None)
    spin = runs["spin"]
    seen = [any(s is not None for s, _ in tick.track) for tick in spin.ticks]
    reference = reference_in_view(spin, body, samples(spin, mate, body.axle_length))  # type: ignore[arg-type]
    assert seen != reference
    assert reference == reference_in_view(runs["still"], body, samples(runs["still"], mate, body.axle_length))  # type: ignore[arg-type]


def test_a_mate_moving_against_its_episode_is_said_so() -> None:
    """Read against the start pose, an approach may be a walk away from a vehicle that has moved (and a
    retreat a walk toward it): the figures say which, instead of a negative approach speed."""
    from verifier.model import ContractClause
    from verifier.sim.contracts import Episode, _guarantee

    away = Episode("approach", 0, 1, 0.0, 2.0, 0.1, 0.0, 1.0, True, 0.5, 1.0, 0.2)
    holds, text = _guarantee(ContractClause("escape-faster"), away)
    assert holds and text.startswith("the mate approaches the vehicle's start position but moves away from the "
                                      "vehicle at 0.100 m/s")
    toward = Episode("retreat", 0, 1, 0.0, 2.0, -0.1, 0.2, 1.0, True, 0.5, 1.0, 0.2)
    holds, text = _guarantee(ContractClause("follow-toward"), toward)
    assert not holds and text.startswith("the mate retreats from the vehicle's start position but comes toward the "
                                         "vehicle at 0.100 m/s")
