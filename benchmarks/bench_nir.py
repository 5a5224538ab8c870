"""Benchmark: cross-simulating every window of the stimulus domain in each simulator beside the interpreter
(issue 31; tests/cross_sim.py): the interpreter (``verifier.concrete.semantics.run_circuit``, one window at a time), the
batched numpy engine (``verifier.concrete.batched``), Brian2 (one network, every window at once) and snnTorch through
the exported NIR graph (nirtorch, one batch), on both Opportunist specs (10^4 windows each) and the follower
(10^4 tracks, each with a seeded tick context).

Run:  nice .venv/bin/python benchmarks/bench_nir.py [--repeats 3] [--specs spec/opportunist.spec,...]

Printed per spec and simulator: the median wall seconds over the repeats (runs interleaved so that load on
the machine hits every simulator alike), the import time once (first import in this process), and whether
its spikes per neuron per step and final potentials equal the interpreter's on every window.  Brian2 and
snnTorch time includes building the network from the circuit or the graph; the snnTorch run reads the .nir
file written once beforehand (its writing and reading are timed apart).  The follower is run from rest in
snnTorch (a NIR graph has no initial state) and compared only on the neurons no cycle reaches
(tests/test_nir.py says why).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

DEFAULT_SPECS = "spec/opportunist.spec,spec/opportunist_repaired.spec,spec/opportunist_follower.spec"


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--specs", default=DEFAULT_SPECS)
    args = parser.parse_args()

    started = time.perf_counter()
    import numpy as np

    from verifier.concrete.batched import _run, compile_batch
    from verifier.lang.loader import load_spec
    from verifier.nir.graph import circuit_graph, graph_bytes, read_graph
    base_import = time.perf_counter() - started
    imports = {}
    for name in ("brian2", "torch", "snntorch", "nirtorch"):
        began = time.perf_counter()
        __import__(name)
        imports[name] = time.perf_counter() - began
    import networkx as nx
    from cross_sim import Runs, brian2_runs, context_inputs, domain_inputs, interpreter_runs, snntorch_runs

    print(f"imports: bvverify+nir {base_import:.2f} s; " + ", ".join(f"{k} {v:.2f} s" for k, v in imports.items()))

    def same(a: Runs, b: Runs, rows: list[int] | None = None) -> bool:
        pick = slice(None) if rows is None else rows
        return all(np.array_equal(getattr(a, f)[pick], getattr(b, f)[pick]) for f in ("potential", "spike", "final"))

    def measure(spec: str, scratch: str) -> None:
        vehicle = load_spec(ROOT / spec)
        circuit, window = vehicle.circuit, vehicle.stimulus.window
        follower = any(n.carry is not None for n in circuit.neurons) or any(s.per_tick for s in circuit.sensors)
        if follower:
            inputs, initial = context_inputs(vehicle, seed=31)
        else:
            inputs, initial = domain_inputs(vehicle), {}
        count = len(next(iter(inputs.values())))
        path = Path(scratch) / "circuit.nir"
        began = time.perf_counter()
        path.write_bytes(graph_bytes(circuit_graph(circuit).graph))
        written = time.perf_counter() - began
        began = time.perf_counter()
        graph = read_graph(path)
        read = time.perf_counter() - began
        batch = compile_batch(circuit)
        links = nx.DiGraph([(s.source, s.target) for s in circuit.synapses])
        looped = {n for part in nx.strongly_connected_components(links) for n in part
                  if len(part) > 1 or links.has_edge(n, n)}
        reached = looped | {d for n in looped for d in nx.descendants(links, n)}
        clean = [i for i, n in enumerate(circuit.neurons) if n.id not in reached]
        simulators = {
            "interpreter": lambda: interpreter_runs(circuit, inputs, window, initial),
            "numpy engine (final potentials only)": lambda: _run(batch, inputs, window, None),
            "Brian2": lambda: brian2_runs(circuit, inputs, window, initial),
            "snnTorch via NIR": lambda: snntorch_runs(graph, circuit, inputs, window),
        }
        if initial:  # the numpy engine has no initial potentials
            del simulators["numpy engine (final potentials only)"]
        times: dict[str, list[float]] = {name: [] for name in simulators}
        results: dict[str, object] = {}
        for _ in range(args.repeats):
            for name, run in simulators.items():
                began = time.perf_counter()
                results[name] = run()
                times[name].append(time.perf_counter() - began)
        reference = results["interpreter"]
        assert isinstance(reference, Runs)
        print(f"\n{spec}: {count:,} windows of {window} steps, {len(circuit.neurons)} neurons, {len(circuit.synapses)} "
              f"synapses; .nir written in {written * 1000:.0f} ms, read in {read * 1000:.0f} ms "
              f"({len(graph.nodes)} nodes)")
        for name, values in times.items():
            result = results[name]
            if name.startswith("numpy"):
                agree = f"final potentials {'equal' if np.array_equal(result, reference.final) else 'DIFFER'}"
            elif name.startswith("snnTorch") and follower:
                rest = interpreter_runs(circuit, inputs, window)
                assert isinstance(result, Runs)
                agree = (f"from rest, on the {len(clean)} neurons no cycle reaches: "
                         f"{'equal' if same(rest, result, clean) else 'DIFFER'}")
            else:
                assert isinstance(result, Runs)
                agree = "equal" if same(reference, result) else "DIFFER"
            print(f"  {name:<38} {statistics.median(values):8.2f} s   (median of {len(values)})   {agree}")

    with tempfile.TemporaryDirectory() as scratch:
        for spec in args.specs.split(","):
            measure(spec, scratch)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
