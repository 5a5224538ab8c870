"""Geometry -> the stimulus model's terms: where the mate is, as the circuit's sensors see it.

Bearing.  ``b = atan2(mate - vehicle) - heading``, wrapped to ``(-pi, pi]``; positive is
to the vehicle's left.  The field of view ``[-fov/2, fov/2]`` is split into
``len(stimulus.sectors)`` equal sectors; ``stimulus.sectors`` is listed right to left,
so ``sectors[0]`` covers ``[-fov/2, -fov/2 + w)``, ``sectors[1]`` the next ``w``, ...,
and the last one ``[fov/2 - w, fov/2]`` (``w = fov / n``).  Outside the field of view
the mate is out of view.

Proximity.  ``body.proximity_radii = r_1 < ... < r_M`` (near to far) with ``M =
stimulus.max_intensity``: distance ``d <= r_1`` is level ``M``, ``r_{i-1} < d <= r_i`` is
level ``M - i + 1``, so ``r_{M-1} < d <= r_M`` is level 1; ``d > r_M`` is out of view, and so is
``d < body.min_range`` (the sensor's dead zone; 0 unless the body gives one).

A position is ``(sector, level)`` in view and ``(None, 0)`` out of view -- exactly the
:data:`verifier.concrete.stimulus.Position` that :func:`verifier.concrete.stimulus.sensor_inputs` takes.

Window sampling.  Control tick ``n`` covers ``[t_n, t_n + dt)``.  The circuit's window of
``W = stimulus.window`` steps is the mate seen at the sub-step times
``t_n + (k - 1) dt / W`` for ``k = 1..W`` (step 1 at the start of the tick), each
relative to the vehicle pose at ``t_n``, held over the tick (a latched sensor frame;
the vehicle moves at most ``max_speed * dt`` meanwhile).  A mate that sweeps the
sectors one per sub-step, at the distances of a scenario's proximity levels, and has
left the field of view by step ``W``, therefore gives that scenario's track exactly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from verifier.errors import Diagnostic, SpecError
from verifier.model import Stimulus
from verifier.sim.vehicle import Body, Pose
from verifier.concrete.stimulus import Position
from verifier.records import record

__all__ = ["Perception", "in_view", "make_perception", "perceive", "sample_offsets", "window_track"]

_TWO_PI = 2.0 * math.pi


@record
class Perception:
    """The perception geometry of a body under a stimulus model, precomputed."""

    sectors: tuple[str, ...]
    half_fov: float
    sectors_per_radian: float
    radii: tuple[float, ...]
    levels: tuple[int, ...]
    """``levels[i]`` is the proximity level of ``d <= radii[i]`` (and above ``radii[i-1]``)."""
    window: int
    min_range: float = 0.0
    """Nearer than this the mate is out of view (the body's dead zone)."""


def make_perception(body: Body, stimulus: Stimulus) -> Perception:
    """Check that the body's bins fit the stimulus model and precompute the geometry."""
    if len(body.proximity_radii) != stimulus.max_intensity:
        raise SpecError([Diagnostic(
            body.radii_span,
            f"{len(body.proximity_radii)} proximity radii, but stimulus {stimulus.id} has proximity levels "
            f"1..{stimulus.max_intensity}",
            ("give one radius per level, near to far",))])
    if not stimulus.sectors:
        raise SpecError([Diagnostic(stimulus.span, f"stimulus {stimulus.id} has no sectors")])
    top = stimulus.max_intensity
    return Perception(
        sectors=stimulus.sectors,
        half_fov=0.5 * body.field_of_view,
        sectors_per_radian=len(stimulus.sectors) / body.field_of_view,
        radii=body.proximity_radii,
        levels=tuple(top - i for i in range(top)),
        window=stimulus.window,
        min_range=body.min_range,
    )


def perceive(perception: Perception, pose: Pose, x: float, y: float) -> Position:
    """The mate at ``(x, y)`` seen from ``pose``: ``(sector, level)`` or ``(None, 0)``."""
    dx = x - pose[0]
    dy = y - pose[1]
    distance = math.hypot(dx, dy)
    radii = perception.radii
    if distance > radii[-1] or distance < perception.min_range:
        return (None, 0)
    bearing = math.atan2(dy, dx) - pose[2]
    bearing = (bearing + math.pi) % _TWO_PI - math.pi  # [-pi, pi)
    if bearing == -math.pi:
        bearing = math.pi
    half = perception.half_fov
    if bearing < -half or bearing > half:
        return (None, 0)
    index = int((bearing + half) * perception.sectors_per_radian)
    sectors = perception.sectors
    if index >= len(sectors):
        index = len(sectors) - 1
    for radius, level in zip(radii, perception.levels):
        if distance <= radius:
            return (sectors[index], level)
    return (None, 0)  # unreachable: distance <= radii[-1]


def in_view(body: Body, pose: Pose, x: float, y: float) -> bool:
    """Whether the mate at ``(x, y)`` is in view from ``pose``: what :func:`perceive` decides (the same
    arithmetic) without the stimulus model's sectors and levels, so a body alone answers it."""
    dx = x - pose[0]
    dy = y - pose[1]
    distance = math.hypot(dx, dy)
    if distance > body.proximity_radii[-1] or distance < body.min_range:
        return False
    bearing = math.atan2(dy, dx) - pose[2]
    bearing = (bearing + math.pi) % _TWO_PI - math.pi  # [-pi, pi)
    if bearing == -math.pi:
        bearing = math.pi
    half = 0.5 * body.field_of_view
    return -half <= bearing <= half


def sample_offsets(dt: float, window: int) -> tuple[float, ...]:
    """Sub-step times of one tick relative to its start: ``(k - 1) dt / W`` for ``k = 1..W``."""
    return tuple(k * dt / window for k in range(window))


def window_track(perception: Perception, pose: Pose, points: Sequence[tuple[float, float]]) -> tuple[Position, ...]:
    """The track of one window: the mate at each sub-step's ``(x, y)``, seen from the held ``pose``."""
    return tuple(perceive(perception, pose, x, y) for x, y in points)
