"""Hypothesis strategies that produce mate motions as ``.mate`` TEXT.

Every example is the text of a file that ``bvverify sim SPEC --mate FILE`` replays
(format: :mod:`verifier.sim.mate`).  Positions are relative to the vehicle's start pose
(``Body.start``, e.g. ``(0, 0)`` facing ``+y`` for ``models/vehicles/opportunist.vehicle``).

:func:`mate_motions` and :func:`contract_motions` are the families of
:mod:`verifier.fuzz.families` (written once, also drawn by plain seeded sampling in
:mod:`verifier.fuzz.sampling`), each primitive draw one Hypothesis draw.  :func:`mate_motions`:
physically plausible motions, ending in a pause of ``Limits.tail`` seconds (so the file's own
duration is what the fuzzer simulates, and ``bvverify sim`` without ``--duration`` replays exactly
that); :func:`contract_motions`: motions inside a contract's assumptions by construction.

:func:`adversary_motions` -- for a whole-run contract (no-collision), half the examples: the adversaries of
:mod:`verifier.sim.search` (a lure, then a strike at the vehicle or its blind side), aimed by simulating each
motion's own prefix with the vehicle under test, so the search presses the design rather than waiting for a
random motion to meet it.

:func:`crossings` -- "clearly classified" crossings: the mate crosses the field of view
right-to-left or left-to-right within the first control window, one bearing sector per
sub-step (the stimulus model's crossing), at distances inside the proximity bins of a
trend (approaching / straight / distancing), each point kept away from every sector and
bin boundary by a margin, and out of view at the window's remaining steps.  Such a crossing
is necessarily fast (it covers the field of view in ``(len(sectors)) * dt / window``
seconds), so it is exempt from ``Limits.max_speed``: the stimulus model, not the mate
limits, fixes its speed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TypeVar

from hypothesis import strategies as st

from verifier.fuzz.families import (DEFAULT_MAX_SEGMENT_SECONDS, DEFAULT_MAX_TURN_RATE, DEFAULT_SPEED_FACTOR, DEFAULT_TAIL,
                                    Limits, _num, _wrap_deg, contract_motion, limits_for, mate_motion)
from verifier.model import Contract, Depth, Horizontal, Stimulus, Vehicle
from verifier.sim.planar import PlanarClass
from verifier.sim.run import Controller
from verifier.sim.search import adversary_motion
from verifier.sim.vehicle import Body
from verifier.concrete.stimulus import sector_order

__all__ = ["ADVERSARY_SECONDS", "DEFAULT_MAX_SEGMENT_SECONDS", "DEFAULT_MAX_TURN_RATE", "DEFAULT_SPEED_FACTOR",
           "DEFAULT_TAIL", "Limits", "adversary_motions", "contract_motions", "crossings", "limits_for", "mate_motions",
           "perception_motions", "property_motions"]

_T = TypeVar("_T")

class _HypothesisDraws:
    """:class:`verifier.fuzz.families.Draws` over a Hypothesis ``draw``: each primitive is one strategy draw."""

    def __init__(self, draw: st.DrawFn):
        self.draw = draw

    def floats(self, low: float, high: float) -> float:
        return self.draw(st.floats(low, high))

    def integers(self, low: int, high: int) -> int:
        return self.draw(st.integers(low, high))

    def choice(self, options: Sequence[_T]) -> _T:
        return self.draw(st.sampled_from(options))

    def boolean(self) -> bool:
        return self.draw(st.booleans())


@st.composite
def mate_motions(draw: st.DrawFn, body: Body, limits: Limits) -> str:
    """A plausible mate motion as ``.mate`` text (:func:`verifier.fuzz.families.mate_motion`)."""
    return mate_motion(_HypothesisDraws(draw), body, limits)


_TRENDS = {Depth.APPROACHING: "approaching", Depth.STRAIGHT: "straight", Depth.DISTANCING: "distancing"}


def _bins(body: Body) -> list[tuple[float, float]]:
    """Distance interval of each proximity level 1..M (index level - 1), with the near bin from the axle length."""
    radii = body.proximity_radii
    top = len(radii)
    inner = [body.axle_length * 1.5, *radii[:-1]]
    bins = [(inner[i], radii[i]) for i in range(top)]  # bins[i] is level top - i
    return [bins[top - level] for level in range(1, top + 1)]


@st.composite
def crossings(draw: st.DrawFn, body: Body, stimulus: Stimulus, dt: float, limits: Limits) -> str:
    """A clearly classified crossing in the first control window (see the module docstring)."""
    horizontal = draw(st.sampled_from([Horizontal.RIGHT_TO_LEFT, Horizontal.LEFT_TO_RIGHT]))
    depth = draw(st.sampled_from([Depth.APPROACHING, Depth.STRAIGHT, Depth.DISTANCING]))
    order = sector_order(stimulus, horizontal)
    n = len(order)
    if depth is Depth.STRAIGHT:
        level = draw(st.integers(1, stimulus.max_intensity))
        levels = (level,) * n
    else:
        levels = stimulus.levels(depth)
    bins = _bins(body)
    fov = math.degrees(body.field_of_view)
    width = fov / len(stimulus.sectors)
    index = {name: k for k, name in enumerate(stimulus.sectors)}
    x0, y0, h0 = body.start
    points: list[tuple[float, float]] = []
    for k in range(stimulus.window):
        if k < n:
            low = -fov / 2 + index[order[k]] * width
            bearing = draw(st.floats(low + 0.15 * width, low + 0.85 * width))
            lo, hi = bins[levels[k] - 1]
            span = hi - lo
            distance = draw(st.floats(lo + 0.15 * span, hi - 0.15 * span))
        else:  # out of view: past the exit edge of the field of view
            side = 1.0 if horizontal is Horizontal.RIGHT_TO_LEFT else -1.0
            bearing = side * (fov / 2 + draw(st.floats(0.3 * width, 1.0 * width)))
            distance = draw(st.floats(body.axle_length * 2, body.proximity_radii[-1] * 0.9))
        angle = h0 + math.radians(bearing)
        points.append((x0 + distance * math.cos(angle), y0 + distance * math.sin(angle)))
    step = dt / stimulus.window
    head = math.degrees(math.atan2(points[1][1] - points[0][1], points[1][0] - points[0][0]))
    lines = [f"# generated by bvverify fuzz: a {horizontal.value} {_TRENDS[depth]} crossing in the first control "
             f"window (levels {' '.join(map(str, levels))})",
             f"start {_num(points[0][0], 5)} {_num(points[0][1], 5)} {_num(head, 4)}"]
    for k in range(1, len(points)):
        (ax, ay), (bx, by) = points[k - 1], points[k]
        new = math.degrees(math.atan2(by - ay, bx - ax))
        if k > 1:
            lines.append(f"turn {_num(_wrap_deg(new - head), 4)}")
        head = new
        length = math.hypot(bx - ax, by - ay)
        lines.append(f"line {_num(length, 6)} speed {_num(length / step, 6)} phase crossing")
    # then it walks away along its last heading at a plausible speed, and stands still
    speed = draw(st.floats(limits.min_speed, limits.max_speed))
    seconds = draw(st.floats(0.5, limits.max_segment_seconds))
    lines.append(f"line {_num(max(speed * seconds, 1e-3))} speed {_num(max(speed, 1e-3))}")
    lines.append(f"pause {_num(limits.tail, 3)}")
    return "\n".join(lines) + "\n"


def perception_motions(body: Body, stimulus: Stimulus, dt: float, limits: Limits) -> st.SearchStrategy[str]:
    """Mostly clearly classified crossings, sometimes a general motion (which may cross clearly by chance)."""
    return st.one_of(crossings(body, stimulus, dt, limits), crossings(body, stimulus, dt, limits),
                     crossings(body, stimulus, dt, limits), mate_motions(body, limits))


@st.composite
def contract_motions(draw: st.DrawFn, body: Body, contract: Contract, limits: Limits, dt: float = 1.0) -> str:
    """A motion inside ``contract``'s assumptions by construction (:func:`verifier.fuzz.families.contract_motion`),
    its episode at least ``ticks`` control ticks of ``dt`` seconds long."""
    return contract_motion(_HypothesisDraws(draw), body, contract, limits, dt)


def adversary_motions(vehicle: Vehicle, body: Body, limits: Limits, dt: float) -> st.SearchStrategy[str]:
    """An adversary of :mod:`verifier.sim.search` (a lure, then a strike at the vehicle or its blind side, aimed
    by simulating the motion's own prefix with ``vehicle``), starting within the fuzzer's start distances anywhere
    around and moving at most ``limits.max_speed``; each parameter one Hypothesis draw.  The strategy closes over
    its arguments (Hypothesis would otherwise write the whole vehicle into the strategy's repr)."""
    klass = PlanarClass((limits.min_start_distance, limits.max_start_distance), math.pi, limits.max_speed)
    controller = Controller(vehicle)

    @st.composite
    def adversaries(draw: st.DrawFn) -> str:
        draws = _HypothesisDraws(draw)
        return adversary_motion(draws, vehicle, body, klass, draws.boolean(), ADVERSARY_SECONDS, controller, dt)

    return adversaries()


ADVERSARY_SECONDS = 16.0
"""How long a fuzzed adversary lasts (s): a lure of up to 8 s, then the strike."""


def property_motions(name: str, body: Body, stimulus: Stimulus, dt: float, limits: Limits,
                     contract: Contract | None, vehicle: Vehicle | None = None) -> st.SearchStrategy[str]:
    """The motions fuzzing draws for property ``name``: crossings for ``perception``, motions inside the
    assumptions for an approach or retreat contract, any plausible motion for a whole-run contract -- or, given
    the ``vehicle``, an adversary aimed at it half the time."""
    if name == "perception":
        return perception_motions(body, stimulus, dt, limits)
    if contract is not None and contract.episode in ("approach", "retreat"):
        return contract_motions(body, contract, limits, dt)
    if vehicle is not None:
        return st.one_of(mate_motions(body, limits), adversary_motions(vehicle, body, limits, dt))
    return mate_motions(body, limits)
