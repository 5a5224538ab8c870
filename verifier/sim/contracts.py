"""Closed-loop contracts: the one evaluation that ``check``, ``sim`` and ``fuzz`` share.

A :class:`verifier.model.Contract` is an assume-guarantee claim about a simulated run
(spec/SEMANTICS.md, *Closed-loop contracts*).  This module turns one run into its verdict:

Assumptions describe the world, never the vehicle: episodes and every assumption are figures of
the mate's own motion, read against the vehicle's *start pose* (the pose the mate scripts are
written relative to) -- what a vehicle that stays where it started would see.  No motion of the
vehicle, turning, spinning or driving away, can make an episode appear, vanish or leave the
assumptions; only the guarantees are measured on the vehicle.

1. **Ticks by the mate's motion.**  At tick ``n`` (quantities of
   :func:`verifier.sim.run.tick_figures`) the mate *approaches* when its own velocity has a
   component toward the vehicle's start position above the threshold,
   ``reference_radial_speed < -EPISODE_THRESHOLD * max_speed``, and *retreats* when
   ``reference_radial_speed > EPISODE_THRESHOLD * max_speed``.  The script's ``phase`` tags play
   no part; a tag that contradicts the motion is a warning (:func:`tag_warnings`).
2. **Episodes.**  A maximal run of consecutive ticks of one kind is an episode of that kind;
   ``episode run`` makes the whole run one episode.
3. **Assumptions.**  An episode *exercises* the contract when it meets every assumption:
   ``ticks >= N``; ``start-in-view`` (the mate is in view of the start pose at some step of the
   first tick's window, :func:`reference_in_view`); ``speed LO .. HI`` (the mean of the mate's
   own speed ``|u_mate|`` over the episode is within ``[LO, HI] * max_speed``); ``settle N`` (the
   episode is longer than ``N`` ticks, and its guarantees are judged on its ticks after the first
   ``N``: the vehicle's reaction time, one tick of latency and one of acceleration for ``N = 2``).
4. **Guarantees**, on every exercised episode (means over its ticks, along the actual
   vehicle-mate line: ``mate_radial_speed`` and ``vehicle_radial_speed``):
   ``escape-faster``: mean vehicle escape speed > mean mate approach speed;
   ``follow-toward``: mean following speed > 0 (the vehicle moves toward the mate);
   ``follow-slower``: mean following speed < mean mate retreat speed;
   ``in-view >= S``: the mate is in view on at least the share ``S`` of the episode's ticks;
   ``clearance > R``: the vehicle-mate distance at every sub-step sample (:func:`samples`)
   is above ``R`` metres.
5. **Verdict** per contract and run: *violated* when some exercised episode breaks a
   guarantee (the first such episode is the counterexample); *proved* -- evidence on this
   one run, never a proof over all motions, and every message says so -- when at least one
   episode is exercised and none breaks a guarantee; *unknown* ("not exercised") when no
   episode is exercised, with the count of episodes each assumption excluded.
6. **Beyond the body.**  A violation of ``escape-faster`` or ``clearance`` may ask more of the
   body than any design can give; when the flee witness (:class:`verifier.sim.run.FleeWitness`)
   breaks every guarantee the design broke on the same motion, the verdict is *unknown*
   (beyond the body), never a pass.  ``follow-*`` and ``in-view`` failures are always the
   design's: the witness does not follow at all.
"""

from __future__ import annotations

import math
from array import array
from collections.abc import Callable, Iterator, Sequence
from typing import Any, overload

from verifier.counterexamples import ContractFailure, json_of
from verifier.errors import Diagnostic
from verifier.model import Contract, ContractClause, Span, Vehicle
from verifier.results import Kind, Obligation, Status, obligation_id
from verifier.sim.mate import MatePath
from verifier.sim.perception import in_view, sample_offsets
from verifier.sim.run import TickRow, Trajectory, tick_figures
from verifier.sim.vehicle import Body, advance
from verifier.records import record

__all__ = ["ATTRIBUTABLE", "EPISODE_THRESHOLD", "Episode", "Sample", "Samples", "Verdict", "beyond_the_body", "evaluate_contract",
           "combine", "episodes_of", "judge", "margin", "obligations_on", "reference_in_view", "samples",
           "run_views", "tag_warnings", "Views"]

EPISODE_THRESHOLD = 0.1
"""A tick approaches (retreats) when the mate's own radial speed toward (away from) the vehicle's
start position is below (above) minus (plus) this share of the body's ``max_speed``."""
ATTRIBUTABLE = frozenset({"escape-faster", "clearance"})
"""Guarantees a failure of which may be the body's (checked against the flee witness)."""


@record
class Sample:
    """The vehicle and the mate at one sub-step of one tick (the vehicle on its exact arc)."""

    tick: int
    step: int
    time: float
    x: float
    y: float
    heading: float
    mate_x: float
    mate_y: float
    distance: float


_SAMPLE_COLUMNS = ("time", "x", "y", "heading", "mate_x", "mate_y", "distance")


class Samples(Sequence[Sample]):
    """The samples of a run (:func:`samples`) held in columns of 8-byte numbers, a :class:`Sample` made
    when one is asked for: a run at sim's own tick limit has 4 million of them, some 1.2 GB as objects,
    280 MB so.  The ``i``-th sample is of tick ``i // per_tick``, step ``i % per_tick`` (the run's end
    is the step 0 of the tick after the last).  A slice is a view, not a copy."""

    __slots__ = ("_columns", "_per_tick", "_start", "_stop")

    def __init__(self, columns: tuple[array[float], ...], per_tick: int, start: int = 0, stop: int | None = None):
        self._columns = columns
        self._per_tick = per_tick
        self._start = start
        self._stop = len(columns[0]) if stop is None else stop

    def __len__(self) -> int:
        return self._stop - self._start

    @overload
    def __getitem__(self, index: int) -> Sample: ...
    @overload
    def __getitem__(self, index: slice) -> Samples: ...

    def __getitem__(self, index: int | slice) -> Sample | Samples:
        if isinstance(index, slice):
            start, stop, step = index.indices(len(self))
            if step != 1:
                raise ValueError("a slice of samples takes every sample")
            return Samples(self._columns, self._per_tick, self._start + start, self._start + max(start, stop))
        if index < 0:
            index += len(self)
        if not 0 <= index < len(self):
            raise IndexError(index)
        at = self._start + index
        time, x, y, heading, mate_x, mate_y, distance = (column[at] for column in self._columns)
        return Sample(at // self._per_tick, at % self._per_tick, time, x, y, heading, mate_x, mate_y, distance)

    def times(self) -> Sequence[float]:
        """The samples' times (a column: no :class:`Sample` made)."""
        return self._columns[0][self._start:self._stop]

    def __iter__(self) -> Iterator[Sample]:
        per_tick = self._per_tick
        columns = [column[self._start:self._stop] for column in self._columns] if self._start or \
            self._stop != len(self._columns[0]) else self._columns
        for at, values in enumerate(zip(*columns), start=self._start):
            yield Sample(at // per_tick, at % per_tick, *values)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Sequence):
            return NotImplemented
        return len(self) == len(other) and all(a == b for a, b in zip(self, other))

    __hash__ = None  # type: ignore[assignment]


def samples(trajectory: Trajectory, mate_path: MatePath, axle: float) -> Samples:
    """Every sub-step of every tick (``window`` per tick, at the window's sampling times), then
    the end of the run: what ``trajectory.csv`` holds, what the figures draw and what
    ``clearance`` is judged on."""
    offsets = sample_offsets(trajectory.dt, trajectory.window)
    columns = tuple(array("d") for _ in _SAMPLE_COLUMNS)
    times, xs, ys, headings, mate_xs, mate_ys, distances = (column.append for column in columns)
    for tick in trajectory.ticks:
        for offset in offsets:
            x, y, h = advance(tick.pose, tick.left, tick.right, offset, axle) if offset else tick.pose
            mx, my, _ = mate_path.pose_at(tick.time + offset)
            times(tick.time + offset), xs(x), ys(y), headings(h), mate_xs(mx), mate_ys(my)
            distances(math.hypot(mx - x, my - y))
    x, y, h = trajectory.end_pose
    mx, my = trajectory.end_mate[0], trajectory.end_mate[1]
    times(trajectory.end_time), xs(x), ys(y), headings(h), mate_xs(mx), mate_ys(my)
    distances(math.hypot(mx - x, my - y))
    return Samples(columns, len(offsets))


def run_metrics(trajectory: Trajectory, mate_path: MatePath, axle: float) -> tuple[dict[str, Any], Samples]:
    """:func:`verifier.sim.run.metrics` of a run, with its minimum distance taken over :func:`samples` (every
    sub-step and the run's end, what ``clearance`` is judged on), and those samples: one run, one closest
    approach, for ``sim``, ``api.simulate`` and the contracts alike."""
    from verifier.sim.run import metrics

    figures = metrics(trajectory, mate_path)
    run_samples = samples(trajectory, mate_path, axle)
    closest = min(run_samples, key=lambda s: (s.distance, s.time))
    figures["min_distance"], figures["time_of_min_distance"] = closest.distance, closest.time
    if isinstance(figures.get("overall"), dict) and figures["overall"].get("ticks"):
        figures["overall"].update(min_distance=closest.distance, time_of_min_distance=closest.time)
    return figures, run_samples


@record
class Episode:
    """A maximal run of ticks ``first..last`` of one kind, with its figures."""

    kind: str
    first: int
    last: int
    start: float
    end: float
    mean_mate_radial_speed: float
    """Positive: the mate moves away (retreat speed); negative: toward (minus the approach speed)."""
    mean_vehicle_radial_speed: float
    """Positive: the vehicle moves away from the mate (escape speed); negative: toward it
    (minus the following speed)."""
    in_view_share: float
    """The share of the episode's ticks on which the vehicle itself has the mate in view (a guarantee's figure)."""
    start_in_view: bool
    """The mate in view of the vehicle's start pose at the first tick's window (an assumption's figure)."""
    min_distance: float
    time_of_min_distance: float
    mean_mate_speed: float
    """The mean of the mate's own speed ``|u_mate|`` over the episode (an assumption's figure)."""

    @property
    def ticks(self) -> int:
        return self.last - self.first + 1

    def to_json(self) -> dict[str, Any]:
        return {"kind": self.kind, "from": self.start, "to": self.end, "ticks": self.ticks,
                "mean_mate_radial_speed": self.mean_mate_radial_speed,
                "mean_vehicle_radial_speed": self.mean_vehicle_radial_speed,
                "mean_mate_speed": self.mean_mate_speed,
                "in_view_share": self.in_view_share, "start_in_view": self.start_in_view,
                "min_distance": self.min_distance, "time_of_min_distance": self.time_of_min_distance}


def _tick_kind(radial: float, threshold: float) -> str | None:
    if radial < -threshold:
        return "approach"
    if radial > threshold:
        return "retreat"
    return None


def _in_view(trajectory: Trajectory) -> list[bool]:
    return [any(sector is not None for sector, _ in tick.track) for tick in trajectory.ticks]


def reference_in_view(trajectory: Trajectory, body: Body, run_samples: Sequence[Sample]) -> list[bool]:
    """Per tick: the mate in view, at some step of the tick's window, of a vehicle that stays at the
    run's start pose -- the window sampled as the body samples it (``window_steps``), the mate where it
    is in the run.  A figure of the mate's motion alone: the same for every design."""
    ticks = trajectory.ticks
    if not ticks:
        return []
    origin = ticks[0].pose
    window = trajectory.window
    seen = [in_view(body, origin, s.mate_x, s.mate_y) for s in run_samples[:len(ticks) * window]]
    if body.window_steps == "ticks":
        starts = seen[::window]
        return [any(starts[max(0, n - window + 1):n + 1]) for n in range(len(ticks))]
    return [any(seen[n * window:(n + 1) * window]) for n in range(len(ticks))]


def _spans(kind: str, rows: Sequence[TickRow], threshold: float) -> list[tuple[int, int]]:
    """Maximal runs ``(first, last)`` of ticks of ``kind`` (the whole run for ``run``)."""
    if kind == "run":
        return [(0, len(rows) - 1)] if rows else []
    spans = []
    start: int | None = None
    for n, row in enumerate(rows):
        here = _tick_kind(row["reference_radial_speed"], threshold) == kind
        if here and start is None:
            start = n
        elif not here and start is not None:
            spans.append((start, n - 1))
            start = None
    if start is not None:
        spans.append((start, len(rows) - 1))
    return spans


def _episode(kind: str, first: int, last: int, trajectory: Trajectory, rows: Sequence[TickRow],
             seen: Sequence[bool], reference_seen: Sequence[bool], run_samples: Sequence[Sample]) -> Episode:
    chosen = rows[first:last + 1]
    window = trajectory.window
    # the episode's sub-steps, and the run's end when the episode reaches it (the instant trajectory.csv, the
    # figures and sim's minimum distance end on): one run, one closest approach, whoever asks
    end = (last + 1) * window + (1 if last == len(trajectory.ticks) - 1 else 0)
    inside = run_samples[first * window:end] or run_samples[-1:]
    closest = min(inside, key=lambda s: (s.distance, s.time))
    return Episode(
        kind=kind, first=first, last=last, start=chosen[0]["time"], end=chosen[-1]["time"] + trajectory.dt,
        mean_mate_radial_speed=math.fsum(r["mate_radial_speed"] for r in chosen) / len(chosen),
        mean_vehicle_radial_speed=math.fsum(r["vehicle_radial_speed"] for r in chosen) / len(chosen),
        in_view_share=sum(seen[first:last + 1]) / len(chosen), start_in_view=reference_seen[first],
        min_distance=closest.distance, time_of_min_distance=closest.time,
        mean_mate_speed=math.fsum(r["mate_speed"] for r in chosen) / len(chosen))


Views = tuple[list[bool], list[bool]]
"""Per tick of one run: the mate in view of the vehicle, and of a vehicle at the start pose
(:func:`reference_in_view`)."""


def run_views(trajectory: Trajectory, body: Body, run_samples: Sequence[Sample]) -> Views:
    """The two in-view figures of a run, computed once for all its episodes."""
    return _in_view(trajectory), reference_in_view(trajectory, body, run_samples)


def episodes_of(kind: str, trajectory: Trajectory, rows: Sequence[TickRow], body: Body,
                run_samples: Sequence[Sample], views: Views | None = None) -> list[Episode]:
    """The episodes of ``kind`` (``approach``, ``retreat`` or ``run``) of one run (``views``: the run's
    :func:`run_views`, when already computed)."""
    seen, reference_seen = views or run_views(trajectory, body, run_samples)
    return [_episode(kind, first, last, trajectory, rows, seen, reference_seen, run_samples)
            for first, last in _spans(kind, rows, EPISODE_THRESHOLD * body.max_speed)]


def settled(episode: Episode, ticks: int, trajectory: Trajectory, rows: Sequence[TickRow],
            body: Body, run_samples: Sequence[Sample], views: Views | None = None) -> Episode | None:
    """``episode`` without its first ``ticks`` ticks (the vehicle's reaction time), or None if nothing is left."""
    if ticks <= 0:
        return episode
    if episode.first + ticks > episode.last:
        return None
    seen, reference_seen = views or run_views(trajectory, body, run_samples)
    return _episode(episode.kind, episode.first + ticks, episode.last, trajectory, rows, seen, reference_seen,
                    run_samples)


def _assumption_holds(clause: ContractClause, episode: Episode, body: Body) -> bool:
    if clause.name == "ticks":
        return episode.ticks >= (clause.value or 0)
    if clause.name == "start-in-view":
        return episode.start_in_view
    if clause.name == "settle":
        return episode.ticks > (clause.value or 0)
    if clause.name == "speed":
        unit = body.max_speed
        low, high = (clause.value or 0.0) * unit, (clause.high or 0.0) * unit
        return low <= episode.mean_mate_speed <= high
    raise ValueError(f"unknown assumption {clause.name!r}")


def _guarantee(clause: ContractClause, episode: Episode) -> tuple[bool, str]:
    """Whether ``clause`` holds on ``episode``, and the figures that say so, in words."""
    mate, vehicle = episode.mean_mate_radial_speed, episode.mean_vehicle_radial_speed
    if clause.name == "escape-faster":
        approach, escape = -mate, vehicle
        words = (f"the vehicle escapes at {escape:.3f} m/s" if escape >= 0 else
                 f"the vehicle drives toward the mate at {-escape:.3f} m/s instead of escaping")
        mate_words = (f"the mate approaches at {approach:.3f} m/s" if approach >= 0 else
                      f"the mate approaches the vehicle's start position but moves away from the vehicle at "
                      f"{-approach:.3f} m/s")
        return escape > approach, f"{mate_words}, {words}"
    if clause.name in ("follow-toward", "follow-slower"):
        retreat, follow = mate, -vehicle
        words = (f"the vehicle follows at {follow:.3f} m/s" if follow > 0 else
                 f"the vehicle does not follow: it moves away at {-follow:.3f} m/s" if follow < 0 else
                 "the vehicle does not follow: it keeps its distance along the line")
        holds = follow > 0 if clause.name == "follow-toward" else follow < retreat
        mate_words = (f"the mate retreats at {retreat:.3f} m/s" if retreat >= 0 else
                      f"the mate retreats from the vehicle's start position but comes toward the vehicle at "
                      f"{-retreat:.3f} m/s")
        return holds, f"{mate_words}, {words}"
    if clause.name == "in-view":
        return (episode.in_view_share >= (clause.value or 0.0),
                f"the mate is in view on {episode.in_view_share:.0%} of the {episode.ticks} tick(s)")
    if clause.name == "clearance":
        return (episode.min_distance > (clause.value or 0.0),
                f"the closest approach is {episode.min_distance:.3f} m at t = {episode.time_of_min_distance:g} s")
    raise ValueError(f"unknown guarantee {clause.name!r}")


@record
class Verdict:
    """A contract on one run: what was exercised and what broke."""

    contract: Contract
    status: Status
    message: str
    episodes: tuple[Episode, ...]
    exercised: tuple[Episode, ...]
    """The parts of the episodes that meet every assumption on which the guarantees were judged
    (each exercised episode without its first ``settle`` ticks)."""
    excluded: dict[str, int]
    """Per assumption (as written): how many episodes it excluded."""
    failure: Episode | None
    broken: tuple[str, ...]
    """The guarantees the first failing episode breaks."""
    figures: tuple[str, ...]
    """Per guarantee, its figures on the failing episode, or on the tightest exercised one."""

    def counterexample(self, motion: str) -> ContractFailure | None:
        if self.failure is None:
            return None
        return ContractFailure(motion, self.contract.id, self.broken, self.figures, self.failure.to_json())

    def details(self) -> dict[str, Any]:
        return {"episode_kind": self.contract.episode,
                "assumptions": [c.text() for c in self.contract.assumptions],
                "guarantees": [c.text() for c in self.contract.guarantees],
                "episodes": [{**e.to_json(), "exercised": any(e.first <= x.first <= e.last for x in self.exercised)}
                             for e in self.episodes],
                "exercised": len(self.exercised), "excluded_by": dict(self.excluded),
                "figures": list(self.figures), "evidence": "simulation"}


def _margin(clause: ContractClause, episode: Episode) -> float:
    """How far ``episode`` is from breaking ``clause`` (smaller is tighter)."""
    mate, vehicle = episode.mean_mate_radial_speed, episode.mean_vehicle_radial_speed
    return {"escape-faster": vehicle + mate, "follow-toward": -vehicle, "follow-slower": mate + vehicle,
            "in-view": episode.in_view_share - (clause.value or 0.0),
            "clearance": episode.min_distance - (clause.value or 0.0)}[clause.name]


def evaluate_contract(contract: Contract, trajectory: Trajectory, rows: Sequence[TickRow], body: Body,
             run_samples: Sequence[Sample], motion: str) -> Verdict:
    """The verdict of ``contract`` on one run (module docstring)."""
    views = run_views(trajectory, body, run_samples)
    episodes = episodes_of(contract.episode, trajectory, rows, body, run_samples, views)
    excluded: dict[str, int] = {}
    exercised = []
    for episode in episodes:
        failing = [c.text() for c in contract.assumptions if not _assumption_holds(c, episode, body)]
        for text in failing:
            excluded[text] = excluded.get(text, 0) + 1
        if not failing:
            exercised.append(episode)
    settle = int((contract.clause("settle") or ContractClause("settle", value=0.0)).value or 0)
    judged = []
    for episode in exercised:
        part = settled(episode, settle, trajectory, rows, body, run_samples, views)
        if part is not None:
            judged.append(part)
    exercised = judged
    for episode in exercised:
        results = [(c, *_guarantee(c, episode)) for c in contract.guarantees]
        broken = tuple(c.name for c, holds, _ in results if not holds)
        if broken:
            figures = tuple(text for c, holds, text in results if not holds)
            where = f"{episode.kind} episode {episode.start:g}-{episode.end:g} s"
            message = (f"fails on the simulated motion {motion}: {where}: "
                       + "; ".join(f"{name}: {text}" for name, text in zip(broken, figures)))
            return Verdict(contract, Status.VIOLATED, message, tuple(episodes), tuple(exercised), excluded,
                           episode, broken, figures)
    if not exercised:
        reasons = ", ".join(f"{text}: {count}" for text, count in excluded.items()) or "no such episode"
        message = (f"not exercised on the simulated motion {motion}: none of its {len(episodes)} "
                   f"{contract.episode} episode(s) meets the assumptions (episodes excluded by {reasons})")
        return Verdict(contract, Status.UNKNOWN, message, tuple(episodes), (), excluded, None, (), ())
    tightest = {c.name: min(exercised, key=lambda e: _margin(c, e)) for c in contract.guarantees}
    figures = tuple(_guarantee(c, tightest[c.name])[1] for c in contract.guarantees)
    message = (f"holds on the simulated motion {motion} "
               f"({_exercise_text(len(exercised), len(episodes), contract.episode, figures)}); "
               "evidence on this motion, not a proof")
    return Verdict(contract, Status.PROVED, message, tuple(episodes), tuple(exercised), excluded, None, (), figures)


def _exercise_text(exercised: int, episodes: int, kind: str, figures: Sequence[str]) -> str:
    """What a proved verdict rests on: ``3 of 4 retreat episode(s) exercised; tightest: ...``."""
    return f"{exercised} of {episodes} {kind} episode(s) exercised; tightest: {'; '.join(figures)}"


def margin(verdict: Verdict) -> float | None:
    """The smallest guarantee margin over the exercised episodes (<= 0: broken), None if none was exercised;
    fuzzing steers toward small margins with it."""
    values = [_margin(c, e) for e in verdict.exercised for c in verdict.contract.guarantees]
    return min(values) if values else None


def judge(contract: Contract, trajectory: Trajectory, mate_path: MatePath, body: Body) -> Verdict:
    """:func:`evaluate` on one run, computing its figures and samples."""
    rows = tick_figures(trajectory, mate_path)
    return evaluate_contract(contract, trajectory, rows, body, samples(trajectory, mate_path, body.axle_length), mate_path.name)


def beyond_the_body(design: Verdict, witness: Verdict) -> bool:
    """The design broke only guarantees a body may be unable to meet, and the witness broke them too."""
    if design.status is not Status.VIOLATED or not set(design.broken) <= ATTRIBUTABLE:
        return False
    if witness.status is not Status.VIOLATED:
        return False
    witness_broken = {name for e in witness.exercised for c in witness.contract.guarantees
                      for name in [c.name] if not _guarantee(c, e)[0]}
    return set(design.broken) <= witness_broken


BODY_LIMITS = ("speed_step", "max_backward", "max_forward", "max_speed", "control_tick", "proximity_radii",
               "field_of_view")
"""The body keys that bound what a design can do, in the order a fault of the body is located at."""


def body_notes(body: Body | None, contract: Contract) -> tuple[Span | None, tuple[str, ...]]:
    """Where a claim the body cannot meet is located: at the body file's line of its acceleration (the speed
    step, the first limit the flee witness meets), with the other limits and the claim's own line as notes."""
    if body is None:
        return contract.span, ()
    given = [(key, body.value_span(key)) for key in BODY_LIMITS]
    lines = [f"{key} at {span}" for key, span in given if span is not None]
    first = next((span for _, span in given if span is not None), None)
    notes = (f"the body {body.file} bounds every design: {', '.join(lines)}" if lines else f"the body {body.file}",
             f"the claim is written at {contract.span}")
    return (first or contract.span), notes


def _obligation(verdict: Verdict, motion: str, witness: Verdict | None, body: Body | None = None) -> Obligation:
    contract = verdict.contract
    ident = obligation_id(Kind.BEHAVIOUR, contract.id)
    details = verdict.details()
    if witness is not None and beyond_the_body(verdict, witness):
        message = (f"beyond the body ({body.file if body else 'the simulated body'}): {verdict.message}; the flee "
                   f"witness (same body, sensors and latency, backing off whenever it sees the mate) fails too: "
                   f"{witness.message}")
        details.update(beyond_body=True, design_counterexample=json_of(verdict.counterexample(motion)),
                       witness=json_of(witness.counterexample(motion)))
        span, notes = body_notes(body, contract)
        return Obligation(id=ident, kind=Kind.BEHAVIOUR, subject=contract.id, status=Status.UNKNOWN, message=message,
                          span=span,
                          requirements=contract.requirements, details=details, notes=notes)
    status = Status.HOLDS if verdict.status is Status.PROVED else verdict.status  # evidence on one run, never a proof
    return Obligation(id=ident, kind=Kind.BEHAVIOUR, subject=contract.id, status=status, message=verdict.message,
                      counterexample=verdict.counterexample(motion), span=contract.span, requirements=contract.requirements,
                          details=details)


WitnessRun = Callable[[], Trajectory]


def obligations_on(vehicle: Vehicle, body: Body, mate_path: MatePath, trajectory: Trajectory,
                   witness_run: WitnessRun | None = None, contracts: Sequence[Contract] | None = None) -> list[Obligation]:
    """One obligation per contract of ``vehicle`` on one run; ``witness_run`` (called at most once,
    only when some attributable guarantee is broken) gives the flee witness' run of the same motion."""
    chosen = vehicle.contracts if contracts is None else contracts
    motion = mate_path.name
    rows = tick_figures(trajectory, mate_path)
    run_samples = samples(trajectory, mate_path, body.axle_length)
    verdicts = [evaluate_contract(c, trajectory, rows, body, run_samples, motion) for c in chosen]
    del rows, run_samples  # before the witness' run: a long run holds one set of figures at a time
    witness: dict[str, Verdict] = {}
    if witness_run is not None and any(v.status is Status.VIOLATED and set(v.broken) <= ATTRIBUTABLE for v in verdicts):
        reference = witness_run()
        reference_rows = tick_figures(reference, mate_path)
        reference_samples = samples(reference, mate_path, body.axle_length)
        witness = {c.id: evaluate_contract(c, reference, reference_rows, body, reference_samples, motion) for c in chosen}
    return [_obligation(v, motion, witness.get(v.contract.id), body) for v in verdicts]


def tag_warnings(mate_path: MatePath, body: Body, dt: float = 1.0) -> list[Diagnostic]:
    """A warning for each script segment tagged ``approach`` or ``retreat`` whose motion, read against
    the vehicle's start position (what the script's author could mean; no design's run involved),
    is mostly the opposite at the segment's tick times.  Tags are labels; contracts read the same
    motion against the same start position, tick by tick."""
    threshold = EPISODE_THRESHOLD * body.max_speed
    x0, y0, _ = body.start
    opposite = {"approach": "retreat", "retreat": "approach"}
    result = []
    for segment in mate_path.segments:
        if segment.phase not in opposite:
            continue
        kinds = []
        t = math.ceil(segment.t0 / dt - 1e-9) * dt
        while t < segment.t1:
            x, y, _ = segment.pose(t)
            vx, vy = segment.velocity(t)
            distance = math.hypot(x - x0, y - y0) or 1.0
            kinds.append(_tick_kind(((x - x0) * vx + (y - y0) * vy) / distance, threshold))
            t += dt
        against = sum(1 for k in kinds if k == opposite[segment.phase])
        agree = sum(1 for k in kinds if k == segment.phase)
        if kinds and against > agree:
            result.append(Diagnostic(
                segment.span, f"segment tagged 'phase {segment.phase}', but on {against} of its {len(kinds)} tick(s) the "
                f"mate {'moves away from' if segment.phase == 'approach' else 'moves toward'} the vehicle's start position",
                ("contracts find episodes in the mate's motion at each tick, not in the tags; the tag is only a label",),
                severity="warning"))
    return result


def combine(contract: Contract, per_motion: Sequence[tuple[str, Obligation]]) -> Obligation:
    """One obligation for ``contract`` over all simulated motions (``(motion, its obligation on that run)``):
    violated if it fails on some motion (the first is the counterexample); proved if it holds on every motion
    that exercises it and some motion does; otherwise unknown (beyond the body, or not exercised at all).
    The message names every motion and what it showed; ``details["motions"]`` has each motion's verdict."""
    ident = obligation_id(Kind.BEHAVIOUR, contract.id)
    parts = {"motions": [{"motion": motion, "status": o.status.value, "message": o.message,
                          "beyond_body": bool((o.details or {}).get("beyond_body")), **(o.details or {})}
                         for motion, o in per_motion],
             "evidence": "simulation"}
    violated = [(motion, o) for motion, o in per_motion if o.status is Status.VIOLATED]
    proved = [motion for motion, o in per_motion if o.status is Status.HOLDS]
    beyond = [motion for motion, o in per_motion if (o.details or {}).get("beyond_body")]
    idle = [motion for motion, o in per_motion if o.status is Status.UNKNOWN and motion not in beyond]
    tail = "".join((f"; holds on {', '.join(proved)}" if proved else "",
                    f"; beyond the body on {', '.join(beyond)}" if beyond else "",
                    f"; not exercised on {', '.join(idle)}" if idle else ""))
    if violated:
        motion, first = violated[0]
        others = [m for m, _ in violated[1:]]
        message = first.message + (f"; fails also on {', '.join(others)}" if others else "") + tail
        return Obligation(id=ident, kind=Kind.BEHAVIOUR, subject=contract.id, status=Status.VIOLATED, message=message,
                          counterexample=first.counterexample,
                          span=contract.span, requirements=contract.requirements, details=parts)
    if proved:
        count = len(per_motion)
        message = (f"holds on {len(proved)} of {count} simulated motion(s) ({', '.join(proved)})"
                   + "".join((f"; beyond the body on {', '.join(beyond)}" if beyond else "",
                              f"; not exercised on {', '.join(idle)}" if idle else ""))
                   + "; evidence on these motions, not a proof over all motions")
        if len(proved) == 1:
            only = next(o.details or {} for m, o in per_motion if m == proved[0])
            exercised, episodes, kind, figures = (only.get(k) for k in ("exercised", "episodes", "episode_kind", "figures"))
            assert isinstance(exercised, int) and isinstance(episodes, list) and isinstance(kind, str) \
                and isinstance(figures, list)
            message += f" ({_exercise_text(exercised, len(episodes), kind, [str(f) for f in figures])})"
        return Obligation(id=ident, kind=Kind.BEHAVIOUR, subject=contract.id, status=Status.HOLDS, message=message,
                          span=contract.span,
                          requirements=contract.requirements, details=parts)
    reasons = "; ".join(f"{motion}: {o.message}" for motion, o in per_motion) or "no simulated motion"
    # beyond the body on some motion: located where the body bounds every design (body_notes), not at the claim
    located = next((o for motion, o in per_motion if motion in beyond), None)
    return Obligation(id=ident, kind=Kind.BEHAVIOUR, subject=contract.id, status=Status.UNKNOWN,
                      message=f"not shown on any simulated motion, never a pass: {reasons}", counterexample=None,
                      span=located.span if located is not None else contract.span, requirements=contract.requirements, details=parts,
                      notes=located.notes if located is not None else ())
