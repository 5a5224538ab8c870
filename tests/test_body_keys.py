"""The body file's optional keys max_forward, max_backward and control_tick (issue 26, item 4).

Absent, the body is exactly what it was (both limits max_speed, a tick of 1 s); given, each wheel is
clipped to [-max_backward, max_forward] and check, fuzz and sim simulate with the body's tick (an
explicit sim --dt still wins).  Bad values are located errors, exit 2.
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import pytest
from hypothesis import given, settings

from conftest import copy_repaired, edit_once
from verifier.cli import main
from verifier.errors import SpecError
from verifier.fuzz.properties import Context
from verifier.fuzz.strategies import contract_motions, limits_for
from verifier.lang.loader import load_spec
from verifier.model import WheelAction
from verifier.sim.behaviour import check_behaviour
from verifier.sim.mate import load_mate, parse_mate
from verifier.sim.run import Controller, FleeWitness, simulate_closed_loop
from verifier.sim.vehicle import apply_action, parse_body

REPO = Path(__file__).resolve().parents[1]
BODY_FILE = REPO / "models" / "vehicles" / "opportunist.vehicle"
GOOD = BODY_FILE.read_text("utf-8")
SPEC = REPO / "spec" / "opportunist_repaired.spec"
SUSPICIOUS = REPO / "models" / "mates" / "suspicious.mate"
ASYMMETRIC = GOOD + "max_forward = 0.2\nmax_backward = 0.4\n"
HALF_TICK = GOOD + "control_tick = 0.5\n"


def _errors(text: str) -> list[tuple[int, int, str]]:
    with pytest.raises(SpecError) as caught:
        parse_body(text, "b.vehicle")
    return [(d.span.line, d.span.column, d.message) for d in caught.value.diagnostics if d.span is not None]


def _where(text: str, line_start: str, value: str) -> tuple[int, int]:
    lines = text.split("\n")
    number = next(i for i, line in enumerate(lines, 1) if line.startswith(line_start))
    return number, lines[number - 1].index(value, len(line_start)) + 1


def test_absent_keys_give_the_body_they_always_gave() -> None:
    body = parse_body(GOOD, "b.vehicle")
    assert (body.max_forward, body.max_backward, body.control_tick) == (body.max_speed, body.max_speed, 1.0)
    explicit = parse_body(GOOD + "max_forward = 0.30\nmax_backward = 0.30\ncontrol_tick = 1\n", "b.vehicle")
    assert explicit == body


def test_the_keys_are_read() -> None:
    body = parse_body(ASYMMETRIC + "control_tick = 0.25\n", "b.vehicle")
    assert (body.max_speed, body.max_forward, body.max_backward, body.control_tick) == (0.3, 0.2, 0.4, 0.25)


@pytest.mark.parametrize(("line", "message"), [
    ("max_forward = 0", "max_forward must be > 0, got 0"),
    ("max_backward = -0.1", "max_backward must be > 0, got -0.1"),
    ("max_forward = fast", "expected a number, got 'fast'"),
    ("max_backward = 2000", "max_backward 2000 is out of range: at most 1000 m/s in absolute value"),
    ("control_tick = 0", "control_tick must be > 0, got 0"),
    ("control_tick = 0.001", "control_tick 0.001 is out of range: at least 0.01 s"),
    ("control_tick = 61", "control_tick 61 is out of range: at most 60 s in absolute value"),
    ("control_tick = nan", "expected a finite number, got 'nan'"),
])
def test_a_bad_value_is_located_at_the_value(line: str, message: str) -> None:
    text = GOOD + line + "\n"
    key, value = (part.strip() for part in line.split("="))
    assert _errors(text) == [(*_where(text, key, value), message)]


def test_initial_speeds_are_bounded_by_the_limits_apart() -> None:
    text = GOOD.replace("initial_left  = 0.0", "initial_left  = 0.25") + "max_forward = 0.2\n"
    assert _errors(text) == [(*_where(text, "initial_left", "0.25"),
                              "initial_left 0.25 is outside [-max_backward, max_forward]")]
    backing = GOOD.replace("initial_right = 0.0", "initial_right = -0.35") + "max_backward = 0.4\n"
    assert parse_body(backing, "b.vehicle").initial_right == -0.35
    # without the new keys the message names max_speed, as it always did
    old = GOOD.replace("initial_left  = 0.0", "initial_left  = 0.35")
    assert _errors(old) == [(*_where(old, "initial_left", "0.35"), "initial_left 0.35 is outside [-max_speed, max_speed]")]


def test_a_bad_body_is_exit_2_with_a_located_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.vehicle"
    bad.write_text(GOOD + "control_tick = 0\n", "utf-8")
    err = io.StringIO()
    code = main(["sim", str(SPEC), "--mate", str(SUSPICIOUS), "-o", str(tmp_path / "out"), "--vehicle", str(bad)],
                out=io.StringIO(), err=err)
    line = len(GOOD.split("\n"))
    assert code == 2 and f"bad.vehicle:{line}:16: error: control_tick must be > 0, got 0" in err.getvalue()
    assert "Traceback" not in err.getvalue()


def test_each_wheel_is_clipped_to_its_own_limit() -> None:
    body = parse_body(ASYMMETRIC, "b.vehicle")
    left = right = 0.0
    for _ in range(5):
        left, right = apply_action(left, right, WheelAction("+", "+"), body)
    assert (left, right) == (0.2, 0.2)
    for _ in range(10):
        left, right = apply_action(left, right, WheelAction("-", "-"), body)
    assert (left, right) == (-0.4, -0.4)
    for _ in range(10):
        left, right = apply_action(left, right, WheelAction("+", "-"), body)
    assert (left, right) == (0.2, -0.4)


def test_the_flee_witness_backs_off_at_the_backward_limit() -> None:
    vehicle = load_spec(SPEC)
    mate = load_mate(SUSPICIOUS)
    for text, top in ((GOOD, 0.3), (ASYMMETRIC, 0.4)):
        body = parse_body(text, "b.vehicle")
        run = simulate_closed_loop(vehicle, body, mate, mate.duration, 1.0, controller=FleeWitness(Controller(vehicle)))
        assert min(tick.left for tick in run.ticks) == pytest.approx(-top)


def test_check_simulates_with_the_body_tick() -> None:
    vehicle = load_spec(SPEC)
    body = parse_body(HALF_TICK, "b.vehicle")
    mates = [SUSPICIOUS]
    half = check_behaviour(vehicle, mates, body=body)
    whole = check_behaviour(vehicle, mates, body=parse_body(GOOD, "b.vehicle"))
    ends = [e["to"] for o in half.obligations for m in o.details["motions"] for e in m["episodes"]]  # type: ignore[index]
    assert any(end % 1 == 0.5 for end in ends)
    assert all(end % 1 == 0 for o in whole.obligations for m in o.details["motions"] for e in m["episodes"]  # type: ignore[index]
               for end in [e["to"]])
    assert check_behaviour(vehicle, mates, body=body, dt=1.0) == whole  # an explicit dt wins


def test_check_on_the_command_line_reads_the_project_body(tmp_path: Path) -> None:
    spec = copy_repaired(tmp_path)
    edit_once(tmp_path / "models" / "vehicles" / "opportunist.vehicle", "speed_step   = 0.15",
              "speed_step   = 0.15\ncontrol_tick = 0.5")
    out = io.StringIO()
    main(["check", str(spec), "--only", "behaviour", "--json"], out=out, err=io.StringIO())
    document = json.loads(out.getvalue())
    ends = [e["to"] for o in document["obligations"] for m in o["details"]["motions"] for e in m["episodes"]]
    assert ends and any(end % 1 == 0.5 for end in ends)


def test_fuzz_simulates_and_draws_with_the_body_tick() -> None:
    vehicle = load_spec(SPEC)
    body = parse_body(HALF_TICK, "b.vehicle")
    context = Context(vehicle, body)
    assert context.tick == 0.5
    mate = load_mate(SUSPICIOUS)
    assert context.simulate(mate, "suspicious").dt == 0.5
    assert Context(vehicle, body, dt=2.0).tick == 2.0
    contract = next(c for c in vehicle.contracts if c.id == "follow-slower")
    limits = limits_for(body)
    ticks = (contract.clause("ticks").value or 0)  # type: ignore[union-attr]
    lengths: list[float] = []

    @settings(max_examples=20, derandomize=True, database=None, deadline=None)
    @given(contract_motions(body, contract, limits, 0.5))
    def drawn(text: str) -> None:
        first = parse_mate(text, "<drawn>").segments[0]
        lengths.append(first.t1 - first.t0)

    drawn()
    assert min(lengths) >= (ticks + 1) * 0.5 - 1e-9 and min(lengths) < ticks + 1  # half-second ticks, not seconds


def test_the_mate_limit_follows_the_faster_wheel_limit() -> None:
    assert limits_for(parse_body(ASYMMETRIC, "b.vehicle")).max_speed == 0.4
    assert limits_for(parse_body(GOOD, "b.vehicle")).max_speed == 0.3


@pytest.mark.parametrize(("extra", "expected"), [((), "ticks of 0.5 s"), (("--dt", "0.25"), "ticks of 0.25 s")])
def test_sim_uses_the_body_tick_unless_dt_is_given(tmp_path: Path, extra: tuple[str, ...], expected: str) -> None:
    pytest.importorskip("matplotlib")
    body = tmp_path / "half.vehicle"
    body.write_text(HALF_TICK, "utf-8")
    out = io.StringIO()
    main(["sim", str(SPEC), "--mate", str(SUSPICIOUS), "-o", str(tmp_path / "out"), "--vehicle", str(body), *extra],
         out=out, err=io.StringIO())
    assert expected in out.getvalue()
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text("utf-8"))
    assert math.isclose(metrics["dt"], float(expected.split()[2]))
