"""What no circuit can change: the wheel logic's answer when the mate is out of view, and the
closed-loop contracts that no design of the paper's family can meet.

A window in which the mate is never in view gives every sensor 0 at every step; then no
neuron of any circuit ever gets a positive potential (potentials start at 0 and are floored
at 0, thresholds are at least 1), so every output is false and the logic selects what it
selects on the all-false state -- under equation (1), ``otherwise (L+,R+)``.  The closed loop
on a motion that never enters the field of view is therefore the same for every circuit, and
a failure there can only be repaired in the wheel logic.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings

from verifier.concrete import logic
from verifier.lang.loader import load_spec
from verifier.results import Status
from verifier.concrete.semantics import output_values, run_circuit
from verifier.sim.contracts import judge
from verifier.sim.mate import load_mate, parse_mate
from verifier.sim.perception import make_perception
from verifier.sim.run import Controller, simulate_closed_loop
from verifier.sim.vehicle import load_body

from design_space import FOUR, KEEP, Task, designs, first_design  # noqa: E402
from test_agreement import circuits  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


@settings(max_examples=200, deadline=None)
@given(circuits())
def test_an_empty_window_leaves_every_circuit_silent(circuit) -> None:  # type: ignore[no-untyped-def]
    window = 4
    run = run_circuit(circuit, {s.id: (0,) * window for s in circuit.sensors}, window)
    assert not any(any(spikes) for spikes in run.spikes.values())
    assert set(run.final.values()) <= {0}
    assert not any(output_values(circuit, run))


@pytest.mark.parametrize(("spec", "blind"), [
    ("spec/opportunist.spec", "(L+,R+)"),            # equation (1)'s otherwise: forward, at full speed
    ("spec/opportunist_repaired.spec", "(L-,R-)"),   # note repair_default: back off
])
def test_what_the_logic_does_blind(spec: str, blind: str) -> None:
    vehicle = load_spec(ROOT / spec)
    silent = {name: False for name in vehicle.circuit.outputs}
    assert [str(c.action) for c in logic.select(vehicle.actuation, silent)] == [blind]


# The paper's family cannot meet the closed-loop contracts --------------------------------------------
#
# Every design of the family decides from the current window alone (tests/design_space.py).  On
# Fig. 5 and on a slow head-on approach from the middle distance, escape-faster forces every such
# design to back off on the constant, centred windows the approach begins with ...

CONTRACTS = {c.id: c for c in load_spec(ROOT / "spec" / "opportunist_repaired.spec").contracts}
assert set(CONTRACTS) == {c.id for c in load_spec(ROOT / "spec" / "opportunist.spec").contracts}
BODY = load_body(ROOT / "models" / "vehicles" / "opportunist.vehicle")
PERCEPTION = make_perception(BODY, load_spec(ROOT / "spec" / "opportunist.spec").stimulus)
FIG5 = Task(load_mate(ROOT / "models" / "mates" / "suspicious.mate"), 6, (CONTRACTS["escape-faster"],))
SLOW_APPROACH = Task(parse_mate("start 0 0.95 270\nline 0.6 speed 0.1\npause 2\n", "slow-approach"), 8,
                     (CONTRACTS["escape-faster"],))
SLOW_RETREAT = Task(parse_mate("start 0 0.8 90\nline 1.92 speed 0.12\npause 2\n", "slow-retreat"), 16,
                    (CONTRACTS["follow-slower"],))


def _window(text: str) -> tuple:  # type: ignore[type-arg]
    return tuple((None, 0) if step == "-" else (step[0], int(step[1:])) for step in text.split())


@pytest.mark.parametrize(("task", "window"), [(FIG5, "C1 C1 C1 C1"), (SLOW_APPROACH, "C2 C2 C2 C2")],
                         ids=["fig5", "slow-approach"])
@pytest.mark.parametrize("actions", [FOUR, (*FOUR, KEEP)], ids=["four-actions", "with-keep-speed"])
def test_escaping_a_head_on_approach_forces_backing_off_on_a_constant_centred_window(task, window, actions) -> None:  # type: ignore[no-untyped-def]
    answers = {design[_window(window)] for design in designs([task], BODY, PERCEPTION, actions)}
    assert answers == {"(L-,R-)"}


def test_the_same_windows_begin_a_slow_retreat() -> None:
    start = [tick.track for tick in simulate_closed_loop(load_spec(ROOT / "spec" / "opportunist.spec"), BODY,
                                                           SLOW_RETREAT.mate, 2.0, 1.0).ticks]
    assert start[0] == _window("C2 C2 C2 C2")


@pytest.mark.parametrize("actions", [FOUR, (*FOUR, KEEP)], ids=["four-actions", "with-keep-speed"])
def test_no_design_of_the_family_meets_the_contracts(actions) -> None:  # type: ignore[no-untyped-def]
    # ... so none can follow the slow retreat: backing off on every constant window, it keeps the mate in
    # view on too few ticks or does not move toward it.  Exhaustive over every window -> action map.
    assert first_design([FIG5, SLOW_APPROACH, SLOW_RETREAT], BODY, PERCEPTION, actions) is None


@pytest.mark.parametrize("task", [FIG5, SLOW_APPROACH, SLOW_RETREAT], ids=["fig5", "slow-approach", "slow-retreat"])
def test_each_contract_alone_is_attainable(task) -> None:  # type: ignore[no-untyped-def]
    # the proof is not vacuous: each motion's contract alone is met by some design; only together they clash
    assert first_design([task], BODY, PERCEPTION) is not None


def test_reading_the_window_across_ticks_removes_the_clash() -> None:
    # the smallest extension the search supports: the window is the last four per-tick readings
    # (body key window_steps = ticks), so the history tells an approach from a retreat.  Four actions.
    design = first_design([FIG5, SLOW_APPROACH, SLOW_RETREAT], BODY, PERCEPTION, sliding=True)
    assert design is not None


@pytest.mark.parametrize("spec", ["spec/opportunist.spec", "spec/opportunist_repaired.spec"])
def test_neither_committed_design_meets_them(spec: str) -> None:
    vehicle = load_spec(ROOT / spec)
    controller = Controller(vehicle)
    failed = []
    for task in (FIG5, SLOW_APPROACH, SLOW_RETREAT):
        trajectory = simulate_closed_loop(vehicle, BODY, task.mate, float(task.ticks), 1.0, controller=controller)
        verdicts = [judge(c, trajectory, task.mate, BODY).status for c in task.contracts]
        failed.extend(status is not Status.PROVED for status in verdicts)
    assert any(failed)
