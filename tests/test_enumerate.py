"""The enumeration engine (verifier/concrete/batched.py) is a second execution of the one semantics.

* On random circuits and random batches of inputs (the generators of tests/test_agreement.py),
  its final potentials equal the interpreter's (verifier/concrete/semantics.py), column by column.
* Window numbering: codes and tracks convert both ways, and windows come in lexicographic order.
* On the Opportunist specs, the reachable output states over the whole domain are those the
  interpreter reaches when it runs every window one by one.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from test_agreement import circuits_and_inputs
from verifier.concrete import batched as en
from verifier import model as m
from verifier.lang.loader import load_spec
from verifier.concrete.semantics import output_values, run_circuit
from verifier.concrete.stimulus import sensor_inputs

ROOT = Path(__file__).resolve().parent.parent


def _padded(values: list[int], window: int) -> list[int]:
    return list(values) + [0] * (window - len(values))


@settings(max_examples=300, deadline=None)
@given(st.lists(circuits_and_inputs(), min_size=1, max_size=1), st.data())
def test_batched_runs_agree_with_the_interpreter(first: list[tuple[m.Circuit, dict[str, list[int]], int]],
                                                 data: st.DataObject) -> None:
    circuit, inputs, window = first[0]
    # more input sets for the same circuit and window, so that a batch has several columns
    batch_inputs = [inputs] + [
        {s.id: data.draw(st.lists(st.integers(0, 3), min_size=window, max_size=window)) for s in circuit.sensors}
        for _ in range(data.draw(st.integers(0, 4)))
    ]
    arrays = {s.id: np.array([_padded(i.get(s.id, []), window) for i in batch_inputs], dtype=np.int64)
              for s in circuit.sensors}
    final = en.final_potentials(en.compile_batch(circuit), arrays, window, len(batch_inputs))
    for k, given_inputs in enumerate(batch_inputs):
        run = run_circuit(circuit, given_inputs, window)
        assert [int(v) for v in final[:, k]] == [run.final[n.id] for n in circuit.neurons]


def test_a_zero_delay_cycle_is_an_error() -> None:
    neurons = (m.Neuron("a", None, 1), m.Neuron("b", None, 1))
    synapses = (m.Synapse("a", "b", m.SynapseKind.EXCITATORY, 1, 0), m.Synapse("b", "a", m.SynapseKind.EXCITATORY, 1, 0))
    with pytest.raises(ValueError, match="zero-delay cycle"):
        en.compile_batch(m.Circuit((), neurons, synapses, ("a",)))


def test_a_long_zero_delay_chain_needs_no_recursion() -> None:
    count = 5000  # deeper than Python's default recursion limit
    sensors = (m.Sensor("s", m.SensorKind.RANGE, None),)
    neurons = tuple(m.Neuron(f"n{k}", None, 1) for k in range(count))
    synapses = (m.Synapse("s", "n0", m.SynapseKind.EXCITATORY, 1, 0),) + tuple(
        m.Synapse(f"n{k}", f"n{k + 1}", m.SynapseKind.EXCITATORY, 1, 0) for k in range(count - 1))
    circuit = m.Circuit(sensors, neurons[::-1], synapses, (f"n{count - 1}",))  # listed against the chain
    batch = en.compile_batch(circuit)
    assert len(batch.levels) == count
    final = en.final_potentials(batch, {"s": np.array([[2]], dtype=np.int64)}, 1, 1)
    # every neuron of the chain spikes in the one step: n0 keeps 2 - 1, the others 1 - 1
    assert int(final[-1, 0]) == 1 and int(final[0, 0]) == 0


def test_windows_are_numbered_in_lexicographic_order_and_convert_both_ways() -> None:
    stimulus = load_spec(ROOT / "spec" / "opportunist.spec").stimulus
    assert stimulus is not None
    total = en.domain_size(stimulus)
    assert total == (1 + 3 * 3) ** 4
    codes = en.window_codes(stimulus, 0, total)
    assert [tuple(r) for r in codes] == sorted(tuple(r) for r in codes)
    assert len({tuple(r) for r in codes}) == total
    positions = [(None, 0)] + [(s, p) for s in stimulus.sectors for p in range(1, 4)]
    expected = list(itertools.product(positions, repeat=4))  # out of view first, then by sector, then level
    tracks = [en.track_of_codes(stimulus, row) for row in codes]
    assert tracks == expected
    assert (en.codes_of_tracks(stimulus, tracks) == codes).all()


@pytest.mark.parametrize("spec", ["opportunist.spec", "opportunist_repaired.spec"])
def test_reachable_output_states_match_the_interpreter_window_by_window(spec: str) -> None:
    vehicle = load_spec(ROOT / "spec" / spec)
    stimulus = vehicle.stimulus
    assert stimulus is not None
    reached = en.domain_outputs(en.compile_batch(vehicle.circuit), stimulus)
    assert reached.windows == en.domain_size(stimulus)
    first: dict[tuple[bool, ...], tuple[int, ...]] = {}
    for row in en.window_codes(stimulus, 0, reached.windows):
        track = en.track_of_codes(stimulus, row)
        run = run_circuit(vehicle.circuit, sensor_inputs(stimulus, vehicle.circuit, track), stimulus.window)
        first.setdefault(output_values(vehicle.circuit, run), tuple(int(c) for c in row))
    assert {tuple(bool(x) for x in s): w for s, w in zip(reached.states, reached.first)} == first
    assert list(reached.first) == sorted(reached.first)


def test_the_domain_limit_is_enforced(monkeypatch: pytest.MonkeyPatch) -> None:
    vehicle = load_spec(ROOT / "spec" / "opportunist.spec")
    assert vehicle.stimulus is not None
    monkeypatch.setattr(en, "MAX_WINDOWS", 9999)
    with pytest.raises(ValueError, match="10000 windows, above the enumeration limit of 9999"):
        en.domain_outputs(en.compile_batch(vehicle.circuit), vehicle.stimulus)


def test_currents_too_large_for_32_bits_are_computed_in_64() -> None:
    sensors = (m.Sensor("s", m.SensorKind.RANGE, None),)
    circuit = m.Circuit(sensors, (m.Neuron("n", None, 1),), (m.Synapse("s", "n", m.SynapseKind.EXCITATORY, 3 * 10**9, 0),),
                        ("n",))
    final = en.final_potentials(en.compile_batch(circuit), {"s": np.array([[1, 1]], dtype=np.int64)}, 2, 1)
    assert int(final[0, 0]) == run_circuit(circuit, {"s": [1, 1]}, 2).final["n"] == 6 * 10**9 - 2


def test_numpy_is_imported_only_by_the_enumeration_engine() -> None:
    importers = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "verifier").rglob("*.py")
                       if any(line.lstrip().startswith(("import numpy", "from numpy"))
                              for line in p.read_text("utf-8").splitlines()))
    # and the NIR mapping, whose node parameters are numpy arrays (only export --nir and import-nir import it), and
    # the planar abstraction's geometry, distances of thousands of points to thousands of cells (only planar and
    # check --closed-loop import it), and the diagnoser's judgement of an edit over the whole domain (imported only
    # when a violation is searched for a cause there), and synth's per-neuron enumeration (imported only when synth
    # minimises a layer), and the guesses of the carried-state fixpoint (imported only for a circuit that carries state)
    assert importers == ["verifier/concrete/batched.py", "verifier/concrete/successors.py", "verifier/nir/graph.py",
                         "verifier/obligations/domain_edits.py",
                         "verifier/obligations/enumerated.py", "verifier/sim/planar.py", "verifier/synth/by_neuron.py",
                         "verifier/synth/neurons.py"]


def test_a_plain_check_does_not_import_numpy() -> None:
    import subprocess
    import sys

    code = ("import sys, io; from verifier.cli import main; "
            "main(['check', 'spec/opportunist.spec', '--only', 'determinism'], out=io.StringIO()); "
            "print('numpy' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"
