"""The two executions of the semantics agree: interpreter vs z3 encoding.

Random small circuits (1-6 neurons, 1-3 sensors, weights in [-4, 4] minus 0,
delays 0..3 with an acyclic zero-delay subgraph, thresholds 1..4) are run on
random inputs in 0..3 over windows of 1..6 steps:

* with concrete inputs, the interpreter's run equals the z3 terms simplified to
  constants and the z3 model of the inputs fixed by constraints;
* with symbolic inputs, any input z3 finds for a random goal replays to the same
  run in the interpreter and meets the goal there; when z3 says no input meets
  the goal and the input space is small, enumeration confirms it.

The stimulus model and its input domain agree too: every track's sensor
inputs lie in the domain, and every domain model decodes to a track whose
sensor inputs are the model's inputs.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import z3
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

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
from verifier.concrete.semantics import Run, compile_circuit, never_true_outputs, output_values, run_circuit
from verifier.smt.domain import decode_track, domain_constraints
from verifier.smt.encode import (
    Encoding,
    encode_circuit,
    input_bounds,
    run_from_model,
    symbolic_inputs,
)
from verifier.concrete.stimulus import Position, mate_track, sensor_inputs

MAX_INPUT = 3
WEIGHTS = (-4, -3, -2, -1, 1, 2, 3, 4)
# integers(1, 6) alone draws T = 1 about a third of the time
WINDOWS = st.integers(1, 6) | st.integers(3, 6)
# integers(0, 3) alone gives many all-silent runs
INTENSITIES = st.integers(0, MAX_INPUT) | st.integers(1, MAX_INPUT)

# Strategies ---------------------------------------------------------------------------


@st.composite
def circuits(draw: st.DrawFn) -> Circuit:
    sensor_count = draw(st.integers(1, 3))
    neuron_count = draw(st.integers(1, 6))
    sensors = tuple(Sensor(f"s{k}", SensorKind.RANGE, None) for k in range(sensor_count))
    neurons = tuple(Neuron(f"n{k}", None, draw(st.integers(1, 4))) for k in range(neuron_count))
    # Zero-delay neuron->neuron synapses go up this random rank, which differs from
    # the listing order, so the interpreter has to sort.
    rank = draw(st.permutations(range(neuron_count)))
    sources = [s.id for s in sensors] + [n.id for n in neurons]
    # Most neurons get a sensor drive so that runs spike; the rest is random wiring.
    wiring = [
        (
            draw(st.sampled_from(sensors)).id,
            target,
            draw(st.integers(1, 4)),
            draw(st.integers(0, 1)),
        )
        for target in range(neuron_count)
        if draw(st.integers(0, 3)) > 0
    ]
    for _ in range(draw(st.integers(0, 10))):
        wiring.append(
            (
                draw(st.sampled_from(sources)),
                draw(st.integers(0, neuron_count - 1)),
                draw(st.sampled_from(WEIGHTS)),
                draw(st.integers(0, 3)),
            )
        )
    synapses = []
    for source, target, weight, delay in draw(st.permutations(wiring)):
        if delay == 0 and source.startswith("n") and rank[int(source[1:])] >= rank[target]:
            if rank[int(source[1:])] == rank[target]:
                delay = draw(st.integers(1, 3))  # a zero-delay self-loop is a cycle
            else:
                source, target = f"n{target}", int(source[1:])  # flip it upward
        kind = SynapseKind.EXCITATORY if weight > 0 else SynapseKind.INHIBITORY
        synapses.append(Synapse(source, f"n{target}", kind, abs(weight), delay))
    outputs = tuple(draw(st.lists(st.sampled_from([n.id for n in neurons]), unique=True, max_size=3)))
    return Circuit(sensors, neurons, tuple(synapses), outputs, readout=draw(st.integers(1, 3)))


@st.composite
def circuits_and_inputs(draw: st.DrawFn) -> tuple[Circuit, dict[str, list[int]], int]:
    circuit = draw(circuits())
    window = draw(WINDOWS)
    inputs: dict[str, list[int]] = {}
    for sensor in circuit.sensors:
        # mostly the full window; sometimes a short sequence, padded with 0
        length = draw(st.sampled_from([window, window, window, draw(st.integers(0, window))]))
        inputs[sensor.id] = draw(st.lists(INTENSITIES, min_size=length, max_size=length))
    if draw(st.integers(0, 9)) == 0:
        inputs.pop(circuit.sensors[0].id)  # a missing sensor is silent
    return circuit, inputs, window


# Helpers ---------------------------------------------------------------------------


def _keyed(inputs: dict[str, list[int]]) -> dict[tuple[str, int], int]:
    return {(name, t): v for name, values in inputs.items() for t, v in enumerate(values, start=1)}


def _check_outputs(circuit: Circuit, run: Run, encoding: Encoding, model: z3.ModelRef | None) -> None:
    def truth(term: z3.BoolRef) -> bool:
        value = z3.simplify(term) if model is None else model.eval(term, model_completion=True)
        return bool(z3.is_true(value))

    assert tuple(truth(encoding.outputs[name]) for name in circuit.outputs) == output_values(circuit, run)
    final = {
        name: (z3.simplify(term) if model is None else model.eval(term, model_completion=True)).as_long()
        for name, term in encoding.final.items()
    }
    assert final == run.final


# Concrete inputs ------------------------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(circuits_and_inputs())
def test_interpreter_and_encoding_agree_on_concrete_inputs(
    case: tuple[Circuit, dict[str, list[int]], int],
) -> None:
    circuit, inputs, window = case
    run = run_circuit(circuit, inputs, window)
    event(f"spikes: {min(3, sum(sum(s) for s in run.spikes.values()))}+")
    if any(s.delay == 0 and s.source.startswith("n") for s in circuit.synapses):
        event("has a zero-delay neuron->neuron synapse")
    assert run_circuit(compile_circuit(circuit), inputs, window) == run

    # Concrete ints substituted: every term simplifies to the interpreter's constant.
    ctx = z3.Context()
    encoding = encode_circuit(circuit, window, _keyed(inputs), ctx)
    assert run_from_model(encoding) == run
    _check_outputs(circuit, run, encoding, None)

    # Symbolic inputs fixed by constraints: z3's own arithmetic gives the same run.
    variables = symbolic_inputs(circuit, window, ctx)
    encoding = encode_circuit(circuit, window, variables, ctx)
    solver = z3.Solver(ctx=ctx)
    given_inputs = _keyed(inputs)
    solver.add(*[var == given_inputs.get(key, 0) for key, var in variables.items()])
    assert solver.check() == z3.sat
    model = solver.model()
    assert run_from_model(encoding, model) == run
    _check_outputs(circuit, run, encoding, model)


# Symbolic inputs ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Goal:
    """One atomic condition on a run: ``kind`` in final / potential / spike / output."""

    kind: str
    neuron: str
    step: int
    value: int

    def on_run(self, circuit: Circuit, run: Run) -> bool:
        if self.kind == "final":
            return run.final[self.neuron] == self.value
        if self.kind == "potential":
            return run.potentials[self.neuron][self.step - 1] == self.value
        if self.kind == "spike":
            return run.spikes[self.neuron][self.step - 1] is bool(self.value)
        return output_values(circuit, run)[circuit.outputs.index(self.neuron)] is bool(self.value)

    def on_encoding(self, encoding: Encoding) -> z3.BoolRef:
        if self.kind == "final":
            return encoding.final[self.neuron] == self.value
        if self.kind == "potential":
            return encoding.potentials[(self.neuron, self.step)] == self.value
        if self.kind == "spike":
            spike = encoding.spikes[(self.neuron, self.step)]
            return spike if self.value else z3.Not(spike)
        output = encoding.outputs[self.neuron]
        return output if self.value else z3.Not(output)


@st.composite
def goals(draw: st.DrawFn, circuit: Circuit, window: int) -> Goal:
    kinds = ["final", "potential", "spike"] + (["output"] if circuit.outputs else [])
    kind = draw(st.sampled_from(kinds))
    if kind == "output":
        neuron = draw(st.sampled_from(circuit.outputs))
    else:
        neuron = draw(st.sampled_from([n.id for n in circuit.neurons]))
    step = draw(st.integers(1, window))
    value = draw(st.integers(0, 1) if kind in ("spike", "output") else st.integers(0, 5))
    return Goal(kind, neuron, step, value)


@st.composite
def symbolic_cases(draw: st.DrawFn) -> tuple[Circuit, int, list[Goal]]:
    circuit = draw(circuits())
    window = draw(WINDOWS)
    return (
        circuit,
        window,
        draw(st.lists(goals(circuit, window), min_size=1, max_size=2)),
    )


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(symbolic_cases())
def test_symbolic_solutions_replay_in_the_interpreter(
    case: tuple[Circuit, int, list[Goal]],
) -> None:
    circuit, window, targets = case
    ctx = z3.Context()
    variables = symbolic_inputs(circuit, window, ctx)
    encoding = encode_circuit(circuit, window, variables, ctx)
    solver = z3.Solver(ctx=ctx)
    solver.add(*input_bounds(variables, ctx, upper=MAX_INPUT))
    solver.add(*[goal.on_encoding(encoding) for goal in targets])
    verdict = solver.check()
    assert verdict in (z3.sat, z3.unsat)
    event(str(verdict))
    compiled = compile_circuit(circuit)
    if verdict == z3.sat:
        model = solver.model()
        symbolic_run = run_from_model(encoding, model)
        replay = run_circuit(compiled, symbolic_run.inputs, window)
        assert replay == symbolic_run
        assert all(goal.on_run(circuit, replay) for goal in targets)
        return
    keys = list(variables)
    assume(len(keys) <= 6)  # enumerate at most 4**6 inputs
    for values in itertools.product(range(MAX_INPUT + 1), repeat=len(keys)):
        inputs: dict[str, list[int]] = {sensor.id: [0] * window for sensor in circuit.sensors}
        for (name, t), value in zip(keys, values):
            inputs[name][t - 1] = value
        run = run_circuit(compiled, inputs, window)
        assert not all(goal.on_run(circuit, run) for goal in targets), inputs


# Stimulus and input domain -------------------------------------------------------------------


@st.composite
def stimulus_cases(draw: st.DrawFn) -> tuple[Stimulus, Circuit, list[Position]]:
    sector_count = draw(st.integers(1, 4))
    sectors = tuple(f"S{k}" for k in range(sector_count))
    max_intensity = draw(st.integers(1, 4))
    window = draw(WINDOWS)
    levels = st.lists(st.integers(0, max_intensity), min_size=sector_count, max_size=sector_count)
    proximity = tuple((depth, tuple(draw(levels))) for depth in Depth)
    stimulus = Stimulus("st", window, sectors, proximity, max_intensity)
    sensors = []
    for k in range(draw(st.integers(1, 4))):
        if draw(st.booleans()):
            sensors.append(Sensor(f"b{k}", SensorKind.BEARING, draw(st.sampled_from(sectors))))
        else:
            sensors.append(Sensor(f"r{k}", SensorKind.RANGE, None))
    circuit = Circuit(tuple(sensors), (), (), ())
    position: st.SearchStrategy[Position] = st.one_of(
        st.just((None, 0)),
        st.tuples(st.sampled_from(sectors), st.integers(0, max_intensity)),
    )
    track = draw(st.lists(position, min_size=window, max_size=window))
    return stimulus, circuit, track


@settings(max_examples=50, deadline=None)
@given(stimulus_cases())
def test_every_track_reading_lies_in_the_domain(
    case: tuple[Stimulus, Circuit, list[Position]],
) -> None:
    stimulus, circuit, track = case
    scenarios = [mate_track(stimulus, Motion(h, d)) for h in Horizontal for d in Depth]
    ctx = z3.Context()
    for path in [track, *scenarios]:
        values = sensor_inputs(stimulus, circuit, path)
        inputs = {(name, t): v for name, seq in values.items() for t, v in enumerate(seq, start=1)}
        constraints, _ = domain_constraints(stimulus, circuit, inputs, ctx)
        solver = z3.Solver(ctx=ctx)
        solver.add(*constraints)
        assert solver.check() == z3.sat, path


@settings(max_examples=100, deadline=None)
@given(stimulus_cases(), st.data())
def test_every_domain_point_is_a_track_reading(case: tuple[Stimulus, Circuit, list[Position]], data: st.DataObject) -> None:
    stimulus, circuit, _ = case
    window = stimulus.window
    ctx = z3.Context()
    variables = symbolic_inputs(circuit, window, ctx)
    constraints, mate = domain_constraints(stimulus, circuit, variables, ctx)
    solver = z3.Solver(ctx=ctx)
    solver.add(*constraints)
    # Steer the solver away from the all-silent point: any sensor can read any value.
    key = data.draw(st.sampled_from(sorted(variables)))
    solver.add(variables[key] == data.draw(st.integers(0, stimulus.max_intensity)))
    assert solver.check() == z3.sat
    model = solver.model()
    track = decode_track(stimulus, model, mate)
    assert len(track) == window
    replay = sensor_inputs(stimulus, circuit, track)
    for (name, t), var in variables.items():
        assert replay[name][t - 1] == model.eval(var, model_completion=True).as_long()


@settings(max_examples=50, deadline=None)
@given(stimulus_cases())
def test_one_step_domain_is_exactly_the_readings_of_one_position(
    case: tuple[Stimulus, Circuit, list[Position]],
) -> None:
    stimulus, circuit, _ = case
    positions: list[Position] = [(None, 0)] + [
        (sector, p) for sector in stimulus.sectors for p in range(1, stimulus.max_intensity + 1)
    ]
    readings = {tuple(values[0] for values in sensor_inputs(stimulus, circuit, [pos]).values()) for pos in positions}
    ctx = z3.Context()
    variables = symbolic_inputs(circuit, 1, ctx)
    constraints, _ = domain_constraints(stimulus, circuit, variables, ctx)
    solver = z3.Solver(ctx=ctx)
    solver.add(*constraints)
    terms = [variables[(sensor.id, 1)] for sensor in circuit.sensors]
    domain: set[tuple[int, ...]] = set()
    while solver.check() == z3.sat and len(domain) <= len(readings):
        model = solver.model()
        point = tuple(model.eval(term, model_completion=True).as_long() for term in terms)
        domain.add(point)
        solver.add(z3.Or([term != value for term, value in zip(terms, point)]))
    assert domain == readings


# Synthesis' own encoding (verifier.synth.circuit._Problem) is a third execution of the semantics: pinned to a
# random circuit's numbers it must give the interpreter's final potentials. ---------------------------


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(circuits_and_inputs())
def test_synthesis_encoding_agrees_with_the_interpreter(case: tuple[Circuit, dict[str, list[int]], int]) -> None:
    circuit = case[0]
    pairs = [(s.source, s.target) for s in circuit.synapses]
    assume(len(pairs) == len(set(pairs)))  # the template has one weight per (source, target)
    _synthesis_agrees(*case)


def test_synthesis_orders_a_step_by_its_zero_delay_links_only() -> None:
    # found by the test above: a cycle n5 -> n1 -> n2 -> n5 whose last link has delay 3 made synthesis
    # order the step by declaration (n1 before n5) and drop n5's same-step inhibition of n1
    from verifier.model import Synapse, SynapseKind

    def link(source: str, target: str, weight: int, delay: int) -> Synapse:
        kind = SynapseKind.EXCITATORY if weight > 0 else SynapseKind.INHIBITORY
        return Synapse(source, target, kind, abs(weight), delay)

    circuit = Circuit(
        sensors=(Sensor("s0", SensorKind.RANGE, None),),
        neurons=tuple(Neuron(f"n{k}", None, 1) for k in range(6)),
        synapses=(link("s0", "n5", 1, 0), link("n5", "n1", -4, 0), link("n1", "n2", -4, 0), link("n2", "n5", -4, 3),
                  link("s0", "n1", 4, 0)),
        outputs=(), readout=1)
    _synthesis_agrees(circuit, {"s0": [0, 0, 0, 0, 0, 2]}, 6)


def _synthesis_agrees(circuit: Circuit, raw_inputs: dict[str, list[int]], window: int) -> None:
    import types

    import z3

    from verifier.model import SynthTemplate
    from verifier.synth.circuit import Candidate, _Problem

    inputs = {s.id: tuple((raw_inputs.get(s.id, []) + [0] * window)[:window]) for s in circuit.sensors}
    cands = tuple(Candidate(s.source, s.target, s.delay, s.delay) for s in circuit.synapses)
    top = max([1, *(abs(s.weight) for s in circuit.synapses), *(n.threshold or 1 for n in circuit.neurons)])
    template = SynthTemplate((1, top), (1, top), (0, max([0, *(s.delay for s in circuit.synapses)])), (), None)
    holder = types.SimpleNamespace(circuit=circuit)  # _Problem reads the sensors from vehicle.circuit
    ctx = z3.Context()
    neurons = [n.id for n in circuit.neurons]
    problem = _Problem(holder, template, neurons, cands, {}, {"run": inputs}, window, ctx)  # type: ignore[arg-type]
    solver = z3.Solver(ctx=ctx)
    solver.add(*problem.domain)
    for n in circuit.neurons:
        solver.add(problem.threshold[n.id] == problem.const(n.threshold or 1))
    for s in circuit.synapses:
        solver.add(problem.weight[(s.source, s.target)] == problem.const(s.weight))
        solver.add(problem.delay[(s.source, s.target)] == problem.const(s.delay))
    assert solver.check() == z3.sat
    model = solver.model()
    run = run_circuit(circuit, {k: list(v) for k, v in inputs.items()}, window)
    for n in neurons:
        assert model.eval(problem.final[("run", n)], model_completion=True).as_signed_long() == run.final[n], n


# The interval analysis that shows outputs never true (realizability's shortcut) is an over-approximation --


@settings(max_examples=400, deadline=None)
@given(circuits_and_inputs())
def test_an_output_shown_never_true_is_false_on_every_run(case) -> None:  # type: ignore[no-untyped-def]
    circuit, inputs, window = case
    never = never_true_outputs(circuit, window, MAX_INPUT)
    run = run_circuit(circuit, inputs, window)
    true = {name for name, value in zip(circuit.outputs, output_values(circuit, run)) if value}
    assert not (true & never)


def test_the_interval_analysis_finds_an_output_fed_only_by_inhibition_and_spares_the_rest() -> None:
    sensors = (Sensor("s", SensorKind.RANGE, None),)
    neurons = (Neuron("a", None, 2), Neuron("b", None, 1), Neuron("c", None, 5))
    synapses = (Synapse("s", "a", SynapseKind.EXCITATORY, 2, 0), Synapse("a", "b", SynapseKind.INHIBITORY, 3, 0),
                Synapse("s", "c", SynapseKind.EXCITATORY, 1, 1))
    circuit = Circuit(sensors, neurons, synapses, ("a", "b", "c"), readout=1)
    assert never_true_outputs(circuit, 4, 3) == frozenset({"b"})
    assert never_true_outputs(circuit, 1, 3) == frozenset({"b", "c"})  # c's only input arrives one step late
    run = run_circuit(circuit, {"s": (3, 3, 3, 3)}, 4)
    assert output_values(circuit, run) == (True, False, True)  # and the others are reached
