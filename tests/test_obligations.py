"""The SMT obligations, verdict by verdict.

* On the published Opportunist spec: exactly the expected statuses, and every
  counterexample is a real run (replayed in the concrete interpreter, never trusted).
* On small hand-made vehicles (written to ``tmp_path``): determinism over the *reachable*
  output states, for exclusive and ordered logic, with and without ``otherwise``.
* Solver ``unknown``: never counted as proved; exit code 3 when nothing is violated.
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest
import z3

from verifier.counterexamples import DeadCases
from verifier.obligations import solver
from verifier import model as m
from verifier.cli import main

from checkjson import by_id, check_json, statuses  # noqa: E402
from verifier.obligations.explain import coverage_obligation
from verifier.lang.loader import load_spec
from verifier.results import Status
from verifier.concrete.semantics import run_circuit
from verifier.concrete.stimulus import scenario_inputs, sensor_inputs

ROOT = Path(__file__).resolve().parent.parent
PUBLISHED = ROOT / "spec" / "opportunist.spec"
SCENARIOS = ("RLD", "RLS", "RLA", "LRD", "LRS", "LRA")
OUTPUTS_1001 = {"A": True, "B": False, "C": False, "D": True}


def assert_summary_counts_statuses(document: Mapping[str, Any]) -> None:
    """The summary counts exactly the statuses listed; unknown is a count of its own."""
    listed = [o["status"] for o in document["obligations"]]
    assert document["summary"] == {s: listed.count(s) for s in ("proved", "holds", "violated", "unknown", "expected")}
    assert set(listed) <= {"proved", "holds", "violated", "unknown", "expected"}


# Equation (1), written out independently of verifier.concrete.logic --------------------------------------


def equation_1(v: Mapping[str, bool]) -> list[str]:
    a, b, c, d = v["A"], v["B"], v["C"], v["D"]
    holding = []
    if a and b and c:
        holding.append("(L-,R-)")
    if not c and d and (a != b):
        holding.append("(L-,R+)")
    if a and not b and (c != d):
        holding.append("(L+,R-)")
    return holding


def replay(vehicle: m.Vehicle, cex: Mapping[str, Any]) -> None:
    """Re-run a counterexample's per-step sensor inputs in the interpreter; every claim must reproduce."""
    assert vehicle.stimulus is not None
    window = vehicle.stimulus.window
    steps = cex["steps"]
    assert [s["t"] for s in steps] == list(range(1, window + 1))
    inputs = {sensor.id: [s["inputs"][sensor.id] for s in steps] for sensor in vehicle.circuit.sensors}
    run = run_circuit(vehicle.circuit, inputs, window)
    neurons = [n.id for n in vehicle.circuit.neurons]
    for k, step in enumerate(steps):
        assert step["potentials"] == {n: run.potentials[n][k] for n in neurons}
        assert step["residuals"] == {n: run.residuals[n][k] for n in neurons}
        assert step["spikes"] == [n for n in neurons if run.spikes[n][k]]
    assert cex["final"] == run.final
    readout = vehicle.circuit.readout
    assert cex["outputs"] == {o: run.final[o] >= readout for o in vehicle.circuit.outputs}
    # the inputs are a reading of the mate positions the counterexample claims (the input domain)
    track = []
    for step in steps:
        mate = step["mate"]
        track.append((None, 0) if mate is None else (mate["sector"], mate["proximity"]))
    for sector, proximity in track:
        assert sector is None or (sector in vehicle.stimulus.sectors and 1 <= proximity <= vehicle.stimulus.max_intensity)
    readings = sensor_inputs(vehicle.stimulus, vehicle.circuit, track)
    assert {s: list(v) for s, v in readings.items()} == inputs


# The published spec -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def published() -> tuple[int, dict[str, Any]]:
    return check_json(PUBLISHED)


@pytest.fixture(scope="module")
def vehicle() -> m.Vehicle:
    return load_spec(PUBLISHED)


def test_published_statuses_exactly(published: tuple[int, dict[str, Any]]) -> None:
    code, document = published
    smt = {k: v for k, v in statuses(document).items() if not k.startswith(("trace/", "behaviour/"))}
    expected = {f"table/{s}": "proved" for s in SCENARIOS}
    expected |= {"table/RLA": "violated", "table/LRA": "violated"}
    expected |= {f"action/{s}": "proved" for s in SCENARIOS}
    expected |= {"action/RLD": "violated", "action/LRD": "violated"}
    # perception: RLD/LRD as in action (their class is their one track); RLS/LRS at levels 1 and 3
    expected |= {f"perception/{s}": "violated" for s in SCENARIOS}
    expected |= {"perception/RLA": "proved", "perception/LRA": "proved"}
    expected |= {"determinism": "violated", "realizability": "violated", "coverage": "proved"}
    # over every window: a mate approaching in the right sector late in the window (_ _ R1 R2) leaves every
    # output 0, and equation (1)'s default drives forward; and 6973 of the 9999 windows with the mate in
    # view are none of Table 1's six classes, against the note's claim of exhaustiveness
    expected |= {"intent/approach": "violated", "exhaustive": "violated"}
    # and no class keeps its action at every mate speed from 1/3 to 2 sectors per step (Section V)
    expected |= {f"robust/{s}": "violated" for s in SCENARIOS}
    assert smt == expected
    window_claims = {o["id"]: o for o in document["obligations"] if o["kind"] in ("intent", "exhaustive")}
    assert window_claims["intent/approach"]["counterexample"]["selected"] == ["(L+,R+)"]
    assert window_claims["exhaustive"]["message"].startswith("6973 of the 9999 windows with the mate in view")
    assert all(v == "proved" for k, v in statuses(document).items() if k.startswith("trace/"))
    behaviour = {k: v for k, v in statuses(document).items() if k.startswith("behaviour/")}
    # the contracts on the declared Fig. 5-7 motions: the vehicle drives at the approaching mate of Fig. 5
    # (escape-faster, and it passes within 0.15 m of it: no-collision), is beyond it when it retreats and
    # drives on (follow-toward, in-view), and overtakes Fig. 6's retreating mate (follow-slower fails there too)
    assert behaviour == {"behaviour/escape-faster": "violated", "behaviour/follow-slower": "violated",
                         "behaviour/no-collision": "violated"}
    by_id = {o["id"]: o for o in document["obligations"]}
    assert by_id["behaviour/escape-faster"]["counterexample"]["motion"] == "suspicious"
    assert by_id["behaviour/follow-slower"]["counterexample"]["motion"] == "suspicious"
    assert by_id["behaviour/follow-slower"]["counterexample"]["guarantees"] == ["follow-toward", "in-view"]
    motions = {m["motion"]: m["status"] for m in by_id["behaviour/follow-slower"]["details"]["motions"]}
    assert motions == {"suspicious": "violated", "following": "violated", "wandering": "unknown"}
    assert document["summary"] == {"proved": 23, "holds": 0, "violated": 21, "unknown": 0, "expected": 0}
    assert_summary_counts_statuses(document)
    assert code == 1


@pytest.mark.parametrize(("scenario", "computed"), [("RLA", 12), ("LRA", 10)])
def test_published_sigma_violations(published: tuple[int, dict[str, Any]], vehicle: m.Vehicle, scenario: str, computed: int) -> None:
    o = by_id(published[1])[f"table/{scenario}"]
    assert o["message"] == f"{scenario}: Σ published 6, computed {computed}"
    cex = o["counterexample"]
    assert [(x["column"], x["published"], x["computed"]) for x in cex["mismatches"]] == [("Σ", 6, computed)]
    # computed independently: the sum of the row's final potentials in the interpreter
    assert vehicle.stimulus is not None
    run = run_circuit(
        vehicle.circuit, scenario_inputs(vehicle.stimulus, vehicle.circuit, vehicle.scenario(scenario).motion), vehicle.stimulus.window
    )
    assert sum(run.final.values()) == computed
    assert cex["final"] == run.final
    replay(vehicle, cex)


@pytest.mark.parametrize("scenario", ["RLD", "LRD"])
def test_published_distancing_actions_are_ambiguous(published: tuple[int, dict[str, Any]], vehicle: m.Vehicle, scenario: str) -> None:
    o = by_id(published[1])[f"action/{scenario}"]
    assert o["status"] == "violated"
    cex = o["counterexample"]
    assert cex["outputs"] == OUTPUTS_1001
    assert set(cex["guards_holding"]) == {"(L-,R+)", "(L+,R-)"}
    assert set(equation_1(cex["outputs"])) == {"(L-,R+)", "(L+,R-)"}
    assert "ambiguous" in o["message"] and "1001" in o["message"]
    assert cex["intended"] == str(vehicle.scenario(scenario).action)
    replay(vehicle, cex)
    # and the replayed inputs are the scenario's own
    assert vehicle.stimulus is not None
    expected = scenario_inputs(vehicle.stimulus, vehicle.circuit, vehicle.scenario(scenario).motion)
    assert {s: tuple(step["inputs"][s] for step in cex["steps"]) for s in expected} == expected


@pytest.mark.parametrize("scenario", ["RLS", "RLA", "LRS", "LRA"])
def test_published_other_actions_hold_in_the_interpreter(
    published: tuple[int, dict[str, Any]], vehicle: m.Vehicle, scenario: str
) -> None:
    assert by_id(published[1])[f"action/{scenario}"]["status"] == "proved"
    assert vehicle.stimulus is not None
    s = vehicle.scenario(scenario)
    run = run_circuit(vehicle.circuit, scenario_inputs(vehicle.stimulus, vehicle.circuit, s.motion), vehicle.stimulus.window)
    assert equation_1({o: run.final[o] >= 1 for o in "ABCD"}) == [str(s.action)]


def test_published_determinism_counterexample_is_a_real_run(published: tuple[int, dict[str, Any]], vehicle: m.Vehicle) -> None:
    o = by_id(published[1])["determinism"]
    assert o["status"] == "violated"
    cex = o["counterexample"]
    replay(vehicle, cex)
    holding = equation_1(cex["outputs"])
    assert len(holding) >= 2
    assert set(cex["guards_holding"]) == set(holding)
    vector = "".join("1" if cex["outputs"][x] else "0" for x in "ABCD")
    assert f"A/B/C/D = {vector}" in o["message"]
    # the scenarios said to reach that state really do
    assert vehicle.stimulus is not None
    reaching = []
    for s in vehicle.scenarios:
        run = run_circuit(vehicle.circuit, scenario_inputs(vehicle.stimulus, vehicle.circuit, s.motion), vehicle.stimulus.window)
        if {x: run.final[x] >= 1 for x in "ABCD"} == cex["outputs"]:
            reaching.append(s.id)
    assert cex["scenarios_reaching_state"] == reaching


def test_published_realizability_names_RLD_and_LRD(published: tuple[int, dict[str, Any]]) -> None:
    o = by_id(published[1])["realizability"]
    assert o["status"] == "violated"
    assert "RLD and LRD" in o["message"]
    (collision,) = o["counterexample"]["collisions"]
    assert collision["scenarios"] == ["RLD", "LRD"]
    assert collision["actions"] == ["(L-,R+)", "(L+,R-)"]
    assert collision["outputs"] == "1001"
    assert o["counterexample"]["unreachable"] == []


def test_published_coverage(published: tuple[int, dict[str, Any]]) -> None:
    o = by_id(published[1])["coverage"]
    assert o["status"] == "proved"
    exercised = o["details"]["exercised"]
    assert exercised["(L-,R-)"] == ["RLA", "LRA"]
    assert exercised["(L-,R+)"] == ["RLS"]
    assert exercised["(L+,R-)"] == ["LRS"]
    assert exercised["otherwise"] == []


# Hand-made vehicles: determinism over reachable states -------------------------------------------
#
# One range sensor, window 2, proximity 1..2 per step.  A (threshold 5) keeps the sum of the
# range readings (at most 4), B (threshold 2) keeps it modulo 2 after a spike; so A = 0 forces
# B = 0: the output state A=0, B=1 is unreachable; 00, 10 and 11 are reachable.

TINY = """\
vehicle Tiny

stimulus sweep {{
  window 2
  sectors R L
  proximity approaching 1 2
  proximity straight    1 1
  proximity distancing  2 1
  intensity max 2
}}

behaviour {{
  requirement MOVE "The vehicle reacts to the mate."
  scenario RLS {{ motion right_to_left straight    action (L-,R-) exercises MOVE }}
  scenario RLA {{ motion right_to_left approaching action (L-,R+) exercises MOVE }}
}}

partitions {{
  partition all realizes MOVE
}}

circuit {{
  sensor rng range
  neuron A in all threshold 5
  neuron B in all threshold 2
  synapse rng -> A excitatory weight 1 delay 0
  synapse rng -> B excitatory weight 1 delay 0
  output A, B
}}

actuation {mode} {{
{cases}
}}

table T {{
  columns A B
  row RLS: 2 0
  row RLA: 3 1
}}
"""

ALL_PROVED = ("exclusive", ["case (L-,R-) when A and not B", "case (L-,R+) when B", "otherwise (L+,R+)"])


def tiny_spec(directory: Path, mode: str, cases: list[str]) -> Path:
    path = directory / "tiny.spec"
    body = "\n".join(f"  {c} traces MOVE" for c in cases)
    path.write_text(TINY.format(mode=mode, cases=body), "utf-8")
    return path


def determinism(directory: Path, mode: str, cases: list[str]) -> dict[str, Any]:
    _, document = check_json(tiny_spec(directory, mode, cases))
    return by_id(document)["determinism"]


def test_tiny_reachable_states_are_as_claimed() -> None:
    """The premise of the tests below, by enumeration in the interpreter (every track of the domain)."""
    from itertools import product

    from verifier.lang.parser import parse_text
    from verifier.lang.resolve import resolve

    text = TINY.format(mode=ALL_PROVED[0], cases="\n".join(f"  {c} traces MOVE" for c in ALL_PROVED[1]))
    vehicle = resolve([parse_text(text, "tiny.spec")])
    assert vehicle.stimulus is not None
    positions = [(None, 0)] + [(s, p) for s in vehicle.stimulus.sectors for p in (1, 2)]
    states = set()
    for track in product(positions, repeat=2):
        run = run_circuit(vehicle.circuit, sensor_inputs(vehicle.stimulus, vehicle.circuit, track), 2)
        states.add((run.final["A"] >= 1, run.final["B"] >= 1))
    assert states == {(False, False), (True, False), (True, True)}


def test_tiny_all_proved(tmp_path: Path) -> None:
    code, document = check_json(tiny_spec(tmp_path, *ALL_PROVED))
    assert set(statuses(document).values()) == {"proved"}
    assert code == 0


def test_exclusive_and_total_guards_are_deterministic(tmp_path: Path) -> None:
    o = determinism(
        tmp_path, "exclusive", ["case (L-,R-) when A and not B", "case (L-,R+) when B", "case (L+,R+) when not A and not B"]
    )
    assert o["status"] == "proved"
    assert "or none" in o["message"]  # no otherwise: totality was part of the claim


def test_overlap_on_an_unreachable_state_is_not_a_violation(tmp_path: Path) -> None:
    # 'not A' and 'B' overlap only at A=0, B=1, which no input reaches
    o = determinism(tmp_path, "exclusive", ["case (L-,R-) when A and not B", "case (L-,R+) when B", "case (L+,R+) when not A"])
    assert o["status"] == "proved"


def test_gap_on_an_unreachable_state_is_not_a_violation(tmp_path: Path) -> None:
    # no guard holds at A=0, B=1 only, which no input reaches
    o = determinism(
        tmp_path, "exclusive", ["case (L-,R-) when A and not B", "case (L-,R+) when A and B", "case (L+,R+) when not A and not B"]
    )
    assert o["status"] == "proved"


def test_reachable_overlap_is_a_violation(tmp_path: Path) -> None:
    o = determinism(tmp_path, "exclusive", ["case (L-,R-) when A", "case (L-,R+) when B", "otherwise (L+,R+)"])
    assert o["status"] == "violated"
    cex = o["counterexample"]
    assert cex["outputs"] == {"A": True, "B": True}
    assert cex["guards_holding"] == ["(L-,R-)", "(L-,R+)"]
    assert cex["scenarios_reaching_state"] == ["RLA"]
    replay(load_spec(tmp_path / "tiny.spec"), cex)


def test_ordered_overlapping_guards_with_otherwise_are_deterministic(tmp_path: Path) -> None:
    o = determinism(tmp_path, "ordered", ["case (L-,R-) when A", "case (L-,R+) when A or B", "otherwise (L+,R+)"])
    assert o["status"] == "proved"


def test_ordered_overlapping_total_guards_without_otherwise_are_deterministic(tmp_path: Path) -> None:
    # 'A' and 'not B' overlap at 10 (first wins) and leave only the unreachable 01 uncovered
    o = determinism(tmp_path, "ordered", ["case (L-,R-) when A", "case (L-,R+) when not B"])
    assert o["status"] == "proved"


def test_ordered_without_otherwise_and_a_reachable_gap_is_a_violation(tmp_path: Path) -> None:
    o = determinism(tmp_path, "ordered", ["case (L-,R-) when A and B", "case (L-,R+) when A"])
    assert o["status"] == "violated"
    cex = o["counterexample"]
    assert cex["outputs"] == {"A": False, "B": False}
    assert cex["guards_holding"] == [] and cex["selected"] == []
    replay(load_spec(tmp_path / "tiny.spec"), cex)


def test_no_otherwise_and_a_reachable_state_where_no_guard_holds(tmp_path: Path) -> None:
    o = determinism(tmp_path, "exclusive", ["case (L-,R-) when A and not B", "case (L-,R+) when B"])
    assert o["status"] == "violated"
    cex = o["counterexample"]
    assert cex["outputs"] == {"A": False, "B": False}
    assert cex["guards_holding"] == []
    assert "satisfies no guard and there is no otherwise case" in o["message"]
    # only the all-silent run reaches 00: the mate is out of view at both steps
    assert all(step["mate"] is None for step in cex["steps"])
    replay(load_spec(tmp_path / "tiny.spec"), cex)


def test_ordered_logic_first_match_wins_for_actions(tmp_path: Path) -> None:
    # RLA reaches 11, where both guards hold; it intends (L-,R+), the second case
    cases = ["case (L-,R-) when A", "case (L-,R+) when B", "otherwise (L+,R+)"]
    _, ordered = check_json(tiny_spec(tmp_path, "ordered", cases))
    o = by_id(ordered)["action/RLA"]
    assert o["status"] == "violated"
    assert o["counterexample"]["selected"] == ["(L-,R-)"]
    assert o["counterexample"]["guards_holding"] == ["(L-,R-)", "(L-,R+)"]
    # the same cases as an exclusive set: ambiguous there, not "first wins"
    _, exclusive = check_json(tiny_spec(tmp_path, "exclusive", cases))
    o = by_id(exclusive)["action/RLA"]
    assert o["status"] == "violated"
    assert o["counterexample"]["selected"] == ["(L-,R-)", "(L-,R+)"]
    assert "ambiguous" in o["message"]
    # swapping the order makes the ordered logic right
    _, swapped = check_json(tiny_spec(tmp_path, "ordered", [cases[1], cases[0], cases[2]]))
    assert statuses(swapped)["action/RLA"] == "proved"
    assert statuses(swapped)["action/RLS"] == "proved"


def test_a_shadowed_ordered_case_is_dead(tmp_path: Path) -> None:
    _, document = check_json(tiny_spec(tmp_path, "ordered", ["case (L-,R-) when A", "case (L-,R+) when A and B", "otherwise (L+,R+)"]))
    o = by_id(document)["coverage"]
    assert o["status"] == "violated"
    assert o["counterexample"]["dead"] == ["(L-,R+)"]
    assert o["details"]["exercised"]["(L-,R-)"] == ["RLS", "RLA"]


# Solver unknown ------------------------------------------------------------------------------------


def always_unknown(self: z3.Solver, *assumptions: Any) -> z3.CheckSatResult:
    return z3.unknown


REAL_CHECK = z3.Solver.check


def unsat_becomes_unknown(self: z3.Solver, *assumptions: Any) -> z3.CheckSatResult:
    """A solver that finds models but can never prove anything."""
    result = REAL_CHECK(self, *assumptions)
    return z3.unknown if result == z3.unsat else result


def test_a_real_timeout_gives_unknown() -> None:
    vehicle = load_spec(PUBLISHED)
    o = solver.check_determinism(vehicle, solver.SolverOptions(timeout_s=1e-6))
    assert o.status is solver.Status.UNKNOWN
    assert o.message.startswith("no verdict")
    assert o.counterexample is None


def test_a_real_timeout_never_turns_a_verdict_into_proved(published: tuple[int, dict[str, Any]]) -> None:
    code, document = check_json(PUBLISHED, "--timeout", "1e-6")
    real = statuses(published[1])
    for key, status in statuses(document).items():
        assert status in (real[key], "unknown"), key
    assert_summary_counts_statuses(document)
    assert code == (1 if document["summary"]["violated"] else 3 if document["summary"]["unknown"] else 0)


def test_unknown_everywhere_on_an_all_proved_spec_exits_3(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    spec = tiny_spec(tmp_path, *ALL_PROVED)
    code, document = check_json(spec)
    assert code == 0
    trace = sum(1 for o in document["obligations"] if o["kind"] == "trace")
    smt = len(document["obligations"]) - trace
    monkeypatch.setattr(solver.z3.Solver, "check", always_unknown)
    code, document = check_json(spec)
    assert code == 3
    assert document["summary"] == {"proved": trace, "holds": 0, "violated": 0, "unknown": smt, "expected": 0}
    for o in document["obligations"]:
        if o["kind"] != "trace":
            assert o["status"] == "unknown", o["id"]
            assert o["message"].startswith("no verdict")
            assert o["counterexample"] is None
    assert_summary_counts_statuses(document)


SMT_KINDS = ("table", "action", "determinism", "realizability", "coverage")


def test_unknown_everywhere_on_the_published_spec_exits_3(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(solver.z3.Solver, "check", always_unknown)
    # behaviour obligations come from simulation, not from the solver: leave them out here
    code, document = check_json(PUBLISHED, *[f"--only={k}" for k in ("trace", *SMT_KINDS)])
    assert document["summary"]["violated"] == 0
    assert all(o["status"] == "unknown" for o in document["obligations"] if o["kind"] != "trace")
    assert code == 3


def test_text_report_counts_unknown_separately(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    spec = tiny_spec(tmp_path, *ALL_PROVED)
    monkeypatch.setattr(solver.z3.Solver, "check", always_unknown)
    out, err = io.StringIO(), io.StringIO()
    assert main(["check", str(spec)], out=out, err=err) == 3
    assert "0 violated, 9 unknown" in out.getvalue()
    assert "proved    table/" not in out.getvalue()


def test_a_solver_that_cannot_prove_proves_nothing(published: tuple[int, dict[str, Any]], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(solver.z3.Solver, "check", unsat_becomes_unknown)
    code, document = check_json(PUBLISHED)
    real = statuses(published[1])
    for o in document["obligations"]:
        if o["kind"] in ("trace", "behaviour"):  # not solver verdicts
            continue
        assert o["status"] != "proved", o["id"]
        # a violation needs only a model, so the violations found with a sound solver are all still found
        if o["id"].startswith(("table/", "action/", "determinism")):
            expected = "violated" if real[o["id"]] == "violated" else "unknown"
            assert o["status"] == expected, o["id"]
    assert code == 1


# regression: a proven collision used to be reported unknown when another query hit the limit
def test_a_proven_collision_survives_an_unknown_query(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(solver.z3.Solver, "check", unsat_becomes_unknown)
    code, document = check_json(PUBLISHED, "--only", "realizability")
    o = by_id(document)["realizability"]
    assert o["status"] == "violated"
    assert "RLD and LRD" in o["message"]
    assert code == 1


def test_coverage_with_undecided_queries_names_only_certain_dead_cases(vehicle: m.Vehicle) -> None:
    """A case counted dead whose query went undecided may be live: it is not reported dead, and if no
    dead case is certain the verdict is unknown, never proved."""
    exercised = {"(L-,R-)": [], "(L-,R+)": [], "(L+,R-)": ["RLA"], "otherwise": []}
    one_open = coverage_obligation(vehicle, exercised, [("RLD", "(L-,R-)")])
    assert one_open.status is Status.VIOLATED
    assert isinstance(one_open.counterexample, DeadCases) and one_open.counterexample.dead == ("(L-,R+)",)
    all_open = coverage_obligation(vehicle, exercised, [("RLD", "(L-,R-)"), ("LRD", "(L-,R+)")])
    assert all_open.status is Status.UNKNOWN
    assert "RLD selects (L-,R-)?" in all_open.message and "LRD selects (L-,R+)?" in all_open.message
    decided = coverage_obligation(vehicle, {**exercised, "(L-,R-)": ["RLD"], "(L-,R+)": ["LRD"]})
    assert decided.status is Status.PROVED
