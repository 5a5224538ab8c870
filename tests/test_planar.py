"""bvverify planar: no-collision over every planar mate motion of a class, by a finite abstraction
(verifier/sim/planar.py, verifier/sim/planar_paths.py).

Soundness is held to the simulator: random closed-loop runs of the class (tests/planar_runs.py), each of whose
abstract image must be a path of the abstraction -- its first state initial, each window among the codes its state
allows, each next state a successor by the decision taken, each tick with a sample within the clearance an unsafe
state.  Here 10^4 runs of the repaired design and 1,500 of the published one on the coarse grid, 300 each on the fine
one (about 40 s); benchmarks/bench_planar.py runs 10^4 per design on the coarse grid
(benchmarks/results/issue28_status.md).  A mate that outruns the abstraction's reach is caught, so the check can
fail.  Verdicts: the repaired design is refuted (it reverses blind into a mate behind it), its
counterexample replayed by `sim`; a slow mate starting in view is proved for every horizon, after the coarse grid's
counterexamples are shown spurious; a path no motion realises is recognised as spurious, never reported."""

from __future__ import annotations

import dataclasses
import io
import math
from pathlib import Path

import pytest

from planar_runs import check_runs
from verifier import api
from verifier.cli import main
from verifier.results import Status
from verifier.sim.behaviour import default_body_path
from verifier.sim.planar import GRIDS, Abstraction, PlanarClass, abstract
from verifier.sim.planar_paths import Spurious, concretise, prove_planar, realise
from verifier.sim.vehicle import load_body

ROOT = Path(__file__).resolve().parent.parent
EVERYWHERE = PlanarClass((0.4, 2.0), math.pi, 0.3)
SLOW_IN_VIEW = PlanarClass((0.4, 2.0), math.radians(45), 0.1)


def _run(*argv: str) -> tuple[int, str]:
    out = io.StringIO()
    code = main(list(argv), out=out, err=io.StringIO())
    return code, out.getvalue()


def _load(name: str):  # type: ignore[no-untyped-def]
    vehicle = api.load(ROOT / "spec" / name)
    body = load_body(default_body_path(vehicle))
    return vehicle, body, next(c for c in vehicle.contracts if c.id == "no-collision")


@pytest.mark.parametrize(("spec", "runs"), [("opportunist.spec", 1_500), ("opportunist_repaired.spec", 10_000)])
def test_every_random_run_is_a_path_of_the_abstraction(spec: str, runs: int) -> None:
    vehicle, body, _ = _load(spec)
    coarse = abstract(vehicle, body, EVERYWHERE, 0.2, GRIDS[0])
    collided, ticks, problems = check_runs(coarse, runs, seed=28)
    assert not problems, problems[:3]
    assert ticks == runs * 12 and collided > runs // 30  # the runs do press the vehicle, and collide
    fine = abstract(vehicle, body, EVERYWHERE, 0.2, GRIDS[1])
    collided, _, problems = check_runs(fine, 300, seed=29)
    assert not problems and collided > 10, problems[:3]


def test_the_soundness_check_catches_a_mate_faster_than_the_abstraction_allows() -> None:
    vehicle, body, _ = _load("opportunist_repaired.spec")
    slow = abstract(vehicle, body, dataclasses.replace(EVERYWHERE, speed=0.02), 0.2, GRIDS[0])
    fast = Abstraction(vehicle, body, EVERYWHERE, 0.2, GRIDS[0], slow.controller)
    fast.reach = slow.reach  # the mate moves at 0.3 m/s, the abstraction believes 0.02
    fast.klass = EVERYWHERE
    _, _, problems = check_runs(fast, 40, seed=3)
    assert any("not a successor" in p for p in problems), problems[:3]


def test_the_repaired_design_reverses_blind_into_a_mate_behind_it_and_sim_replays_it(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    code, out = _run("planar", "spec/opportunist_repaired.spec", "--save-dir", str(tmp_path / "motions"))
    assert code == 1 and "VIOLATED  planar/no-collision" in out, out
    saved = tmp_path / "motions" / "planar-no-collision.mate"
    code, replay = _run("sim", "spec/opportunist_repaired.spec", "--mate", str(saved), "-o", str(tmp_path / "sim"))
    line = next(x for x in replay.splitlines() if "behaviour/no-collision" in x)
    assert line.split()[0] == "violated"  # not beyond the body: the flee witness, at rest, keeps clear
    assert line.split("clearance: ", 1)[1] in out  # the same closest approach, to the millimetre


def test_a_slow_mate_that_starts_in_view_is_proved_for_every_horizon_after_a_refinement() -> None:
    vehicle, body, contract = _load("opportunist_repaired.spec")
    result = prove_planar(vehicle, body, contract, SLOW_IN_VIEW)
    assert result.status is Status.PROVED and "for every horizon" in result.message, result.message
    # the coarse grid's counterexamples were all spurious: unknown there, never a violation, and refined
    assert result.spurious > 0 and "first, on a coarser grid" in result.message and "spurious" in result.message


def test_an_abstract_path_no_motion_realises_is_spurious() -> None:
    vehicle, body, contract = _load("opportunist_repaired.spec")
    abstraction = abstract(vehicle, body, SLOW_IN_VIEW, 0.2, GRIDS[0])
    start = next(state for state in abstraction.initial() if abstraction.cells[state[0], 0] >= 1.9)
    near = next(code for code in abstraction.regions if code[0] == ("C", 3))[0]
    # the mate starts at least 1.9 m ahead, and is read in the near bin (0.5 m) a quarter of a second later
    path = [(start, ((None, 0), near, near, near)), (start, None)]
    outcome = realise(abstraction, path, 0)
    assert isinstance(outcome, Spurious), outcome
    assert isinstance(concretise(abstraction, path, 0, contract), Spurious)


def test_other_contracts_are_not_decided(monkeypatch: pytest.MonkeyPatch) -> None:
    # a circuit that reads the tick context gets a seeded search instead: tests/test_planar_search.py
    monkeypatch.chdir(ROOT)
    code, out = _run("planar", "spec/opportunist_repaired.spec", "--contract", "escape-faster")
    assert code == 3 and "not decided" in out, out


@pytest.mark.parametrize(("argv", "message"), [
    (["--bearing", "0"], "--bearing must be in (0, 180]"),
    (["--speed", "-1"], "--speed must be 0..10"),
    (["--ring", "0.001"], "--ring must be 0.01..1"),
    (["--contract", "nope"], "no contract 'nope'"),
])
def test_bad_options_are_usage_errors(argv: list[str], message: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    err = io.StringIO()
    assert main(["planar", "spec/opportunist_repaired.spec", *argv], out=io.StringIO(), err=err) == 2
    assert message in err.getvalue() and "Traceback" not in err.getvalue()
