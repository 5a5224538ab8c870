"""The input domain: every sensor input the stimulus model can produce, as z3 constraints.

At each step the mate is out of view or in exactly one sector, at a proximity
level ``1..max_intensity``; the sensors read it as
:func:`verifier.stimulus.sensor_inputs` does. Steps are independent: the domain
contains every track, not only the sweeps of :func:`verifier.stimulus.mate_track`
(those are a subset), so a property proved over the domain holds for any mate
path the simulation can produce.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import z3

from verifier.model import Circuit, SensorKind, Stimulus
from verifier.smt.encode import step_name
from verifier.stimulus import Track

__all__ = ["MateVars", "decode_track", "domain_constraints", "domain_steps", "sector_codes"]

MATE_SECTOR = "mate!sector"
MATE_PROXIMITY = "mate!proximity"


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
        for sensor in circuit.sensors:
            value = inputs[(sensor.id, t)]
            term = z3.IntVal(value, ctx) if isinstance(value, int) else value
            if sensor.kind is SensorKind.BEARING:
                seen = sector == z3.IntVal(index[sensor.sector], ctx)  # type: ignore[index]
            else:
                seen = sector != zero
            constraints.append(term == z3.If(seen, proximity, zero))
        steps.append(constraints)
    return steps, mate


def decode_track(stimulus: Stimulus, model: z3.ModelRef, mate: Mapping[int, MateVars]) -> Track:
    """The mate positions of a z3 ``model``, in :func:`verifier.stimulus.mate_track` form.

    Feeding the result to :func:`verifier.stimulus.sensor_inputs` reproduces the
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
