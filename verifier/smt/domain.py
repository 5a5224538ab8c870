"""The input domain: every sensor input the stimulus model can produce, as z3 constraints.

At each step the mate is out of view or in exactly one sector, at a proximity
level ``1..max_intensity``; the sensors read it as
:func:`verifier.concrete.stimulus.sensor_inputs` does. Steps are independent: the domain
contains every track, not only the sweeps of :func:`verifier.concrete.stimulus.mate_track`
(those are a subset), so a property proved over the domain holds for any mate
path the simulation can produce.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import z3

from verifier.model import Circuit, Sensor, SensorKind, Stimulus
from verifier.smt.encode import step_name
from verifier.concrete.stimulus import TickContext, Track

__all__ = ["ContextVars", "MateVars", "carried_vars", "context_vars", "decode_context", "decode_track", "rate_bounds",
           "domain_constraints", "domain_steps", "sector_codes"]

MATE_SECTOR = "mate!sector"
MATE_PROXIMITY = "mate!proximity"
TICK_RATE = "tick!rate"
TICK_LEFT = "tick!left"
TICK_RIGHT = "tick!right"
CARRIED = "carry!"


@dataclass(frozen=True)
class ContextVars:
    """The tick's context (:class:`verifier.concrete.stimulus.TickContext`) as z3 variables: ``rate`` is 0 for no
    reading, else ``k`` for ``stimulus.rates[k-1]``; ``left`` and ``right`` are the wheel levels."""

    rate: z3.ArithRef
    left: z3.ArithRef
    right: z3.ArithRef


def context_vars(ctx: z3.Context, prefix: str = "") -> ContextVars:
    """The context variables (the same terms on every call with the same ``prefix``)."""
    return ContextVars(z3.Int(prefix + TICK_RATE, ctx), z3.Int(prefix + TICK_LEFT, ctx), z3.Int(prefix + TICK_RIGHT, ctx))


def carried_vars(circuit: Circuit, ctx: z3.Context, prefix: str = "") -> dict[str, z3.ArithRef]:
    """``v(0)`` of each carried neuron as a variable (the same terms on every call with the same ``prefix``)."""
    return {n.id: z3.Int(prefix + CARRIED + n.id, ctx) for n in circuit.neurons if n.carry is not None}


@dataclass(frozen=True)
class MateVars:
    """The mate's position at one step.

    ``sector`` is 0 when out of view, else ``k`` for ``stimulus.sectors[k-1]``
    (1-based, in the right-to-left listing order); ``proximity`` is in
    ``1..max_intensity`` and means nothing when out of view.
    """

    sector: z3.ArithRef
    proximity: z3.ArithRef


def sector_codes(stimulus: Stimulus) -> dict[str, int]:
    """The value of :attr:`MateVars.sector` for each stimulus sector (0 is out of view)."""
    return {sector: k for k, sector in enumerate(stimulus.sectors, start=1)}


def domain_constraints(
    stimulus: Stimulus,
    circuit: Circuit,
    inputs: Mapping[tuple[str, int], z3.ArithRef | int],
    ctx: z3.Context,
    prefix: str = "",
) -> tuple[list[z3.BoolRef], dict[int, MateVars]]:
    """Constraints saying ``inputs`` is a reading of some mate position at every step.

    ``inputs`` maps ``(sensor, t)`` to a term (typically :func:`symbolic_inputs`),
    for every sensor of ``circuit`` and every step ``1..T``, ``T`` the largest
    step present. Per step ``t`` there are fresh variables ``sector_t`` in
    ``0..len(sectors)`` and ``p_t`` in ``1..max_intensity`` (named with
    :func:`step_name` and ``prefix``), and each bearing sensor input equals
    ``If(sector_t == index of its sector, p_t, 0)`` and each range sensor input
    ``If(sector_t != 0, p_t, 0)``. Returns the constraints and ``{t: MateVars}``.
    Raises :class:`ValueError` for a missing input, a bearing sensor without a
    stimulus sector, duplicate stimulus sectors, or ``max_intensity < 1``.
    """
    steps, mate = domain_steps(stimulus, circuit, inputs, ctx, prefix)
    return [c for step in steps for c in step], mate


def domain_steps(
    stimulus: Stimulus,
    circuit: Circuit,
    inputs: Mapping[tuple[str, int], z3.ArithRef | int],
    ctx: z3.Context,
    prefix: str = "",
) -> tuple[list[list[z3.BoolRef]], dict[int, MateVars]]:
    """:func:`domain_constraints` step by step: element ``t - 1`` of the list holds the constraints of
    step ``t`` (the flat list is their concatenation), so that the first ``n`` of them are the domain of
    the window's first ``n`` steps."""
    if len(set(stimulus.sectors)) != len(stimulus.sectors):
        raise ValueError(f"stimulus {stimulus.id}: duplicate sector")
    if stimulus.max_intensity < 1:
        raise ValueError(f"stimulus {stimulus.id}: max_intensity must be >= 1")
    index = sector_codes(stimulus)
    for sensor in circuit.sensors:
        if sensor.kind is SensorKind.BEARING and sensor.sector not in index:
            raise ValueError(f"bearing sensor {sensor.id}: sector {sensor.sector!r} is not a stimulus sector")
    window = max((t for _, t in inputs), default=0)
    for sensor in circuit.sensors:
        for t in range(1, window + 1):
            if (sensor.id, t) not in inputs:
                raise ValueError(f"no input for sensor {sensor.id} at step {t}")

    zero = z3.IntVal(0, ctx)
    steps: list[list[z3.BoolRef]] = []
    mate: dict[int, MateVars] = {}
    tick = context_vars(ctx, prefix)
    for t in range(1, window + 1):
        sector = z3.Int(step_name(MATE_SECTOR, t, prefix), ctx)
        proximity = z3.Int(step_name(MATE_PROXIMITY, t, prefix), ctx)
        mate[t] = MateVars(sector, proximity)
        constraints: list[z3.BoolRef] = [
            sector >= zero,
            sector <= z3.IntVal(len(stimulus.sectors), ctx),
            proximity >= z3.IntVal(1, ctx),
            proximity <= z3.IntVal(stimulus.max_intensity, ctx),
        ]
        if t == 1:
            constraints += _context_constraints(stimulus, circuit, tick, sector, ctx)
        for sensor in circuit.sensors:
            value = inputs[(sensor.id, t)]
            term = z3.IntVal(value, ctx) if isinstance(value, int) else value
            if sensor.per_tick:
                constraints.append(term == (_tick_reading(stimulus, sensor, tick, ctx) if t == 1 else zero))
                continue
            if sensor.kind is SensorKind.BEARING:
                seen = sector == z3.IntVal(index[sensor.sector], ctx)  # type: ignore[index]
            else:
                seen = sector != zero
            constraints.append(term == z3.If(seen, proximity, zero))
        steps.append(constraints)
    return steps, mate


def _context_constraints(stimulus: Stimulus, circuit: Circuit, tick: ContextVars, sector: z3.ArithRef,
                         ctx: z3.Context) -> list[z3.BoolRef]:
    """The context's range (only the channels the circuit reads; :func:`verifier.concrete.stimulus.tick_contexts`):
    no rate reading unless the mate is in view at step 1, wheel levels within the stimulus model's."""
    result = rate_bounds(stimulus, sector, ctx, tick)  # intents may name the rate where no sensor reads it
    sides = {s.wheel[0] for s in circuit.sensors if s.wheel is not None}
    for side, var in (("left", tick.left), ("right", tick.right)):
        if side in sides and stimulus.wheels is not None:
            result += [var >= z3.IntVal(stimulus.wheels[0], ctx), var <= z3.IntVal(stimulus.wheels[1], ctx)]
    return result


def rate_bounds(stimulus: Stimulus, first_sector: z3.ArithRef, ctx: z3.Context,
                tick: ContextVars | None = None) -> list[z3.BoolRef]:
    """The range of the tick's range-rate reading (``tick``'s, default :func:`context_vars`'): none, or one
    of the stimulus model's levels when the mate is in view at step 1 (``first_sector`` != 0); nothing when
    the model declares no levels."""
    if not stimulus.rates:
        return []
    rate = (tick or context_vars(ctx)).rate
    zero = z3.IntVal(0, ctx)
    return [rate >= zero, rate <= z3.IntVal(len(stimulus.rates), ctx), z3.Implies(first_sector == zero, rate == zero)]


def _tick_reading(stimulus: Stimulus, sensor: Sensor, tick: ContextVars, ctx: z3.Context) -> z3.ArithRef:
    """A per-tick sensor's reading at step 1, as :func:`verifier.concrete.stimulus.sensor_inputs` gives it."""
    zero, one = z3.IntVal(0, ctx), z3.IntVal(1, ctx)
    if sensor.kind is SensorKind.RATE:
        if sensor.rate_level not in stimulus.rates:
            raise ValueError(f"rate sensor {sensor.id}: level {sensor.rate_level!r} is not a stimulus rate level")
        code = z3.IntVal(stimulus.rates.index(sensor.rate_level) + 1, ctx)  # type: ignore[arg-type]
        reading: z3.ArithRef = z3.If(tick.rate == code, one, zero)
        return reading
    assert sensor.wheel is not None
    side, direction = sensor.wheel
    level = tick.left if side == "left" else tick.right
    if direction == "forward":
        forward: z3.ArithRef = z3.If(level > zero, level, zero)
        return forward
    backward: z3.ArithRef = z3.If(level < zero, -level, zero)
    return backward


def decode_context(stimulus: Stimulus, circuit: Circuit, model: z3.ModelRef, ctx: z3.Context,
                   prefix: str = "") -> TickContext:
    """The tick context of a z3 ``model``: the range-rate reading whenever the stimulus model declares levels
    (an intent may name it), the wheel levels the circuit reads (others at rest), the carried potentials."""
    tick = context_vars(ctx, prefix)

    def value(term: z3.ArithRef) -> int:
        return int(model.eval(term, model_completion=True).as_long())

    rate = value(tick.rate) if stimulus.rates else 0
    sides = {s.wheel[0] for s in circuit.sensors if s.wheel is not None}
    carried = tuple(value(v) for v in carried_vars(circuit, ctx, prefix).values())
    return TickContext(stimulus.rates[rate - 1] if rate else None,
                       value(tick.left) if "left" in sides else 0, value(tick.right) if "right" in sides else 0, carried)


def decode_track(stimulus: Stimulus, model: z3.ModelRef, mate: Mapping[int, MateVars]) -> Track:
    """The mate positions of a z3 ``model``, in :func:`verifier.concrete.stimulus.mate_track` form.

    Feeding the result to :func:`verifier.concrete.stimulus.sensor_inputs` reproduces the
    model's sensor inputs.
    """
    track: list[tuple[str | None, int]] = []
    for t in sorted(mate):
        sector = model.eval(mate[t].sector, model_completion=True).as_long()
        if sector == 0:
            track.append((None, 0))
        else:
            proximity = model.eval(mate[t].proximity, model_completion=True).as_long()
            track.append((stimulus.sectors[sector - 1], int(proximity)))
    return tuple(track)
