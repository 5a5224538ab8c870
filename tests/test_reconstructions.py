"""``bvverify synth --alternatives N`` (verifier/synth/alternatives.py): every circuit the layered minimisation
can return, checked against an independent brute force over the tiny template, and the verdicts that
depend on which one synth keeps."""

from __future__ import annotations

import io
import itertools
import re
import shutil
from pathlib import Path

import pytest

from verifier import limits
from verifier import model as m
from verifier.cli import main
from verifier.lang.loader import load_for_synthesis, load_spec
from verifier.synth.alternatives import alternatives, numbers
from verifier.concrete.semantics import Run, run_circuit
from verifier.concrete.stimulus import scenario_inputs
from verifier.synth.circuit import synthesize

SPECS = Path(__file__).resolve().parent / "specs" / "synth"


def run_cli(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def tiny(directory: Path, situation: str = "") -> Path:
    """A copy of the tiny synthesis spec, with ``situation`` added at the end of its behaviour block."""
    (directory / "spec").mkdir()
    (directory / "models").mkdir()
    spec = directory / "spec" / "tiny.spec"
    text = (SPECS / "tiny.spec").read_text("utf-8")
    if situation:
        grown = text.replace("}\n\npartitions", situation + "\n}\n\npartitions", 1)
        assert grown != text
        text = grown
    spec.write_text(text, "utf-8")
    return spec


def _circuit(vehicle: m.Vehicle, thresholds: dict[str, int], synapses: list[tuple[str, str, int, int]]) -> m.Circuit:
    old = vehicle.circuit
    return m.Circuit(old.sensors, tuple(m.Neuron(n.id, n.partition, thresholds[n.id]) for n in old.neurons),
                     tuple(m.Synapse(s, t, m.SynapseKind.EXCITATORY if w > 0 else m.SynapseKind.INHIBITORY, abs(w), d)
                           for s, t, w, d in synapses if w != 0),
                     old.outputs, old.readout)


def _runs(vehicle: m.Vehicle, circuit: m.Circuit) -> dict[str, Run]:
    assert vehicle.stimulus is not None
    return {s.id: run_circuit(circuit, scenario_inputs(vehicle.stimulus, circuit, s.motion), vehicle.stimulus.window)
            for s in vehicle.scenarios}


Synapses = tuple[tuple[str, str, int, int], ...]


def _brute_force(vehicle: m.Vehicle) -> tuple[set[tuple[object, ...]], bool]:
    """The reconstructions of spec/SEMANTICS.md (*Reconstructions*) for the two-layer templates of
    tests/specs/synth (X from the bearing sensors, Y from X and, where the spec allows it, the range sensor),
    found by enumeration through the interpreter, and whether the list is complete (no choice of X after
    which Y has no solution, so that synth would back up).

    Layer X: thresholds 1..3, each allowed synapse absent or of weight +-1, +-2 with delay 0 or 1,
    reproducing X's cells and keeping apart (different spike trains of X) every pair of scenarios whose Y
    cells differ; if no setting keeps them apart, the retry without them.  The fewest synapses,
    then the least total weight.  Layer Y, after each: the same, with X -> Y present (X must feed on)."""
    cells = {(row.scenario, c.column): c.value for table in vehicle.tables for row in table.rows for c in row.cells}
    ids = [sc.id for sc in vehicle.scenarios]
    bearings = [s.id for s in vehicle.circuit.sensors if s.kind is m.SensorKind.BEARING]
    ranges = [s.id for s in vehicle.circuit.sensors if s.kind is m.SensorKind.RANGE]
    y_sources = [("X", False)] + [(r, True) for r in ranges]

    def options(source: str, target: str, may_be_absent: bool) -> list[tuple[str, str, int, int]]:
        return ([(source, target, 0, 0)] if may_be_absent else []) + [
            (source, target, w, d) for w in (-2, -1, 1, 2) for d in (0, 1)]

    def cost(synapses: Synapses) -> tuple[int, int]:
        return sum(1 for s in synapses if s[2]), sum(abs(s[2]) for s in synapses)

    def reproduces(runs: dict[str, Run], neuron: str) -> bool:
        return all(runs[s].final[neuron] == cells[(s, neuron)] for s in ids)

    xs: list[tuple[int, Synapses, dict[str, Run]]] = []
    for theta in (1, 2, 3):
        for pair in itertools.product(*(options(b, "X", True) for b in bearings)):
            runs = _runs(vehicle, _circuit(vehicle, {"X": theta, "Y": 1}, list(pair)))
            if reproduces(runs, "X"):
                xs.append((theta, pair, runs))
    # (these synth blocks require no actions, so only Y's cells ask X to keep scenarios apart)
    assert vehicle.synth is not None and not vehicle.synth.requires
    apart = [(a, b) for a, b in itertools.combinations(ids, 2) if cells[(a, "Y")] != cells[(b, "Y")]]
    separated = [x for x in xs if all(x[2][a].spikes["X"] != x[2][b].spikes["X"] for a, b in apart)]
    pool = separated or xs
    if not pool:
        return set(), True
    best_x = min(cost(x[1]) for x in pool)
    found: set[tuple[object, ...]] = set()
    complete = True
    for theta, pair, _ in (x for x in pool if cost(x[1]) == best_x):
        ys = [(y_theta, syns) for y_theta in (1, 2, 3)
              for syns in itertools.product(*(options(src, "Y", absent) for src, absent in y_sources))
              if reproduces(_runs(vehicle, _circuit(vehicle, {"X": theta, "Y": y_theta}, [*pair, *syns])), "Y")]
        if not ys:
            complete = False
            continue
        best_y = min(cost(syns) for _, syns in ys)
        found |= {numbers(_circuit(vehicle, {"X": theta, "Y": y_theta}, [*pair, *syns]))
                  for y_theta, syns in ys if cost(syns) == best_y}
    return found, complete


def test_the_reconstructions_are_the_brute_force_layered_optima(tmp_path: Path) -> None:
    vehicle = load_for_synthesis(tiny(tmp_path))
    found = alternatives(vehicle, None, 16, 60.0)
    assert found.exact, found.reason
    expected, complete = _brute_force(vehicle)
    assert complete and len(expected) >= 2  # the template has ties: the test would not show anything otherwise
    assert {numbers(r.circuit) for r in found.reconstructions} == expected
    assert [r.name for r in found.reconstructions] == [f"1.{k}" for k in range(1, len(expected) + 1)]
    assert [(c.stage, c.optima, c.exact) for c in found.counts] == [(1, 1, True), (2, len(expected), True)]


def test_no_verdict_depends_on_the_pick_and_the_committed_circuit_is_found(tmp_path: Path) -> None:
    spec = tiny(tmp_path)
    code, out, err = run_cli("synth", str(spec), "--alternatives", "16")
    assert code == 0, out + err
    assert "no committed circuit file to compare" in out
    assert re.search(r"check on each: (\d+) of \1 obligations have the same verdict on all 2", out), out
    # after synth writes its pick, that file is one of the reconstructions
    assert run_cli("synth", str(spec))[0] == 0
    code, out, err = run_cli("synth", str(spec), "--alternatives", "16")
    assert code == 0, out + err
    assert re.search(r"the committed circuit \(.*circuit\.bvm\) is reconstruction 1\.1\n", out), out
    # the committed numbers are listed first in each layer they are an optimum of, so a count the cap
    # stops still has them: here the other optimum of Y (the delay of X -> Y changed by hand)
    written = tmp_path / "models" / "tiny" / "circuit.bvm"
    text = written.read_text("utf-8")
    delay = re.search(r"synapse X +-> Y excitatory weight 1 delay ([01])", text)
    assert delay is not None, text
    other = f"{delay.group(0)[:-1]}{1 - int(delay.group(1))}"
    written.write_text(text.replace(delay.group(0), other), "utf-8")
    code, out, err = run_cli("synth", str(spec), "--alternatives", "2")
    assert code == 3 and "is reconstruction 1.1\n" in out, out + err


def test_a_verdict_that_depends_on_the_pick_is_reported_with_exit_1(tmp_path: Path) -> None:
    # _ _ L1: the two optima of Y differ only in the delay of X -> Y, and on this window that delay decides
    situation = ('  situation late "The mate appears on the left at the last step."\n'
                 '    { window _ _ L1  action (L-,R-)  exercises MOVE }')
    code, out, err = run_cli("synth", str(tiny(tmp_path, situation)), "--alternatives", "16")
    assert code == 1, out + err
    line = next(row for row in out.splitlines() if row.strip().startswith("situation/late:"))
    assert "proved on 1." in line and "violated on 1." in line
    assert "findings about the reconstruction" in out


def test_a_count_stopped_by_the_cap_is_unknown_not_a_pass(tmp_path: Path) -> None:
    code, out, err = run_cli("synth", str(tiny(tmp_path)), "--alternatives", "2")
    assert code == 3, out + err
    assert "not all: layer 2 after 1: counted to the cap of 2" in out
    assert "unknown: no verdict differs among these" in out


@pytest.mark.parametrize("extra", [("--alternatives", "1"), ("--alternatives", "x"),
                                   ("--alternatives", "4", "--check"), ("--alternatives", "4", "--no-minimise"),
                                   ("--alternatives", "4", "-o", "elsewhere.bvm"), ("--alternatives", "65")])
def test_bad_alternatives_arguments_are_usage_errors(tmp_path: Path, extra: tuple[str, ...]) -> None:
    code, out, err = run_cli("synth", str(tiny(tmp_path)), *extra)
    assert code == 2, out + err
    assert "Traceback" not in err


def test_require_intent_is_refused(tmp_path: Path) -> None:
    (tmp_path / "spec").mkdir()
    (tmp_path / "models").mkdir()
    spec = tmp_path / "spec" / "tiny_intent.spec"
    shutil.copyfile(SPECS / "tiny_intent.spec", spec)
    code, out, err = run_cli("synth", str(spec), "--alternatives", "4")
    assert code == 2 and "require intent" in err, out + err


def test_the_closed_loop_claims_are_checked_on_every_reconstruction() -> None:
    # --alternatives loads the spec for synthesis with its simulate lines, so the spread covers the closed loop
    spec = Path(__file__).resolve().parent.parent / "spec" / "opportunist.spec"
    assert load_for_synthesis(spec, simulations=True).simulations == load_spec(spec).simulations != ()
    assert load_for_synthesis(spec).simulations == ()


def test_the_circuits_listed_are_limited_and_a_cut_list_is_not_exact(tmp_path: Path,
                                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(limits, "RECONSTRUCTIONS", 1)
    found = alternatives(load_for_synthesis(tiny(tmp_path)), None, 16, 60.0)
    assert len(found.reconstructions) == 1 and not found.exact
    assert "the limit of 1 circuits listed" in found.reason


def _table_of(vehicle: m.Vehicle, circuit: m.Circuit) -> str:
    runs = _runs(vehicle, circuit)
    return "".join(f"  row {s}: {runs[s].final['X']} {runs[s].final['Y']}\n" for s in runs)


def _ranged(directory: Path, seed: int) -> Path:
    """The tiny template with a range sensor that Y may read, and a table computed from a random circuit of it
    (so a circuit exists; whether the layers tie, retry or back up is up to the table)."""
    import random

    rnd = random.Random(seed)
    spec = tiny(directory)
    text = (spec.read_text("utf-8").replace("  sensor bL bearing L\n", "  sensor bL bearing L\n  sensor rng range\n")
            .replace("  allow horizontal -> depth\n", "  allow horizontal -> depth\n  allow range -> depth\n"))
    spec.write_text(text, "utf-8")
    vehicle = load_for_synthesis(spec)
    weights = [0, -2, -1, 1, 2]
    synapses = [("bR", "X", rnd.choice(weights), rnd.randint(0, 1)), ("bL", "X", rnd.choice(weights), rnd.randint(0, 1)),
                ("X", "Y", rnd.choice(weights[1:]), rnd.randint(0, 1)), ("rng", "Y", rnd.choice(weights), rnd.randint(0, 1))]
    table = _table_of(vehicle, _circuit(vehicle, {"X": rnd.randint(1, 3), "Y": rnd.randint(1, 3)}, synapses))
    spec.write_text(re.sub(r"(  columns X Y\n)(  row .*\n)+", lambda found: found.group(1) + table, text), "utf-8")
    return spec


@pytest.mark.parametrize("seed", [0, 2, 5, 11, 19, 21, 14, 16])
def test_random_tables_agree_with_the_brute_force(tmp_path: Path, seed: int) -> None:
    # seeds picked to cover each path: ties only (0, 2, 5); X solved in the retry without separations (11, 19,
    # 21); a layer with no solution after X's optimum, so that synth backs up (14, 16; also a retry in 16)
    vehicle = load_for_synthesis(_ranged(tmp_path, seed))
    found = alternatives(vehicle, None, 64, 60.0)
    expected, complete = _brute_force(vehicle)
    if found.no_circuit:  # the table's actions contradict its cells: then the brute force finds none either
        assert expected == set()
        return
    assert {numbers(r.circuit) for r in found.reconstructions} == expected
    assert found.exact == complete, found.reason
    if not complete:
        assert "synth backs up from there" in found.reason


def test_a_layer_solved_without_its_separations_is_counted_whole(tmp_path: Path) -> None:
    # false_unsat.spec: X cannot keep RLS and RLA apart (the same bearing input), so X is solved in the retry
    # without separations; every one of its optima must be extended, and the circuit synth writes is one
    (tmp_path / "spec").mkdir()
    (tmp_path / "models").mkdir()
    spec = tmp_path / "spec" / "false_unsat.spec"
    shutil.copyfile(SPECS / "false_unsat.spec", spec)
    vehicle = load_for_synthesis(spec)
    found = alternatives(vehicle, None, 64, 60.0)
    expected, complete = _brute_force(vehicle)
    assert complete and found.exact and {numbers(r.circuit) for r in found.reconstructions} == expected
    assert [c.optima for c in found.counts] == [4, 8, 8, 8, 8]
    plain = synthesize(vehicle, timeout_s=30)
    assert plain.circuit is not None and numbers(plain.circuit) in expected
    assert run_cli("synth", str(spec))[0] == 0
    code, out, err = run_cli("synth", str(spec), "--alternatives", "64")
    assert code == 1, out + err  # perception/RLS holds on some of the 32 and not on others
    assert "circuit.bvm is not compared: the spec does not import it" in out, out  # this spec's header says why
    assert re.search(r"  perception/RLS: (violated|proved) on .*; (proved|violated) on ", out), out


def test_an_unreadable_circuit_file_is_said_so_and_not_compared(tmp_path: Path) -> None:
    spec = tiny(tmp_path)
    (tmp_path / "models" / "tiny").mkdir()
    (tmp_path / "models" / "tiny" / "circuit.bvm").write_text("garbage {\n", "utf-8")
    code, out, err = run_cli("synth", str(spec), "--alternatives", "16")
    assert code == 0, out + err
    assert "is not compared: it could not be loaded (" in out and "circuit.bvm:1:" in out, out


def test_a_template_with_no_circuit_is_exit_1(tmp_path: Path) -> None:
    spec = tiny(tmp_path)
    spec.write_text(spec.read_text("utf-8").replace("  row RLA: 1 1\n", "  row RLA: 9 1\n"), "utf-8")
    code, out, err = run_cli("synth", str(spec), "--alternatives", "4")
    assert code == 1 and "no circuit within the template reproduces the table" in out, out + err


def test_the_time_limit_cuts_the_count_short(tmp_path: Path) -> None:
    code, out, err = run_cli("synth", str(tiny(tmp_path)), "--alternatives", "16", "--timeout", "0.001")
    assert code == 3, out + err
    assert "not all" in out and "unknown" in out
