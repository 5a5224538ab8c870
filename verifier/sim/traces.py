"""A closed-loop violation's run, tick by tick, as a trace (``check --trace-dir``, SARIF ``codeFlows``).

A ``behaviour`` obligation is violated on one of the spec's ``simulate`` motions
(:class:`verifier.counterexamples.ContractFailure` names it).  The closed loop is deterministic, so the
run is simulated again from the same files, body and tick ``check`` used, and written as

* CSV, one row per control tick: the time, the poses, the distance at the tick's start and the closest
  approach within the tick (every sub-step, and the run's end on the last tick: what ``clearance`` is
  judged on), the window's readings (the track; with per-tick channels the range-rate level and the
  wheel levels), each neuron's spiking steps in the window (``2 4``: it spiked at steps 2 and 4), the
  outputs and the action;
* VCD, one time unit per tick: the mate's sector and level per window step (sector codes in the stimulus
  model's order), each output, each action, the wheel speeds, the distance, and each neuron's number of
  spikes in the window.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from verifier.counterexamples import ContractFailure
from verifier.model import Vehicle
from verifier.notation import output_vector, track_text
from verifier.records import record
from verifier.results import Obligation, Status
from verifier.concrete.semantics import Run, compile_circuit, run_circuit
from verifier.sim.contracts import Sample, samples
from verifier.sim.output import vcd_header
from verifier.sim.run import Controller, Trajectory, simulate_closed_loop
from verifier.sim.vehicle import Body
from verifier.concrete.stimulus import initial_potentials, sensor_inputs

__all__ = ["ClosedLoopTrace", "closed_loop_trace", "sarif_ticks", "trace_csv", "trace_vcd"]


@record
class ClosedLoopTrace:
    """The run a violated ``behaviour`` obligation failed on, with each tick's window replayed."""

    obligation: str
    motion: str
    mate_file: str
    trajectory: Trajectory
    windows: tuple[Run, ...]
    """Per tick, the circuit's run on the tick's window (its readings and the carried state it started with)."""
    closest: tuple[Sample, ...]
    """Per tick, the closest sub-step sample (the last tick's includes the run's end)."""
    neurons: tuple[str, ...]
    sectors: tuple[str, ...]


def closed_loop_trace(vehicle: Vehicle, obligation: Obligation, body: Body | None = None) -> ClosedLoopTrace | None:
    """The run of a violated ``behaviour`` obligation (None for any other, or when its motion is not one of
    the spec's ``simulate`` files), simulated as ``check`` simulated it."""
    cex = obligation.counterexample
    if obligation.status is not Status.VIOLATED or not isinstance(cex, ContractFailure) or vehicle.stimulus is None:
        return None
    from verifier.sim.behaviour import loaded_body, loaded_mate

    for mate_file, _ in vehicle.simulations:
        mate_path = loaded_mate(vehicle, mate_file)
        if mate_path.name == cex.motion:
            break
    else:
        return None
    the_body = body or loaded_body(vehicle)
    controller = Controller(vehicle)
    trajectory = simulate_closed_loop(vehicle, the_body, mate_path, mate_path.duration, the_body.control_tick,
                                      controller=controller)
    compiled = compile_circuit(vehicle.circuit)
    windows = tuple(run_circuit(compiled, sensor_inputs(vehicle.stimulus, vehicle.circuit, tick.track, tick.context),
                             vehicle.stimulus.window, initial_potentials(vehicle.circuit, tick.context))
                    for tick in trajectory.ticks)
    run_samples = samples(trajectory, mate_path, the_body.axle_length)
    window, last = trajectory.window, len(trajectory.ticks) - 1
    per_tick = [min(run_samples[n * window:(n + 1) * window + (1 if n == last else 0)],  # the last: and the end
                    key=lambda s: (s.distance, s.time)) for n in range(len(trajectory.ticks))]
    return ClosedLoopTrace(obligation.id, cex.motion, str(mate_file), trajectory, windows, tuple(per_tick),
                           tuple(n.id for n in vehicle.circuit.neurons), tuple(vehicle.stimulus.sectors))


def _f(value: float) -> str:
    return f"{value:.6f}"


def _distance(trace: ClosedLoopTrace, n: int) -> float:
    tick = trace.trajectory.ticks[n]
    return math.hypot(tick.mate[0] - tick.pose[0], tick.mate[1] - tick.pose[1])


def _steps(spikes: Sequence[bool]) -> str:
    return " ".join(str(k) for k, fired in enumerate(spikes, start=1) if fired)


def trace_csv(trace: ClosedLoopTrace) -> str:
    """One row per control tick (module docstring)."""
    contextual = any(tick.context is not None for tick in trace.trajectory.ticks)
    header = ["tick", "time", "x", "y", "mate_x", "mate_y", "distance", "closest", "closest_time", "track",
              *(("rate", "left_level", "right_level") if contextual else ()),
              *(f"spikes:{name}" for name in trace.neurons), "outputs", "action"]
    lines = [",".join(header)]
    for n, (tick, window, closest) in enumerate(zip(trace.trajectory.ticks, trace.windows, trace.closest)):
        context = tick.context
        channels = ((context.rate or "", str(context.left), str(context.right)) if context is not None
                    else ("", "", "")) if contextual else ()
        lines.append(",".join((str(n), _f(tick.time), _f(tick.pose[0]), _f(tick.pose[1]), _f(tick.mate[0]),
                               _f(tick.mate[1]), _f(_distance(trace, n)), _f(closest.distance), _f(closest.time),
                               track_text(tick.track), *channels,
                               *(_steps(window.spikes[name]) for name in trace.neurons),
                               output_vector(tick.outputs), f'"{tick.action}"')))
    return "\n".join(lines) + "\n"


def trace_vcd(trace: ClosedLoopTrace, spec: str) -> str:
    """One time unit per control tick (module docstring); no date, so the same run gives the same bytes."""
    trajectory = trace.trajectory
    code = {name: k for k, name in enumerate(trace.sectors, start=1)}
    actions = sorted({tick.action for tick in trajectory.ticks})
    signals = ([("mate", f"sector{k + 1}", 8) for k in range(trajectory.window)]
               + [("mate", f"level{k + 1}", 8) for k in range(trajectory.window)]
               + [("mate", "distance", 0), ("mate", "closest", 0)]
               + [("spikes", name, 8) for name in trace.neurons]
               + [("output", name, 1) for name in trajectory.output_names]
               + [("action", a.strip("()").replace(",", ""), 1) for a in actions]
               + [("wheel", "left", 0), ("wheel", "right", 0)])
    legend = ", ".join(f"{k}={name}" for name, k in code.items())
    lines, ids = vcd_header(f"bvverify counterexample {trace.obligation} of {spec} on the simulated motion "
                            f"{trace.mate_file}; one time unit is one control tick of {trajectory.dt:g} s; sector codes "
                            f"0=out of view, {legend} (the stimulus model's listing order); spikes: how many times the "
                            f"neuron spiked in the tick's window", "closed_loop", signals)
    for n, (tick, window, closest) in enumerate(zip(trajectory.ticks, trace.windows, trace.closest)):
        lines.append(f"#{n}")
        values = [f"b{code.get(s, 0) if s is not None else 0:b}" for s, _ in tick.track]
        values += [f"b{level:b}" for _, level in tick.track]
        values += [f"r{_f(_distance(trace, n))}", f"r{_f(closest.distance)}"]
        values += [f"b{sum(window.spikes[name]):b}" for name in trace.neurons]
        values += ["1" if o else "0" for o in tick.outputs]
        values += ["1" if tick.action == a else "0" for a in actions]
        values += [f"r{_f(tick.left)}", f"r{_f(tick.right)}"]
        lines += [f"{value}{ident}" if len(value) == 1 else f"{value} {ident}" for value, ident in zip(values, ids)]
    lines.append(f"#{len(trajectory.ticks)}")
    return "\n".join(lines) + "\n"


def sarif_ticks(trace: ClosedLoopTrace, location: dict[str, object]) -> dict[str, object]:
    """A SARIF ``codeFlow``: one thread-flow location per control tick (at the contract's line)."""
    flow = []
    for n, (tick, closest) in enumerate(zip(trace.trajectory.ticks, trace.closest)):
        rate = f", range rate {tick.context.rate}" if tick.context is not None and tick.context.rate else ""
        flow.append({"location": {**location, "message": {"text": (
            f"t = {tick.time:g} s: mate {track_text(tick.track)}{rate}; distance {_distance(trace, n):.3f} m "
            f"(closest in the tick {closest.distance:.3f} m); outputs {output_vector(tick.outputs)}; "
            f"action {tick.action}")}}, "state": {"tick": {"text": str(n)}}})
    return {"message": {"text": f"the closed loop on {trace.mate_file}, tick by tick"},
            "threadFlows": [{"locations": flow}]}
