"""Issue 31: verified circuits out to NIR and back, and two simulators nobody here wrote (Brian2, and snnTorch
through the exported NIR graph) against the interpreter on every window of the stimulus domain
(spec/SEMANTICS.md, *NIR* and *Cross-simulation*).  nir, brian2, torch, snntorch and nirtorch are in the
``test`` extra that ./setup.sh installs: a missing one fails here, it is never skipped."""

from __future__ import annotations

import dataclasses
import io
import re
import subprocess
import sys
from pathlib import Path

import nir
import numpy as np
import pytest
from hypothesis import given, settings

from cross_sim import Runs, brian2_runs, context_inputs, domain_inputs, interpreter_runs, snntorch_runs
from test_agreement import circuits
from verifier import model as m
from verifier.commands.main import main
from verifier.lang.loader import load_spec
from verifier.nir.bvm import circuit_text
from verifier.nir.graph import NirError, circuit_graph, graph_bytes, graph_circuit, read_graph

pytestmark = pytest.mark.filterwarnings("ignore:'\\w+' deprecated - use:DeprecationWarning")  # Brian2's pyparsing calls

ROOT = Path(__file__).resolve().parent.parent
SPECS = ("spec/opportunist.spec", "spec/opportunist_repaired.spec")
FOLLOWER = "spec/opportunist_follower.spec"


def _run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def _through_file(graph: object, tmp_path: Path, name: str = "g.nir") -> object:
    path = tmp_path / name
    path.write_bytes(graph_bytes(graph))
    return read_graph(path)


@pytest.fixture(scope="module")
def vehicles() -> dict[str, m.Vehicle]:
    return {spec: load_spec(ROOT / spec) for spec in (*SPECS, FOLLOWER)}


# -- export: the file, the node list, the warnings ------------------------------------------------------


def test_export_writes_a_graph_nir_reads_whose_nodes_match_the_circuit_one_to_one(tmp_path: Path,
                                                                                   vehicles: dict[str, m.Vehicle]) -> None:
    target = tmp_path / "out.nir"
    code, out, err = _run("export", str(ROOT / SPECS[0]), "--nir", str(target))
    assert (code, err) == (0, ""), err
    graph = nir.read(target)
    graph.validate_structure()
    graph.check_types()
    circuit = vehicles[SPECS[0]].circuit
    kinds: dict[str, list[str]] = {}
    for name, node in graph.nodes.items():
        kinds.setdefault(type(node).__name__, []).append(name)
    assert sorted(kinds) == ["Delay", "IF", "Input", "Linear", "Output"]
    assert np.asarray(graph.nodes["input"].input_type["input"]).tolist() == [len(circuit.sensors)]
    assert np.asarray(graph.nodes["output"].output_type["output"]).tolist() == [len(circuit.outputs)]
    # one IF per neuron, with its threshold
    neurons = {str(graph.nodes[n].metadata["bvverify_id"]): graph.nodes[n] for n in kinds["IF"]}
    assert sorted(neurons) == sorted(n.id for n in circuit.neurons)
    for neuron in circuit.neurons:
        node = neurons[neuron.id]
        assert (node.v_threshold.tolist(), node.r.tolist(), node.v_reset.tolist()) == ([neuron.threshold], [1.0], [0.0])
    # one Linear per synapse with its weight from its source, a Delay after it exactly when its delay is >= 1
    column = {s.id: k for k, s in enumerate(circuit.sensors)}
    edges = set(graph.edges)
    synapse_nodes = [n for n in kinds["Linear"] if n.startswith("synapse_")]
    assert len(synapse_nodes) == len(circuit.synapses)
    assert len(kinds["Delay"]) == sum(1 for s in circuit.synapses if s.delay)
    for synapse in circuit.synapses:
        name = f"synapse_{synapse.source}_to_{synapse.target}"
        weight = graph.nodes[name].weight
        if synapse.source in column:
            expected = np.zeros((1, len(circuit.sensors)))
            expected[0, column[synapse.source]] = synapse.weight
            assert ("input", name) in edges
        else:
            expected = np.array([[synapse.weight]])
            assert (f"neuron_{synapse.source}", name) in edges
        assert np.array_equal(weight, expected)
        if synapse.delay:
            delay = f"delay_{synapse.source}_to_{synapse.target}"
            assert graph.nodes[delay].delay.tolist() == [synapse.delay]
            assert {(name, delay), (delay, f"neuron_{synapse.target}")} <= edges
        else:
            assert (name, f"neuron_{synapse.target}") in edges
    # output k reaches component k of the Output through its readout Linear
    assert sorted(n for n in kinds["Linear"] if n.startswith("readout_")) == sorted(f"readout_{o}" for o in circuit.outputs)
    for k, output in enumerate(circuit.outputs):
        e_k = np.zeros((len(circuit.outputs), 1))
        e_k[k, 0] = 1
        assert np.array_equal(graph.nodes[f"readout_{output}"].weight, e_k)
        assert {(f"neuron_{output}", f"readout_{output}"), (f"readout_{output}", "output")} <= edges
    assert len(graph.nodes) == 2 + len(circuit.neurons) + len(circuit.synapses) + len(kinds["Delay"]) + len(circuit.outputs)


def test_export_warns_of_everything_nir_cannot_express(tmp_path: Path) -> None:
    code, out, _ = _run("export", str(ROOT / FOLLOWER), "--nir", str(tmp_path / "f.nir"))
    assert code == 0
    warnings = [line for line in out.splitlines() if line.startswith("warning: ")]
    for needle in ("u >= threshold", "soft reset", "no floor", "integers", "final potential",
                   "carry their potential", "read the tick's context"):
        assert any(needle in line for line in warnings), (needle, warnings)
    code, out, _ = _run("export", str(ROOT / SPECS[0]), "--nir", str(tmp_path / "o.nir"))
    assert not any("carry" in line or "tick's context" in line for line in out.splitlines())  # only what applies


def test_export_refuses_what_it_cannot_write(tmp_path: Path) -> None:
    code, _, err = _run("export", str(ROOT / SPECS[0]), "--nir", str(tmp_path))
    assert code == 2 and "directory" in err
    code, _, err = _run("export", str(ROOT / SPECS[0]), "--nir", str(tmp_path / "x.nir"), "--only", "table")
    assert code == 2 and "--only" in err
    code, _, err = _run("export", str(ROOT / SPECS[0]))
    assert code == 2 and "--smt2" in err and "--nir" in err


# -- import: the round trip is the identity ---------------------------------------------------------------


@pytest.mark.parametrize("spec", [*SPECS, FOLLOWER])
def test_round_trip_is_the_identity_on_the_committed_specs(spec: str, tmp_path: Path, vehicles: dict[str, m.Vehicle]) -> None:
    circuit = vehicles[spec].circuit
    converted = graph_circuit(_through_file(circuit_graph(circuit).graph, tmp_path))
    assert converted.warnings == ()
    assert converted.circuit == circuit  # every sensor, neuron, synapse, output and the readout, in order


@settings(max_examples=60, deadline=None)
@given(circuits())
def test_round_trip_is_the_identity_on_the_agreement_circuits(circuit: m.Circuit) -> None:
    if not circuit.outputs:
        circuit = dataclasses.replace(circuit, outputs=(circuit.neurons[0].id,))
    buffer = io.BytesIO(graph_bytes(circuit_graph(circuit).graph))
    assert graph_circuit(nir.read(buffer, type_check=False)).circuit == circuit


def test_a_neuron_fed_only_by_itself_round_trips() -> None:
    # found by Hypothesis (the test above): NIR's type inference found no input node to start from and
    # circuit_graph raised ValueError
    circuit = m.Circuit((m.Sensor("s0", m.SensorKind.RANGE, None),), (m.Neuron("n0", None, 1),),
                        (m.Synapse("n0", "n0", m.SynapseKind.INHIBITORY, 4, 1),), ("n0",), 1)
    buffer = io.BytesIO(graph_bytes(circuit_graph(circuit).graph))
    assert graph_circuit(nir.read(buffer, type_check=False)).circuit == circuit


def _spec_importing(tmp_path: Path, spec: str, bvm: str) -> Path:
    """A copy of ``spec`` whose circuit is only an ``import`` of ``bvm`` (its circuit blocks and its circuit
    file import removed), in a project with the checkout's models."""
    text = (ROOT / spec).read_text("utf-8")
    text = re.sub(r"^circuit \{.*?^\}\n", "", text, flags=re.S | re.M)
    text = re.sub(r'^import "models/opportunist[a-z_]*/[a-z_]+\.bvm"\n', "", text, flags=re.M)
    assert "circuit {" not in text
    project = tmp_path / "project"
    (project / "spec").mkdir(parents=True)
    for folder in ("stimulus", "vehicles", "mates", "opportunist_repaired"):
        (project / "models" / folder).mkdir(parents=True)
        for source in (ROOT / "models" / folder).iterdir():
            (project / "models" / folder / source.name).write_bytes(source.read_bytes())
    (project / "models" / "imported.bvm").write_text(bvm, "utf-8")
    target = project / "spec" / Path(spec).name
    target.write_text('import "models/imported.bvm"\n' + text, "utf-8")
    return target


@pytest.mark.parametrize("spec", SPECS)
def test_import_nir_gives_a_circuit_file_the_spec_imports_as_the_same_circuit(spec: str, tmp_path: Path,
                                                                               vehicles: dict[str, m.Vehicle]) -> None:
    assert _run("export", str(ROOT / spec), "--nir", str(tmp_path / "c.nir"))[0] == 0
    code, out, err = _run("import-nir", str(tmp_path / "c.nir"), "-o", str(tmp_path / "c.bvm"))
    assert (code, err) == (0, ""), err
    bvm = (tmp_path / "c.bvm").read_text("utf-8")
    loaded = load_spec(_spec_importing(tmp_path, spec, bvm))
    assert loaded.circuit == vehicles[spec].circuit
    # and the text is a fixed point: exported again and imported again, the same file
    again = graph_circuit(_through_file(circuit_graph(loaded.circuit).graph, tmp_path, "again.nir")).circuit
    assert circuit_text(again) == circuit_text(graph_circuit(read_graph(tmp_path / "c.nir")).circuit)


def test_import_reads_a_population_graph_of_another_tool(tmp_path: Path) -> None:
    graph = nir.NIRGraph(nodes={
        "input": nir.Input(input_type={"input": np.array([2])}),
        "fc": nir.Affine(weight=np.array([[2.0, 0.0], [0.0, -1.0], [1.0, 1.0]]), bias=np.zeros(3)),
        "lag": nir.Delay(delay=np.array([0.0, 2.0, 1.0])),
        "lif": nir.IF(r=np.ones(3), v_threshold=np.array([1.0, 2.0, 3.0]), v_reset=np.zeros(3)),
        "out": nir.Output(output_type={"output": np.array([3])}),
    }, edges=[("input", "fc"), ("fc", "lag"), ("lag", "lif"), ("lif", "out")])
    converted = graph_circuit(_through_file(graph, tmp_path))
    circuit = converted.circuit
    assert [s.id for s in circuit.sensors] == ["input_0", "input_1"]
    assert [(n.id, n.threshold) for n in circuit.neurons] == [("lif_0", 1), ("lif_1", 2), ("lif_2", 3)]
    assert [(s.source, s.target, s.weight, s.delay) for s in circuit.synapses] == [
        ("input_0", "lif_0", 2, 0), ("input_1", "lif_1", -1, 2), ("input_0", "lif_2", 1, 1), ("input_1", "lif_2", 1, 1)]
    assert circuit.outputs == ("lif_0", "lif_1", "lif_2")
    assert any("range sensors" in w for w in converted.warnings) and any("readout" in w for w in converted.warnings)


def _bad(tmp_path: Path, nodes: dict[str, object], edges: list[tuple[str, str]]) -> str:
    path = tmp_path / "bad.nir"
    path.write_bytes(graph_bytes(nir.NIRGraph(nodes=nodes, edges=edges, type_check=False)))
    code, out, err = _run("import-nir", str(path))
    assert (code, out) == (2, "") and err.startswith("bvverify import-nir: error: ") and "Traceback" not in err
    return err


def test_import_refuses_what_a_circuit_cannot_be_with_the_node_and_the_reason(tmp_path: Path) -> None:
    one = {"input": nir.Input(input_type={"input": np.array([1])}), "out": nir.Output(output_type={"output": np.array([1])})}
    lif = nir.LIF(tau=np.ones(1), r=np.ones(1), v_leak=np.zeros(1), v_threshold=np.ones(1))
    assert "'cell': LIF is not supported (a leak" in _bad(tmp_path, {**one, "cell": lif}, [("input", "cell"), ("cell", "out")])
    cell = nir.IF(r=np.ones(1), v_threshold=np.ones(1), v_reset=np.zeros(1))
    half = nir.Linear(weight=np.array([[0.5]]))
    err = _bad(tmp_path, {**one, "w": half, "cell": cell}, [("input", "w"), ("w", "cell"), ("cell", "out")])
    assert "0.5, not an integer" in err
    hard = nir.IF(r=np.ones(1), v_threshold=np.ones(1), v_reset=np.array([-1.0]))
    assert "v_reset" in _bad(tmp_path, {**one, "cell": hard}, [("input", "cell"), ("cell", "out")])
    two = {**one, "more": nir.Input(input_type={"input": np.array([1])}), "cell": cell}
    assert "2 Input" in _bad(tmp_path, two, [("input", "cell"), ("more", "cell"), ("cell", "out")])
    (tmp_path / "text.nir").write_text("circuit {}\n", "utf-8")
    code, _, err = _run("import-nir", str(tmp_path / "text.nir"))
    assert code == 2 and "HDF5" in err
    with pytest.raises(NirError, match="not a NIR graph"):
        graph_circuit(nir.Input(input_type={"input": np.array([1])}))


def test_the_main_job_imports_none_of_the_heavy_packages() -> None:
    probe = ("import sys\nfrom verifier.commands.main import main\n"
             "main(['check', 'spec/opportunist.spec', '--only', 'table'])\n"
             "main(['export', '--smt2', sys.argv[1], 'spec/opportunist.spec', '--only', 'table'])\n"
             "heavy = sorted({n.split('.')[0] for n in sys.modules} & {'nir', 'brian2', 'torch', 'snntorch', 'nirtorch', 'h5py'})\n"
             "print('heavy:', heavy)\n")
    import tempfile
    with tempfile.TemporaryDirectory() as scratch:
        done = subprocess.run([sys.executable, "-c", probe, str(Path(scratch) / "q")], cwd=ROOT, capture_output=True,
                              text=True, timeout=300)
    assert done.stdout.strip().splitlines()[-1] == "heavy: []", done.stdout + done.stderr


# -- cross-simulation: every window of the stimulus domain ----------------------------------------------


def _assert_same(reference: Runs, other: Runs, simulator: str) -> None:
    for field in ("potential", "spike", "final"):
        a, b = getattr(reference, field), getattr(other, field)
        assert a.shape == b.shape
        wrong = np.argwhere(a != b)
        assert not len(wrong), f"{simulator}: {len(wrong)} {field} values differ, first at (neuron, window, step) {wrong[0]}"


References = dict[str, tuple[dict[str, np.ndarray], Runs]]
"""Per spec: every window's sensor inputs and the interpreter's runs on them."""


@pytest.fixture(scope="module")
def references(vehicles: dict[str, m.Vehicle]) -> References:
    found = {}
    for spec in SPECS:
        vehicle = vehicles[spec]
        inputs = domain_inputs(vehicle)
        assert len(inputs["bR"]) == 10**4
        found[spec] = inputs, interpreter_runs(vehicle.circuit, inputs, vehicle.stimulus.window)
    return found


@pytest.mark.parametrize("spec", SPECS)
def test_brian2_agrees_with_the_interpreter_on_every_window(spec: str, vehicles: dict[str, m.Vehicle],
                                                            references: References) -> None:
    inputs, reference = references[spec]
    assert reference.spike.any() and (reference.final > 0).any()  # the windows do exercise the circuit
    _assert_same(reference, brian2_runs(vehicles[spec].circuit, inputs, vehicles[spec].stimulus.window), "Brian2")


@pytest.mark.parametrize("spec", SPECS)
def test_snntorch_through_the_exported_nir_file_agrees_on_every_window(spec: str, tmp_path: Path, vehicles: dict[str, m.Vehicle],
                                                                       references: References) -> None:
    target = tmp_path / "c.nir"
    assert _run("export", str(ROOT / spec), "--nir", str(target))[0] == 0
    inputs, reference = references[spec]
    vehicle = vehicles[spec]
    _assert_same(reference, snntorch_runs(nir.read(target), vehicle.circuit, inputs, vehicle.stimulus.window), "snnTorch")


def test_a_delay_off_by_one_in_the_export_is_caught(tmp_path: Path, vehicles: dict[str, m.Vehicle],
                                                    references: References) -> None:
    vehicle = vehicles[SPECS[0]]
    inputs, reference = references[SPECS[0]]
    graph = circuit_graph(vehicle.circuit).graph
    delays = [name for name, node in graph.nodes.items() if isinstance(node, nir.Delay)]
    seeded = delays[0]
    graph.nodes[seeded] = nir.Delay(delay=graph.nodes[seeded].delay + 1)
    with pytest.raises(AssertionError, match="snnTorch: .* differ"):
        _assert_same(reference, snntorch_runs(_through_file(graph, tmp_path), vehicle.circuit, inputs, 4), "snnTorch")
    # and Brian2's check can fail too: the same delay off by one in the circuit it is given
    k = next(i for i, s in enumerate(vehicle.circuit.synapses) if f"delay_{s.source}_to_{s.target}" == seeded)
    wrong = list(vehicle.circuit.synapses)
    wrong[k] = dataclasses.replace(wrong[k], delay=wrong[k].delay + 1)
    with pytest.raises(AssertionError, match="Brian2: .* differ"):
        _assert_same(reference, brian2_runs(dataclasses.replace(vehicle.circuit, synapses=tuple(wrong)), inputs, 4), "Brian2")


def test_the_follower_in_brian2_with_tick_contexts_and_carried_state(vehicles: dict[str, m.Vehicle]) -> None:
    # every track of the domain, each with one seeded context: range rate, wheel levels, carried potentials
    vehicle = vehicles[FOLLOWER]
    inputs, initial = context_inputs(vehicle, seed=31)
    assert len(inputs["bR"]) == 10**4 and any(v.any() for v in initial.values())
    reference = interpreter_runs(vehicle.circuit, inputs, vehicle.stimulus.window, initial)
    _assert_same(reference, brian2_runs(vehicle.circuit, inputs, vehicle.stimulus.window, initial), "Brian2")


def test_the_follower_through_nir_differs_only_where_nirtorch_breaks_a_cycle(tmp_path: Path, vehicles: dict[str, m.Vehicle]) -> None:
    # The difference, stated: nirtorch runs a graph cycle with the value the node closing it had one step
    # before, which adds a step to every recurrent path; the follower's counters and latches are delay-1
    # loops.  The rest -- every neuron no cycle reaches -- must agree exactly, here on 2,000 tracks from rest
    # with their contexts (a NIR graph has no initial state: carried potentials start at 0).
    import networkx as nx

    vehicle = vehicles[FOLLOWER]
    circuit = vehicle.circuit
    inputs, _ = context_inputs(vehicle, seed=31)
    inputs = {name: values[::5] for name, values in inputs.items()}
    reference = interpreter_runs(circuit, inputs, vehicle.stimulus.window)
    consumer = snntorch_runs(_through_file(circuit_graph(circuit).graph, tmp_path), circuit, inputs, vehicle.stimulus.window)
    links = nx.DiGraph([(s.source, s.target) for s in circuit.synapses])
    looped = {n for part in nx.strongly_connected_components(links) for n in part if len(part) > 1 or links.has_edge(n, n)}
    reached = looped | {d for n in looped for d in nx.descendants(links, n)}
    clean = [i for i, n in enumerate(circuit.neurons) if n.id not in reached]
    assert len(clean) >= 40 and len(looped) >= 40
    _assert_same(Runs(reference.potential[clean], reference.spike[clean], reference.final[clean]),
                 Runs(consumer.potential[clean], consumer.spike[clean], consumer.final[clean]), "snnTorch")
    differing = {circuit.neurons[i].id for i in range(len(circuit.neurons))
                 if not np.array_equal(reference.spike[i], consumer.spike[i])}
    assert differing and differing <= reached
