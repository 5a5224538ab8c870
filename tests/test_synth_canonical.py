"""Canonical synthesis (spec/SEMANTICS.md, *The canonical optimum*): synth keeps the least optimum of each layer
in a fixed order, whatever route z3 takes, and no ``check`` verdict depends on which optimum that is.

The perturbed runs change z3's seeds (``random_seed``, ``smt.random_seed``, ``sat.random_seed``) and shuffle the
order in which every query's assertions are added; the circuit must come out byte for byte the same.
"""

from __future__ import annotations

import dataclasses
import io
import json
import random
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import z3

from conftest import REPO
from verifier import model as m
from verifier.synth import circuit as synth
from verifier.obligations.runner import run_checks
from verifier.cli import main
from verifier.lang.loader import load_for_synthesis, load_spec
from verifier.synth.alternatives import numbers
from verifier.smt.least import Choice, Cost, least_model

DATA = REPO / "tests" / "data" / "alternatives"
TINY = REPO / "tests" / "specs" / "synth" / "tiny.spec"


@pytest.fixture
def perturbed(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """z3 with other seeds and every query's assertions in a shuffled order."""
    shuffle = random.Random(7)

    def seeded(solver: z3.Solver | z3.Optimize, timeout_ms: int) -> None:
        solver.set("timeout", timeout_ms)
        solver.set("random_seed", 11)

    monkeypatch.setattr(synth, "_seeded", seeded)
    monkeypatch.setattr(synth, "_assert_all", _shuffling(shuffle))
    z3.set_param("smt.random_seed", 5)
    z3.set_param("sat.random_seed", 5)
    try:
        yield
    finally:
        z3.set_param("smt.random_seed", 0)
        z3.set_param("sat.random_seed", 0)


def tiny_copy(directory: Path) -> Path:
    (directory / "spec").mkdir()
    (directory / "models").mkdir()
    spec = directory / "spec" / "tiny.spec"
    shutil.copyfile(TINY, spec)
    return spec


def test_the_least_model_is_the_least_in_the_order() -> None:
    # x, y in 0..7 with x + y >= 6 and x != y: both below 4 is impossible (3 + 2 < 6), so one is big; then
    # x is the least it can be (0), and y the least after it (6)
    x, y = z3.BitVecs("x y", 4)
    solver = z3.Solver()
    solver.add(z3.ULE(x, 7), z3.ULE(y, 7), z3.UGE(z3.ZeroExt(1, x) + z3.ZeroExt(1, y), 6), x != y)
    found = least_model(solver, [Cost("big", ((z3.UGE(x, 4), 1), (z3.UGE(y, 4), 1)))],
                        [Choice(x, tuple(z3.BitVecVal(v, 4) for v in range(8))),
                         Choice(y, tuple(z3.BitVecVal(v, 4) for v in range(8)))])
    assert found.status == z3.sat and found.model is not None and found.costs == (1,)
    assert (found.model.eval(x).as_long(), found.model.eval(y).as_long()) == (0, 6)


def test_an_unknown_query_is_never_an_answer() -> None:
    x = z3.BitVec("x", 8)
    solver = z3.Solver()
    solver.set("timeout", 1)
    solver.add(x * x * x == 77 * x + 3)  # hard enough not to be decided in a millisecond, or unsat
    found = least_model(solver, [], [Choice(x, tuple(z3.BitVecVal(v, 8) for v in range(256)))])
    assert found.status != z3.sat or found.model is not None
    if found.status == z3.unknown:
        assert found.model is None and found.reason


def _shuffling(shuffle: random.Random) -> Callable[[z3.Solver | z3.Optimize, list[z3.BoolRef]], None]:
    def assert_all(solver: z3.Solver | z3.Optimize, constraints: list[z3.BoolRef]) -> None:
        solver.add(*shuffle.sample(list(constraints), len(constraints)))
    return assert_all


def test_a_perturbed_solver_gives_the_same_tiny_circuit(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    vehicle = load_for_synthesis(tiny_copy(tmp_path))
    plain = synth.synthesize(vehicle, timeout_s=60)
    assert plain.circuit is not None
    for seed in (1, 2, 3):
        monkeypatch.setattr(synth, "_assert_all", _shuffling(random.Random(seed)))
        z3.set_param("smt.random_seed", seed)
        z3.set_param("sat.random_seed", seed)
        try:
            again = synth.synthesize(vehicle, timeout_s=60)
        finally:
            z3.set_param("smt.random_seed", 0)
            z3.set_param("sat.random_seed", 0)
        assert again.circuit is not None and numbers(again.circuit) == numbers(plain.circuit)


def test_a_perturbed_solver_reproduces_the_committed_published_circuit_byte_for_byte(
        perturbed: None, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(REPO)  # the header records the command, relative to the root
    out, err = io.StringIO(), io.StringIO()
    code = main(["synth", "spec/opportunist.spec", "--check"], out=out, err=err)
    assert code == 0, out.getvalue() + err.getvalue()
    assert "models/opportunist/circuit.bvm is up to date" in out.getvalue()


def _verdicts(vehicle: m.Vehicle) -> dict[str, str]:
    return {o.id: o.status.value for o in run_checks(vehicle).obligations}


def _circuit_of(vehicle: m.Vehicle, recorded: dict[str, object]) -> m.Circuit:
    thresholds = recorded["thresholds"]
    synapses = recorded["synapses"]
    assert isinstance(thresholds, dict) and isinstance(synapses, list)
    old = vehicle.circuit
    return dataclasses.replace(
        old, neurons=tuple(dataclasses.replace(n, threshold=thresholds[n.id]) for n in old.neurons),
        synapses=tuple(m.Synapse(s, t, m.SynapseKind.EXCITATORY if w > 0 else m.SynapseKind.INHIBITORY, abs(w), d)
                       for s, t, w, d in synapses))


@pytest.mark.parametrize("name", ["opportunist", "opportunist_repaired"])
def test_every_verdict_is_the_same_on_the_committed_circuit_and_on_the_recorded_alternatives(name: str) -> None:
    """The committed (canonical) circuit and other reconstructions of the same spec recorded in
    tests/data/alternatives (benchmarks/record_alternatives.py; the circuit committed before issue 30 among them)
    give every obligation of ``check`` the same verdict."""
    spec = REPO / "spec" / f"{name}.spec"
    vehicle = load_spec(spec)
    recorded = json.loads((DATA / f"{name}.json").read_text("utf-8"))
    circuits = [_circuit_of(vehicle, r) for r in recorded["reconstructions"]]
    assert len({numbers(c) for c in circuits}) == len(circuits) >= 2
    assert numbers(vehicle.circuit) in {numbers(c) for c in circuits}, "the committed circuit is one of them"
    expected = _verdicts(vehicle)
    for circuit, record in zip(circuits, recorded["reconstructions"]):
        if numbers(circuit) == numbers(vehicle.circuit):
            continue
        assert _verdicts(dataclasses.replace(vehicle, circuit=circuit)) == expected, record["name"]
