"""The closed-loop simulation (verifier/sim): geometry replays Table 1, parsing, determinism, metrics, CLI."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import pytest

from conftest import copy_repaired, edit_once  # noqa: E402
from verifier.counterexamples import ContractFailure
from verifier.errors import SpecError, render_error
from verifier.lang.files import OUTPUT_MARKER
from verifier.lang.loader import load_spec
from verifier.concrete.logic import output_map, select
from verifier.model import Stimulus
from verifier.results import Status
from verifier.concrete.semantics import compile_circuit, output_values, run_circuit
from verifier.sim.behaviour import check_behaviour
from verifier.sim.mate import load_mate, parse_mate
from verifier.sim.contracts import samples
from verifier.sim.output import csv_text, plotted_paths, samples_text, write_all
from verifier.sim.perception import make_perception, perceive
from verifier.sim.run import AMBIGUOUS, metrics, simulate_closed_loop
from verifier.sim.vehicle import Body, advance, apply_action, load_body, parse_body
from verifier.concrete.stimulus import mate_track, scenario_inputs, sector_order, sensor_inputs

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "spec" / "opportunist.spec"
BODY = ROOT / "models" / "vehicles" / "opportunist.vehicle"
MATES = ROOT / "models" / "mates"


@pytest.fixture(scope="module")
def vehicle():
    return load_spec(SPEC)


@pytest.fixture(scope="module")
def body() -> Body:
    return load_body(BODY)


# Table 1, replayed geometrically -------------------------------------------------------


def _level_distance(body: Body, level: int, top: int) -> float:
    """The middle of the distance bin of a proximity level."""
    index = top - level
    low = body.proximity_radii[index - 1] if index > 0 else 0.0
    return 0.5 * (low + body.proximity_radii[index])


def _crossing_mate(body: Body, stimulus: Stimulus, sectors: tuple[str, ...], levels: tuple[int, ...], substep: float) -> str:
    """A .mate script whose mate is at the centre of ``sectors[k]``, at the middle of the bin of
    ``levels[k]``, at sub-step k, then one sector further -- out of the field of view."""
    x0, y0, heading = body.start
    width = body.field_of_view / len(stimulus.sectors)
    right_edge = -0.5 * body.field_of_view
    direction = 1 if sectors == stimulus.sectors else -1  # right-to-left sweeps toward +bearing
    points = []
    for k in range(stimulus.window):
        if k < len(sectors):
            bearing = right_edge + width * (stimulus.sectors.index(sectors[k]) + 0.5)
            distance = _level_distance(body, levels[k], stimulus.max_intensity)
        else:  # keep sweeping, past the edge of the field of view
            bearing = right_edge + width * (stimulus.sectors.index(sectors[-1]) + 0.5) + direction * width * (k - len(sectors) + 1)
        points.append((x0 + distance * math.cos(heading + bearing), y0 + distance * math.sin(heading + bearing)))
    lines = []
    course = math.atan2(points[1][1] - points[0][1], points[1][0] - points[0][0])
    lines.append(f"start {points[0][0]!r} {points[0][1]!r} {math.degrees(course)!r}")
    for a, b in zip(points, points[1:]):
        new_course = math.atan2(b[1] - a[1], b[0] - a[0])
        lines.append(f"turn {math.degrees(new_course - course)!r}")
        course = new_course
        length = math.hypot(b[0] - a[0], b[1] - a[1])
        lines.append(f"line {length!r} speed {length / substep!r} phase sweep")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("name", ["RLD", "RLS", "RLA", "LRD", "LRS", "LRA"])
def test_table1_scenario_replayed_geometrically(vehicle, body, name):
    """A mate sweeping the sectors one per sub-step of a tick, at the distances of the scenario's
    proximity levels, gives exactly the proof's input and outputs for that scenario."""
    stimulus = vehicle.stimulus
    scenario = vehicle.scenario(name)
    dt = 2.0
    text = _crossing_mate(
        body,
        stimulus,
        sector_order(stimulus, scenario.motion.horizontal),
        stimulus.levels(scenario.motion.depth),
        dt / stimulus.window,
    )
    mate = parse_mate(text, f"{name}.mate")
    trajectory = simulate_closed_loop(vehicle, body, mate, 2 * dt, dt)  # the crossing, then one more tick
    assert len(trajectory.ticks) == 2
    tick, after = trajectory.ticks

    assert tick.track == mate_track(stimulus, scenario.motion)
    expected_inputs = scenario_inputs(stimulus, vehicle.circuit, scenario.motion)
    assert sensor_inputs(stimulus, vehicle.circuit, tick.track) == expected_inputs
    compiled = compile_circuit(vehicle.circuit)
    expected_outputs = output_values(compiled, run_circuit(compiled, expected_inputs, stimulus.window))
    assert tick.outputs == expected_outputs
    cases = select(vehicle.actuation, output_map(compiled.outputs, expected_outputs))
    assert tick.candidates == tuple(str(case.action) for case in cases)
    if name in ("RLD", "LRD"):  # equation (1) is ambiguous on outputs 1001: reported, not hidden
        assert tick.action == AMBIGUOUS and len(tick.candidates) == 2
        assert metrics(trajectory, mate)["ambiguous_ticks"] == 1
        assert (after.left, after.right) == (tick.left, tick.right)  # the hold rule: speeds unchanged
    else:
        assert tick.action == str(scenario.action)
        assert (after.left, after.right) == apply_action(tick.left, tick.right, scenario.action, body)


def test_perception_bins_and_sectors(vehicle, body):
    perception = make_perception(body, vehicle.stimulus)
    pose = (0.0, 0.0, math.pi / 2)  # facing +y: the right is +x
    assert perceive(perception, pose, 0.0, 0.3) == ("C", 3)
    assert perceive(perception, pose, 0.0, 0.7) == ("C", 2)
    assert perceive(perception, pose, 0.0, 1.5) == ("C", 1)
    assert perceive(perception, pose, 0.0, 2.5) == (None, 0)
    assert perceive(perception, pose, 0.5, 0.5) == ("R", 2)  # 45 deg right: on the edge, in view
    assert perceive(perception, pose, -0.5, 0.5) == ("L", 2)
    assert perceive(perception, pose, 0.6, 0.4) == (None, 0)  # beyond 45 deg right
    assert perceive(perception, pose, 0.0, -0.5) == (None, 0)  # behind


def test_exact_arc_integration():
    # a quarter circle of radius 1 m: left 0.9, right 1.1 on a 0.2 m axle -> omega 1 rad/s, v 1 m/s
    x, y, h = advance((0.0, 0.0, 0.0), 0.9, 1.1, math.pi / 2, 0.2)
    assert (x, y, h) == pytest.approx((1.0, 1.0, math.pi / 2))
    assert advance((1.0, 2.0, 0.0), 0.5, 0.5, 2.0, 0.2) == pytest.approx((2.0, 2.0, 0.0))


# Parsing errors are located --------------------------------------------------------------

GOOD_BODY = BODY.read_text("utf-8")


def _diagnostics(error: SpecError) -> list[tuple[int, int, str]]:
    return [(d.span.line, d.span.column, d.message) for d in error.diagnostics if d.span is not None]


def test_vehicle_errors_are_located():
    text = (
        GOOD_BODY.replace("max_speed    = 0.30", "max_speed    = fast")
        .replace("axle_length  = 0.20", "axel_length  = 0.20")
        .replace("proximity_radii = 0.5 1.0 2.0", "proximity_radii = 0.5 0.4 2.0")
    )
    text += "speed_step = 0.1\nnonsense line\n"
    with pytest.raises(SpecError) as caught:
        parse_body(text, "bad.vehicle")
    found = _diagnostics(caught.value)
    lines = text.splitlines()
    speed_line = next(i for i, line in enumerate(lines, 1) if line.startswith("max_speed"))
    assert (speed_line, lines[speed_line - 1].index("fast") + 1, "expected a number, got 'fast'") in found
    axle_line = next(i for i, line in enumerate(lines, 1) if line.startswith("axel_length"))
    assert any(f == (axle_line, 1, "unknown key 'axel_length'") for f in found)
    radii_line = next(i for i, line in enumerate(lines, 1) if line.startswith("proximity_radii"))
    assert any(
        line == radii_line and column == lines[radii_line - 1].index("0.4") + 1 and "must increase" in message
        for line, column, message in found
    )
    assert any(message == "duplicate key 'speed_step'" and line == len(lines) - 1 for line, _c, message in found)
    assert any(message == "expected 'key = value'" and line == len(lines) for line, _c, message in found)
    assert any("missing key 'axle_length'" in message for _l, _c, message in found)
    rendered = render_error(caught.value)
    assert f"bad.vehicle:{speed_line}:" in rendered and ": error: expected a number" in rendered


def test_radii_must_match_the_stimulus_levels(vehicle):
    body = parse_body(GOOD_BODY.replace("proximity_radii = 0.5 1.0 2.0", "proximity_radii = 0.5 1.0"), "two.vehicle")
    with pytest.raises(SpecError) as caught:
        make_perception(body, vehicle.stimulus)
    (diagnostic,) = caught.value.diagnostics
    assert diagnostic.span is not None and diagnostic.span.file == "two.vehicle"
    assert "2 proximity radii" in diagnostic.message


@pytest.mark.parametrize(
    ("text", "line", "column", "fragment"),
    [
        ("start 0 0 0\nline 1 sped 0.2\n", 2, 8, "expected 'speed'"),
        ("start 0 0 0\nline -1 speed 0.2\n", 2, 6, "DIST must be > 0"),
        ("start 0 0 0\narc 1 0 speed 0.2\n", 2, 7, "ANGLE must not be 0"),
        ("start 0 0 0\npause x\n", 2, 7, "SECONDS must be a number"),
        ("start 0 0 0\nwalk 3\n", 2, 1, "unknown statement 'walk'"),
        ("line 1 speed 1\n", 1, 1, "'line' before 'start'"),
        ("start 0 0 0\nline 1 speed 1 phase 9x\n", 2, 22, "bad phase name"),
        ("start 0 0 0\nline 1 speed 1 extra\n", 2, 16, "too many words"),
        ("start 0 0 0\nline 1 speed 1\nstart 1 1 1\n", 3, 1, "duplicate 'start'"),
        ("# nothing\n", 1, 1, "missing 'start"),
    ],
)
def test_mate_errors_are_located(text, line, column, fragment):
    with pytest.raises(SpecError) as caught:
        parse_mate(text, "bad.mate")
    found = _diagnostics(caught.value)
    assert any((ln, c) == (line, column) and fragment in m for ln, c, m in found), found
    assert f"bad.mate:{line}:{column}: error:" in render_error(caught.value)


def test_mate_geometry():
    path = parse_mate("start 0 0 0\nline 1 speed 0.5 phase a\nturn 90\narc 1 90 speed 0.5 phase b\npause 1\n", "m.mate")
    assert path.duration == pytest.approx(2 + math.pi + 1)
    assert path.pose_at(2.0)[:2] == pytest.approx((1.0, 0.0))
    x, y, h = path.pose_at(2 + math.pi)  # quarter circle to the left, centre (0, 0)
    assert (x, y, h) == pytest.approx((0.0, 1.0, math.pi))
    assert path.phase_at(1.0) == "a" and path.phase_at(3.0) == "b" and path.phase_at(2 + math.pi + 0.5) is None
    assert path.pose_at(100.0)[:2] == pytest.approx((0.0, 1.0))  # stands still after the end
    assert path.velocity_at(1.0) == pytest.approx((0.5, 0.0))
    for name in ("suspicious", "following", "wandering"):
        assert load_mate(MATES / f"{name}.mate").duration > 10


# Determinism and metrics --------------------------------------------------------------------


def test_two_runs_give_identical_files(vehicle, body, tmp_path):
    mate = load_mate(MATES / "following.mate")
    runs = [simulate_closed_loop(vehicle, body, mate, 20.0, 0.5) for _ in range(2)]
    assert runs[0] == runs[1]
    assert csv_text(runs[0]).encode() == csv_text(runs[1]).encode()
    for k, run in enumerate(runs):
        write_all(run, mate, metrics(run, mate), samples(run, mate, body.axle_length), tmp_path / str(k))
    for name in ("trajectory.csv", "samples.csv", "trajectory.vcd", "metrics.json", "trajectory.svg", "trajectory.png"):
        assert (tmp_path / "0" / name).read_bytes() == (tmp_path / "1" / name).read_bytes(), name


def test_the_figure_draws_exactly_the_samples_csv(vehicle, body):
    # the closest approach `clearance` judges, samples.csv and the figure are the same points
    mate = load_mate(MATES / "suspicious.mate")
    run = simulate_closed_loop(vehicle, body, mate, mate.duration, 1.0)
    run_samples = samples(run, mate, body.axle_length)
    rows = [line.split(",") for line in samples_text(run_samples).splitlines()[1:]]
    vx, vy, mx, my = plotted_paths(run_samples)
    assert len(rows) == len(vx) == len(run.ticks) * run.window + 1
    assert [round(x, 6) for x in vx] == [float(r[3]) for r in rows]
    assert [round(y, 6) for y in my] == [float(r[7]) for r in rows]
    closest = min(float(r[8]) for r in rows)
    (clearance,) = [o for o in check_behaviour(vehicle, [MATES / "suspicious.mate"], body=body).obligations
                    if o.subject == "no-collision"]
    assert clearance.status is Status.VIOLATED and f"{closest:.3f} m" in clearance.message


def test_metrics_on_a_straight_line_mate(vehicle, body):
    # The mate starts 1 m behind the vehicle (out of view) and walks straight away at 0.2 m/s; the
    # vehicle never sees it and speeds up straight ahead: everything is on the y axis.
    mate = parse_mate("start 0 -1 270\nline 4 speed 0.2 phase retreat\n", "line.mate")
    trajectory = simulate_closed_loop(vehicle, body, mate, 10.0, 0.5)
    figures = metrics(trajectory, mate)
    phase = figures["phases"]["retreat"]
    assert phase["ticks"] == 20
    assert phase["mean_mate_radial_speed"] == pytest.approx(0.2)
    assert phase["mean_mate_speed"] == pytest.approx(0.2)
    speeds = [0.5 * (t.left + t.right) for t in trajectory.ticks]
    assert phase["mean_vehicle_speed"] == pytest.approx(sum(speeds) / len(speeds))
    assert phase["mean_vehicle_radial_speed"] == pytest.approx(phase["mean_vehicle_speed"])
    assert phase["mean_range_rate"] == pytest.approx(0.2 + phase["mean_vehicle_speed"])
    assert phase["speed_ratio"] == pytest.approx(phase["mean_vehicle_speed"] / 0.2)
    assert figures["min_distance"] == pytest.approx(1.0) and figures["time_of_min_distance"] == 0.0
    assert figures["mate_out_of_view_ticks"] == 20 and figures["ambiguous_ticks"] == 0
    assert figures["actions"] == {"(L+,R+)": 20}
    assert max(speeds) == pytest.approx(body.max_speed)  # clipped at max_speed


def test_behaviour_contracts(vehicle, body, tmp_path):
    result = check_behaviour(vehicle, [MATES / "suspicious.mate"], body=body)
    by_id = {o.id: o for o in result.obligations}
    assert set(by_id) == {"behaviour/escape-faster", "behaviour/follow-slower", "behaviour/no-collision"}
    escape = by_id["behaviour/escape-faster"]
    assert escape.kind == "behaviour" and escape.status is Status.VIOLATED
    assert isinstance(escape.counterexample, ContractFailure)
    assert escape.counterexample.guarantees == ("escape-faster",)
    assert escape.counterexample.to_json()["guarantees"] == ["escape-faster"]
    assert "drives toward" in escape.message or "moves toward the mate" in escape.message
    # a slow mate coming up from behind is not seen at the start of its approach: not exercised, never a pass
    slow = tmp_path / "slow.mate"
    slow.write_text("start 0 -1.5 90\nline 0.6 speed 0.1 phase approach\n", "utf-8")
    escape = {o.subject: o for o in check_behaviour(vehicle, [slow], body=body).obligations}["escape-faster"]
    assert escape.status is Status.UNKNOWN and "not shown on any simulated motion" in escape.message
    assert "start-in-view" in escape.message


def test_episodes_come_from_the_geometry_not_the_tags(vehicle, body, tmp_path):
    # the same approach, tagged as a retreat: same verdicts, and a located warning at the lying tag
    honest = tmp_path / "honest.mate"
    honest.write_text("start 0 1.8 270\nline 1.2 speed 0.2 phase approach\npause 2\n", "utf-8")
    lying = tmp_path / "lying.mate"
    lying.write_text("start 0 1.8 270\nline 1.2 speed 0.2 phase retreat\npause 2\n", "utf-8")
    first, second = (check_behaviour(vehicle, [path], body=body) for path in (honest, lying))
    assert [(o.id, o.status) for o in first.obligations] == [(o.id, o.status) for o in second.obligations]
    assert not first.warnings
    (warning,) = second.warnings
    assert warning.severity == "warning" and warning.span is not None and warning.span.line == 2
    assert "moves toward the vehicle's start position" in warning.message


def test_a_simulated_motion_exercising_nothing_is_unknown(vehicle, body, tmp_path):
    # the mate stands still far away: no approach, no retreat -- the speed claims are unknown, not passes
    still = tmp_path / "still.mate"
    still.write_text("start 0 3 0\npause 5\n", "utf-8")
    statuses = {o.subject: o.status for o in check_behaviour(vehicle, [still], body=body).obligations}
    assert statuses == {"escape-faster": Status.UNKNOWN, "follow-slower": Status.UNKNOWN, "no-collision": Status.HOLDS}


# The command line ---------------------------------------------------------------------------


def _sim(argv: list[str], out) -> int:
    from verifier.cli import _Parser
    from verifier.commands.sim import add_sim_parser, run_sim

    parser = _Parser(prog="bvverify")
    add_sim_parser(parser.add_subparsers(dest="command", parser_class=_Parser))
    args: argparse.Namespace = parser.parse_args(argv)
    return run_sim(args, out)


@pytest.mark.parametrize("name", ["suspicious", "following", "wandering"])
def test_cli_writes_the_five_files_and_exits_with_the_contract_verdicts(name, tmp_path, capsys):
    import sys

    target = tmp_path / name
    code = _sim(
        ["sim", str(SPEC), "--mate", str(MATES / f"{name}.mate"), "-o", str(target), "--duration", "8", "--dt", "1"], sys.stdout
    )
    names = sorted(p.name for p in target.iterdir())
    assert names == [OUTPUT_MARKER, "metrics.json", "samples.csv", "trajectory.csv", "trajectory.png", "trajectory.svg",
                     "trajectory.vcd"]
    assert (target / "trajectory.png").read_bytes().startswith(b"\x89PNG")
    assert b"<svg" in (target / "trajectory.svg").read_bytes()
    figures = json.loads((target / "metrics.json").read_text("utf-8"))
    assert figures["ticks"] == 8 and figures["mate"].endswith(f"{name}.mate")
    assert len((target / "trajectory.csv").read_text("utf-8").splitlines()) == 9
    assert len((target / "samples.csv").read_text("utf-8").splitlines()) == 1 + 8 * 4 + 1
    statuses = {c["id"]: c["status"] for c in figures["contracts"]}
    assert set(statuses) == {"behaviour/escape-faster", "behaviour/follow-slower", "behaviour/no-collision"}
    expected = 1 if "violated" in statuses.values() else 3 if "unknown" in statuses.values() else 0
    assert code == expected
    out = capsys.readouterr().out
    assert "simulated Opportunist" in out and all(ident in out for ident in statuses)


def test_cli_rejects_a_bad_tick(tmp_path):
    from verifier.cli import UsageError

    with pytest.raises(UsageError, match="--dt"):
        _sim(["sim", str(SPEC), "--mate", str(MATES / "wandering.mate"), "-o", str(tmp_path), "--dt", "0"], None)


# Beyond the body: the flee witness ------------------------------------------------------------------

REPAIRED = ROOT / "spec" / "opportunist_repaired.spec"


def _claims(spec_vehicle, body: Body, mate: Path, witness: bool) -> dict[str, Status]:
    from verifier.sim.contracts import judge
    from verifier.sim.run import Controller, FleeWitness

    controller = Controller(spec_vehicle)
    path = load_mate(mate)
    trajectory = simulate_closed_loop(spec_vehicle, body, path, path.duration, 1.0,
                                      controller=FleeWitness(controller) if witness else controller)
    return {c.id: judge(c, trajectory, path, body).status for c in spec_vehicle.contracts}


def test_the_body_can_escape_the_fig5_approach(vehicle, body):
    # the calibration recorded in models/vehicles/opportunist.vehicle: the flee witness meets escape-faster
    # and no-collision on Fig. 5, so the published design's violations there are the design's, not the body's
    statuses = _claims(vehicle, body, MATES / "suspicious.mate", witness=True)
    assert statuses["escape-faster"] is Status.PROVED and statuses["no-collision"] is Status.PROVED
    design = _claims(vehicle, body, MATES / "suspicious.mate", witness=False)
    assert design["escape-faster"] is Status.VIOLATED and design["no-collision"] is Status.VIOLATED


def test_a_sluggish_body_makes_the_fig5_violation_unattributable(vehicle, body):
    import dataclasses

    sluggish = dataclasses.replace(body, speed_step=0.03)
    assert _claims(vehicle, sluggish, MATES / "suspicious.mate", witness=True)["escape-faster"] is Status.VIOLATED
    by_subject = {o.subject: o for o in check_behaviour(vehicle, [MATES / "suspicious.mate"], body=sluggish).obligations}
    escape = by_subject["escape-faster"]
    assert escape.status is Status.UNKNOWN and "beyond the body" in escape.message
    assert escape.details is not None and escape.details["motions"][0]["beyond_body"]
    # with the committed body the same motion is a violation of the design's
    by_subject = {o.subject: o for o in check_behaviour(vehicle, [MATES / "suspicious.mate"], body=body).obligations}
    assert by_subject["escape-faster"].status is Status.VIOLATED


def test_the_repaired_design_escapes_fig5_and_keeps_clear(body):
    repaired = load_spec(REPAIRED)
    statuses = _claims(repaired, body, MATES / "suspicious.mate", witness=False)
    assert statuses["escape-faster"] is Status.PROVED and statuses["no-collision"] is Status.PROVED


def test_the_repaired_design_does_not_follow_and_the_contract_says_so(body):
    # the first wave's repair "met by not following": it reverses on every tick of Fig. 6; follow-toward
    # and in-view make that a violation, not a pass -- one the spec declares as an expected finding (a proven limit
    # of the family), so its status is `expected`, with the broken contract kept as the counterexample
    (follow,) = [o for o in check_behaviour(load_spec(REPAIRED), [MATES / "following.mate"], body=body).obligations
                 if o.subject == "follow-slower"]
    assert follow.status is Status.EXPECTED and follow.expectation is not None
    assert isinstance(follow.counterexample, ContractFailure) and "follow-toward" in follow.counterexample.guarantees
    assert "does not follow" in follow.message


def test_without_the_frontal_situation_the_repaired_design_drives_at_the_fig5_mate(body, tmp_path):
    # seeded mistake: the circuit synthesized before `situation frontal` answers the head-on
    # approach of Fig. 5 with a turn; the witness shows the body could escape
    mistaken = load_spec(copy_repaired(tmp_path, ROOT / "tests" / "data" / "repaired_no_frontal_circuit.bvm",
                                       caution=False))  # the caution module would veto its turns
    assert _claims(mistaken, body, MATES / "suspicious.mate", witness=False)["escape-faster"] is Status.VIOLATED
    assert _claims(mistaken, body, MATES / "suspicious.mate", witness=True)["escape-faster"] is Status.PROVED


def test_with_equation_1s_default_the_repaired_design_loses_the_fig6_mate(body, tmp_path):
    # seeded mistake: the repaired design under the published default (L+,R+), with a circuit
    # synthesized for that logic, frontal situation included
    spec = copy_repaired(tmp_path, ROOT / "tests" / "data" / "repaired_published_default_circuit.bvm")
    edit_once(spec, "otherwise (L-,R-)                                  traces RETREAT, CAUTIOUS",
              "case (L-,R-) when A and B and C traces RETREAT\n  otherwise (L+,R+) traces FOLLOW")
    mistaken = load_spec(spec)
    assert _claims(mistaken, body, MATES / "suspicious.mate", witness=False)["escape-faster"] is Status.PROVED
    (follow,) = [o for o in check_behaviour(mistaken, [MATES / "following.mate"], body=body).obligations
                 if o.subject == "follow-slower"]
    # still violated, so the copied spec's expected finding holds: status `expected`, the broken contract kept
    assert follow.status is Status.EXPECTED and isinstance(follow.counterexample, ContractFailure)
    assert follow.counterexample.guarantees == ("in-view",)  # it drives on blind: the mate drops out of view


@pytest.mark.parametrize("dt", [0.5, 1.0])
@pytest.mark.parametrize("step", [0.15, 0.2, 0.3])
def test_the_fig5_verdicts_do_not_hinge_on_the_calibration(body, step, dt):
    import dataclasses

    other = dataclasses.replace(body, speed_step=step)
    fig5 = [MATES / "suspicious.mate"]
    repaired = {o.subject: o.status for o in check_behaviour(load_spec(REPAIRED), fig5, body=other, dt=dt).obligations}
    assert repaired["escape-faster"] is Status.HOLDS and repaired["no-collision"] is Status.HOLDS, repaired
    published = {o.subject: o.status for o in check_behaviour(load_spec(SPEC), fig5, body=other, dt=dt).obligations}
    assert published["no-collision"] is Status.VIOLATED, published


def test_window_steps_ticks_reads_the_last_w_ticks(vehicle, body):
    import dataclasses

    by_ticks = dataclasses.replace(body, window_steps="ticks")
    mate = parse_mate("start 0 1.8 270\nline 1.2 speed 0.2\n", "toward.mate")
    ticks = simulate_closed_loop(vehicle, by_ticks, mate, 6.0, 1.0).ticks
    perception = make_perception(by_ticks, vehicle.stimulus)
    readings = [perceive(perception, tick.pose, *mate.pose_at(tick.time)[:2]) for tick in ticks]
    assert ticks[0].track == ((None, 0),) * 3 + (readings[0],)  # nothing seen before the start
    assert ticks[5].track == tuple(readings[2:6])
    assert parse_body(GOOD_BODY + "window_steps = ticks\n", "t.vehicle").window_steps == "ticks"
    with pytest.raises(SpecError, match="window_steps must be one of"):
        parse_body(GOOD_BODY + "window_steps = weekly\n", "t.vehicle")


def test_the_reports_hand_drawn_figure_draws_exactly_the_samples_too(vehicle, body):
    # verifier/report/trajectory.py: each polyline has a vertex per row of samples.csv, and the vertices
    # are those rows under one map x -> a + s x, y -> b - s y (equal scales: a metre is as long on both axes)
    import re

    from verifier.report.trajectory import trajectory_svg

    mate = load_mate(MATES / "suspicious.mate")
    run = simulate_closed_loop(vehicle, body, mate, mate.duration, 1.0)
    run_samples = samples(run, mate, body.axle_length)
    svg = trajectory_svg(run, mate, run_samples)
    assert svg == trajectory_svg(run, mate, run_samples)  # its bytes depend on the run alone
    lines = re.findall(r'<polyline points="([^"]*)"[^>]*stroke="([^"]*)"', svg)
    drawn = {colour: [tuple(map(float, p.split(","))) for p in points.split()] for points, colour in lines}
    vx, vy, mx, my = plotted_paths(run_samples)
    (x0, y0), (x1, _) = drawn["black"][0], drawn["black"][-1]
    scale = (x1 - x0) / (mx[-1] - mx[0])
    assert scale > 0
    for colour, xs, ys in (("black", mx, my), ("#c0141c", vx, vy)):
        assert len(drawn[colour]) == len(xs) == len(run_samples)
        for (px, py), x, y in zip(drawn[colour], xs, ys):
            assert px == pytest.approx(x0 + scale * (x - mx[0]), abs=0.02)
            assert py == pytest.approx(y0 - scale * (y - my[0]), abs=0.02)


def test_vcd_sector_codes_follow_the_stimulus_models_order(vehicle, body, tmp_path):
    # issue 27 item 5: 1=R, 2=C, 3=L whichever sectors the run happens to see, and the header says so
    from verifier.sim.output import vcd_text

    mate = tmp_path / "left.mate"
    mate.write_text("start -0.5 0.6 90\npause 3\n", "utf-8")  # ahead-left only: the run never sees R
    path = load_mate(mate)
    run = simulate_closed_loop(vehicle, body, path, path.duration, 1.0)
    seen = {s for tick in run.ticks for s, _ in tick.track if s is not None}
    assert "R" not in seen and seen, seen
    assert vehicle.stimulus.sectors == ("R", "C", "L")
    text = vcd_text(run, vehicle.stimulus.sectors)
    assert "sector codes 0=out of view, 1=R, 2=C, 3=L (the stimulus model's listing order)" in text.splitlines()[0]
    ident = next(line.split()[3] for line in text.splitlines() if line.endswith(" sector1 $end"))
    first = run.ticks[0].track[0][0]
    expected = {"R": "b1", "C": "b10", "L": "b11", None: "b0"}[first]
    tick0 = text.split("#0\n", 1)[1].split("#1\n", 1)[0].splitlines()
    assert f"{expected} {ident}" in tick0, (first, tick0[:4])


def test_a_body_that_cannot_escape_is_located_at_its_line(tmp_path):
    # issue 27 item 6: a fault of the body is located in the .vehicle file, not at the contract
    import io
    import shutil

    from verifier.cli import main

    shutil.copytree(ROOT / "models", tmp_path / "models")
    (tmp_path / "spec").mkdir()
    shutil.copy(REPAIRED, tmp_path / "spec" / "repaired.spec")
    body = tmp_path / "models" / "vehicles" / "opportunist.vehicle"
    text = body.read_text("utf-8")
    line = 1 + next(n for n, row in enumerate(text.splitlines()) if row.startswith("speed_step"))
    out = io.StringIO()
    main(["check", str(tmp_path / "spec" / "repaired.spec"), "--only", "behaviour", "--json"], out=out, err=io.StringIO())
    clean = {o["id"]: o for o in json.loads(out.getvalue())["obligations"]}
    assert clean["behaviour/escape-faster"]["status"] == "holds"  # the unmutated body escapes
    body.write_text(text.replace("speed_step   = 0.15", "speed_step   = 0.03"), "utf-8")
    out = io.StringIO()
    main(["check", str(tmp_path / "spec" / "repaired.spec"), "--only", "behaviour", "--json"], out=out, err=io.StringIO())
    escape = {o["id"]: o for o in json.loads(out.getvalue())["obligations"]}["behaviour/escape-faster"]
    assert escape["status"] == "unknown" and "beyond the body" in escape["message"]
    assert escape["location"].endswith(f"opportunist.vehicle:{line}:16"), escape["location"]
