"""Boundary tests pinning each rule of spec/SEMANTICS.md.

Every rule test runs on each execution of the semantics: the interpreter, the z3
encoding with concrete inputs (simplified to constants), and the z3 encoding with
symbolic inputs fixed by constraints and solved.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import pytest
import z3

from verifier.model import (
    Circuit,
    Depth,
    Horizontal,
    Motion,
    Neuron,
    Sensor,
    SensorKind,
    Stimulus,
    Synapse,
    SynapseKind,
)
from verifier.concrete.semantics import (
    Run,
    compile_circuit,
    evaluation_order,
    output_values,
    run_circuit,
)
from verifier.smt.encode import (
    encode_circuit,
    run_from_model,
    step_name,
    symbolic_inputs,
)
from verifier.concrete.stimulus import mate_track, scenario_inputs, sector_order, sensor_inputs

Inputs = Mapping[str, Sequence[int]]
Execute = Callable[[Circuit, Inputs, int], Run]


# Builders -------------------------------------------------------------------


def sensor(name: str, sector: str | None = None) -> Sensor:
    if sector is None:
        return Sensor(name, SensorKind.RANGE, None)
    return Sensor(name, SensorKind.BEARING, sector)


def neuron(name: str, threshold: int) -> Neuron:
    return Neuron(name, None, threshold)


def syn(source: str, target: str, weight: int, delay: int = 0) -> Synapse:
    kind = SynapseKind.EXCITATORY if weight > 0 else SynapseKind.INHIBITORY
    return Synapse(source, target, kind, abs(weight), delay)


def circuit(
    sensors: Sequence[Sensor],
    neurons: Sequence[Neuron],
    synapses: Sequence[Synapse],
    outputs: Sequence[str] = (),
    readout: int = 1,
) -> Circuit:
    return Circuit(tuple(sensors), tuple(neurons), tuple(synapses), tuple(outputs), readout)


# The three executions ---------------------------------------------------------


def _interpreter(c: Circuit, inputs: Inputs, window: int) -> Run:
    return run_circuit(c, inputs, window)


def _concrete_inputs(inputs: Inputs) -> dict[tuple[str, int], int]:
    return {(name, t): v for name, values in inputs.items() for t, v in enumerate(values, start=1)}


def _z3_simplify(c: Circuit, inputs: Inputs, window: int) -> Run:
    ctx = z3.Context()
    return run_from_model(encode_circuit(c, window, _concrete_inputs(inputs), ctx))


def _z3_solve(c: Circuit, inputs: Inputs, window: int) -> Run:
    ctx = z3.Context()
    variables = symbolic_inputs(c, window, ctx)
    encoding = encode_circuit(c, window, variables, ctx)
    solver = z3.Solver(ctx=ctx)
    given = _concrete_inputs(inputs)
    for key, var in variables.items():
        solver.add(var == given.get(key, 0))
    assert solver.check() == z3.sat
    return run_from_model(encoding, solver.model())


@pytest.fixture(
    params=[_interpreter, _z3_simplify, _z3_solve],
    ids=["interpreter", "z3-simplify", "z3-solve"],
)
def execute(request: pytest.FixtureRequest) -> Execute:
    return request.param  # type: ignore[no-any-return]


# Time window -------------------------------------------------------------------

ONE = circuit([sensor("s")], [neuron("a", 2)], [syn("s", "a", 1)], outputs=["a"])


def test_first_step_counts(execute: Execute) -> None:
    run = execute(ONE, {"s": [2, 0, 0]}, 3)
    assert run.potentials["a"] == (2, 0, 0)
    assert run.spikes["a"] == (True, False, False)


def test_last_step_counts(execute: Execute) -> None:
    run = execute(ONE, {"s": [0, 0, 3]}, 3)
    assert run.potentials["a"] == (0, 0, 3)
    assert run.spikes["a"] == (False, False, True)
    assert run.final == {"a": 1}


# Threshold and reset ------------------------------------------------------------


def test_exactly_at_threshold_spikes(execute: Execute) -> None:
    run = execute(ONE, {"s": [2]}, 1)
    assert run.spikes["a"] == (True,)
    assert run.residuals["a"] == (0,)


def test_one_below_threshold_does_not_spike_and_accumulates(execute: Execute) -> None:
    run = execute(ONE, {"s": [1, 1]}, 2)
    assert run.potentials["a"] == (1, 2)
    assert run.spikes["a"] == (False, True)
    assert run.residuals["a"] == (1, 0)


def test_soft_reset_leaves_the_excess(execute: Execute) -> None:
    run = execute(ONE, {"s": [5, 0, 0]}, 3)
    # 5 >= 2: one spike, 3 carried; 3 >= 2 again: one spike, 1 carried; no leak.
    assert run.potentials["a"] == (5, 3, 1)
    assert run.spikes["a"] == (True, True, False)
    assert run.residuals["a"] == (3, 1, 1)
    assert run.final == {"a": 1}


def test_floor_at_zero_after_inhibition(execute: Execute) -> None:
    c = circuit(
        [sensor("e"), sensor("i")],
        [neuron("a", 3)],
        [syn("e", "a", 1), syn("i", "a", -4)],
    )
    run = execute(c, {"e": [2, 0, 3], "i": [0, 1, 0]}, 3)
    # 2, then max(0, 2 - 4) = 0 (not -2), then 0 + 3 = 3 spikes.
    assert run.potentials["a"] == (2, 0, 3)
    assert run.spikes["a"] == (False, False, True)
    assert run.residuals["a"] == (2, 0, 0)


def test_floor_when_just_below_zero(execute: Execute) -> None:
    c = circuit(
        [sensor("e"), sensor("i")],
        [neuron("a", 3)],
        [syn("e", "a", 1), syn("i", "a", -3)],
    )
    run = execute(c, {"e": [2, 0, 3], "i": [0, 1, 0]}, 3)
    # 2 - 3 = -1 floors to 0, so 3 more reach the threshold.
    assert run.potentials["a"] == (2, 0, 3)
    assert run.spikes["a"] == (False, False, True)


def test_inhibition_and_excitation_in_one_step_are_summed_before_the_floor(
    execute: Execute,
) -> None:
    c = circuit(
        [sensor("e"), sensor("i")],
        [neuron("a", 2)],
        [syn("e", "a", 3), syn("i", "a", -2)],
    )
    run = execute(c, {"e": [1], "i": [1]}, 1)
    assert run.potentials["a"] == (1,)


def test_parallel_synapses_add(execute: Execute) -> None:
    c = circuit([sensor("s")], [neuron("a", 4)], [syn("s", "a", 2), syn("s", "a", 2)])
    assert execute(c, {"s": [1]}, 1).spikes["a"] == (True,)


# Delays -----------------------------------------------------------------------------


def test_delay_zero_arrives_in_the_same_step(execute: Execute) -> None:
    c = circuit(
        [sensor("s")],
        [neuron("a", 1), neuron("b", 1)],
        [syn("s", "a", 1), syn("a", "b", 1, 0)],
    )
    run = execute(c, {"s": [1, 0]}, 2)
    assert run.spikes["a"] == (True, False)
    assert run.spikes["b"] == (True, False)


@pytest.mark.parametrize("delay", [1, 2, 3])
def test_spike_at_t_with_delay_d_arrives_at_t_plus_d(execute: Execute, delay: int) -> None:
    c = circuit(
        [sensor("s")],
        [neuron("a", 1), neuron("b", 1)],
        [syn("s", "a", 1), syn("a", "b", 1, delay)],
    )
    window = 1 + delay
    run = execute(c, {"s": [1]}, window)
    assert run.spikes["a"] == (True,) + (False,) * delay
    assert run.spikes["b"] == (False,) * delay + (True,)


def test_spike_arriving_after_the_window_is_lost(execute: Execute) -> None:
    c = circuit(
        [sensor("s")],
        [neuron("a", 1), neuron("b", 1)],
        [syn("s", "a", 1), syn("a", "b", 1, 2)],
    )
    run = execute(c, {"s": [0, 1]}, 3)  # a spikes at 2, would arrive at 4 > T
    assert run.spikes["a"] == (False, True, False)
    assert run.potentials["b"] == (0, 0, 0)
    assert run.final["b"] == 0


def test_sensor_delay(execute: Execute) -> None:
    c = circuit([sensor("s")], [neuron("a", 9)], [syn("s", "a", 2, 2)])
    run = execute(c, {"s": [3, 0, 0, 1]}, 5)
    # s(1) arrives at step 3, s(4) at step 6 > T: lost.
    assert run.potentials["a"] == (0, 0, 6, 6, 6)


def test_input_before_step_one_is_zero(execute: Execute) -> None:
    # A delayed excitatory synapse and a delayed self-inhibition: at t <= d both read
    # x(t - d) with t - d < 1, i.e. 0.
    c = circuit(
        [sensor("s")],
        [neuron("a", 5)],
        [syn("s", "a", 1, 0), syn("s", "a", 4, 2), syn("a", "a", -3, 1)],
    )
    run = execute(c, {"s": [1, 1, 1]}, 3)
    assert run.potentials["a"] == (1, 2, 7)


# Same-step order -------------------------------------------------------------------


CHAIN = circuit(
    [sensor("s")],
    # listed against the chain's direction
    [neuron("c", 1), neuron("b", 1), neuron("a", 1)],
    [syn("s", "a", 1), syn("a", "b", 1, 0), syn("b", "c", 1, 0)],
    outputs=["c"],
)


def test_zero_delay_chain_is_evaluated_in_topological_order(execute: Execute) -> None:
    assert evaluation_order(CHAIN) == ("a", "b", "c")
    run = execute(CHAIN, {"s": [1, 0]}, 2)
    assert list(run.potentials) == ["c", "b", "a"]  # reported in listing order
    for name in "abc":
        assert run.spikes[name] == (True, False)


def test_zero_delay_inhibition_in_the_same_step(execute: Execute) -> None:
    c = circuit(
        [sensor("s")],
        [neuron("out", 2), neuron("gate", 1)],
        [syn("s", "out", 2), syn("s", "gate", 1), syn("gate", "out", -2, 0)],
    )
    run = execute(c, {"s": [1]}, 1)
    assert run.spikes["gate"] == (True,)
    assert run.potentials["out"] == (0,)


def test_evaluation_order_ties_follow_listing_order() -> None:
    c = circuit(
        [sensor("s")],
        [neuron("z", 1), neuron("y", 1), neuron("x", 1), neuron("w", 1)],
        # y -> w at delay 0; x -> z at delay 1 (no ordering constraint)
        [syn("y", "w", 1, 0), syn("x", "z", 1, 1)],
    )
    assert evaluation_order(c) == ("z", "y", "x", "w")


def test_evaluation_order_smallest_ready_first() -> None:
    c = circuit(
        [],
        [neuron("p", 1), neuron("q", 1), neuron("r", 1)],
        [syn("r", "p", 1, 0)],
    )
    assert evaluation_order(c) == ("q", "r", "p")


@pytest.mark.parametrize(
    "synapses",
    [
        [syn("a", "a", 1, 0)],
        [syn("a", "b", 1, 0), syn("b", "a", -1, 0)],
        [syn("a", "b", 1, 0), syn("b", "c", 1, 0), syn("c", "a", 1, 0)],
    ],
    ids=["self-loop", "two-cycle", "three-cycle"],
)
def test_zero_delay_cycle_is_rejected(execute: Execute, synapses: list[Synapse]) -> None:
    c = circuit([sensor("s")], [neuron("a", 1), neuron("b", 1), neuron("c", 1)], synapses)
    with pytest.raises(ValueError, match="zero-delay cycle"):
        evaluation_order(c)
    with pytest.raises(ValueError, match="zero-delay cycle"):
        execute(c, {}, 1)


def test_delayed_cycle_is_allowed(execute: Execute) -> None:
    c = circuit(
        [sensor("s")],
        [neuron("a", 1), neuron("b", 1)],
        [
            syn("s", "a", 1),
            syn("a", "b", 1, 0),
            syn("b", "a", 1, 1),
            syn("a", "a", -1, 1),
        ],
    )
    run = execute(c, {"s": [1]}, 3)
    # t1: a=1 spikes, b=1 spikes; t2: a gets +1 (b) -1 (self) = 0; t3: nothing.
    assert run.spikes["a"] == (True, False, False)
    assert run.spikes["b"] == (True, False, False)


# Readout ------------------------------------------------------------------------------


def test_readout_is_final_potential_at_least_readout() -> None:
    c = circuit(
        [sensor("s")],
        [neuron("lo", 5), neuron("hi", 5), neuron("zero", 1)],
        [syn("s", "lo", 1), syn("s", "hi", 2)],
        outputs=["zero", "hi", "lo"],
        readout=2,
    )
    run = run_circuit(c, {"s": [1]}, 1)
    assert run.final == {"lo": 1, "hi": 2, "zero": 0}
    assert output_values(c, run) == (False, True, False)  # in circuit.outputs order


def test_readout_uses_the_potential_after_the_last_reset(execute: Execute) -> None:
    # a reaches 2 = threshold at the last step and resets to 0: false with readout 1.
    run = execute(ONE, {"s": [0, 2]}, 2)
    assert run.final == {"a": 0}
    assert output_values(ONE, run) == (False,)


def test_readout_default_is_one() -> None:
    c = circuit([sensor("s")], [neuron("a", 3)], [syn("s", "a", 1)], outputs=["a"])
    assert c.readout == 1
    assert output_values(c, run_circuit(c, {"s": [1]}, 1)) == (True,)
    assert output_values(c, run_circuit(c, {"s": [0]}, 1)) == (False,)


def test_z3_outputs_follow_the_readout() -> None:
    c = circuit([sensor("s")], [neuron("a", 5)], [syn("s", "a", 1)], outputs=["a"], readout=3)
    for value, expected in [(2, False), (3, True), (4, True)]:
        encoding = encode_circuit(c, 1, {("s", 1): value}, z3.Context())
        assert z3.is_true(z3.simplify(encoding.outputs["a"])) is expected


# Inputs -------------------------------------------------------------------------------


def test_missing_sensor_is_silent_and_short_input_is_padded(execute: Execute) -> None:
    c = circuit(
        [sensor("s"), sensor("t")],
        [neuron("a", 9)],
        [syn("s", "a", 1), syn("t", "a", 2)],
    )
    run = execute(c, {"s": [1]}, 3)
    assert run.inputs == {"s": (1, 0, 0), "t": (0, 0, 0)}
    assert run.potentials["a"] == (1, 1, 1)


def test_bad_inputs_are_rejected() -> None:
    with pytest.raises(ValueError):
        run_circuit(ONE, {"s": [1, 2, 3]}, 2)
    with pytest.raises(ValueError):
        run_circuit(ONE, {"s": [-1]}, 1)
    with pytest.raises(ValueError):
        run_circuit(ONE, {"nope": [1]}, 1)
    with pytest.raises(ValueError):
        run_circuit(ONE, {}, -1)
    with pytest.raises(ValueError):
        encode_circuit(ONE, 2, {("s", 3): 1}, z3.Context())
    with pytest.raises(ValueError):
        encode_circuit(ONE, 2, {("s", 1): -1}, z3.Context())


def test_bad_circuits_are_rejected(execute: Execute) -> None:
    bad = [
        circuit([sensor("s")], [Neuron("a", None, None)], []),
        circuit([sensor("s")], [neuron("a", 0)], []),
        circuit([sensor("s")], [neuron("a", 1)], [syn("s", "a", 1, -1)]),
        circuit([sensor("s")], [neuron("a", 1)], [syn("x", "a", 1)]),
        circuit([sensor("s")], [neuron("a", 1)], [syn("a", "s", 1)]),
        circuit([sensor("s")], [neuron("a", 1)], [], outputs=["s"]),
        circuit([sensor("a")], [neuron("a", 1)], []),
    ]
    for c in bad:
        with pytest.raises(ValueError):
            execute(c, {}, 1)


def test_empty_window() -> None:
    run = run_circuit(ONE, {}, 0)
    assert run.final == {"a": 0}
    assert run.potentials == {"a": ()}
    encoding = encode_circuit(ONE, 0, {}, z3.Context())
    assert z3.simplify(encoding.final["a"]).as_long() == 0


def test_compiled_and_plain_circuit_agree() -> None:
    compiled = compile_circuit(CHAIN)
    for inputs in ({"s": [1, 0, 1]}, {"s": [0, 2, 0]}, {}):
        assert run_circuit(compiled, inputs, 3) == run_circuit(CHAIN, inputs, 3)
    assert output_values(compiled, run_circuit(compiled, {"s": [1]}, 1)) == (False,)


def test_variable_names() -> None:
    ctx = z3.Context()
    assert step_name("bR", 2, "s!") == "s!bR@2"
    names = {str(v) for v in symbolic_inputs(ONE, 2, ctx, prefix="A.").values()}
    assert names == {"A.s!s@1", "A.s!s@2"}


# The worked example of SEMANTICS.md ----------------------------------------------------


def test_worked_example(execute: Execute) -> None:
    c = circuit(
        [sensor("s")],
        [neuron("B", 3), neuron("A", 2)],
        [syn("s", "A", 3, 0), syn("A", "B", 2, 0), syn("B", "A", -4, 1)],
        outputs=["A", "B"],
    )
    run = execute(c, {"s": [1, 2, 0, 1, 0]}, 5)
    assert run.potentials == {"A": (3, 7, 1, 4, 0), "B": (2, 4, 1, 3, 0)}
    assert run.spikes == {
        "A": (True, True, False, True, False),
        "B": (False, True, False, True, False),
    }
    assert run.residuals == {"A": (1, 5, 1, 2, 0), "B": (2, 1, 1, 0, 0)}
    assert output_values(c, run) == (False, False)
    assert output_values(c, execute(c, {"s": [1, 2, 0, 1]}, 4)) == (True, False)


# Stimulus --------------------------------------------------------------------------------

STIM = Stimulus(
    id="st",
    window=5,
    sectors=("R", "C", "L"),  # right to left
    proximity=(
        (Depth.APPROACHING, (1, 2, 3)),
        (Depth.STRAIGHT, (2, 2, 2)),
        (Depth.DISTANCING, (3, 2, 1)),
    ),
    max_intensity=3,
)
EYES = circuit(
    [sensor("bR", "R"), sensor("bC", "C"), sensor("bL", "L"), sensor("rng")],
    [neuron("n", 1)],
    [],
)


def test_sector_order() -> None:
    assert sector_order(STIM, Horizontal.RIGHT_TO_LEFT) == ("R", "C", "L")
    assert sector_order(STIM, Horizontal.LEFT_TO_RIGHT) == ("L", "C", "R")


def test_mate_track_sweeps_then_leaves_view() -> None:
    motion = Motion(Horizontal.LEFT_TO_RIGHT, Depth.APPROACHING)
    assert mate_track(STIM, motion) == (
        ("L", 1),
        ("C", 2),
        ("R", 3),
        (None, 0),
        (None, 0),
    )


def test_scenario_inputs() -> None:
    motion = Motion(Horizontal.RIGHT_TO_LEFT, Depth.DISTANCING)
    assert scenario_inputs(STIM, EYES, motion) == {
        "bR": (3, 0, 0, 0, 0),
        "bC": (0, 2, 0, 0, 0),
        "bL": (0, 0, 1, 0, 0),
        "rng": (3, 2, 1, 0, 0),
    }


def test_short_window_truncates_the_sweep() -> None:
    stim = Stimulus("s2", 2, STIM.sectors, STIM.proximity, 3)
    assert mate_track(stim, Motion(Horizontal.RIGHT_TO_LEFT, Depth.STRAIGHT)) == (
        ("R", 2),
        ("C", 2),
    )


def test_sensor_inputs_rejects_what_the_domain_cannot_produce() -> None:
    with pytest.raises(ValueError):
        sensor_inputs(STIM, EYES, [("X", 1)])
    with pytest.raises(ValueError):
        sensor_inputs(STIM, EYES, [("R", 4)])
    with pytest.raises(ValueError):
        sensor_inputs(STIM, circuit([sensor("bX", "X")], [], []), [("R", 1)])
    bad = Stimulus("s3", 3, STIM.sectors, ((Depth.STRAIGHT, (1, 2)),), 3)
    with pytest.raises(ValueError):
        mate_track(bad, Motion(Horizontal.RIGHT_TO_LEFT, Depth.STRAIGHT))


def test_a_large_run_is_kept_and_is_the_same_as_a_fresh_one(monkeypatch: pytest.MonkeyPatch) -> None:
    """The runs kept for a large circuit (issue 30: ``check`` at N = 10,000 ran the same inputs dozens of times)
    are the interpreter's: a run found again equals one computed without the store, for every input, and
    another input or another circuit is never answered from it."""
    from verifier.concrete import semantics

    chain = Circuit(sensors=(sensor("s"),), neurons=tuple(neuron(f"n{k}", 1 + k % 3) for k in range(40)),
                    synapses=(syn("s", "n0", 2, 1), *(syn(f"n{k}", f"n{k + 1}", 1 + k % 2, k % 2) for k in range(39))),
                    outputs=(), readout=1)
    other = Circuit(sensors=chain.sensors, neurons=chain.neurons, synapses=(syn("s", "n0", 1, 1), *chain.synapses[1:]),
                    outputs=(), readout=1)
    compiled = compile_circuit(chain)
    assert compile_circuit(chain) is compiled
    monkeypatch.setattr(semantics, "CACHED_RUN_STEPS", 1)
    for values in ([1, 0, 2, 1], [0, 0, 0, 0], [1, 0, 2, 1], [3, 3, 3, 3], [0, 0, 0, 0]):
        kept = run_circuit(compiled, {"s": values}, 4)
        assert run_circuit(compiled, {"s": tuple(values)}, 4) is kept
        assert kept == semantics._run(semantics._compile(chain), {"s": tuple(values)}, 4, None)
        assert run_circuit(other, {"s": values}, 4) == semantics._run(semantics._compile(other), {"s": tuple(values)}, 4, None)
    assert run_circuit(compiled, {"s": [1, 0, 2, 1]}, 4) != run_circuit(other, {"s": [1, 0, 2, 1]}, 4)
    assert run_circuit(compiled, {"s": [1, 0, 2]}, 3).window == 3


def test_the_runs_kept_weigh_at_most_their_limit() -> None:
    """The store of runs is bounded by their neuron-steps together (KEPT_RUN_STEPS), the oldest dropped first; an
    entry is found only with its own owner (an id reused by another object is not a hit)."""
    from verifier.concrete.semantics import _Recent

    store = _Recent(10)
    owner = object()
    for key in range(6):
        store.put(key, owner, f"run {key}", 3)
    assert list(store.entries) == [3, 4, 5] and store.weight == 9
    store.put(4, owner, "again", 1)
    assert list(store.entries) == [3, 5, 4] and store.weight == 7 and store.get(4, owner) == "again"
    assert store.get(4, object()) is None and store.get(0, owner) is None
    store.put(9, owner, "heavier than the limit", 50)
    assert list(store.entries) == [9] and store.get(9, owner) == "heavier than the limit"
