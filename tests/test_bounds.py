"""The ``bound`` obligations (spec/SEMANTICS.md, *Activity bounds*): a seizure the limits catch, a
circuit where they provably hold, seeded mistakes, witnesses replayed in the interpreter, and
``unknown`` under a solver limit (never a pass)."""

from __future__ import annotations

import dataclasses
from io import StringIO
from pathlib import Path

import pytest

from conftest import REPO
from verifier.counterexamples import BoundWitness
from verifier import model as m
from verifier.activity import figure
from verifier.bounds import check_bounds, maximise
from verifier.cli import main
from verifier.loader import load_spec
from verifier.results import KIND_ORDER, Status
from verifier.semantics import simulate
from verifier.smt.activity import a_priori_maximum
from verifier.stimulus import Track, sensor_inputs

BOUNDS = REPO / "tests" / "specs" / "bounds"
CALM, SEIZURE = BOUNDS / "calm.spec", BOUNDS / "seizure.spec"


def track_of(text: str) -> Track:
    """A witness as shown (``C3 _ L1``) back as a track."""
    return tuple((None, 0) if step == "_" else (step[0], int(step[1:])) for step in text.split())


def replay(vehicle: m.Vehicle, track: Track, quantity: m.Quantity) -> int:
    assert vehicle.stimulus is not None
    run = simulate(vehicle.circuit, sensor_inputs(vehicle.stimulus, vehicle.circuit, track), len(track))
    return figure(run, quantity).value


def with_limits(vehicle: m.Vehicle, steps: int, **limits: int) -> m.Vehicle:
    bounds = tuple(m.Bound(m.Quantity(name.replace("_", "-")), value) for name, value in limits.items())
    return dataclasses.replace(vehicle, bounds=m.Bounds(bounds, steps))


def test_the_calm_circuit_meets_its_limits_and_they_are_the_maxima() -> None:
    vehicle = load_spec(CALM)
    results = {o.id: o for o in check_bounds(vehicle)}
    assert list(results) == ["bound/spikes-per-step", "bound/rate", "bound/potential"]
    assert all(o.status is Status.PROVED for o in results.values()), [o.message for o in results.values()]
    assert [results[i].details["maximum"] for i in results] == [2, 4, 6]  # type: ignore[index]
    for o in results.values():
        details = o.details or {}
        assert details["steps"] == 8 and details["range"] == [details["maximum"]] * 2
        # the witness of each maximum replays in the interpreter to the figure claimed
        assert replay(vehicle, track_of(details["witness"]), m.Quantity(o.subject)) == details["maximum"]


def test_the_seizure_breaks_every_limit_with_a_witness_that_replays() -> None:
    vehicle = load_spec(SEIZURE)
    results = check_bounds(vehicle)
    assert [o.status for o in results] == [Status.VIOLATED] * 3
    witnesses = {o.subject: o.counterexample for o in results}
    assert all(isinstance(w, BoundWitness) for w in witnesses.values())
    reached = {name: w.reached for name, w in witnesses.items() if isinstance(w, BoundWitness)}
    assert reached == {"spikes-per-step": 3, "rate": 8, "potential": 33}
    for o in results:
        cex = o.counterexample
        assert isinstance(cex, BoundWitness)
        assert cex.reached > cex.limit
        assert replay(vehicle, track_of(cex.witness), m.Quantity(o.subject)) == cex.reached
        assert len(cex.run.steps) == 8  # the counterexample shows the whole run, step by step
        assert cex.to_json()["reached"] == cex.reached and len(cex.to_json()["steps"]) == 8  # type: ignore[arg-type]


def test_the_seizure_runs_away_with_the_run_length_and_the_calm_circuit_does_not() -> None:
    calm, seizure = load_spec(CALM), load_spec(SEIZURE)
    potential = m.Quantity.POTENTIAL
    calm_maxima = [maximise(calm, steps, (potential,))[potential] for steps in (4, 8, 12)]
    seizure_maxima = [maximise(seizure, steps, (potential,))[potential] for steps in (4, 8, 12)]
    assert all(x.exact for x in calm_maxima + seizure_maxima)
    assert [x.low for x in calm_maxima] == [6, 6, 6]
    assert [x.low for x in seizure_maxima] == [17, 33, 49]  # 16 more every 4 steps: it grows without end
    for x in seizure_maxima:
        assert replay(seizure, x.witness, potential) == x.low == x.reached.value


@pytest.mark.parametrize(("quantity", "maximum"), [("spikes-per-step", 2), ("rate", 4), ("potential", 6)])
def test_a_limit_one_below_the_maximum_is_violated_and_the_maximum_is_proved(quantity: str, maximum: int) -> None:
    calm = load_spec(CALM)
    name = quantity.replace("-", "_")
    low = check_bounds(with_limits(calm, 8, **{name: maximum - 1}))[0]
    assert low.status is Status.VIOLATED
    cex = low.counterexample
    assert isinstance(cex, BoundWitness)
    assert cex.reached == maximum and cex.limit == maximum - 1
    assert replay(calm, track_of(cex.witness), m.Quantity(quantity)) == maximum
    exact = check_bounds(with_limits(calm, 8, **{name: maximum}))[0]
    assert exact.status is Status.PROVED and exact.counterexample is None


def test_a_mutated_spec_text_with_a_limit_too_low_is_caught(tmp_path: Path, in_repo: Path) -> None:
    text = CALM.read_text("utf-8").replace("potential <= 6", "potential <= 5")
    assert text != CALM.read_text("utf-8")
    mutated = BOUNDS / "calm_mutated_tmp.spec"
    mutated.write_text(text, "utf-8")
    try:
        out, err = StringIO(), StringIO()
        code = main(["check", mutated.relative_to(REPO).as_posix(), "--only", "bound", "--json"], out=out, err=err)
    finally:
        mutated.unlink()
    assert code == 1, err.getvalue()
    assert '"id": "bound/potential"' in out.getvalue() and '"status": "violated"' in out.getvalue()
    assert f"calm_mutated_tmp.spec:{text.splitlines().index('  potential <= 5') + 1}:3" in out.getvalue()


def test_a_solver_limit_gives_unknown_never_a_pass() -> None:
    vehicle = with_limits(load_spec(REPO / "spec" / "opportunist_repaired.spec"), 8, potential=200)
    (result,) = check_bounds(vehicle, timeout_s=0.001)
    assert result.status is Status.UNKNOWN
    assert "timeout" in result.message or "canceled" in result.message, result.message
    assert result.counterexample is None


def test_only_bound_runs_the_bounds_alone(in_repo: Path) -> None:
    assert "bound" in KIND_ORDER and KIND_ORDER.index("bound") < KIND_ORDER.index("behaviour")
    out, err = StringIO(), StringIO()
    code = main(["check", SEIZURE.relative_to(REPO).as_posix(), "--only", "bound"], out=out, err=err)
    assert code == 1, err.getvalue()
    lines = [line.split()[1] for line in out.getvalue().splitlines() if line.startswith("  VIOLATED")]
    assert lines == ["bound/spikes-per-step", "bound/rate", "bound/potential"]
    assert "trace/" not in out.getvalue()


def test_the_rules_own_upper_limit_is_above_every_run() -> None:
    seizure = load_spec(SEIZURE)
    assert seizure.stimulus is not None
    for text in ("C3 C3 C3 C3 C3 C3 C3 C3", "C1 _ R2 C3 _ _ C2 C3", "_ _ _ _ _ _ _ _"):
        for quantity in m.Quantity:
            assert replay(seizure, track_of(text), quantity) <= a_priori_maximum(
                seizure.circuit, quantity, 8, seizure.stimulus.max_intensity)


def test_bounds_default_to_two_windows(tmp_path: Path) -> None:
    text = CALM.read_text("utf-8").replace("  steps 8      # two windows of 4\n", "")
    assert "steps" not in text.split("bounds {")[1]
    spec = BOUNDS / "calm_default_tmp.spec"
    spec.write_text(text, "utf-8")
    try:
        vehicle = load_spec(spec)
    finally:
        spec.unlink()
    assert vehicle.bounds is not None and vehicle.bounds.steps == 2 * 4
