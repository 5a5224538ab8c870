"""The repaired design's caution module (note repair_caution; models/opportunist_repaired/caution.bvm, designed
by hand): its output E is what its derivation says, window by window, and the synth block leaves it out.

E's claimed meaning, written here independently of the circuit: the mate is in view at some step, and the
window is not a *clean sweep* -- R, C, L or L, C, R at steps 1, 2, 3 with the proximity never rising from one
step to the next, then out of view at step 4.  The interpreter runs every one of the 10,000 windows.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest

from conftest import copy_repaired, edit_once
from verifier.concrete import logic
from verifier.obligations.runner import run_checks
from verifier.errors import SpecError
from verifier.lang.loader import load_for_synthesis, load_spec
from verifier.concrete.semantics import compile_circuit, run_circuit
from verifier.concrete.stimulus import positions, sensor_inputs
from verifier.synth.circuit import excluded_neurons, synthesized_part

ROOT = Path(__file__).resolve().parent.parent
REPAIRED = ROOT / "spec" / "opportunist_repaired.spec"


def clean_sweep(track: tuple[tuple[str | None, int], ...]) -> bool:
    sectors = tuple(sector for sector, _ in track)
    levels = [level for _, level in track[:3]]
    return sectors in (("R", "C", "L", None), ("L", "C", "R", None)) and levels[0] >= levels[1] >= levels[2]


def test_e_is_true_exactly_on_the_windows_in_view_that_are_no_clean_sweep() -> None:
    vehicle = load_spec(REPAIRED)
    stimulus, circuit = vehicle.stimulus, vehicle.circuit
    assert stimulus is not None
    compiled = compile_circuit(circuit)
    wrong, turns = [], 0
    for track in itertools.product(positions(stimulus), repeat=stimulus.window):
        run = run_circuit(compiled, sensor_inputs(stimulus, circuit, track), stimulus.window)
        in_view = any(sector is not None for sector, _ in track)
        if (run.final["E"] >= circuit.readout) != (in_view and not clean_sweep(track)):
            wrong.append(track)
        values = {o: run.final[o] >= circuit.readout for o in circuit.outputs}
        turns += logic.select(vehicle.actuation, values)[0].action != vehicle.actuation.cases[-1].action
        # as derived: T and T2 spike at most once, only at step 4, never both; E never reaches its threshold
        assert not any(run.spikes["T"][:3]) and not any(run.spikes["T2"][:3])
        assert not (run.spikes["T"][3] and run.spikes["T2"][3]) and not any(run.spikes["E"])
    assert wrong == []
    assert turns == 13  # note repair_caution: it turns on 13 of the 10,000 windows (all of them clean sweeps)


def test_synthesis_leaves_the_module_out_and_reads_e_as_false() -> None:
    vehicle = load_for_synthesis(REPAIRED)
    assert excluded_neurons(vehicle) == ("PR", "PC", "PL", "U1", "U2", "V1", "V2", "T", "T2", "E")
    part = synthesized_part(vehicle)
    assert [n.id for n in part.circuit.neurons] == ["1", "2", "3", "4", "5", "6", "7", "A", "B", "C", "D"]
    assert part.circuit.outputs == ("A", "B", "C", "D") and not any(
        s.source == "E" or s.target == "E" for s in part.circuit.synapses)
    guards = [logic.render(c.guard) for c in part.actuation.cases if c.guard is not None]
    assert guards == ["not C and D and (A xor B)", "A and not B and C"]  # `and not E` gone, nothing else changed
    assert synthesized_part(part) is part


@pytest.mark.parametrize(("old", "new", "problem"), [
    ("synapse T2  -> E  inhibitory weight 100 delay 0", "synapse T2  -> A  inhibitory weight 100 delay 0",
     "feeds the synthesized neuron A from the excluded neuron T2"),
])
def test_an_excluded_neuron_feeding_a_synthesized_one_is_a_located_error(tmp_path: Path, old: str, new: str,
                                                                          problem: str) -> None:
    spec = copy_repaired(tmp_path)
    edit_once(tmp_path / "models" / "opportunist_repaired" / "caution.bvm", old, new)
    with pytest.raises(SpecError) as caught:
        synthesized_part(load_for_synthesis(spec))
    (d,) = caught.value.diagnostics
    assert problem in d.message and d.span is not None and d.span.file.endswith("caution.bvm")


def test_a_guard_left_with_only_excluded_outputs_is_a_located_error(tmp_path: Path) -> None:
    spec = copy_repaired(tmp_path)
    edit_once(spec, "case (L+,R-) when A and not B and C and not E", "case (L+,R-) when not E")
    with pytest.raises(SpecError) as caught:
        synthesized_part(load_for_synthesis(spec))
    (d,) = caught.value.diagnostics
    assert "is constant once the excluded outputs are read as false" in d.message and "always True" in d.notes[0]


def test_exclude_names_a_partition(tmp_path: Path) -> None:
    spec = copy_repaired(tmp_path)
    edit_once(spec, "  exclude caution ", "  exclude cautious ")
    with pytest.raises(SpecError) as caught:
        load_spec(spec)
    (d,) = caught.value.diagnostics
    assert "'cautious' is not a partition" in d.message and d.span is not None


def test_issue_12s_first_mistake_changes_two_clean_sweeps_no_obligation_fixes(tmp_path: Path) -> None:
    """`(A xor B)` written `(A or B)` turned 95 windows in the design before the caution module (test_diagnose
    locates it at its case line there).  With the module and the circuit re-committed for issue 30 (the canonical
    optimum), the two guards differ on 318 windows' outputs; E vetoes all but two, the clean sweeps
    R3 C3 L1 _ and R3 C3 L2 _, where the mistake turns the other way.  No obligation fixes the action of those two
    windows (none of Table 1's tracks, no clearly classified track, no situation's window, and no intent matches
    them), so check passes the mutated spec: a mistake the claims cannot see.  (On the circuit kept before
    issue 30, E vetoed all of them and the mutant was an equivalent design.)"""
    spec = copy_repaired(tmp_path)
    edit_once(spec, "(A xor B) and not E", "(A or B) and not E")
    before, after = load_spec(REPAIRED), load_spec(spec)
    stimulus, circuit = before.stimulus, before.circuit
    assert stimulus is not None
    compiled = compile_circuit(circuit)
    changed_outputs, changed = 0, []
    for track in itertools.product(positions(stimulus), repeat=stimulus.window):
        run = run_circuit(compiled, sensor_inputs(stimulus, circuit, track), stimulus.window)
        values = {o: run.final[o] >= circuit.readout for o in circuit.outputs}
        if [c.action for c in logic.select(before.actuation, values)] != \
                [c.action for c in logic.select(after.actuation, values)]:
            changed.append(track)
        if values["A"] and values["B"] and values["D"] and not values["C"]:  # where the two guards differ
            changed_outputs += 1
    assert changed_outputs == 318
    assert changed == [(("R", 3), ("C", 3), ("L", 1), (None, 0)), (("R", 3), ("C", 3), ("L", 2), (None, 0))]
    assert all(clean_sweep(track) for track in changed)
    assert run_checks(after).exit_code == 0
