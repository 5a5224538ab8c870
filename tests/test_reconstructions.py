"""``bvverify synth --alternatives N`` (verifier/reconstructions.py): every circuit the layered minimisation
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
from verifier.loader import load_for_synthesis, load_spec
from verifier.reconstructions import alternatives, numbers
from verifier.semantics import simulate
from verifier.stimulus import scenario_inputs

SPECS = Path(__file__).resolve().parent / "specs" / "synth"
SCENARIOS = ("RLA", "RLS", "LRA", "LRD")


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


def _reproduces(vehicle: m.Vehicle, circuit: m.Circuit, neuron: str) -> bool:
    assert vehicle.stimulus is not None
    cells = {(row.scenario, c.column): c.value for table in vehicle.tables for row in table.rows for c in row.cells}
    return all(simulate(circuit, scenario_inputs(vehicle.stimulus, circuit, vehicle.scenario(s).motion),
                        vehicle.stimulus.window).final[neuron] == cells[(s, neuron)] for s in SCENARIOS)


def _brute_force(vehicle: m.Vehicle) -> set[tuple[object, ...]]:
    """The layered optima of the tiny template by enumeration through the interpreter: X (from bR, bL) with
    the fewest synapses, then the least weight, among the settings that reproduce X's cells and admit a Y;
    then, after each, Y (from X, which must feed on) likewise.  Absent synapses have no delay to choose."""
    signed = [w for w in range(-2, 3)]
    def synapse_options(source: str, target: str, may_be_absent: bool) -> list[tuple[str, str, int, int]]:
        return [(source, target, w, d) for w in signed if w or may_be_absent
                for d in ((0, 1) if w else (0,))]

    def cost(synapses: tuple[tuple[str, str, int, int], ...]) -> tuple[int, int]:
        return sum(1 for s in synapses if s[2]), sum(abs(s[2]) for s in synapses)

    def ys(x_theta: int, x_syn: tuple[tuple[str, str, int, int], ...]) -> list[tuple[int, tuple[tuple[str, str, int, int], ...]]]:
        return [(theta, (syn,)) for theta in (1, 2, 3) for syn in synapse_options("X", "Y", False)
                if _reproduces(vehicle, _circuit(vehicle, {"X": x_theta, "Y": theta}, [*x_syn, syn]), "Y")]

    xs = []
    for theta in (1, 2, 3):
        for pair in itertools.product(synapse_options("bR", "X", True), synapse_options("bL", "X", True)):
            if _reproduces(vehicle, _circuit(vehicle, {"X": theta, "Y": 1}, list(pair)), "X") and ys(theta, pair):
                xs.append((theta, pair))
    best_x = min(cost(p) for _, p in xs)
    found = set()
    for theta, pair in (x for x in xs if cost(x[1]) == best_x):
        options = ys(theta, pair)
        best_y = min(cost(p) for _, p in options)
        for y_theta, y_syn in (y for y in options if cost(y[1]) == best_y):
            found.add(numbers(_circuit(vehicle, {"X": theta, "Y": y_theta}, [*pair, *y_syn])))
    return found


def test_the_reconstructions_are_the_brute_force_layered_optima(tmp_path: Path) -> None:
    vehicle = load_for_synthesis(tiny(tmp_path))
    found = alternatives(vehicle, None, 16, 60.0)
    assert found.exact, found.reason
    expected = _brute_force(vehicle)
    assert len(expected) >= 2  # the template has ties: the test would not show anything otherwise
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
                                   ("--alternatives", "4", "--check"), ("--alternatives", "4", "--no-minimise")])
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
