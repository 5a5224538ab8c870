"""How a scenario (a mate motion) becomes sensor input.

A *track* is the mate's position per step ``1..T``: ``(sector, proximity)``
while the mate is in view, ``(None, 0)`` when it is out of view.
:func:`sensor_inputs` is the single place that maps a track to sensor values;
:mod:`verifier.smt.domain` describes the set of all its possible outputs.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from fractions import Fraction

from verifier.model import Circuit, Depth, Horizontal, Motion, Sensor, SensorKind, Situation, Stimulus, Vehicle
from verifier.notation import track_text
from verifier.records import record

__all__ = [
    "Position",
    "TickContext",
    "Track",
    "carried_neurons",
    "context_text",
    "initial_potentials",
    "needs_tick_context",
    "reads_context",
    "tick_contexts",
    "class_tracks",
    "classify_track",
    "mate_track",
    "positions",
    "scenario_inputs",
    "sector_order",
    "sensor_inputs",
    "situation_size",
    "situation_text",
    "situation_tracks",
    "speed_samples",
    "speed_track",
    "tick_reading",
]

Position = tuple[str | None, int]
"""``(sector, proximity)`` of the mate at one step; ``(None, 0)`` out of view."""
Track = tuple[Position, ...]


@record
class TickContext:
    """What a window reads besides the mate's positions, constant over one control tick (spec/SEMANTICS.md,
    *Per-tick channels* and *Carried state*): the range-rate level read at the tick's start (None: none,
    the mate was out of view at this tick's start or the last one's), the vehicle's own wheel-speed levels,
    and the potential each carried neuron starts the window with (``circuit.neurons`` order)."""

    rate: str | None = None
    left: int = 0
    right: int = 0
    carried: tuple[int, ...] = ()


def carried_neurons(circuit: Circuit) -> tuple[str, ...]:
    """The ids of the carried neurons, in ``circuit.neurons`` order."""
    return tuple(n.id for n in circuit.neurons if n.carry is not None)


def reads_context(circuit: Circuit) -> bool:
    """Whether the circuit reads anything of the tick's context: a rate or wheel sensor, a carried neuron.
    A circuit that does not is checked over tracks alone, exactly as before the per-tick channels."""
    return any(s.per_tick for s in circuit.sensors) or any(n.carry is not None for n in circuit.neurons)


def needs_tick_context(vehicle: Vehicle) -> bool:
    """Whether the spec's window claims involve the tick's context: its circuit reads it
    (:func:`reads_context`) or an intent names the range rate (``looming``)."""
    return reads_context(vehicle.circuit) or any(i.looming is not None for i in vehicle.intents)


def initial_potentials(circuit: Circuit, context: TickContext | None) -> dict[str, int]:
    """``v(0)`` of the carried neurons under ``context`` (empty for None or nothing carried)."""
    if context is None or not context.carried:
        return {}
    return dict(zip(carried_neurons(circuit), context.carried))


def tick_contexts(stimulus: Stimulus, circuit: Circuit, in_view_at_start: bool,
                  carried: Sequence[tuple[int, ...]] = ((),)) -> tuple[TickContext, ...]:
    """Every context a window can have, over the channels the circuit reads (others stay at rest): a rate
    level only when the mate is in view at step 1, every pair of wheel levels, every carried state given."""
    kinds = {s.kind for s in circuit.sensors}
    rates: list[str | None] = [None]
    if SensorKind.RATE in kinds and in_view_at_start:
        rates += list(stimulus.rates)
    wheels = [0]
    if SensorKind.WHEEL in kinds and stimulus.wheels is not None:
        wheels = list(range(stimulus.wheels[0], stimulus.wheels[1] + 1))
    sides = {s.wheel[0] for s in circuit.sensors if s.wheel is not None}
    lefts = wheels if "left" in sides else [0]
    rights = wheels if "right" in sides else [0]
    return tuple(TickContext(rate, left, right, tuple(state))
                 for state in carried for rate in rates for left in lefts for right in rights)


def context_text(context: TickContext | None) -> str:
    """A context as a reader sees it: ``rate approaching, wheels +1/-1, carried M=2``."""
    if context is None:
        return "at rest"
    parts = [f"rate {context.rate}" if context.rate is not None else "no range rate",
             f"wheels {context.left:+d}/{context.right:+d}"]
    if context.carried:
        parts.append("carried " + " ".join(str(v) for v in context.carried))
    return ", ".join(parts)


def positions(stimulus: Stimulus) -> list[Position]:
    """Every mate position at one step the stimulus model allows, in the enumeration order: out of view,
    then each sector in listing order at levels ``1..max_intensity`` (as :mod:`verifier.smt.domain`)."""
    return [(None, 0)] + [(s, level) for s in stimulus.sectors for level in range(1, stimulus.max_intensity + 1)]


def sector_order(stimulus: Stimulus, horizontal: Horizontal) -> tuple[str, ...]:
    """The sectors in the order the mate sweeps them.

    ``stimulus.sectors`` is listed right to left, so a right-to-left motion visits
    it in that order and a left-to-right motion in reverse.
    """
    if horizontal is Horizontal.RIGHT_TO_LEFT:
        return stimulus.sectors
    return tuple(reversed(stimulus.sectors))


def mate_track(stimulus: Stimulus, motion: Motion) -> Track:
    """The mate's position at each step ``1..stimulus.window`` for ``motion``.

    Step ``k <= len(sectors)`` of the sweep is ``(sector_order[k-1], levels[k-1])``
    with ``levels = stimulus.levels(motion.depth)``; later steps are ``(None, 0)``.
    Raises :class:`ValueError` if the levels are not one per sector or outside
    ``0..stimulus.max_intensity``, and :class:`KeyError` if the depth has no levels.
    """
    order = sector_order(stimulus, motion.horizontal)
    levels = stimulus.levels(motion.depth)
    if len(levels) != len(order):
        raise ValueError(
            f"stimulus {stimulus.id}: {len(levels)} proximity levels for {motion.depth.value}, expected one per sector ({len(order)})"
        )
    for level in levels:
        if not 0 <= level <= stimulus.max_intensity:
            raise ValueError(f"stimulus {stimulus.id}: proximity level {level} outside 0..{stimulus.max_intensity}")
    return tuple((order[k], levels[k]) if k < len(order) else (None, 0) for k in range(stimulus.window))


def sensor_inputs(stimulus: Stimulus, circuit: Circuit, track: Sequence[Position],
                  context: TickContext | None = None) -> dict[str, tuple[int, ...]]:
    """The value of every sensor of ``circuit`` at each step of ``track``.

    A bearing sensor watching sector ``S`` reads the proximity when the mate is in
    ``S`` and 0 otherwise; a range sensor reads the proximity whenever the mate is
    in view and 0 otherwise. The per-tick sensors read ``context`` (None: at rest)
    at step 1 and are silent after: a rate sensor reads 1 when the tick's range-rate
    level is its own, a wheel sensor the forward (``max(0, level)``) or backward
    (``max(0, -level)``) part of its wheel's level. Raises :class:`ValueError` for a sector that is not
    one of ``stimulus.sectors`` (in the track or on a bearing sensor) and for a
    proximity outside ``0..stimulus.max_intensity`` (which would leave the input
    domain of :mod:`verifier.smt.domain`).
    """
    sectors = set(stimulus.sectors)
    for step, (sector, proximity) in enumerate(track, start=1):
        if sector is not None and sector not in sectors:
            raise ValueError(f"track step {step}: unknown sector {sector!r}")
        if not 0 <= proximity <= stimulus.max_intensity:
            raise ValueError(f"track step {step}: proximity {proximity} outside 0..{stimulus.max_intensity}")
    result: dict[str, tuple[int, ...]] = {}
    for sensor in circuit.sensors:
        if sensor.kind is SensorKind.BEARING:
            if sensor.sector not in sectors:
                raise ValueError(f"bearing sensor {sensor.id}: sector {sensor.sector!r} is not a stimulus sector")
            watched = sensor.sector
            result[sensor.id] = tuple(p if s == watched else 0 for s, p in track)
        elif sensor.kind is SensorKind.RANGE:
            result[sensor.id] = tuple(p if s is not None else 0 for s, p in track)
        else:
            result[sensor.id] = tuple(tick_reading(sensor, context) if t == 0 else 0 for t in range(len(track)))
    if context is not None and context.rate is not None:
        if context.rate not in stimulus.rates:
            raise ValueError(f"range-rate level {context.rate!r} is not one of stimulus {stimulus.id}'s")
        if not track or track[0][0] is None:
            raise ValueError("a range-rate level is read only when the mate is in view at step 1")
    return result


def tick_reading(sensor: Sensor, context: TickContext | None) -> int:
    """A per-tick sensor's reading at step 1 under ``context`` (None: at rest; :func:`sensor_inputs`)."""
    if context is None:
        return 0
    if sensor.kind is SensorKind.RATE:
        return 1 if context.rate is not None and context.rate == sensor.rate_level else 0
    assert sensor.wheel is not None
    side, direction = sensor.wheel
    level = context.left if side == "left" else context.right
    return max(0, level) if direction == "forward" else max(0, -level)


def scenario_inputs(stimulus: Stimulus, circuit: Circuit, motion: Motion) -> dict[str, tuple[int, ...]]:
    """Sensor inputs of the scenario ``motion``: ``sensor_inputs(mate_track(...))``."""
    return sensor_inputs(stimulus, circuit, mate_track(stimulus, motion))


def _trend(levels: Sequence[int]) -> Depth | None:
    pairs = list(zip(levels, levels[1:]))
    if all(a < b for a, b in pairs):
        return Depth.APPROACHING
    if all(a == b for a, b in pairs):
        return Depth.STRAIGHT
    if all(a > b for a, b in pairs):
        return Depth.DISTANCING
    return None


def classify_track(stimulus: Stimulus, track: Sequence[Position]) -> Motion | None:
    """The motion class of a *clearly classified* window, else None.

    A track ``(p_1..p_W)`` is clearly of class ``(horizontal, depth)`` when

    1. the mate is in view at steps ``1..n`` (``n`` = number of sectors) and visits the
       sectors in the sweep order of ``horizontal`` (:func:`sector_order`), one sector per
       step, each exactly once, starting at step 1;
    2. it is out of view at steps ``n+1..W``;
    3. its proximity levels ``l_1..l_n`` (each in ``1..max_intensity``) follow the trend of
       ``depth``: strictly increasing for approaching, constant for straight, strictly
       decreasing for distancing.

    A scenario's own track (:func:`mate_track`) is one of its class's tracks; the others
    are the same crossing at the other distances the class allows.  The ``perception``
    obligation proves the intended action on every one; ``bvverify fuzz`` checks the same
    definition on geometric runs.
    """
    n = len(stimulus.sectors)
    if len(track) != stimulus.window or n < 1 or any(sector is not None for sector, _ in track[n:]):
        return None
    sectors = tuple(sector for sector, _ in track[:n])
    levels = [level for _, level in track[:n]]
    if any(not 1 <= level <= stimulus.max_intensity for level in levels):
        return None
    for horizontal in (Horizontal.RIGHT_TO_LEFT, Horizontal.LEFT_TO_RIGHT):
        if sectors == sector_order(stimulus, horizontal):
            depth = _trend(levels)
            return Motion(horizontal, depth) if depth is not None else None
    return None


def class_tracks(stimulus: Stimulus, motion: Motion) -> tuple[Track, ...]:
    """Every clearly classified track of class ``motion`` (:func:`classify_track`), in
    lexicographic order of the proximity levels."""
    order = sector_order(stimulus, motion.horizontal)
    result = []
    for levels in itertools.product(range(1, stimulus.max_intensity + 1), repeat=len(order)):
        if _trend(levels) is motion.depth:
            result.append(tuple((order[k], levels[k]) if k < len(order) else (None, 0)
                                for k in range(stimulus.window)))
    return tuple(result)


def speed_track(stimulus: Stimulus, motion: Motion, speed: Fraction) -> Track:
    """The mate of class ``motion`` crossing the sectors at ``speed`` sectors per step (spec/SEMANTICS.md,
    *Mate speed*): at step ``k`` it is at sweep position ``p = floor((k - 1) * speed)``, in the ``p``-th
    sector of the sweep order at that sector's proximity level while ``p < len(sectors)``, and out of
    view after.  Speed 1 is :func:`mate_track`; a slower mate dwells, a faster one skips sectors."""
    order = sector_order(stimulus, motion.horizontal)
    levels = stimulus.levels(motion.depth)
    track: list[Position] = []
    for k in range(stimulus.window):
        position = math.floor(k * speed)
        track.append((order[position], levels[position]) if position < len(order) else (None, 0))
    return tuple(track)


def speed_samples(stimulus: Stimulus, low: Fraction, high: Fraction) -> tuple[tuple[Fraction, Fraction], ...]:
    """Every distinct :func:`speed_track` over ``[low, high]``, as ``(first speed, last speed)`` intervals
    with one representative each (the first): the track changes only where some ``(k - 1) * speed``
    crosses an integer, at the speeds ``j / (k - 1)``, and is constant (floor is right-continuous) from
    one such speed up to the next, excluded; the last interval is ``high`` alone.  Checking each
    interval's first speed therefore covers every speed of the range."""
    breaks = {low, high}
    sectors = len(stimulus.sectors)
    for k in range(1, stimulus.window):
        # only positions 1..len(sectors) matter: past the last sector the mate is out of view either way
        for j in range(max(1, math.ceil(low * k)), min(sectors, math.floor(high * k)) + 1):
            speed = Fraction(j, k)
            if low <= speed <= high:
                breaks.add(speed)
    points = sorted(breaks)
    return tuple((start, points[i + 1] if i + 1 < len(points) else high) for i, start in enumerate(points))


def situation_text(track: Sequence[Position]) -> str:
    """A track in the notation of a situation's window: ``C3`` in view, ``_`` out of view."""
    return track_text(track)


def situation_size(stimulus: Stimulus, situation: Situation) -> int:
    """How many windows :func:`situation_tracks` gives, without enumerating them."""
    return stimulus.max_intensity ** sum(1 for step in situation.steps if step.sector is not None and step.level is None)


def situation_tracks(stimulus: Stimulus, situation: Situation) -> tuple[Track, ...]:
    """Every track a situation's window stands for: a step ``_`` is ``(None, 0)``, a step ``S3``
    is ``(S, 3)``, and a bare sector ``S`` is ``(S, l)`` for every ``l`` in ``1..max_intensity``;
    in lexicographic order of the levels filled in."""
    choices = [[(None, 0)] if step.sector is None
               else [(step.sector, step.level)] if step.level is not None
               else [(step.sector, level) for level in range(1, stimulus.max_intensity + 1)]
               for step in situation.steps]
    return tuple(tuple(track) for track in itertools.product(*choices))
