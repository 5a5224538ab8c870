"""Mate motion families, written once for both ways of drawing them.

A family is a function of a :class:`Draws` -- four primitive draws (a float in a closed range, an
integer in a closed range, an element of a sequence, a boolean) -- and of the body, limits and
contract; it returns the text of a ``.mate`` file (format: :mod:`verifier.sim.mate`).
:mod:`verifier.fuzz.strategies` wraps each family as a Hypothesis strategy (each primitive is one
``draw(st.floats(...))`` and so on, in the same order, so Hypothesis searches exactly as before);
:mod:`verifier.fuzz.sampling` draws the same families with ``random.Random(seed)``, uniformly over
the same ranges, for statistical model checking.  Positions are relative to the vehicle's start pose
(``Body.start``).

:func:`mate_motion` -- physically plausible motions: a start pose (distance and bearing from the
vehicle, heading relative to the line toward the vehicle), then 1-6 segments
(``line``/``arc``/``turn``/``pause``) within :class:`Limits`, then a final ``pause`` of
``Limits.tail`` seconds.  Every ``line``/``arc`` is tagged ``phase approach`` when the mate moves
toward the vehicle's start position on average over the segment and ``phase retreat`` when it moves
away.

:func:`contract_motion` -- a motion inside a contract's assumptions by construction (its docstring).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol, TypeVar

from verifier.model import Contract
from verifier.sim.mate import parse_mate
from verifier.sim.vehicle import Body
from verifier.records import record

__all__ = ["DEFAULT_MAX_SEGMENT_SECONDS", "DEFAULT_MAX_TURN_RATE", "DEFAULT_SPEED_FACTOR", "DEFAULT_TAIL", "Draws",
           "Limits", "contract_motion", "limits_for", "mate_motion"]

_T = TypeVar("_T")


class Draws(Protocol):
    """The primitive draws a motion family makes."""

    def floats(self, low: float, high: float) -> float:
        """A float in ``[low, high]``."""

    def integers(self, low: int, high: int) -> int:
        """An integer in ``low .. high``, both included."""

    def choice(self, options: Sequence[_T]) -> _T:
        """One of ``options``."""

    def boolean(self) -> bool:
        """True or False."""


DEFAULT_SPEED_FACTOR = 1.0
"""Mate max speed = this x the vehicle's wheel max speed (a mate no faster than the vehicle can go)."""
DEFAULT_MAX_TURN_RATE = 60.0  # deg/s on arcs
DEFAULT_MAX_SEGMENT_SECONDS = 8.0
DEFAULT_TAIL = 3.0  # s of final pause


@record
class Limits:
    """Bounds of a generated mate motion (SI units, degrees for angles)."""

    max_speed: float
    """m/s; default ``DEFAULT_SPEED_FACTOR * max(body.max_forward, body.max_backward)``."""
    min_speed: float
    """m/s; default 10% of ``max_speed``."""
    max_turn_rate: float
    """deg/s on an arc (``speed / radius``); default 60."""
    max_segment_seconds: float
    """the longest line/arc/pause; default 8 s."""
    min_start_distance: float
    """m; default twice the axle length (never starts inside the collision radius)."""
    max_start_distance: float
    """m; default 1.25 x the outermost proximity radius (starts just out of range at most)."""
    tail: float = DEFAULT_TAIL
    """s of final pause appended to every motion."""


def limits_for(body: Body, speed_factor: float = DEFAULT_SPEED_FACTOR, max_turn_rate: float = DEFAULT_MAX_TURN_RATE,
               max_segment_seconds: float = DEFAULT_MAX_SEGMENT_SECONDS) -> Limits:
    """The documented defaults, derived from the vehicle model ``body``."""
    max_speed = speed_factor * max(body.max_forward, body.max_backward)
    return Limits(max_speed=max_speed, min_speed=0.1 * max_speed, max_turn_rate=max_turn_rate,
                  max_segment_seconds=max_segment_seconds, min_start_distance=2.0 * body.axle_length,
                  max_start_distance=1.25 * body.proximity_radii[-1])


def _num(value: float, places: int = 4) -> str:
    text = f"{value:.{places}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _up(value: float, places: int) -> float:
    """``value`` (>= 0) rounded up to ``places`` decimals, as :func:`_num` writes it."""
    scale = 10 ** places
    return math.ceil(value * scale - 1e-9) / scale


def _wrap_deg(angle: float) -> float:
    return (angle + 180.0) % 360.0 - 180.0


def _tag_phases(body: Body, lines: list[tuple[str, bool]], shown: str) -> str:
    """Append ``phase approach``/``phase retreat`` to each moving segment by its mean radial speed."""
    text = "\n".join(line for line, _ in lines) + "\n"
    path = parse_mate(text, shown)
    x0, y0, _ = body.start
    moving = iter([s for s in path.segments if s.kind in ("line", "arc")])
    out: list[str] = []
    for line, moves in lines:
        if moves:
            segment = next(moving)
            radial = 0.0
            for k in range(5):
                t = segment.t0 + (k + 0.5) * (segment.t1 - segment.t0) / 5
                x, y, _ = segment.pose(t)
                vx, vy = segment.velocity(t)
                d = math.hypot(x - x0, y - y0) or 1.0
                radial += ((x - x0) * vx + (y - y0) * vy) / d
            line += " phase approach" if radial < 0 else " phase retreat"
        out.append(line)
    return "\n".join(out) + "\n"


def mate_motion(draw: Draws, body: Body, limits: Limits) -> str:
    """A plausible mate motion as ``.mate`` text (see the module docstring)."""
    x0, y0, h0 = body.start
    distance = draw.floats(limits.min_start_distance, limits.max_start_distance)
    bearing = draw.floats(-180.0, 180.0)  # degrees from the vehicle's heading, + left
    relative_heading = draw.floats(-180.0, 180.0)  # 0: facing the vehicle
    angle = math.radians(bearing) + h0
    x, y = x0 + distance * math.cos(angle), y0 + distance * math.sin(angle)
    heading = _wrap_deg(math.degrees(math.atan2(y0 - y, x0 - x)) + relative_heading)
    lines: list[tuple[str, bool]] = [
        (f"# generated by bvverify fuzz: start {distance:.3f} m at bearing {bearing:.1f} deg, "
         f"heading {relative_heading:.1f} deg off the line to the vehicle", False),
        (f"start {_num(x)} {_num(y)} {_num(heading, 2)}", False)]
    count = draw.integers(1, 6)
    for _ in range(count):
        kind = draw.choice(["line", "arc", "turn", "pause"])
        if kind == "turn":
            lines.append((f"turn {_num(draw.floats(-180.0, 180.0), 2)}", False))
            continue
        seconds = draw.floats(0.5, limits.max_segment_seconds)
        if kind == "pause":
            lines.append((f"pause {_num(seconds, 3)}", False))
            continue
        speed = round(draw.floats(limits.min_speed, limits.max_speed), 4)
        speed = max(speed, 1e-3)
        if kind == "line":
            lines.append((f"line {_num(max(speed * seconds, 1e-3))} speed {_num(speed)}", True))
        else:
            rate = draw.floats(5.0, limits.max_turn_rate) * draw.choice([1, -1])
            radius = max(speed / math.radians(abs(rate)), 1e-3)
            sweep = rate * seconds
            lines.append((f"arc {_num(radius)} {_num(sweep, 2) if abs(round(sweep, 2)) > 0 else '0.01'} "
                          f"speed {_num(speed)}", True))
    lines.append((f"pause {_num(limits.tail, 3)}", False))
    return _tag_phases(body, lines, "<generated>")


def _clause_value(contract: Contract, name: str, default: float) -> float:
    clause = contract.clause(name)
    return default if clause is None or clause.value is None else clause.value


def contract_motion(draw: Draws, body: Body, contract: Contract, limits: Limits, dt: float = 1.0) -> str:
    """A motion inside ``contract``'s assumptions by construction (not by rejection): the mate starts
    in view of the vehicle's start pose (a bearing inside the field of view, a distance inside the
    outermost proximity radius), then for at least ``ticks`` control ticks of ``dt`` seconds moves
    toward the start position (``episode approach``) or away from it (``episode retreat``) within 25
    degrees of the line, along a line or a gentle arc, at a speed inside the ``speed`` band; then up
    to two plausible segments (:func:`mate_motion`'s kinds) and the final pause.  The assumptions are
    read on the mate's motion against the start pose (spec/SEMANTICS.md, *Closed-loop contracts*),
    so whatever the vehicle does, the run has the episode this draws."""
    kind = contract.episode
    x0, y0, h0 = body.start
    fov = math.degrees(body.field_of_view)
    reach = body.proximity_radii[-1]
    band = contract.clause("speed")
    low = (band.value if band is not None and band.value is not None else 0.1) * body.max_speed
    high = (band.high if band is not None and band.high is not None else 1.0) * body.max_speed
    ticks = _clause_value(contract, "ticks", 1.0)
    off_line = draw.floats(-25.0, 25.0)
    # the mate's own speed inside the band, with a margin
    speed = draw.floats(low + 0.1 * (high - low), high - 0.1 * (high - low))
    shortest = (ticks + 1.0) * dt
    seconds = draw.floats(shortest, max(shortest, limits.max_segment_seconds + ticks * dt))
    if kind == "approach":
        near = max(limits.min_start_distance, 0.5 * body.axle_length + speed * 2.0)
        distance = draw.floats(min(near + 0.4, reach * 0.95), reach * 0.95)
        seconds = min(seconds, max(shortest, (distance - limits.min_start_distance) / speed))
    else:
        distance = draw.floats(max(limits.min_start_distance, 0.35), reach * 0.8)
    bearing = draw.floats(-0.4 * fov, 0.4 * fov)
    angle = math.radians(bearing) + h0
    x, y = x0 + distance * math.cos(angle), y0 + distance * math.sin(angle)
    toward = math.degrees(math.atan2(y0 - y, x0 - x))
    heading = _wrap_deg(toward + off_line if kind == "approach" else toward + 180.0 + off_line)
    lines = [f"# generated by bvverify fuzz inside the assumptions of contract {contract.id}: the mate starts "
             f"{distance:.3f} m away at bearing {bearing:.1f} deg and {'approaches' if kind == 'approach' else 'retreats'} "
             f"at {speed:.3f} m/s ({off_line:.1f} deg off the line) for {seconds:.1f} s",
             f"start {_num(x)} {_num(y)} {_num(heading, 2)}"]
    # the written numbers are rounded (4 places, angles 2): round the speed first, and the length and the
    # angle up, so that the written episode lasts at least ``seconds`` (never a hair under ``ticks`` ticks)
    speed = round(speed, 4)
    if kind == "retreat" and draw.boolean():
        rate = draw.floats(3.0, 15.0) * draw.choice([1, -1])
        radius = _up(max(speed / math.radians(abs(rate)), 1e-3), 4)
        angle = math.copysign(_up(abs(rate) * seconds, 2), rate)
        lines.append(f"arc {_num(radius)} {_num(angle, 2)} speed {_num(speed)} phase retreat")
    else:
        lines.append(f"line {_num(_up(max(speed * seconds, 1e-3), 4))} speed {_num(speed)} phase {kind}")
    for _ in range(draw.integers(0, 2)):
        segment = draw.choice(["line", "turn", "pause"])
        if segment == "turn":
            lines.append(f"turn {_num(draw.floats(-180.0, 180.0), 2)}")
        elif segment == "pause":
            lines.append(f"pause {_num(draw.floats(0.5, limits.max_segment_seconds), 3)}")
        else:
            v = round(draw.floats(limits.min_speed, limits.max_speed), 4)
            lines.append(f"line {_num(max(v * draw.floats(0.5, limits.max_segment_seconds), 1e-3))} "
                         f"speed {_num(max(v, 1e-3))}")
    lines.append(f"pause {_num(limits.tail, 3)}")
    return "\n".join(lines) + "\n"
