"""The closed loop: perception -> circuit -> wheel logic -> wheel speeds -> kinematics.

Per control tick ``n`` (``t_n = n dt``; ``W = stimulus.window``):

1. the vehicle runs the whole tick at the wheel speeds ``(left_n, right_n)`` (the
   pose advances by the exact arc, :func:`verifier.sim.vehicle.advance`);
2. meanwhile the circuit's window is sampled: the mate at ``t_n + (k-1) dt/W``,
   ``k = 1..W``, seen from the pose at ``t_n`` (:mod:`verifier.sim.perception`), gives a
   track -> :func:`verifier.concrete.stimulus.sensor_inputs` -> :func:`verifier.concrete.semantics.run_circuit`
   -> :func:`verifier.concrete.semantics.output_values` -> :func:`verifier.concrete.logic.select`.  A body with
   ``window_steps = ticks`` reads the mate once per tick instead, at ``t_n`` from the pose at
   ``t_n``, and the window is the last ``W`` readings (out of view before the start): the
   circuit still runs one window from rest per tick, over the last ``W`` ticks;
3. at the end of the tick the selected wheel action sets the speeds of tick ``n + 1``
   (one tick of latency: the controller is causal).

Rule when the logic does not give exactly one action: if several cases are selected
(``ambiguous``, e.g. outputs 1001 under the published equation (1)) or none (``none``,
no ``otherwise``), the wheel speeds are **kept unchanged** for the next tick.  The tick
records ``ambiguous``/``none`` and every selected action; :func:`metrics` counts them.

The circuit is compiled once, and the decision for a track (a pure function of it) is
memoised: there are at most ``(1 + sectors * levels) ** W`` tracks.
"""

from __future__ import annotations

import math
from array import array
from collections.abc import Callable, Iterator, Sequence
from typing import Any, overload

from verifier.concrete.logic import output_map, select
from verifier.model import Vehicle, WheelAction
from verifier.concrete.semantics import compile_circuit, output_values, run_circuit
from verifier.sim.mate import MatePath
from verifier.sim.perception import make_perception, perceive, sample_offsets
from verifier.errors import Diagnostic, SpecError
from verifier.model import Span, Stimulus
from verifier.concrete.semantics import carried_state
from verifier.sim.vehicle import Body, Pose, advance, apply_action, rate_level, wheel_level
from verifier.concrete.stimulus import Position, TickContext, initial_potentials, reads_context, sensor_inputs
from verifier.records import record

__all__ = ["AMBIGUOUS", "NONE", "HOLD_RULE", "Decision", "LoopState", "Tick", "TickRow", "TickRows", "Trajectory",
           "Controller", "FleeWitness", "metrics", "simulate_closed_loop", "tick_figures"]

AMBIGUOUS = "ambiguous"
NONE = "none"
HOLD_RULE = "several actions selected (ambiguous) or none selected: wheel speeds kept unchanged"


@record
class Decision:
    """What the circuit and the logic make of one window's track."""

    outputs: tuple[bool, ...]
    action: str
    """The wheel action as text, or ``ambiguous`` / ``none``."""
    candidates: tuple[str, ...]
    """Every action the logic selected (several when ambiguous)."""
    wheel: WheelAction | None
    """The action applied, or None (speeds kept)."""
    carried: tuple[int, ...] = ()
    """What the window carries into the next tick (:func:`verifier.concrete.semantics.carried_state`)."""


@record
class Tick:
    """One control tick: the state at its start and what was decided during it."""

    time: float
    pose: Pose
    mate: Pose
    left: float
    right: float
    """Wheel speeds during this tick."""
    phase: str | None
    """The mate's phase at ``time``."""
    track: tuple[Position, ...]
    outputs: tuple[bool, ...]
    action: str
    candidates: tuple[str, ...]
    context: TickContext | None = None
    """What the window read besides the track (None: the circuit reads no per-tick channel)."""


@record
class LoopState:
    """Where a closed loop stands at the start of tick ``tick``: all it carries into that tick, so that a run can go
    on from there (:func:`simulate_closed_loop` with ``resume``) and give the very ticks a run from the start gives."""

    tick: int
    pose: Pose
    left: float
    right: float
    history: tuple[Position, ...]
    """The last ``W`` readings (``window_steps = ticks``)."""
    carried: tuple[int, ...]
    last_distance: float | None


@record
class Trajectory:
    vehicle: str
    body: str
    mate: str
    dt: float
    window: int
    output_names: tuple[str, ...]
    ticks: tuple[Tick, ...]
    end_time: float
    end_pose: Pose
    end_mate: Pose
    rule: str = HOLD_RULE
    state: LoopState | None = None
    """Where the loop stands at the end (what a resumed run starts from)."""


class Controller:
    """The spec's circuit and wheel logic as a memoised function of a track."""

    def __init__(self, vehicle: Vehicle):
        if vehicle.stimulus is None:
            from verifier.errors import Diagnostic, SpecError

            raise SpecError([Diagnostic(vehicle.span, "simulation needs a stimulus model (import one)")])
        self.vehicle = vehicle
        self.stimulus = vehicle.stimulus
        self.compiled = compile_circuit(vehicle.circuit)
        self.contextual = reads_context(vehicle.circuit)
        """Whether the circuit reads the tick's context (range rate, wheel levels, carried potentials)."""
        self.cache: dict[tuple[tuple[Position, ...], TickContext | None], Decision] = {}

    def decide(self, track: tuple[Position, ...], context: TickContext | None = None) -> Decision:
        key = (track, context)
        decision = self.cache.get(key)
        if decision is None:
            decision = self._decide(track, context)
            self.cache[key] = decision
        return decision

    def _decide(self, track: tuple[Position, ...], context: TickContext | None) -> Decision:
        compiled = self.compiled
        circuit = self.vehicle.circuit
        inputs = sensor_inputs(self.stimulus, circuit, track, context)
        run = run_circuit(compiled, inputs, self.stimulus.window, initial_potentials(circuit, context))
        outputs = output_values(compiled, run)
        carried = carried_state(compiled, run) if self.contextual else ()
        cases = select(self.vehicle.actuation, output_map(compiled.outputs, outputs))
        candidates = tuple(str(case.action) for case in cases)
        if len(cases) == 1:
            return Decision(outputs, candidates[0], candidates, cases[0].action, carried)
        return Decision(outputs, AMBIGUOUS if cases else NONE, candidates, None, carried)


_BACK = WheelAction("-", "-")


class FleeWitness:
    """The reference controller that decides whether a closed-loop failure is the design's.

    Same body, same sensors, same one-tick latency as the design; it backs off, ``(L-,R-)``,
    whenever the mate is in view at some step of the window and keeps its wheel speeds
    otherwise.  A claim that even this witness fails on a motion asks more of the body (its
    acceleration, its field of view) than any design can give, so the failure is reported
    as *beyond the body* rather than against the design (:mod:`verifier.sim.behaviour`,
    :mod:`verifier.fuzz.properties`).  It is one strategy, not the best of all, so this
    excuses somewhat more than strictly necessary; it never turns a failure into a pass.
    """

    def __init__(self, controller: Controller):
        self.stimulus = controller.stimulus
        self.compiled = controller.compiled
        off = (False,) * len(controller.compiled.outputs)
        self._back = Decision(off, str(_BACK), (str(_BACK),), _BACK)
        self._keep = Decision(off, NONE, (), None)

    def decide(self, track: tuple[Position, ...], context: TickContext | None = None) -> Decision:
        return self._back if any(sector is not None for sector, _ in track) else self._keep


_MATE_CHUNK_TICKS = 4096
"""Ticks whose mate samples are computed together (the same values however the run is cut)."""


def simulate_closed_loop(vehicle_spec: Vehicle, body: Body, mate_path: MatePath, duration: float, dt: float,
                         progress: Callable[[int, int], None] | None = None,
                         controller: Controller | FleeWitness | None = None,
                         resume: LoopState | None = None) -> Trajectory:
    """Simulate ``duration`` seconds in ticks of ``dt``; deterministic (no randomness, no clock).

    The number of ticks is ``ceil(duration / dt)`` (a duration within 1e-9 of a multiple of
    ``dt`` counts as that multiple).  ``progress(done, total)`` is called every 1000 ticks.
    ``resume``: go on from the state an earlier run of the same loop on a mate path that agrees with this one so
    far ended in (its ``state``); the trajectory then holds the ticks from ``resume.tick`` on, the same ticks a run
    from the start would give.
    """
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"dt must be a positive number of seconds, got {dt}")
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"duration must be a positive number of seconds, got {duration}")
    controller = controller or Controller(vehicle_spec)
    perception = make_perception(body, controller.stimulus)
    window = perception.window
    count = max(1, math.ceil(duration / dt - 1e-9))
    by_ticks = body.window_steps == "ticks"
    offsets = (0.0,) if by_ticks else sample_offsets(dt, window)
    decide = controller.decide
    pose: Pose = body.start
    left, right = body.initial_left, body.initial_right
    axle = body.axle_length
    ticks: list[Tick] = []
    append = ticks.append
    history: tuple[Position, ...] = ((None, 0),) * window  # window_steps = ticks: nothing seen before the start
    per_tick = len(offsets)
    contextual = isinstance(controller, Controller) and controller.contextual
    if contextual:
        _check_tick_channels(body, controller.stimulus, by_ticks)
    carried = tuple(0 for n in vehicle_spec.circuit.neurons if n.carry is not None)
    last_distance: float | None = None  # at the previous tick's start, when the mate was in view then
    begin = 0
    if resume is not None:
        begin, pose, left, right = resume.tick, resume.pose, resume.left, resume.right
        history, carried, last_distance = resume.history, resume.carried, resume.last_distance
    samples: list[Pose] = []
    phases: list[str | None] = []
    points: list[tuple[float, float]] = []
    tracks: dict[tuple[Position, ...], tuple[Position, ...]] = {}
    first = 0  # the first tick of the chunk the mate is sampled for: a long run holds one chunk's samples, not all
    for n in range(begin, count):
        t = n * dt
        if n % _MATE_CHUNK_TICKS == 0 or n == begin:
            first = n
            times = [k * dt + offset for k in range(n, min(count, n + _MATE_CHUNK_TICKS)) for offset in offsets]
            samples, phases = mate_path.samples(times)
            points = [(x, y) for x, y, _ in samples]
        base = (n - first) * per_tick
        if by_ticks:
            history = (*history[1:], perceive(perception, pose, *points[base]))
            track = history
        else:
            track = tuple(perceive(perception, pose, x, y) for x, y in points[base:base + window])
        track = tracks.setdefault(track, track)  # one tuple per distinct track, shared by the ticks that read it
        context = None
        if contextual:
            distance = math.hypot(points[base][0] - pose[0], points[base][1] - pose[1])
            in_view = track[0][0] is not None
            rate = None
            if in_view and last_distance is not None:
                rate = controller.stimulus.rates[rate_level(body, (distance - last_distance) / dt)]
            last_distance = distance if in_view else None
            context = TickContext(rate, wheel_level(body, left), wheel_level(body, right), carried)
            decision = decide(track, context)
            carried = decision.carried
        else:
            decision = decide(track)
        append(Tick(t, pose, samples[base], left, right, phases[base], track, decision.outputs,
                    decision.action, decision.candidates, context))
        pose = advance(pose, left, right, dt, axle)
        if decision.wheel is not None:
            left, right = apply_action(left, right, decision.wheel, body)
        if progress is not None and (n + 1) % 1000 == 0:
            progress(n + 1, count)
    end_time = max(count, begin) * dt
    if progress is not None:
        progress(count, count)
    return Trajectory(
        vehicle=vehicle_spec.name,
        body=body.file or body.name,
        mate=mate_path.file or mate_path.name,
        dt=dt,
        window=window,
        output_names=controller.compiled.outputs,
        ticks=tuple(ticks),
        end_time=end_time,
        end_pose=pose,
        end_mate=mate_path.pose_at(end_time),
        state=LoopState(max(count, begin), pose, left, right, history, carried, last_distance),
    )


def _check_tick_channels(body: Body, stimulus: Stimulus, by_ticks: bool) -> None:
    """A body fit for a circuit that reads the tick context: sub-step windows (the range rate is read at
    step 1, the tick's start), one range-rate edge fewer than the stimulus model's levels, and wheel
    levels the stimulus model covers.  Each problem is located at the body's line that sets it, or at the
    body file's first line when the key is left to its default."""
    problems = []
    if by_ticks:
        problems.append(Diagnostic(_body_line(body, "window_steps"), f"body {body.file or body.name}: window_steps = "
                                   "ticks with a circuit that reads the tick context (range rate, wheel levels, "
                                   "carried neurons)",
                                   ("per-tick channels are read at step 1, the tick's start: use window_steps = substeps",)))
    if stimulus.rates and len(body.rate_edges) != len(stimulus.rates) - 1:
        problems.append(Diagnostic(body.rate_edges_span or _body_line(body, "rate_edges"),
                                   f"body {body.file or body.name}: {len(body.rate_edges)} range-rate edges, but "
                                   f"stimulus {stimulus.id} has {len(stimulus.rates)} levels",
                                   (f"give rate_edges = {len(stimulus.rates) - 1} increasing speeds in m/s",)))
    if stimulus.wheels is not None:
        forward, backward = wheel_level(body, body.max_forward), -wheel_level(body, body.max_backward)
        low, high = stimulus.wheels
        if forward > high or backward < low:
            keys = (("max_forward",) if forward > high else ()) + (("max_backward",) if backward < low else ())
            problems.append(Diagnostic(_body_line(body, *keys, "max_speed", "speed_step"),
                                       f"body {body.file or body.name}: its wheels reach levels {backward} .. "
                                       f"{forward} (the wheel limits / speed_step), beyond stimulus {stimulus.id}'s "
                                       f"wheels {low} .. {high}"))
    if problems:
        raise SpecError(problems)


def _body_line(body: Body, *keys: str) -> Span | None:
    """Where the body sets the first of ``keys`` it sets, else its file's first line (None: a body of no file)."""
    for key in keys:
        span = body.value_span(key)
        if span is not None:
            return span
    return Span(body.file, 1, 1, 1, 1) if body.file else None


def _mean(values: Sequence[float]) -> float | None:
    return math.fsum(values) / len(values) if values else None


class TickRow:
    """The figures of one tick (:func:`tick_figures`), read as ``row["distance"]``: slotted, so that a run of
    a million ticks holds a third of the memory a dict per tick would."""

    __slots__ = ("time", "phase", "distance", "mate_radial_speed", "reference_radial_speed", "vehicle_radial_speed",
                 "range_rate", "vehicle_speed", "mate_speed", "action")

    def __init__(self, time: float, phase: str | None, distance: float, mate_radial_speed: float,
                 reference_radial_speed: float, vehicle_radial_speed: float, range_rate: float, vehicle_speed: float,
                 mate_speed: float, action: str):
        self.time, self.phase, self.distance = time, phase, distance
        self.mate_radial_speed, self.reference_radial_speed = mate_radial_speed, reference_radial_speed
        self.vehicle_radial_speed, self.range_rate = vehicle_radial_speed, range_rate
        self.vehicle_speed, self.mate_speed, self.action = vehicle_speed, mate_speed, action

    def __getitem__(self, key: str) -> Any:
        if key not in self.__slots__:
            raise KeyError(key)
        return getattr(self, key)

    def keys(self) -> tuple[str, ...]:
        return self.__slots__

    def as_dict(self) -> dict[str, Any]:
        return {key: getattr(self, key) for key in self.__slots__}


_FLOAT_FIGURES = ("distance", "mate_radial_speed", "reference_radial_speed", "vehicle_radial_speed",
                  "range_rate", "vehicle_speed", "mate_speed")


class TickRows(Sequence[TickRow]):
    """The :class:`TickRow` of every tick of a run, held in columns (8 bytes a number; the phase and the
    action are shared strings), a row made when one is asked for: a run at sim's own tick limit holds
    80 MB of them, not 300 MB of objects.  The times are the ticks' own (a list: the same objects).  A slice
    is a view, not a copy."""

    __slots__ = ("_times", "_floats", "_phases", "_actions", "_start", "_stop")

    def __init__(self, times: list[float], floats: tuple[array[float], ...], phases: list[str | None],
                 actions: list[str], start: int = 0, stop: int | None = None):
        self._times, self._floats, self._phases, self._actions = times, floats, phases, actions
        self._start = start
        self._stop = len(actions) if stop is None else stop

    def __len__(self) -> int:
        return self._stop - self._start

    @overload
    def __getitem__(self, index: int) -> TickRow: ...
    @overload
    def __getitem__(self, index: slice) -> TickRows: ...

    def __getitem__(self, index: int | slice) -> TickRow | TickRows:
        if isinstance(index, slice):
            start, stop, step = index.indices(len(self))
            if step != 1:
                raise ValueError("a slice of tick rows takes every row")
            return TickRows(self._times, self._floats, self._phases, self._actions, self._start + start,
                            self._start + max(start, stop))
        if index < 0:
            index += len(self)
        if not 0 <= index < len(self):
            raise IndexError(index)
        return self._row(self._start + index)

    def _row(self, at: int) -> TickRow:
        distance, mate_radial, reference_radial, vehicle_radial, range_rate, vehicle_speed, mate_speed = (
            column[at] for column in self._floats)
        return TickRow(self._times[at], self._phases[at], distance, mate_radial, reference_radial, vehicle_radial, range_rate,
                       vehicle_speed, mate_speed, self._actions[at])

    def __iter__(self) -> Iterator[TickRow]:
        for at in range(self._start, self._stop):
            yield self._row(at)

    def column(self, key: str) -> Sequence[Any]:
        """The values of figure ``key`` over these rows."""
        if key == "time":
            return self._times[self._start:self._stop]
        if key == "phase":
            return self._phases[self._start:self._stop]
        if key == "action":
            return self._actions[self._start:self._stop]
        return self._floats[_FLOAT_FIGURES.index(key)][self._start:self._stop]

    def where(self, keep: Sequence[bool]) -> TickRows:
        """The rows for which ``keep`` (one flag per row) is true, in order (a copy)."""
        chosen = [at for at, flag in zip(range(self._start, self._stop), keep) if flag]
        floats = tuple(array("d", (column[at] for at in chosen)) for column in self._floats)
        return TickRows([self._times[at] for at in chosen], floats, [self._phases[at] for at in chosen],
                        [self._actions[at] for at in chosen])


def tick_figures(trajectory: Trajectory, mate_path: MatePath) -> TickRows:
    """Per tick ``n`` (at ``t_n``), with vehicle position ``p``, mate position ``m``, distance
    ``d = |m - p|`` and unit vector ``e = (m - p) / d`` (vehicle -> mate):

    * ``mate_radial_speed = u_mate . e``: the mate's own velocity along the line
      (positive: the mate moves away from the vehicle; negative: it approaches);
    * ``reference_radial_speed = u_mate . e0``, with ``e0`` the unit vector from the run's start
      position (the first tick's pose, the body's start) to the mate: the same, read against where
      the vehicle started instead of where it is -- a figure of the mate's motion alone, which the
      contracts' episodes are cut by (:mod:`verifier.sim.contracts`);
    * ``vehicle_radial_speed = -u_vehicle . e`` with ``u_vehicle = (left + right)/2 *
      (cos h, sin h)``: positive when the vehicle moves away from the mate (escapes),
      negative when it moves toward it (follows);
    * ``range_rate = (d_{n+1} - d_n) / dt``: the measured change of distance over the tick
      (``d(distance)/dt``; to first order the sum of the two radial speeds);
    * ``vehicle_speed = |left + right| / 2`` and ``mate_speed = |u_mate|``.
    """
    ticks = trajectory.ticks
    dt = trajectory.dt
    floats = tuple(array("d") for _ in _FLOAT_FIGURES)
    appends = tuple(column.append for column in floats)
    times: list[float] = []
    phases: list[str | None] = []
    actions: list[str] = []
    x0, y0 = (ticks[0].pose[0], ticks[0].pose[1]) if ticks else (0.0, 0.0)
    for n, tick in enumerate(ticks):
        px, py, heading = tick.pose
        mx, my = tick.mate[0], tick.mate[1]
        dx, dy = mx - px, my - py
        distance = math.hypot(dx, dy)
        ex, ey = (dx / distance, dy / distance) if distance > 0 else (0.0, 0.0)
        ux, uy = mate_path.velocity_at(tick.time)
        rx, ry = mx - x0, my - y0
        reach = math.hypot(rx, ry)
        speed = 0.5 * (tick.left + tick.right)
        if n + 1 < len(ticks):
            nxt_pose, nxt_mate = ticks[n + 1].pose, ticks[n + 1].mate
        else:
            nxt_pose, nxt_mate = trajectory.end_pose, trajectory.end_mate
        next_distance = math.hypot(nxt_mate[0] - nxt_pose[0], nxt_mate[1] - nxt_pose[1])
        values = (distance, ux * ex + uy * ey, (ux * rx + uy * ry) / reach if reach > 0 else 0.0,
                  -(speed * math.cos(heading) * ex + speed * math.sin(heading) * ey), (next_distance - distance) / dt,
                  abs(speed), math.hypot(ux, uy))
        for append, value in zip(appends, values):
            append(value)
        times.append(tick.time)
        phases.append(tick.phase)
        actions.append(tick.action)
    return TickRows(times, floats, phases, actions)


def metrics(trajectory: Trajectory, mate_path: MatePath) -> dict[str, Any]:
    """Figures of a run, overall and per mate phase (quantities: :func:`tick_figures`).

    Per phase (the ticks whose ``t_n`` lies in a segment with that phase tag, all its
    occurrences together): the mean of each per-tick quantity, ``speed_ratio = mean
    vehicle_speed / |mean mate_radial_speed|`` (None when the latter is 0), the minimum
    distance and when, and the ambiguous / none ticks.  Overall: the same over every tick,
    the minimum distance, counts of each action and of ticks with the mate never in view.
    """
    ticks = trajectory.ticks
    dt = trajectory.dt
    rows = tick_figures(trajectory, mate_path)

    def summary(selected: TickRows) -> dict[str, Any]:
        if not selected:
            return {"ticks": 0}
        closest = min(selected, key=lambda row: (row.distance, row.time))
        result: dict[str, Any] = {
            "ticks": len(selected),
            "seconds": len(selected) * dt,
            "min_distance": closest["distance"],
            "time_of_min_distance": closest["time"],
            "ambiguous_ticks": sum(1 for action in selected.column("action") if action == AMBIGUOUS),
            "none_ticks": sum(1 for action in selected.column("action") if action == NONE),
        }
        for key in ("mate_radial_speed", "vehicle_radial_speed", "range_rate", "vehicle_speed", "mate_speed"):
            result[f"mean_{key}"] = _mean(selected.column(key))
        radial = result["mean_mate_radial_speed"]
        result["speed_ratio"] = result["mean_vehicle_speed"] / abs(radial) if radial else None
        return result

    phases = {name: summary(rows.where([phase == name for phase in rows.column("phase")])) for name in mate_path.phases}
    overall = summary(rows)
    actions: dict[str, int] = {}
    for tick in ticks:
        actions[tick.action] = actions.get(tick.action, 0) + 1
    return {
        "vehicle": trajectory.vehicle,
        "body": trajectory.body,
        "mate": trajectory.mate,
        "dt": dt,
        "duration": trajectory.end_time,
        "ticks": len(ticks),
        "ambiguous_ticks": overall.get("ambiguous_ticks", 0),
        "none_ticks": overall.get("none_ticks", 0),
        "ambiguity_rule": trajectory.rule,
        "actions": actions,
        "mate_out_of_view_ticks": sum(1 for tick in ticks if all(s is None for s, _ in tick.track)),
        "min_distance": overall.get("min_distance"),
        "time_of_min_distance": overall.get("time_of_min_distance"),
        "overall": overall,
        "phases": phases,
    }
