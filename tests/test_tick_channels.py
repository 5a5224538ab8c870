"""Per-tick channels (range rate, own wheel levels) and carried neurons (spec/SEMANTICS.md, *Per-tick
channels*, *Carried state*): the language accepts and locates them, the interpreter and the z3 encoding
agree on them, and the carried-state fixpoint is the set of states a run of ticks can reach."""

from __future__ import annotations

import itertools
import random
from pathlib import Path

import pytest
import z3
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from verifier import api
from verifier.errors import SpecError
from verifier import model as m
from verifier.model import Circuit, Neuron, Sensor, SensorKind, Stimulus, Synapse, SynapseKind
from verifier.concrete.semantics import carried_state, compile_circuit, run_circuit
from verifier.smt.carried import reachable_carried
from verifier.smt.domain import carried_vars, decode_context, decode_track, domain_constraints
from verifier.smt.encode import encode_circuit, run_from_model, symbolic_inputs
from verifier.concrete.stimulus import TickContext, initial_potentials, positions, sensor_inputs, tick_contexts

STIMULUS = Stimulus("s", 3, ("R", "C", "L"), (), 2, rates=("approaching", "still", "receding"), wheels=(-2, 1))


def _circuit(synapses: list[tuple[str, str, int, int]], thresholds: dict[str, int], carry: dict[str, int],
             outputs: tuple[str, ...]) -> Circuit:
    sensors = (Sensor("bC", SensorKind.BEARING, "C"), Sensor("rng", SensorKind.RANGE, None),
               Sensor("ra", SensorKind.RATE, None, rate_level="approaching"),
               Sensor("rr", SensorKind.RATE, None, rate_level="receding"),
               Sensor("lf", SensorKind.WHEEL, None, wheel=("left", "forward")),
               Sensor("lb", SensorKind.WHEEL, None, wheel=("left", "backward")),
               Sensor("rf", SensorKind.WHEEL, None, wheel=("right", "forward")))
    neurons = tuple(Neuron(n, None, t, carry=carry.get(n)) for n, t in thresholds.items())
    return Circuit(sensors, neurons,
                   tuple(Synapse(a, b, SynapseKind.EXCITATORY if w > 0 else SynapseKind.INHIBITORY, abs(w), d)
                         for a, b, w, d in synapses), outputs)


# The readings -----------------------------------------------------------------------------------


def test_per_tick_sensors_read_the_context_at_step_1_only() -> None:
    circuit = _circuit([], {"A": 1}, {}, ("A",))
    track = (("C", 2), (None, 0), ("R", 1))
    values = sensor_inputs(STIMULUS, circuit, track, TickContext("approaching", -2, 1))
    assert values["ra"] == (1, 0, 0) and values["rr"] == (0, 0, 0)
    assert values["lf"] == (0, 0, 0) and values["lb"] == (2, 0, 0) and values["rf"] == (1, 0, 0)
    assert values["bC"] == (2, 0, 0) and values["rng"] == (2, 0, 1)
    at_rest = sensor_inputs(STIMULUS, circuit, track)
    assert all(at_rest[s] == (0, 0, 0) for s in ("ra", "rr", "lf", "lb", "rf"))


def test_a_rate_reading_needs_the_mate_in_view_at_step_1() -> None:
    circuit = _circuit([], {"A": 1}, {}, ("A",))
    with pytest.raises(ValueError, match="in view at step 1"):
        sensor_inputs(STIMULUS, circuit, ((None, 0), ("C", 1), (None, 0)), TickContext("still"))
    rates = {c.rate for c in tick_contexts(STIMULUS, circuit, in_view_at_start=False)}
    assert rates == {None}
    assert {c.rate for c in tick_contexts(STIMULUS, circuit, in_view_at_start=True)} == {None, *STIMULUS.rates}


def test_a_carried_neuron_starts_from_its_carried_potential() -> None:
    # M integrates the approaching reading; threshold 9 never reached: a counter
    circuit = _circuit([("ra", "M", 1, 0)], {"M": 9}, {"M": 3}, ("M",))
    compiled = compile_circuit(circuit)
    state: tuple[int, ...] = (0,)
    seen = []
    for _ in range(5):
        context = TickContext("approaching", carried=state)
        run = run_circuit(compiled, sensor_inputs(STIMULUS, circuit, (("C", 1), (None, 0), (None, 0)), context), 3,
                       initial_potentials(circuit, context))
        state = carried_state(compiled, run)
        seen.append(state[0])
    assert seen == [1, 2, 3, 3, 3]  # saturates at the ceiling


# The two executions agree -------------------------------------------------------------------------


@st.composite
def circuits(draw: st.DrawFn) -> Circuit:
    count = draw(st.integers(1, 4))
    names = [f"n{i}" for i in range(count)]
    sources = ["bC", "rng", "ra", "rr", "lf", "lb", "rf"] + names
    synapses = []
    for target_index, target in enumerate(names):
        for _ in range(draw(st.integers(1, 4))):
            source = draw(st.sampled_from(sources))
            delay = draw(st.integers(0, 2))
            if source in names and delay == 0 and names.index(source) >= target_index:
                delay = 1  # keep the delay-0 subgraph acyclic
            synapses.append((source, target, draw(st.sampled_from([-3, -2, -1, 1, 2, 3])), delay))
    thresholds = {n: draw(st.integers(1, 4)) for n in names}
    carry = {n: draw(st.integers(1, 5)) for n in names if draw(st.booleans())}
    return _circuit(synapses, thresholds, carry, tuple(names[:2]))


@st.composite
def windows(draw: st.DrawFn, circuit: Circuit) -> tuple[tuple[tuple[str | None, int], ...], TickContext]:
    track = tuple(draw(st.sampled_from(positions(STIMULUS))) for _ in range(STIMULUS.window))
    contexts = tick_contexts(STIMULUS, circuit, track[0][0] is not None)
    context = draw(st.sampled_from(contexts))
    carried = tuple(draw(st.integers(0, n.carry)) for n in circuit.neurons if n.carry is not None)
    return track, TickContext(context.rate, context.left, context.right, carried)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_interpreter_and_z3_agree_on_contexts_and_carried_potentials(data: st.DataObject) -> None:
    circuit = data.draw(circuits())
    track, context = data.draw(windows(circuit))
    compiled = compile_circuit(circuit)
    values = sensor_inputs(STIMULUS, circuit, track, context)
    initial = initial_potentials(circuit, context)
    run = run_circuit(compiled, values, STIMULUS.window, initial)
    ctx = z3.Context()
    inputs = {(s, t): values[s][t - 1] for s in values for t in range(1, STIMULUS.window + 1)}
    encoding = encode_circuit(compiled, STIMULUS.window, inputs, ctx, initial=initial)
    for name, value in run.final.items():
        assert z3.simplify(encoding.final[name]).as_long() == value
    # symbolically: the domain with the context free; a model decodes to a window that replays the same
    inputs_s = symbolic_inputs(circuit, STIMULUS.window, ctx)
    domain, mate = domain_constraints(STIMULUS, circuit, inputs_s, ctx)
    start = carried_vars(circuit, ctx)
    ceilings = {n.id: n.carry for n in circuit.neurons if n.carry is not None}
    symbolic = encode_circuit(compiled, STIMULUS.window, inputs_s, ctx, initial=start)
    solver = z3.Solver(ctx=ctx)
    solver.add(*domain, *(v >= 0 for v in start.values()), *(v <= ceilings[n] for n, v in start.items()))
    goal = data.draw(st.sampled_from(list(circuit.outputs)))
    solver.add(symbolic.outputs[goal] if data.draw(st.booleans()) else z3.Not(symbolic.outputs[goal]))
    if solver.check() == z3.sat:
        model = solver.model()
        found_track = decode_track(STIMULUS, model, mate)
        found = decode_context(STIMULUS, circuit, model, ctx)
        replay = run_circuit(compiled, sensor_inputs(STIMULUS, circuit, found_track, found), STIMULUS.window,
                          initial_potentials(circuit, found))
        assert replay == run_from_model(symbolic, model)


# The carried-state fixpoint ---------------------------------------------------------------------


def _brute_reachable(circuit: Circuit) -> set[tuple[int, ...]]:
    compiled = compile_circuit(circuit)
    tracks = list(itertools.product(positions(STIMULUS), repeat=STIMULUS.window))
    seen = {tuple(0 for n in circuit.neurons if n.carry is not None)}
    frontier = list(seen)
    while frontier:
        state = frontier.pop()
        for track in tracks:
            for context in tick_contexts(STIMULUS, circuit, track[0][0] is not None, (state,)):
                run = run_circuit(compiled, sensor_inputs(STIMULUS, circuit, track, context), STIMULUS.window,
                               initial_potentials(circuit, context))
                nxt = carried_state(compiled, run)
                if nxt not in seen:
                    seen.add(nxt)
                    frontier.append(nxt)
    return seen


def test_the_fixpoint_is_the_reachable_set_not_the_box() -> None:
    # both counters count the same reading: only the diagonal is reachable, 4 of the 16 states
    circuit = _circuit([("ra", "M", 1, 0), ("ra", "N", 1, 0), ("rr", "M", -1, 0), ("rr", "N", -1, 0)],
                       {"M": 9, "N": 9}, {"M": 3, "N": 3}, ("M",))
    result = reachable_carried(compile_circuit(circuit), STIMULUS, z3.Context())
    assert result.exact and set(result.states) == {(0, 0), (1, 1), (2, 2), (3, 3)}
    assert set(result.states) == _brute_reachable(circuit)


@pytest.mark.parametrize("seed", range(6))
def test_the_fixpoint_matches_a_brute_force_on_random_circuits(seed: int) -> None:
    _the_fixpoint_is_the_brute_force(_random_carried(seed, 3, 4, {"M": 2, "N": 3}))


def _random_carried(seed: int, per_target: int, threshold: int, carry: dict[str, int]) -> Circuit:
    """Two carried neurons, each fed by ``per_target`` random synapses from sensors and the neurons."""
    rng = random.Random(seed)
    sources = ["bC", "rng", "ra", "rr", "lf", "lb", "M", "N"]
    synapses = [(rng.choice(sources), target, rng.choice([-2, -1, 1, 2]), rng.choice([1, 2]))
                for target in ("M", "N") for _ in range(per_target)]
    return _circuit(synapses, {"M": rng.randint(1, threshold), "N": rng.randint(1, threshold)}, carry, ("M",))


def _the_fixpoint_is_the_brute_force(circuit: Circuit) -> None:
    result = reachable_carried(compile_circuit(circuit), STIMULUS, z3.Context())
    assert result.exact
    assert set(result.states) == _brute_reachable(circuit)


@pytest.mark.parametrize("seed", range(3))
def test_the_fixpoint_does_not_rest_on_the_sampled_guesses(seed: int, monkeypatch: pytest.MonkeyPatch) -> None:
    # one sampled window per state: the exploration misses most transitions, and z3's closure queries must
    # find every state the brute force reaches, no more
    from verifier.concrete import successors

    monkeypatch.setattr(successors, "SAMPLES_PER_STATE", 1)
    _the_fixpoint_is_the_brute_force(_random_carried(100 + seed, 4, 3, {"M": 3, "N": 3}))


def test_the_guesses_run_only_what_the_carried_cells_read() -> None:
    # an output Z that reads M but feeds no carried cell: the exploration runs M and N alone, and finds the same
    synapses = [("ra", "M", 1, 1), ("M", "M", 1, 1), ("rr", "N", 2, 1), ("M", "N", -1, 1), ("bC", "Z", 1, 0),
                ("M", "Z", 1, 1)]
    circuit = _circuit(synapses, {"M": 1, "N": 2, "Z": 1}, {"M": 2, "N": 3}, ("Z",))
    from verifier.concrete.cone import neuron_cone

    assert [n.id for n in neuron_cone(circuit, ["M", "N"]).neurons] == ["M", "N"]
    _the_fixpoint_is_the_brute_force(circuit)


def test_past_the_guesses_budget_every_state_is_found_by_a_query(monkeypatch: pytest.MonkeyPatch) -> None:
    from verifier.concrete import batched

    monkeypatch.setattr(batched, "MAX_WORK", 1)  # no budget: one chunk of samples per round, then z3
    _the_fixpoint_is_the_brute_force(_random_carried(7, 4, 3, {"M": 3, "N": 3}))


@pytest.mark.parametrize("seed", range(4))
def test_the_batched_engine_carries_what_the_interpreter_carries(seed: int) -> None:
    # the exploration's second implementation, started from carried potentials, on random circuits and windows
    import numpy as np

    from verifier.concrete.batched import codes_of_tracks, compile_batch, final_potentials, inputs_of_codes

    rng = random.Random(200 + seed)
    sources = ["bC", "rng", "ra", "rr", "lf", "lb", "rf", "M", "N"]
    synapses = [(rng.choice(sources), target, rng.choice([-2, -1, 1, 2, 3]), rng.choice([0, 1, 2]))
                for target in ("M", "N") for _ in range(4)]
    synapses = [(a, b, w, 1 if a == b or (a, b) == ("N", "M") else d) for a, b, w, d in synapses]  # no delay-0 cycle
    circuit = _circuit(synapses, {"M": rng.randint(1, 4), "N": rng.randint(1, 4)}, {"M": 4, "N": 2}, ("M",))
    compiled = compile_circuit(circuit)
    cases = []
    for _ in range(60):
        track = tuple(rng.choice(positions(STIMULUS)) for _ in range(STIMULUS.window))
        context = rng.choice(tick_contexts(STIMULUS, circuit, track[0][0] is not None,
                                           [(a, b) for a in range(5) for b in range(3)]))
        cases.append((track, context))
    inputs = inputs_of_codes(STIMULUS, circuit, codes_of_tracks(STIMULUS, [t for t, _ in cases]))
    for sensor in circuit.sensors:
        if sensor.per_tick:
            inputs[sensor.id] = np.array([sensor_inputs(STIMULUS, circuit, t, c)[sensor.id] for t, c in cases])
    initial = np.array([[c.carried[0] for _, c in cases], [c.carried[1] for _, c in cases]], dtype=np.int64)
    final = final_potentials(compile_batch(circuit), inputs, STIMULUS.window, len(cases), initial)
    for k, (track, context) in enumerate(cases):
        run = run_circuit(compiled, sensor_inputs(STIMULUS, circuit, track, context), STIMULUS.window,
                          initial_potentials(circuit, context))
        assert (int(final[0, k]), int(final[1, k])) == (run.final["M"], run.final["N"]), (track, context)


# The language ------------------------------------------------------------------------------------

SPEC = """vehicle T
import "models/stimulus/tick.bvm"
behaviour {
  requirement R "r"
  scenario RLA { motion right_to_left approaching action (L-,R-) exercises R }
}
partitions { partition p realizes R }
circuit {
  sensor bC bearing C
  sensor loom rate approaching
  sensor wl wheel left backward
  neuron M in p threshold 9 carry 3
  synapse loom -> M excitatory weight 1 delay 0
  synapse wl -> M excitatory weight 1 delay 0
  output M
}
actuation exclusive {
  case (L-,R-) when M traces R
  otherwise (L+,R+) traces R
}
"""
STIMULUS_FILE = """stimulus tick {
  window 4
  sectors R C L
  proximity approaching 1 2 3
  proximity straight 2 2 2
  proximity distancing 3 2 1
  intensity max 3
  rates approaching_fast approaching still receding receding_fast
  wheels -2 .. 2
}
"""


def _write(tmp_path: Path, spec: str, stimulus: str = STIMULUS_FILE) -> Path:
    (tmp_path / "models" / "stimulus").mkdir(parents=True)
    (tmp_path / "models" / "stimulus" / "tick.bvm").write_text(stimulus)
    path = tmp_path / "t.spec"
    path.write_text(spec)
    return path


def test_a_spec_declares_rate_and_wheel_sensors_and_carried_neurons(tmp_path: Path) -> None:
    vehicle = api.load(_write(tmp_path, SPEC))
    assert vehicle.stimulus is not None
    assert vehicle.stimulus.rates[1] == "approaching" and vehicle.stimulus.wheels == (-2, 2)
    sensors = {s.id: s for s in vehicle.circuit.sensors}
    assert sensors["loom"].rate_level == "approaching" and sensors["wl"].wheel == ("left", "backward")
    assert vehicle.neuron("M").carry == 3


@pytest.mark.parametrize("edit, message, where", [
    (("sensor loom rate approaching", "sensor loom rate nearing"), "'nearing' is not a range-rate level", (10, 20)),
    (("sensor wl wheel left backward", "sensor wl wheel middle backward"), "wheel side 'middle'", (11, 19)),
    (("sensor wl wheel left backward", "sensor wl wheel left"), "takes a side and a direction", (11, 10)),
    (("threshold 9 carry 3", "threshold 9 carry 0"), "carry ceiling 0 is out of range", (12, 35)),
])
def test_mistakes_in_the_new_declarations_are_located(tmp_path: Path, edit: tuple[str, str], message: str,
                                                      where: tuple[int, int]) -> None:
    path = _write(tmp_path, SPEC.replace(*edit))
    with pytest.raises(SpecError) as error:
        api.load(path)
    diagnostic = error.value.diagnostics[0]
    assert message in diagnostic.message
    assert diagnostic.span is not None and (diagnostic.span.line, diagnostic.span.column) == where


def test_a_stimulus_without_the_channel_is_named(tmp_path: Path) -> None:
    plain = STIMULUS_FILE.replace("  rates approaching_fast approaching still receding receding_fast\n", "")
    with pytest.raises(SpecError) as error:
        api.load(_write(tmp_path, SPEC, plain))
    assert "declares no range-rate levels" in error.value.diagnostics[0].message
    bad = STIMULUS_FILE.replace("wheels -2 .. 2", "wheels 1 .. 2")
    with pytest.raises(SpecError) as error:
        api.load(_write(tmp_path / "b", SPEC, bad))
    assert any("wheel-speed levels 1 .. 2" in d.message for d in error.value.diagnostics)


# The closed loop ---------------------------------------------------------------------------------

BODY = """axle_length = 0.2
max_speed = 0.3
speed_step = 0.15
initial_left = 0
initial_right = 0
start_x = 0
start_y = 0
start_heading = 90
field_of_view = 90
proximity_radii = 0.5 1.0 2.0
rate_edges = -0.12 -0.03 0.03 0.12
"""
MATE = """start 0 1.5 270
line 0.8 speed 0.10 phase approach
pause 1 phase hesitate
turn 180
line 0.8 speed 0.10 phase retreat
"""


def test_the_closed_loop_reads_the_range_rate_and_wheel_levels_from_the_geometry(tmp_path: Path) -> None:
    import math

    from verifier.sim.mate import load_mate
    from verifier.sim.run import simulate_closed_loop
    from verifier.sim.vehicle import load_body

    vehicle = api.load(_write(tmp_path, SPEC))
    (tmp_path / "t.vehicle").write_text(BODY)
    (tmp_path / "m.mate").write_text(MATE)
    body = load_body(tmp_path / "t.vehicle")
    path = load_mate(tmp_path / "m.mate")
    trajectory = simulate_closed_loop(vehicle, body, path, 17.0, 1.0)
    levels = ("approaching_fast", "approaching", "still", "receding", "receding_fast")
    previous: float | None = None
    carried = 0
    seen_rates = set()
    for tick in trajectory.ticks:
        assert tick.context is not None
        distance = math.hypot(tick.mate[0] - tick.pose[0], tick.mate[1] - tick.pose[1])
        in_view = tick.track[0][0] is not None
        expected = None
        if in_view and previous is not None:
            rate = distance - previous
            expected = levels[sum(1 for edge in (-0.12, -0.03, 0.03, 0.12) if edge <= rate)]
        previous = distance if in_view else None
        assert tick.context.rate == expected
        seen_rates.add(expected)
        assert (tick.context.left, tick.context.right) == (round(tick.left / 0.15), round(tick.right / 0.15))
        assert tick.context.carried == (carried,)
        # M counts the approaching readings and the backward wheel level, capped at 3, and never spikes
        carried = min(3, carried + (1 if expected == "approaching" else 0) + max(0, -tick.context.left))
    assert {"approaching", "approaching_fast"} <= seen_rates  # the loop exercised more than one level


@pytest.mark.parametrize(("edit", "message", "line"), [
    (("rate_edges = -0.12 -0.03 0.03 0.12\n", "rate_edges = 0\n"), "1 range-rate edges, but stimulus tick has 5 levels",
     11),
    (("rate_edges = -0.12 -0.03 0.03 0.12\n", ""), "0 range-rate edges", 1),  # left out: the file's first line
    (("speed_step = 0.15\n", "speed_step = 0.05\n"), "its wheels reach levels -6 .. 6", 2),  # max_speed sets them
    (("start_x = 0\n", "start_x = 0\nwindow_steps = ticks\n"), "window_steps = ticks with a circuit", 7),
])
def test_a_body_unfit_for_the_tick_channels_is_refused_at_its_line(edit: tuple[str, str], message: str, line: int,
                                                                   tmp_path: Path) -> None:
    # hostile inputs found these unlocated (issue 29's rule: every error at file:line:col)
    from verifier.sim.mate import load_mate
    from verifier.sim.run import simulate_closed_loop
    from verifier.sim.vehicle import load_body

    vehicle = api.load(_write(tmp_path, SPEC))
    (tmp_path / "t.vehicle").write_text(BODY.replace(*edit))
    (tmp_path / "m.mate").write_text(MATE)
    with pytest.raises(SpecError, match=message) as raised:
        simulate_closed_loop(vehicle, load_body(tmp_path / "t.vehicle"), load_mate(tmp_path / "m.mate"), 5.0, 1.0)
    span = raised.value.diagnostics[0].span
    assert span is not None and span.file.endswith("t.vehicle") and span.line == line, span


def test_a_body_without_the_rate_edges_the_stimulus_needs_is_refused(tmp_path: Path) -> None:
    from verifier.sim.mate import load_mate
    from verifier.sim.run import simulate_closed_loop
    from verifier.sim.vehicle import load_body

    vehicle = api.load(_write(tmp_path, SPEC))
    (tmp_path / "t.vehicle").write_text(BODY.replace("rate_edges = -0.12 -0.03 0.03 0.12\n", "rate_edges = 0\n"))
    (tmp_path / "m.mate").write_text(MATE)
    with pytest.raises(SpecError, match="1 range-rate edges, but stimulus tick has 5 levels"):
        simulate_closed_loop(vehicle, load_body(tmp_path / "t.vehicle"), load_mate(tmp_path / "m.mate"), 5.0, 1.0)


def _brute_selected(vehicle: m.Vehicle) -> dict[tuple[tuple[tuple[str | None, int], ...], TickContext], tuple[str, ...]]:
    """Every window and reachable context of the domain, with the actions the logic selects (brute force)."""
    from verifier.concrete.logic import output_map, select
    from verifier.concrete.semantics import output_values

    assert vehicle.stimulus is not None
    stimulus, circuit = vehicle.stimulus, vehicle.circuit
    compiled = compile_circuit(circuit)
    states = reachable_carried(compiled, stimulus, z3.Context()).states
    result = {}
    for track in itertools.product(positions(stimulus), repeat=stimulus.window):
        for context in tick_contexts(stimulus, circuit, track[0][0] is not None, states):
            run = run_circuit(compiled, sensor_inputs(stimulus, circuit, track, context), stimulus.window,
                           initial_potentials(circuit, context))
            cases = select(vehicle.actuation, output_map(compiled.outputs, output_values(compiled, run)))
            result[(track, context)] = tuple(str(c.action) for c in cases)
    return result


CONTEXT_SPEC = SPEC.replace("""  case (L-,R-) when M traces R
  otherwise (L+,R+) traces R""", """  case (L-,R-) when M traces R
  case (L-,R+) when B traces R
  otherwise (L+,R+) traces R""").replace("""  output M
""", """  neuron B in p threshold 1
  synapse bC -> B excitatory weight 1 delay 0
  output M, B
""").replace("""  scenario RLA""", """  intent looming "centred throughout: back off" { window C C C C  action (L-,R-)  exercises R }
  scenario RLA""")


def test_check_decides_a_context_circuit_as_a_brute_force_over_windows_and_contexts(tmp_path: Path) -> None:
    from verifier.concrete.stimulus import mate_track

    vehicle = api.load(_write(tmp_path, CONTEXT_SPEC))
    report = api.check(vehicle)
    selected = _brute_selected(vehicle)
    by_id = {o.id: o for o in report.obligations}
    # determinism: some reachable window selects two actions (M and B both true)
    overlapping = [w for w, actions in selected.items() if len(actions) > 1]
    assert by_id["determinism"].status.value == ("violated" if overlapping else "proved")
    # action/RLA over every context of the scenario's track
    assert vehicle.stimulus is not None
    track = mate_track(vehicle.stimulus, vehicle.scenarios[0].motion)
    wrong = [w for w, actions in selected.items() if w[0] == track and actions != ("(L-,R-)",)]
    assert by_id["action/RLA"].status.value == ("violated" if wrong else "proved")
    # intent/looming: every window C C C C (any levels), every context
    centred = [w for w, actions in selected.items() if all(s == "C" for s, _ in w[0]) and actions != ("(L-,R-)",)]
    assert by_id["intent/looming"].status.value == ("violated" if centred else "proved")
    assert wrong and centred and overlapping  # the spec exercises the violated side of each claim


def test_a_violation_names_the_context_it_was_found_at(tmp_path: Path) -> None:
    vehicle = api.load(_write(tmp_path, CONTEXT_SPEC))
    action = api.check(vehicle).get("action/RLA")
    assert action is not None and action.status.value == "violated"
    assert "at tick context" in action.message and "select" in action.message


def test_enumeration_and_confirm_refuse_a_context_circuit(tmp_path: Path) -> None:
    import subprocess
    import sys

    path = _write(tmp_path, SPEC)
    for option in ("--engine=enumerate", "--confirm"):
        done = subprocess.run([sys.executable, "-m", "verifier", "check", str(path), option],
                              capture_output=True, text=True)
        assert done.returncode == 2 and "does not model the tick context" in done.stderr


def test_looming_restricts_the_rate_a_scenario_reads(tmp_path: Path) -> None:
    # M counts the approaching reading: RLA backs off only when its crossing reads `approaching`
    report = api.check(_write(tmp_path, SPEC))
    assert report.get("action/RLA").status.value == "violated"  # type: ignore[union-attr]
    looming = STIMULUS_FILE.replace("  wheels -2 .. 2\n", "  wheels -2 .. 2\n  looming approaching approaching\n")
    report = api.check(_write(tmp_path / "l", SPEC, looming))
    assert report.get("action/RLA").status.value == "proved"  # type: ignore[union-attr]
    both = looming.replace("looming approaching approaching", "looming approaching approaching approaching_fast")
    report = api.check(_write(tmp_path / "f", SPEC, both))
    action = report.get("action/RLA")
    assert action is not None and action.status.value == "violated" and "rate approaching_fast" in action.message
    bad = looming.replace("looming approaching approaching", "looming approaching nearing")
    with pytest.raises(SpecError, match="'nearing' is not a range-rate level"):
        api.load(_write(tmp_path / "b", SPEC, bad))


LOOMING_STIMULUS = STIMULUS_FILE.replace("  wheels -2 .. 2\n", "  wheels -2 .. 2\n  looming approaching approaching approaching_fast\n"
                                         "  looming straight still\n  looming distancing receding receding_fast\n")
LOOMING_SPEC = SPEC.replace("""  scenario RLA""", """\
  intent looming "nearer: back off" { looming approaching  action (L-,R-)  exercises R }
  intent calm "still: go on" { looming _|still  action (L+,R+)  exercises R }
  exhaustive "every window is classified"
  scenario RLA""")


def _classified_by_brute_force(vehicle: m.Vehicle) -> int:
    """Windows with the mate in view, at each range-rate reading, that no class, intent or situation covers."""
    from verifier.concrete.patterns import general_class, matches

    assert vehicle.stimulus is not None
    stimulus = vehicle.stimulus
    count = 0
    for track in itertools.product(positions(stimulus), repeat=stimulus.window):
        if all(s is None for s, _ in track):
            continue
        for rate in ([None, *stimulus.rates] if track[0][0] is not None else [None]):
            motion = general_class(stimulus, track)
            if motion is not None and rate in stimulus.looming_of(motion.depth):
                continue
            if any(matches(stimulus, i, track) and (i.looming is None or rate in i.looming) for i in vehicle.intents):
                continue
            count += 1
    return count


def test_intents_name_the_range_rate_and_exhaustive_counts_each_reading(tmp_path: Path) -> None:
    vehicle = api.load(_write(tmp_path, LOOMING_SPEC, LOOMING_STIMULUS))
    report = api.check(vehicle)
    selected = _brute_selected(vehicle)
    # intent/looming: every window at an approaching reading (any track) backs off, at every context
    wrong = [w for w, actions in selected.items() if w[1].rate == "approaching" and actions != ("(L-,R-)",)]
    assert report.get("intent/looming").status.value == ("violated" if wrong else "proved")  # type: ignore[union-attr]
    calm = [w for w, actions in selected.items() if w[1].rate in (None, "still") and actions != ("(L+,R+)",)]
    assert report.get("intent/calm").status.value == ("violated" if calm else "proved")  # type: ignore[union-attr]
    assert not wrong and calm  # M counts the approaching reading; the backward wheel level makes M true on calm ones
    exhaustive = report.get("exhaustive")
    assert exhaustive is not None and exhaustive.status.value == "violated"
    unclassified = _classified_by_brute_force(vehicle)
    assert unclassified > 0 and exhaustive.message.startswith(f"{unclassified} of the ")
    assert "rate receding" in exhaustive.message


def test_intents_at_disjoint_readings_do_not_overlap(tmp_path: Path) -> None:
    api.load(_write(tmp_path, LOOMING_SPEC, LOOMING_STIMULUS))  # loads: looming and calm read different rates
    overlapping = LOOMING_SPEC.replace("looming _|still  action (L+,R+)", "looming _|approaching  action (L+,R+)")
    with pytest.raises(SpecError, match="intent 'looming'"):
        api.load(_write(tmp_path / "o", overlapping, LOOMING_STIMULUS))
    with pytest.raises(SpecError, match="looming 'nearing' is not a range-rate level"):
        api.load(_write(tmp_path / "n", LOOMING_SPEC.replace("looming approaching  action", "looming nearing  action"),
                        LOOMING_STIMULUS))
