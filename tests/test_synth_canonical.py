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
import re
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


# the per-neuron route (verifier/synth/by_neuron.py) against the one-query route ------------------------------


def _tiny_with_table(directory: Path, seed: int) -> Path:
    """tiny.spec with its table computed by the interpreter from a random circuit within its template (X -> Y
    present, so a circuit in which every neuron feeds on exists)."""
    rng = random.Random(seed)
    spec = tiny_copy(directory)
    vehicle = load_for_synthesis(spec)
    assert vehicle.stimulus is not None

    def synapse(source: str, target: str, present: bool) -> list[m.Synapse]:
        if not present:
            return []
        weight = rng.choice([1, -1, 2, -2])
        kind = m.SynapseKind.EXCITATORY if weight > 0 else m.SynapseKind.INHIBITORY
        return [m.Synapse(source, target, kind, abs(weight), rng.randint(0, 1))]

    old = vehicle.circuit
    neurons = tuple(m.Neuron(n.id, n.partition, rng.randint(1, 3), n.span) for n in old.neurons)
    synapses = (*synapse("bR", "X", rng.random() < 0.8), *synapse("bL", "X", rng.random() < 0.8),
                *synapse("X", "Y", True))
    made = m.Circuit(old.sensors, neurons, synapses, old.outputs, old.readout, old.span, old.readout_span)
    text = spec.read_text()
    for scenario in ("RLA", "RLS", "LRA", "LRD"):
        inputs = synth.scenario_inputs(vehicle.stimulus, made, vehicle.scenario(scenario).motion)
        final = synth.run_circuit(made, inputs, vehicle.stimulus.window).final
        text = re.sub(rf"row {scenario}: .*", f"row {scenario}: {final['X']} {final['Y']}", text)
    spec.write_text(text)
    return spec


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_the_per_neuron_route_finds_what_the_one_query_route_finds(tmp_path: Path, seed: int,
                                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    vehicle = load_for_synthesis(_tiny_with_table(tmp_path, seed))
    routes = []
    decomposed = synth.synthesize(vehicle, timeout_s=60)
    monkeypatch.setattr(synth, "_BY_NEURON", lambda *args: None)
    whole = synth.synthesize(vehicle, timeout_s=60)
    for result in (decomposed, whole):
        routes.append((result.status, numbers(result.circuit) if result.circuit is not None else None))
    assert routes[0] == routes[1]
    assert decomposed.status is synth.SynthStatus.SAT


def test_the_enumerated_runs_are_the_interpreters() -> None:
    # one neuron reading two sources, every configuration with two synapses and threshold 2: the final potentials
    # the enumeration keeps are exactly the interpreter's
    from verifier.synth import neurons as enum
    rng = random.Random(5)
    window = 4
    values = [[tuple(rng.randint(0, 3) for _ in range(window)) for _ in range(3)] for _ in range(2)]
    options = [enum.synapse_options(v, range(0, 3), (1, -1, 2, -2), window) for v in values]
    target = {row: 2 for row in range(3)}
    found = enum.level(options, 2, range(2, 3), target)
    kept = set(enum.configurations(found))
    sensors = (m.Sensor("a", m.SensorKind.RANGE, None), m.Sensor("b", m.SensorKind.RANGE, None))
    for i, a in enumerate(options[0]):
        for j, b in enumerate(options[1]):
            synapses = tuple(m.Synapse(src, "n", m.SynapseKind.EXCITATORY if o.weight > 0 else m.SynapseKind.INHIBITORY,
                                       abs(o.weight), o.delay) for src, o in (("a", a), ("b", b)))
            circuit = m.Circuit(sensors, (m.Neuron("n", None, 2),), synapses, ("n",), 1)
            finals = [synth.run_circuit(circuit, {"a": values[0][row], "b": values[1][row]}, window).final["n"]
                      for row in range(3)]
            assert ((2, ((0, i), (1, j))) in kept) == all(f == 2 for f in finals)
