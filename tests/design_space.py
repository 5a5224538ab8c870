"""Exhaustive search over every memoryless design on given mate motions (test support).

A design of the paper's family maps each window the circuit sees (a track: the mate's sector
and proximity level, or out of view, at each step) to one wheel action, the same action every
time it sees that window: whatever the circuit and the logic, the decision is a function of the
window alone (verifier/sim/run.py).  So "some design meets these contracts on these motions"
is a question about partial functions *window -> action*, and it can be settled by depth-first
search: simulate the closed loop tick by tick; at a window already mapped, take its action; at
a new window, branch over every action.  Motions share one map, so a window seen in an approach
and in a retreat gets one action in both.  The search is exact for the closed loop of
:func:`verifier.sim.run.simulate_closed_loop` (same perception, kinematics and latency) and
judges runs with :mod:`verifier.sim.contracts` itself.

``KEEP`` is a fifth pseudo-action that keeps both wheel speeds: the smallest extension of the
paper's four, to ask whether it would help.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

from verifier.model import Contract, WheelAction
from verifier.results import Status
from verifier.sim.contracts import evaluate_contract, samples
from verifier.sim.mate import MatePath
from verifier.sim.perception import Perception, perceive, sample_offsets
from verifier.sim.run import Tick, Trajectory, tick_figures
from verifier.sim.vehicle import Body, Pose, advance, apply_action
from verifier.concrete.stimulus import Position

KEEP = "(L=,R=)"
FOUR = ("(L-,R-)", "(L-,R+)", "(L+,R-)", "(L+,R+)")
Window = tuple[Position, ...]


@dataclass(frozen=True, slots=True)
class Task:
    """One motion, simulated for ``ticks`` ticks, on which every contract in ``contracts`` must hold."""

    mate: MatePath
    ticks: int
    contracts: tuple[Contract, ...]


def _window(perception: Perception, pose: Pose, mate: MatePath, t: float, dt: float) -> Window:
    return tuple(perceive(perception, pose, *mate.pose_at(t + offset)[:2])
                 for offset in sample_offsets(dt, perception.window))


def _apply(left: float, right: float, action: str, body: Body) -> tuple[float, float]:
    if action == KEEP:
        return left, right
    return apply_action(left, right, WheelAction.parse(action), body)


def _holds(task: Task, ticks: Sequence[Tick], pose: Pose, body: Body, dt: float, window: int) -> bool:
    end = len(ticks) * dt
    trajectory = Trajectory("design", "body", task.mate.name, dt, window, (), tuple(ticks), end, pose,
                            task.mate.pose_at(end))
    rows = tick_figures(trajectory, task.mate)
    run_samples = samples(trajectory, task.mate, body.axle_length)
    for contract in task.contracts:
        verdict = evaluate_contract(contract, trajectory, rows, body, run_samples, task.mate.name)
        if verdict.status is not Status.PROVED:
            return False
    return True


def designs(tasks: Sequence[Task], body: Body, perception: Perception, actions: Sequence[str] = FOUR,
            dt: float = 1.0, fixed: dict[Window, str] | None = None, sliding: bool = False,
            key: Callable[[Window], object] | None = None) -> Iterator[dict[Window, str]]:
    """Every window -> action map (restricted to the windows the runs see) under which every contract of
    every task is proved on its motion; ``fixed`` pre-assigns windows.  Lazily, depth first.  With ``key``,
    the map is over ``key(window)`` instead: windows with the same key get the same action (a design
    that looks only at those features of the window)."""
    feature = key or (lambda window: window)
    def run(index: int, mapping: dict[Window, str]) -> Iterator[dict[Window, str]]:
        if index == len(tasks):
            yield dict(mapping)
            return
        task = tasks[index]

        def step(n: int, pose: Pose, left: float, right: float, ticks: list[Tick],
                 history: Window) -> Iterator[dict[Window, str]]:
            if n == task.ticks:
                if _holds(task, ticks, pose, body, dt, perception.window):
                    yield from run(index + 1, mapping)
                return
            t = n * dt
            if sliding:  # one reading per tick, the last W ticks (out of view before the start)
                history = (*history, perceive(perception, pose, *task.mate.pose_at(t)[:2]))[-perception.window:]
                window = history
            else:
                window = _window(perception, pose, task.mate, t, dt)
            name = feature(window)
            known = mapping.get(name)
            for action in (known,) if known is not None else actions:
                if known is None:
                    mapping[name] = action
                tick = Tick(t, pose, task.mate.pose_at(t), left, right, None, window, (), action, (action,))
                after = advance(pose, left, right, dt, body.axle_length)
                yield from step(n + 1, after, *_apply(left, right, action, body), [*ticks, tick], history)
                if known is None:
                    del mapping[name]

        blank: Window = ((None, 0),) * perception.window
        yield from step(0, body.start, body.initial_left, body.initial_right, [], blank)

    yield from run(0, dict(fixed or {}))


def first_design(tasks: Sequence[Task], body: Body, perception: Perception, actions: Sequence[str] = FOUR,
                 dt: float = 1.0, sliding: bool = False) -> dict[Window, str] | None:
    """A design meeting every task, or None when the search proves there is none."""
    return next(iter(designs(tasks, body, perception, actions, dt, sliding=sliding)), None)


def ticks_for(mate: MatePath, dt: float = 1.0) -> int:
    return max(1, math.ceil(mate.duration / dt - 1e-9))
