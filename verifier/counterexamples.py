"""Counterexamples are values: one frozen type per shape of evidence, each with ``to_json()``.

Every violated obligation carries one of the types of :data:`Counterexample`; renderers ``match`` on
the type instead of guessing the shape from a dict's keys, and ``to_json()`` is the obligation's
``counterexample`` object of ``check --json`` and ``report.json`` (spec/README.md), key for key.

- :class:`Replay` -- a window replayed by the concrete interpreter, step by step (what
  :func:`verifier.obligations.explain.describe_run` builds); it is the core of every claim about one window:
  :class:`TableMismatch` (``table``), :class:`WrongAction` (``action``), :class:`PerceptionFailure`
  (``perception``), :class:`SituationFailure` (``situation``), :class:`IntentFailure` (``intent``),
  :class:`Overlap` (``determinism``),
  :class:`BoundWitness` (``bound``);
- :class:`Collisions` (``realizability``), :class:`DeadCases` (``coverage``), :class:`Orphans`
  (``trace``), :class:`Unclassified` (``exhaustive``);
- :class:`ContractFailure` (``behaviour``): a closed-loop contract broken on one simulated motion.
- :class:`StaleExpectation` (``behaviour``): a contract declared violated (``expect violated``) that no longer is.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TypeAlias
from verifier.records import record

__all__ = ["BoundWitness", "CellMismatch", "Collision", "Collisions", "ContractFailure", "Counterexample",
           "DeadCases", "FailingTrack", "IntentFailure", "Orphans", "Overlap", "PerceptionFailure", "RobustFailure",
           "Replay", "RunStep", "SituationFailure", "SpeedFailure", "StaleExpectation", "TableMismatch", "Unclassified",
           "UnclassifiedKind",
           "Unreachable", "WindowCounterexample", "WrongAction", "json_of", "run_of"]

Json: TypeAlias = dict[str, object]
"""A JSON object as ``json.dumps`` writes it (values: JSON-ready dicts, lists, strings, numbers, None)."""


@record
class RunStep:
    """One circuit step ``t`` (1-based) of a run."""

    t: int
    mate: tuple[str | None, int] | None
    """The mate's ``(sector, proximity)`` at this step, ``(None, 0)`` out of view; None when the run was
    not given a track (the JSON then has no ``mate`` key)."""
    inputs: Mapping[str, int]
    potentials: Mapping[str, int]
    residuals: Mapping[str, int]
    spikes: tuple[str, ...]

    @property
    def where(self) -> tuple[str, int] | None:
        """``(sector, proximity)`` when the mate is known to be in view, else None."""
        if self.mate is None or self.mate[0] is None:
            return None
        return (self.mate[0], self.mate[1])

    def to_json(self) -> Json:
        step: Json = {"t": self.t}
        if self.mate is not None:
            sector, proximity = self.mate
            step["mate"] = {"sector": sector, "proximity": proximity} if sector else None
        step["inputs"] = dict(self.inputs)
        step["potentials"] = dict(self.potentials)
        step["residuals"] = dict(self.residuals)
        step["spikes"] = list(self.spikes)
        return step


@record
class Replay:
    """A window replayed by the concrete interpreter: its steps, final potentials, outputs, and what the
    logic makes of them (the guards holding, the actions selected)."""

    steps: tuple[RunStep, ...]
    final: Mapping[str, int]
    outputs: Mapping[str, bool]
    guards_holding: tuple[str, ...]
    selected: tuple[str, ...]

    @property
    def sensors(self) -> tuple[str, ...]:
        return tuple(self.steps[0].inputs) if self.steps else ()

    @property
    def neurons(self) -> tuple[str, ...]:
        return tuple(self.steps[0].potentials) if self.steps else ()

    def to_json(self) -> Json:
        return {"steps": [s.to_json() for s in self.steps], "final": dict(self.final), "outputs": dict(self.outputs),
                "guards_holding": list(self.guards_holding), "selected": list(self.selected)}


@record
class CellMismatch:
    """A published cell (or aggregate) of a table that the circuit does not reproduce."""

    column: str
    published: int
    computed: int
    at: str | None
    """The cell's location, ``file:line:col``."""

    def to_json(self) -> Json:
        return {"column": self.column, "published": self.published, "computed": self.computed, "at": self.at}


@record
class TableMismatch:
    """``table``: the scenario's run and every cell it does not reproduce."""

    run: Replay
    scenario: str
    mismatches: tuple[CellMismatch, ...]

    def to_json(self) -> Json:
        return {**self.run.to_json(), "scenario": self.scenario, "mismatches": [x.to_json() for x in self.mismatches]}


@record
class WrongAction:
    """``action``: the scenario's run, which does not select exactly its intended action."""

    run: Replay
    scenario: str
    intended: str

    def to_json(self) -> Json:
        return {**self.run.to_json(), "scenario": self.scenario, "intended": self.intended}


@record
class FailingTrack:
    """One clearly classified track of a class that does not give the class's action, and why."""

    levels: str
    why: str

    def to_json(self) -> Json:
        return {"levels": self.levels, "why": self.why}


@record
class PerceptionFailure:
    """``perception``: the run of the first failing track, and every failing track of the class."""

    run: Replay
    scenario: str
    intended: str
    failing_tracks: tuple[FailingTrack, ...]

    def to_json(self) -> Json:
        return {**self.run.to_json(), "scenario": self.scenario, "intended": self.intended,
                "failing_tracks": [f.to_json() for f in self.failing_tracks]}


@record
class SituationFailure:
    """``situation``: the least window of the situation that does not give its action, replayed."""

    run: Replay
    situation: str
    intended: str

    def to_json(self) -> Json:
        return {**self.run.to_json(), "situation": self.situation, "intended": self.intended}


@record
class IntentFailure:
    """``intent``: the least window of the intent's pattern that does not give its action, replayed."""

    run: Replay
    intent: str
    intended: str

    def to_json(self) -> Json:
        return {**self.run.to_json(), "intent": self.intent, "intended": self.intended}


@record
class SpeedFailure:
    """The speeds ``first .. last`` (``last`` excluded unless it is the range's end) at which a class's
    track is ``window`` and the logic selects ``selected`` instead of the intended action."""

    speeds: str
    window: str
    selected: tuple[str, ...]

    def to_json(self) -> Json:
        return {"speeds": self.speeds, "window": self.window, "selected": list(self.selected)}


@record
class RobustFailure:
    """``robust/S``: the run at the least failing speed, and every failing speed interval."""

    run: Replay
    scenario: str
    intended: str
    failing: tuple[SpeedFailure, ...]

    def to_json(self) -> Json:
        return {**self.run.to_json(), "scenario": self.scenario, "intended": self.intended,
                "failing_speeds": [f.to_json() for f in self.failing]}


@record
class UnclassifiedKind:
    """One kind of window with the mate in view that no class, intent or situation covers."""

    kind: str
    count: int | None
    """How many windows of the domain are of this kind, None when the domain was too big to count."""
    example: str
    """The least such window, in situation notation (``C1 _ _ _``)."""

    def to_json(self) -> Json:
        return {"kind": self.kind, "count": self.count, "example": self.example}


@record
class Unclassified:
    """``exhaustive``: the kinds of unclassified windows, each with its count and least example."""

    kinds: tuple[UnclassifiedKind, ...]
    windows: int | None
    """The windows of the domain with the mate in view (None: not counted)."""

    def to_json(self) -> Json:
        return {"unclassified": [k.to_json() for k in self.kinds], "windows_in_view": self.windows}


@record
class Overlap:
    """``determinism``: the least window reaching an output state two guards (or none) accept."""

    run: Replay
    scenarios_reaching_state: tuple[str, ...]

    def to_json(self) -> Json:
        return {**self.run.to_json(), "scenarios_reaching_state": list(self.scenarios_reaching_state)}


@record
class BoundWitness:
    """``bound``: an input whose run from rest exceeds a declared activity bound."""

    run: Replay
    quantity: str
    limit: int
    reached: int
    where: str
    witness: str
    steps_run: int

    def to_json(self) -> Json:
        return {**self.run.to_json(), "quantity": self.quantity, "limit": self.limit, "reached": self.reached,
                "where": self.where, "witness": self.witness, "steps_run": self.steps_run}


@record
class Collision:
    """Two scenarios needing different actions with the same outputs, traced back to the phase to change."""

    scenarios: tuple[str, str]
    actions: tuple[str, str]
    outputs: str
    phase: str
    verdict: str
    differing_neurons: tuple[str, ...]
    differing_spikes: tuple[str, ...]
    differing_inputs: tuple[str, ...]

    def to_json(self) -> Json:
        return {"scenarios": list(self.scenarios), "actions": list(self.actions), "outputs": self.outputs,
                "phase": self.phase, "verdict": self.verdict, "differing_neurons": list(self.differing_neurons),
                "differing_spikes": list(self.differing_spikes), "differing_inputs": list(self.differing_inputs)}


@record
class Unreachable:
    """An intended action no reachable output state selects, and why."""

    action: str
    reason: str

    def to_json(self) -> Json:
        return {"action": self.action, "reason": self.reason}


@record
class Collisions:
    """``realizability``: the colliding scenario pairs and the unreachable intended actions."""

    collisions: tuple[Collision, ...]
    unreachable: tuple[Unreachable, ...]

    def to_json(self) -> Json:
        return {"collisions": [c.to_json() for c in self.collisions],
                "unreachable": [u.to_json() for u in self.unreachable]}


@record
class DeadCases:
    """``coverage``: guarded cases no scenario selects, and which scenarios select each case."""

    dead: tuple[str, ...]
    exercised: Mapping[str, tuple[str, ...]]

    def to_json(self) -> Json:
        return {"dead": list(self.dead), "exercised": {case: list(names) for case, names in self.exercised.items()}}


@record
class Orphans:
    """``trace``: the items that break a trace rule."""

    orphans: tuple[str, ...]

    def to_json(self) -> Json:
        return {"orphans": list(self.orphans)}


@record
class ContractFailure:
    """``behaviour``: a closed-loop contract broken on one simulated motion -- the broken guarantees with
    their figures, and the failing episode (:meth:`verifier.sim.contracts.Episode.to_json`)."""

    motion: str
    contract: str
    guarantees: tuple[str, ...]
    figures: tuple[str, ...]
    episode: Json
    """The failing episode's figures: ``kind``, ``from``, ``to``, ``ticks``, speeds, ``in_view_share``,
    ``start_in_view``, ``min_distance``, ``time_of_min_distance``."""

    @property
    def kind(self) -> str:
        return str(self.episode.get("kind", ""))

    def number(self, key: str) -> float | None:
        """An episode figure as a number, or None if the episode does not have it."""
        value = self.episode.get(key)
        return float(value) if isinstance(value, (int, float)) else None

    def to_json(self) -> Json:
        return {"motion": self.motion, "contract": self.contract, "guarantees": list(self.guarantees),
                "figures": list(self.figures), **self.episode}


@record
class StaleExpectation:
    """An expected finding that no longer holds: the spec declares the claim violated (``expect violated``,
    with ``reason``) but ``decider`` now finds it ``found`` (``proved`` or ``unknown``) -- ``message`` is
    that verdict's own message."""

    expected: str
    found: str
    reason: str
    decider: str
    message: str

    def to_json(self) -> Json:
        return {"stale_expectation": True, "expected": self.expected, "found": self.found, "reason": self.reason,
                "decider": self.decider, "message": self.message}


WindowCounterexample: TypeAlias = (TableMismatch | WrongAction | PerceptionFailure | SituationFailure | IntentFailure
                                   | RobustFailure | Overlap | BoundWitness)
"""The counterexamples that are one replayed window (each has a :class:`Replay`)."""
Counterexample: TypeAlias = (WindowCounterexample | Collisions | DeadCases | Orphans | Unclassified | ContractFailure
                             | StaleExpectation)


def json_of(counterexample: Counterexample | None) -> Json | None:
    """``counterexample.to_json()``, or None for no counterexample."""
    return counterexample.to_json() if counterexample is not None else None


def run_of(counterexample: Counterexample | None) -> Replay | None:
    """The replayed window of a counterexample, if it is one (the kinds that replay a window)."""
    match counterexample:
        case TableMismatch(run=run) | WrongAction(run=run) | PerceptionFailure(run=run) | SituationFailure(run=run) \
                | IntentFailure(run=run) | RobustFailure(run=run) | Overlap(run=run) | BoundWitness(run=run):
            return run if run.steps else None
    return None
