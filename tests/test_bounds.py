"""The ``bound`` obligations (spec/SEMANTICS.md, *Activity bounds*): a seizure the limits catch, a
circuit where they provably hold, seeded mistakes, witnesses replayed in the interpreter, and
``unknown`` under a solver limit (never a pass)."""

from __future__ import annotations

import dataclasses
import itertools
import json
from io import StringIO
from pathlib import Path

import pytest

from conftest import REPO, copy_repaired
from verifier.counterexamples import BoundWitness
from verifier import model as m
from verifier.concrete.activity import figure, figures
from verifier.obligations.bounds import check_bounds, maximise
from verifier.cli import main
from verifier.lang.loader import load_spec
from verifier.results import KIND_ORDER, Status
from verifier.concrete.semantics import compile_circuit, run_circuit
from verifier.smt.activity import a_priori_maximum
from verifier.concrete.stimulus import Track, positions, sensor_inputs

BOUNDS = REPO / "tests" / "specs" / "bounds"
CALM, SEIZURE = BOUNDS / "calm.spec", BOUNDS / "seizure.spec"


def track_of(text: str) -> Track:
    """A witness as shown (``C3 _ L1``) back as a track."""
    return tuple((None, 0) if step == "_" else (step[0], int(step[1:])) for step in text.split())


def replay(vehicle: m.Vehicle, track: Track, quantity: m.Quantity) -> int:
    assert vehicle.stimulus is not None
    run = run_circuit(vehicle.circuit, sensor_inputs(vehicle.stimulus, vehicle.circuit, track), len(track))
    return figure(run, quantity).value


def with_limits(vehicle: m.Vehicle, steps: int, **limits: int) -> m.Vehicle:
    bounds = tuple(m.Bound(m.Quantity(name.replace("_", "-")), value) for name, value in limits.items())
    return dataclasses.replace(vehicle, bounds=m.Bounds(bounds, steps))


def test_the_calm_circuit_meets_its_limits_and_they_are_the_maxima() -> None:
    vehicle = load_spec(CALM)
    for windows, maxima in ((None, [2, 2, 6]), (2, [2, 4, 6])):  # one window by enumeration; two by z3
        results = {o.id: o for o in check_bounds(vehicle, windows=windows)}
        assert list(results) == ["bound/spikes-per-step", "bound/rate", "bound/potential"]
        assert all(o.status is Status.PROVED for o in results.values()), [o.message for o in results.values()]
        assert [results[i].details["maximum"] for i in results] == maxima  # type: ignore[index]
        for o in results.values():
            details = o.details or {}
            assert details["steps"] == 4 * (windows or 1) and details["range"] == [details["maximum"]] * 2
            assert details.get("engine") == ("enumerate" if windows is None else None)
            # the witness of each maximum replays in the interpreter to the figure claimed
            assert replay(vehicle, track_of(details["witness"]), m.Quantity(o.subject)) == details["maximum"]


def test_the_seizure_breaks_every_limit_with_a_witness_that_replays() -> None:
    vehicle = load_spec(SEIZURE)
    # within one window, a window has 4 steps: rate <= 4 holds; over two windows never reset, nothing does
    one = check_bounds(vehicle)
    assert [o.status for o in one] == [Status.VIOLATED, Status.PROVED, Status.VIOLATED]
    results = check_bounds(vehicle, windows=2)
    assert [o.status for o in results] == [Status.VIOLATED] * 3
    for run, expected, steps in ((one, {"spikes-per-step": 3, "potential": 17}, 4),
                                 (results, {"spikes-per-step": 3, "rate": 8, "potential": 33}, 8)):
        witnesses = {o.subject: o.counterexample for o in run if o.status is Status.VIOLATED}
        assert all(isinstance(w, BoundWitness) for w in witnesses.values())
        reached = {name: w.reached for name, w in witnesses.items() if isinstance(w, BoundWitness)}
        assert reached == expected
        for o in run:
            cex = o.counterexample
            if o.status is Status.PROVED:
                continue
            assert isinstance(cex, BoundWitness)
            assert cex.reached > cex.limit
            assert replay(vehicle, track_of(cex.witness), m.Quantity(o.subject)) == cex.reached
            assert len(cex.run.steps) == steps  # the counterexample shows the whole run, step by step
            assert cex.to_json()["reached"] == cex.reached and len(cex.to_json()["steps"]) == steps  # type: ignore[arg-type]


def test_enumeration_and_z3_agree_on_every_one_window_maximum() -> None:
    published = load_spec(REPO / "spec" / "opportunist.spec")
    for vehicle in (load_spec(CALM), load_spec(SEIZURE), with_limits(published, 4, spikes_per_step=99, rate=99,
                                                                     potential=999)):
        enumerated = {o.id: o.details for o in check_bounds(vehicle)}
        assert vehicle.stimulus is not None
        solved = maximise(vehicle, vehicle.stimulus.window, timeout_s=60.0)
        for quantity, found in solved.items():
            details = enumerated[f"bound/{quantity.value}"] or {}
            assert found.exact and details["maximum"] == found.low, (quantity, details, found)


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

@pytest.mark.parametrize(("quantity", "maximum"), [("spikes-per-step", 2), ("rate", 2), ("potential", 6)])
def test_a_limit_one_below_the_maximum_is_violated_and_the_maximum_is_proved(quantity: str, maximum: int) -> None:
    calm = load_spec(CALM)
    name = quantity.replace("-", "_")
    low = check_bounds(with_limits(calm, 4, **{name: maximum - 1}))[0]
    assert low.status is Status.VIOLATED
    cex = low.counterexample
    assert isinstance(cex, BoundWitness)
    assert cex.reached == maximum and cex.limit == maximum - 1
    assert replay(calm, track_of(cex.witness), m.Quantity(quantity)) == maximum
    exact = check_bounds(with_limits(calm, 4, **{name: maximum}))[0]
    assert exact.status is Status.PROVED and exact.counterexample is None


def _with_bounds(spec: Path, block: str) -> None:
    spec.write_text(spec.read_text("utf-8") + "\n" + block, "utf-8")


def test_a_seeded_too_low_bound_on_the_repaired_spec_is_violated_with_the_exact_maximum(tmp_path: Path) -> None:
    spec = copy_repaired(tmp_path)
    vehicle = load_spec(spec)
    assert vehicle.stimulus is not None
    # the interpreter over every window (the other execution of the semantics) gives the maximum to find
    compiled = compile_circuit(vehicle.circuit)
    most: dict[str, int] = {}
    for track in itertools.product(positions(vehicle.stimulus), repeat=vehicle.stimulus.window):
        run = run_circuit(compiled, sensor_inputs(vehicle.stimulus, vehicle.circuit, track), vehicle.stimulus.window)
        for quantity, found in figures(run).items():
            most[quantity.value] = max(most.get(quantity.value, 0), found.value)
    _with_bounds(spec, f"bounds {{\n  spikes-per-step <= {most['spikes-per-step']}\n"
                       f"  potential <= {most['potential'] - 1}\n}}\n")
    out, err = StringIO(), StringIO()
    code = main(["check", str(spec), "--only", "bound", "--json"], out=out, err=err)
    assert code == 1, err.getvalue()
    document = json.loads(out.getvalue())
    by_id = {o["id"]: o for o in document["obligations"]}
    assert by_id["bound/spikes-per-step"]["status"] == "proved"
    assert f"the maximum is {most['spikes-per-step']}, reached" in by_id["bound/spikes-per-step"]["message"]
    wrong = by_id["bound/potential"]
    assert wrong["status"] == "violated"
    assert wrong["details"]["maximum"] == most["potential"] and wrong["details"]["engine"] == "enumerate"
    witness = wrong["details"]["witness"]
    assert f"potential reaches {most['potential']} > {most['potential'] - 1}" in wrong["message"]
    assert f"on the input {witness}," in wrong["message"] and "is the maximum" in wrong["message"]
    assert replay(vehicle, track_of(witness), m.Quantity.POTENTIAL) == most["potential"]
    assert wrong["location"].endswith(f"opportunist_repaired.spec:{len(spec.read_text('utf-8').splitlines()) - 1}:3")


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
    vehicle = with_limits(load_spec(REPO / "spec" / "opportunist_repaired.spec"), 4, potential=200)
    (result,) = check_bounds(vehicle, timeout_s=0.001, windows=2)  # z3 decides runs of several windows
    assert result.status is Status.UNKNOWN
    assert "timeout" in result.message or "canceled" in result.message, result.message
    assert result.counterexample is None


def test_only_bound_runs_the_bounds_alone(in_repo: Path) -> None:
    assert "bound" in KIND_ORDER and KIND_ORDER.index("bound") < KIND_ORDER.index("behaviour")
    out, err = StringIO(), StringIO()
    code = main(["check", SEIZURE.relative_to(REPO).as_posix(), "--only", "bound"], out=out, err=err)
    assert code == 1, err.getvalue()
    lines = [line.split()[1] for line in out.getvalue().splitlines() if line.startswith("  VIOLATED")]
    assert lines == ["bound/spikes-per-step", "bound/potential"]
    assert "trace/" not in out.getvalue()
    out, err = StringIO(), StringIO()
    code = main(["check", SEIZURE.relative_to(REPO).as_posix(), "--only", "bound", "--activity", "2"], out=out, err=err)
    assert code == 1, err.getvalue()
    lines = [line.split()[1] for line in out.getvalue().splitlines() if line.startswith("  VIOLATED")]
    assert lines == ["bound/spikes-per-step", "bound/rate", "bound/potential"]
    assert "a run of 8 steps from rest (2 windows of 4, never reset)" in out.getvalue()


def test_activity_is_opt_in_says_its_cost_and_needs_a_bounds_block(in_repo: Path,
                                                                   capsys: pytest.CaptureFixture[str]) -> None:
    out = StringIO()
    assert main(["check", "--help"], out=out, err=StringIO()) == 0
    shown = " ".join((out.getvalue() + capsys.readouterr().out).split())
    assert "--activity K" in shown and "costs far more" in shown and "milliseconds for one window" in shown
    code = main(["check", "spec/opportunist.spec", "--activity", "2"], out=StringIO(), err=(err := StringIO()))
    assert code == 2 and "has none" in err.getvalue()
    code = main(["check", SEIZURE.relative_to(REPO).as_posix(), "--activity", "0"], out=StringIO(), err=(err := StringIO()))
    assert code == 2 and "--activity" in err.getvalue()


def test_the_rules_own_upper_limit_is_above_every_run() -> None:
    seizure = load_spec(SEIZURE)
    assert seizure.stimulus is not None
    for text in ("C3 C3 C3 C3 C3 C3 C3 C3", "C1 _ R2 C3 _ _ C2 C3", "_ _ _ _ _ _ _ _"):
        for quantity in m.Quantity:
            assert replay(seizure, track_of(text), quantity) <= a_priori_maximum(
                seizure.circuit, quantity, 8, seizure.stimulus.max_intensity)


def test_a_bound_is_over_one_window_and_a_steps_line_is_a_located_error(tmp_path: Path) -> None:
    vehicle = load_spec(CALM)
    assert vehicle.bounds is not None and vehicle.stimulus is not None
    assert vehicle.bounds.steps == vehicle.stimulus.window == 4
    text = CALM.read_text("utf-8").replace("  potential <= 6\n", "  potential <= 6\n  steps 8\n")
    spec = BOUNDS / "calm_steps_tmp.spec"
    spec.write_text(text, "utf-8")
    try:
        err = StringIO()
        code = main(["check", str(spec)], out=StringIO(), err=err)
    finally:
        spec.unlink()
    line = text.splitlines().index("  steps 8") + 1
    assert code == 2 and f"calm_steps_tmp.spec:{line}:" in err.getvalue(), err.getvalue()
    assert "one control window" in err.getvalue() and "--activity K" in err.getvalue()
