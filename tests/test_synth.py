"""Synthesis of the lost circuit: what it reconstructs, when it must refuse, and that it regenerates the file.

The slow tests (``bvverify synth SPEC --check``: about half a minute for the published spec, minutes for the
repaired one on a shared 2-core machine) are kept in the default run on purpose: they are the only evidence
that the committed circuits are what the specs' templates yield.
"""

from __future__ import annotations

import io
import re
import shutil
from pathlib import Path

import pytest

from conftest import copy_repaired, drop_window_claims, edit_once  # noqa: E402
from verifier import model as m
from verifier.cli import main
from verifier.lang.loader import load_for_synthesis, load_spec
from verifier.concrete.semantics import run_circuit
from verifier.concrete.stimulus import scenario_inputs
from verifier.synth.circuit import synthesize

ROOT = Path(__file__).resolve().parent.parent
SPECS = Path(__file__).resolve().parent / "specs" / "synth"
SPEC = "spec/opportunist.spec"
CIRCUIT = "models/opportunist/circuit.bvm"
STIMULUS = "models/stimulus/crossing.bvm"
SCENARIOS = ("RLD", "RLS", "RLA", "LRD", "LRS", "LRA")


def run_cli(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def final_potentials(vehicle: m.Vehicle, circuit: m.Circuit, scenario: str) -> dict[str, int]:
    assert vehicle.stimulus is not None
    inputs = scenario_inputs(vehicle.stimulus, circuit, vehicle.scenario(scenario).motion)
    return run_circuit(circuit, inputs, vehicle.stimulus.window).final


def published_cells(vehicle: m.Vehicle) -> dict[tuple[str, str], int]:
    return {(row.scenario, cell.column): cell.value for table in vehicle.tables for row in table.rows for cell in row.cells}


# (a) the committed circuit ------------------------------------------------------------------------


def test_the_committed_circuit_reproduces_every_published_neuron_cell() -> None:
    vehicle = load_spec(ROOT / SPEC)
    cells = published_cells(vehicle)
    assert len(cells) == 6 * 11  # every neuron column of Table 1, Σ excluded
    assert {s for s, _ in cells} == set(SCENARIOS)
    wrong = {}
    for scenario in SCENARIOS:
        final = final_potentials(vehicle, vehicle.circuit, scenario)
        for (s, neuron), value in cells.items():
            if s == scenario and final[neuron] != value:
                wrong[(s, neuron)] = (value, final[neuron])
    assert wrong == {}


def test_the_published_table_as_transcribed() -> None:
    """A guard on the transcription the tests above depend on (blank cells are 0)."""
    vehicle = load_spec(ROOT / SPEC)
    cells = published_cells(vehicle)
    row = lambda s: [cells[(s, c)] for c in ("1", "2", "3", "4", "5", "6", "7", "A", "B", "C", "D")]  # noqa: E731
    assert row("RLD") == [0, 1, 0, 1, 0, 0, 1, 1, 0, 0, 1]
    assert row("RLA") == [2, 1, 0, 0, 2, 1, 1, 1, 2, 1, 1]
    assert row("LRA") == [1, 0, 1, 1, 1, 2, 0, 1, 1, 2, 0]


# (b) isolated modules and binary bearing: no circuit ----------------------------------------------


def binary_isolated(directory: Path) -> Path:
    """The published spec with all proximity levels 1 and no horizontal -> depth synapses allowed."""
    for rel in (SPEC, STIMULUS):
        (directory / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(ROOT / rel, directory / rel)
    (directory / "models" / "opportunist").mkdir(parents=True)
    stimulus = directory / STIMULUS
    text = stimulus.read_text("utf-8")
    for old, new in [
        ("proximity approaching 1 2 3", "proximity approaching 1 1 1"),
        ("proximity straight    2 2 2", "proximity straight    1 1 1"),
        ("proximity distancing  3 2 1", "proximity distancing  1 1 1"),
        ("intensity max 3", "intensity max 1"),
    ]:
        assert text.count(old) == 1
        text = text.replace(old, new)
    stimulus.write_text(text, "utf-8")
    spec = directory / SPEC
    text = spec.read_text("utf-8")
    assert text.count("  allow horizontal -> depth\n") == 1
    spec.write_text(text.replace("  allow horizontal -> depth\n", ""), "utf-8")
    return spec


def test_binary_bearing_with_isolated_modules_is_unsat(tmp_path: Path) -> None:
    spec = binary_isolated(tmp_path)
    vehicle = load_for_synthesis(spec)
    result = synthesize(vehicle)
    assert result.status == "unsat"
    assert result.circuit is None
    conflicts = result.conflicts
    assert conflicts, "an unsat verdict must name the conflicting cells"
    cells = published_cells(vehicle)
    # every conflicting cell is a published cell with its published value and location
    text = spec.read_text("utf-8").splitlines()
    for c in conflicts:
        assert cells[(c.scenario, c.neuron)] == c.value
        assert c.span is not None
        printed = text[c.span.line - 1][c.span.column - 1]
        assert printed == ("." if c.value == 0 else str(c.value))
    # What the core contains: cells of neuron 1 only, in right-to-left scenarios, with different values.
    # Neuron 1 may read only the bearing sensors, and with binary bearing RLD, RLS and RLA give those
    # identical input (R, C, L at level 1), yet Table 1 asks 0, 1 and 2 of it: no circuit can do that.
    assert {c.neuron for c in conflicts} == {"1"}
    assert {(c.scenario, c.value) for c in conflicts} <= {("RLD", 0), ("RLS", 1), ("RLA", 2)}
    assert len({c.value for c in conflicts}) == len(conflicts) >= 2
    assert vehicle.stimulus is not None
    bearing = [s.id for s in vehicle.circuit.sensors if s.kind is m.SensorKind.BEARING]
    seen = {
        tuple(scenario_inputs(vehicle.stimulus, vehicle.circuit, vehicle.scenario(c.scenario).motion)[b] for b in bearing)
        for c in conflicts
    }
    assert len(seen) == 1  # identical input to everything neuron 1 may read


def test_binary_bearing_with_isolated_modules_via_the_cli(tmp_path: Path) -> None:
    spec = binary_isolated(tmp_path)
    code, out, err = run_cli("synth", str(spec))
    assert code == 1, out + err
    assert "synthesis: unsat" in out
    assert "conflicting cells" in out
    listed = [line.split()[0] for line in out.splitlines() if line.startswith("  ")]
    assert len(listed) >= 2
    assert set(listed) <= {"RLD/1", "RLS/1", "RLA/1"}
    assert not (tmp_path / CIRCUIT).exists()  # nothing written


def test_intensity_coded_bearing_with_isolated_modules_is_still_unsat(tmp_path: Path) -> None:
    """Even with intensity-coded bearing, isolated modules fail: without horizontal -> depth the depth
    neurons read only the range sensor, which is the same for RLS and LRS (2 2 2), yet Table 1 gives
    neurons 4-7 the values 0 1 0 1 in RLS and 1 0 1 0 in LRS."""
    for rel in (SPEC, STIMULUS):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(ROOT / rel, tmp_path / rel)
    (tmp_path / "models" / "opportunist").mkdir(parents=True)
    spec = tmp_path / SPEC
    spec.write_text(spec.read_text("utf-8").replace("  allow horizontal -> depth\n", ""), "utf-8")
    vehicle = load_for_synthesis(spec)
    result = synthesize(vehicle)
    assert result.status == "unsat"
    depth = {"4", "5", "6", "7"}
    assert result.conflicts and {c.neuron for c in result.conflicts} <= depth | {"1", "2", "3"}
    assert vehicle.stimulus is not None
    for neuron in {c.neuron for c in result.conflicts}:
        mine = [c for c in result.conflicts if c.neuron == neuron]
        sources = {"rng"} if neuron in depth else {"bR", "bC", "bL"}
        readings = {
            tuple(scenario_inputs(vehicle.stimulus, vehicle.circuit, vehicle.scenario(c.scenario).motion)[s] for s in sorted(sources))
            for c in mine
        }
        values = {c.value for c in mine}
        # a genuine conflict: the same input to all the neuron may read, different published values
        assert len(readings) == 1 and len(values) == len(mine) >= 2


# (c) the committed file is what synthesis gives -----------------------------------------------------


@pytest.mark.parametrize(("spec", "circuit"), [
    (SPEC, CIRCUIT),
    # with `require perception`: the table's cells and every clearly classified window's action
    ("spec/opportunist_repaired.spec", "models/opportunist_repaired/circuit.bvm"),
])
def test_synthesis_regenerates_the_committed_circuit_byte_for_byte(monkeypatch: pytest.MonkeyPatch, spec: str,
                                                                   circuit: str) -> None:
    # slow (the repaired spec: minutes since synth proves its pick the least optimum, issue 30; the time limit is
    # synth's default, 900 s); the header records the command, so run it exactly as documented, from the root
    monkeypatch.chdir(ROOT)
    before = (ROOT / circuit).read_bytes()
    code, out, err = run_cli("synth", spec, "--check")
    assert code == 0, out + err
    assert f"{circuit} is up to date" in out
    assert (ROOT / circuit).read_bytes() == before  # --check never writes


# (d) a tiny problem, solved and replayed --------------------------------------------------------------


def tiny_copy(directory: Path, name: str) -> Path:
    (directory / "spec").mkdir()
    (directory / "models").mkdir()
    spec = directory / "spec" / name
    shutil.copyfile(SPECS / name, spec)
    return spec


def test_tiny_synthesis_is_sat_and_replays(tmp_path: Path) -> None:
    spec = tiny_copy(tmp_path, "tiny.spec")
    vehicle = load_for_synthesis(spec)
    result = synthesize(vehicle, timeout_s=30)
    assert result.status == "sat", result.reason
    circuit = result.circuit
    assert circuit is not None
    assert [n.id for n in circuit.neurons] == ["X", "Y"]
    # within the template
    assert all(n.threshold is not None and 1 <= n.threshold <= 3 for n in circuit.neurons)
    for s in circuit.synapses:
        assert 1 <= s.magnitude <= 2 and 0 <= s.delay <= 1
        assert (s.source, s.target) in {("bR", "X"), ("bL", "X"), ("X", "Y")}
    # replayed in the interpreter, it reproduces every published cell
    cells = published_cells(vehicle)
    for scenario in ("RLA", "RLS", "LRA", "LRD"):
        final = final_potentials(vehicle, circuit, scenario)
        assert {n: final[n] for n in ("X", "Y")} == {n: cells[(scenario, n)] for n in ("X", "Y")}


def test_tiny_synthesis_written_by_the_cli_then_checked(tmp_path: Path) -> None:
    spec = tiny_copy(tmp_path, "tiny.spec")
    code, out, err = run_cli("synth", str(spec))
    assert code == 0, out + err
    written = tmp_path / "models" / "tiny" / "circuit.bvm"
    assert written.is_file()
    code, out, err = run_cli("synth", str(spec), "--check")
    assert code == 0 and "is up to date" in out
    # the spec imports what was written: the checker agrees that every cell is reproduced
    code, out, err = run_cli("check", str(spec), "--only", "table")
    assert code == 0, out + err
    assert out.count("proved    table/") == 4
    # a hand edit is detected
    written.write_text(written.read_text("utf-8").replace("threshold Y", "threshold  Y"), "utf-8")
    code, out, err = run_cli("synth", str(spec), "--check")
    assert code == 1 and "differs from what synthesis gives" in out


def test_false_unsat_witness_is_real() -> None:
    """The hand-made circuit in tests/specs/synth/false_unsat.spec does reproduce its table."""
    vehicle = load_for_synthesis(SPECS / "false_unsat.spec")
    s = lambda a, b, w: m.Synapse(a, b, m.SynapseKind.EXCITATORY, w, 0)  # noqa: E731
    circuit = m.Circuit(
        vehicle.circuit.sensors,
        (m.Neuron("X", "horizontal", 3), m.Neuron("Y", "depth", 3)),
        (s("bR", "X", 1), s("rng", "Y", 1), s("X", "Y", 1)),
        vehicle.circuit.outputs,
    )
    cells = published_cells(vehicle)
    for scenario in ("RLS", "RLA"):
        final = final_potentials(vehicle, circuit, scenario)
        assert {n: final[n] for n in ("X", "Y")} == {n: cells[(scenario, n)] for n in ("X", "Y")}


# regression: synthesis used to report unsat with an empty core for a solvable problem
def test_synthesis_does_not_report_unsat_when_a_circuit_exists(tmp_path: Path) -> None:
    spec = tiny_copy(tmp_path, "false_unsat.spec")
    result = synthesize(load_for_synthesis(spec), timeout_s=30)
    assert result.status == "sat", (result.status, result.conflicts, result.reason)


def test_require_perception_against_a_table_that_forbids_it(tmp_path: Path) -> None:
    # the published table gives RLD the outputs 1001, on which equation (1) is ambiguous: no circuit
    # reproducing it can make RLD's class yield (L-,R+), and synthesis says so at once, with the cells
    shutil.copytree(ROOT / "models", tmp_path / "models")
    (tmp_path / "spec").mkdir()
    spec = tmp_path / "spec" / "opportunist.spec"
    text = (ROOT / SPEC).read_text("utf-8")
    spec.write_text(text.replace('  output "models/opportunist/circuit.bvm"',
                                 '  require perception\n  output "models/opportunist/circuit.bvm"'), "utf-8")
    code, out, err = run_cli("synth", str(spec), "-o", str(tmp_path / "x.bvm"))
    assert code == 1, out + err
    assert "require perception cannot hold: RLD's published outputs 1001 make the logic select (L-,R+) and (L+,R-)" in out
    assert [line.split()[0] for line in out.splitlines() if line.startswith("  RLD/")] == ["RLD/A", "RLD/B", "RLD/C", "RLD/D"]
    assert not (tmp_path / "x.bvm").exists()


def test_require_perception_needs_a_case_for_every_intended_action(tmp_path: Path) -> None:
    # the repaired logic has no (L+,R+) case (note repair_default), so no case produces LRA's new action
    spec = copy_repaired(tmp_path)
    drop_window_claims(spec)  # LRA's new action would contradict the approach intent (exit 2 before synth)
    edit_once(spec, "motion left_to_right approaching action (L-,R-)", "motion left_to_right approaching action (L+,R+)")
    code, out, err = run_cli("synth", str(spec), "-o", str(tmp_path / "x.bvm"))
    assert code == 2, out + err
    assert re.search(r"opportunist_repaired\.spec:\d+:\d+: error: require perception: no case of the logic produces "
                     r"LRA's intended action \(L\+,R\+\)", err), err
    assert "motion left_to_right approaching action (L+,R+)" in err and "^~~~~~~" in err  # the source line, marked
    assert "Traceback" not in err and not (tmp_path / "x.bvm").exists()


# (e) require intent: counterexample-guided synthesis to every window an intent matches --------------


def intent_copy(directory: Path) -> Path:
    """tests/specs/synth/tiny_intent.spec in ``directory`` (its circuit is written into ``directory/models``)."""
    return tiny_copy(directory, "tiny_intent.spec")


def test_require_intent_gives_a_circuit_check_proves_the_intent_for(tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    spec = intent_copy(tmp_path)
    # without require intent, the circuit synthesized to the table alone violates the intent: the clause matters
    plain = tmp_path / "plain"
    plain.mkdir()
    plain_spec = intent_copy(plain)
    edit_once(plain_spec, "  require intent\n", "")
    code, out, err = run_cli("synth", str(plain_spec))
    assert code == 0, out + err
    code, out, err = run_cli("check", str(plain_spec), "--only", "intent")
    assert code == 1 and "VIOLATED  intent/approach" in out, out + err
    capsys.readouterr()

    code, out, err = run_cli("synth", str(spec))
    assert code == 0, out + err
    progress = capsys.readouterr().err
    rounds = int(re.search(r"synthesis: sat in [\d.]+ s \(\d+ solver queries, \d+ retries, (\d+) intent rounds\)", out)[1])
    assert rounds >= 2, out
    assert "every window of every intent gives its action (intent obligations proved" in out
    assert "intent round 1: fails intent approach on _ R1 R2" in progress  # the least failing window
    assert f"intent round {rounds}: every intent is proved" in progress
    written = tmp_path / "models" / "tiny_intent" / "circuit.bvm"
    header = written.read_text("utf-8")
    assert "#   intent approach: trend rising -> (L-,R-)" in header
    assert f"# met counterexample-guided in {rounds} rounds" in header
    # not trusting synthesis: check, on the spec importing what was written, proves the intent and the rest
    code, out, err = run_cli("check", str(spec))
    assert code == 0, out + err
    assert "proved    intent/approach" in out and "proved    table/RLA" in out
    # the same spec gives the same circuit, byte for byte
    code, out, err = run_cli("synth", str(spec), "--check")
    assert code == 0 and "is up to date" in out, out + err


def test_require_intent_the_template_cannot_meet_is_unsat_with_the_window(tmp_path: Path) -> None:
    # seeing nothing, no neuron fires (every threshold is at least 1), so Z stays false and the logic takes
    # its default (L+,R+): no circuit at all can make the window never in view back off
    spec = intent_copy(tmp_path)
    edit_once(spec, "  intent approach", '  intent blind "seeing nothing, back off" { window _ _ _  action (L-,R-)  '
              'exercises MOVE }\n  intent approach')
    code, out, err = run_cli("synth", str(spec))
    assert code == 1, out + err
    assert re.search(r"synthesis: unsat in [\d.]+ s \(\d+ solver queries, \d+ retries, \d+ intent rounds\)", out), out
    assert ("no circuit within the template meets intent blind: none gives its window _ _ _ the action (L-,R-); "
            "conflicting windows and cells (an unsat core):") in out
    core = [line for line in out.splitlines() if line.startswith("  ")]
    assert core == ["  intent blind: _ _ _ -> (L-,R-)"]  # the one window no circuit can give its action
    assert not (tmp_path / "models" / "tiny_intent" / "circuit.bvm").exists()  # nothing written


def test_require_intent_with_an_intent_matching_no_window_is_unsat_at_once(tmp_path: Path) -> None:
    spec = intent_copy(tmp_path)
    edit_once(spec, "  intent approach", '  intent never { window _ _ _  trend rising  action (L-,R-) }\n  intent approach')
    code, out, err = run_cli("synth", str(spec))
    assert code == 1, out + err
    assert ("no circuit within the template meets intent never: no window of the input domain is one of the windows "
            "_ _ _ trend rising, so the intent would hold of nothing") in out
    assert "intent round" not in out


def test_require_intent_needs_an_intent(tmp_path: Path) -> None:
    spec = tiny_copy(tmp_path, "tiny.spec")
    edit_once(spec, '  output "models/tiny/circuit.bvm"', '  require intent\n  output "models/tiny/circuit.bvm"')
    code, out, err = run_cli("synth", str(spec))
    assert code == 2, out + err
    assert re.search(r"tiny\.spec:\d+:\d+: error: require intent, but the behaviour block declares no intent", err), err


def test_require_intent_needs_the_outputs_in_one_layer(tmp_path: Path) -> None:
    # tiny.spec's outputs X and Y are solved in different layers (Y reads X)
    spec = tiny_copy(tmp_path, "tiny.spec")
    edit_once(spec, '  output "models/tiny/circuit.bvm"', '  require intent\n  output "models/tiny/circuit.bvm"')
    edit_once(spec, "  scenario LRD", '  intent approach { trend rising  action (L-,R-)  exercises MOVE }\n  scenario LRD')
    code, out, err = run_cli("synth", str(spec))
    assert code == 3, out + err
    assert "unknown: require intent needs every output neuron in one layer of the template" in out
