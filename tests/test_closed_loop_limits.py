"""What no circuit can change: the wheel logic's answer when the mate is out of view.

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

from verifier import logic
from verifier.fuzz.properties import check
from verifier.loader import load_spec
from verifier.semantics import output_values, simulate
from verifier.sim.mate import load_mate

from test_agreement import circuits  # noqa: E402
from test_fuzz import _context  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
UNSEEN = ROOT / "tests" / "fuzz_regressions" / "opportunist_repaired-follow-slower-unseen.mate"


@settings(max_examples=200, deadline=None)
@given(circuits())
def test_an_empty_window_leaves_every_circuit_silent(circuit) -> None:  # type: ignore[no-untyped-def]
    window = 4
    run = simulate(circuit, {s.id: (0,) * window for s in circuit.sensors}, window)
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


def _unseen(spec: str):  # type: ignore[no-untyped-def]
    context = _context(ROOT / spec)
    path = load_mate(UNSEEN)
    trajectory = context.simulate(path, "unseen")
    return trajectory, check("follow-slower", context, path, key="unseen")


def test_an_unseen_retreating_mate_is_followed_too_fast_under_equation_1() -> None:
    trajectory, outcome = _unseen("spec/opportunist.spec")
    assert all(sector is None for tick in trajectory.ticks for sector, _ in tick.track)  # never in view
    assert {tick.action for tick in trajectory.ticks} == {"(L+,R+)"}
    assert outcome.exercised and outcome.failed, outcome.message  # the design's failure: the witness passes


def test_the_repaired_default_no_longer_follows_an_unseen_mate() -> None:
    # the same motion: only the logic's answer to silence changed, and with it the verdict
    trajectory, outcome = _unseen("spec/opportunist_repaired.spec")
    blind = [tick.action for tick in trajectory.ticks if all(sector is None for sector, _ in tick.track)]
    assert blind and set(blind) == {"(L-,R-)"}  # backing away while it sees nothing, until the mate comes into view
    assert outcome.exercised and not outcome.failed, outcome.message
