"""Seeded synthetic vehicles for the benchmarks: a spec directory that `bvverify check` accepts.

Run:  .venv/bin/python benchmarks/generate.py OUT_DIR [--neurons 100] [--window 16] [--sectors 3]
                                               [--levels 3] [--recurrent] [--seed 1] [--exact]

writes ``OUT_DIR/synthetic.spec`` (behaviour, partitions, circuit structure, logic, table, synth
template) and ``OUT_DIR/models/`` (``stimulus/synthetic.bvm``, ``synthetic/circuit.bvm`` with the
thresholds, weights and delays), laid out like ``spec/`` beside ``models/``.

A vehicle has ``neurons`` neurons: four outputs A-D and the rest in ``layers`` hidden layers, each
layer a partition of its own inside a horizontal (first half of the layers) or a depth partition
(second half), both inside a perception partition, as in Opportunist.  Each neuron receives
``fan_in`` random excitatory or inhibitory synapses from the layer before (the sensors for the
first layer); with ``recurrent`` each hidden neuron also receives one synapse from its own layer and
one from the next (back edges, delay 1..2, so that no delay-0 cycle arises).  The stimulus model has
``sectors`` bearing sectors (one bearing sensor each, plus a range sensor) and ``levels`` proximity
levels: approaching rises from 1 to ``levels`` over the sweep, distancing falls, straight stays at
the middle level.  All six Table 1 scenarios are declared; the table holds the final potentials the
circuit computes (the first six neurons of each layer and the outputs, and their sum), with a cell
of about half the rows increased by one unless ``exact`` so that ``table`` has violations to show.
The same arguments give the same files, byte for byte.

Limits the parameters must respect (verifier/limits.py): ``sectors <= window``,
``levels ** sectors <= 4096``, ``window * neurons <= 100,000``.
"""

from __future__ import annotations

import argparse
import random
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

SCENARIOS = (("RLD", "right_to_left distancing", "(L-,R+)"), ("RLS", "right_to_left straight", "(L-,R+)"),
             ("RLA", "right_to_left approaching", "(L-,R-)"), ("LRD", "left_to_right distancing", "(L+,R-)"),
             ("LRS", "left_to_right straight", "(L+,R-)"), ("LRA", "left_to_right approaching", "(L-,R-)"))
OUTPUTS = ("A", "B", "C", "D")
SPEC_NAME = "synthetic.spec"
STIMULUS_PATH = "models/stimulus/synthetic.bvm"
CIRCUIT_PATH = "models/synthetic/circuit.bvm"


@dataclass(frozen=True, slots=True)
class Shape:
    """The parameters of one synthetic vehicle."""

    neurons: int = 300
    window: int = 4
    sectors: int = 3
    levels: int = 3
    recurrent: bool = False
    seed: int = 1
    layers: int = 4
    fan_in: int = 3
    exact: bool = False

    def problems(self) -> list[str]:
        """Why this shape is outside the spec language's limits (empty when it is inside)."""
        found = []
        if self.neurons < 4 + self.layers:
            found.append(f"neurons {self.neurons} < 4 outputs + {self.layers} layers")
        if not 1 <= self.sectors <= self.window:
            found.append(f"sectors {self.sectors} must be 1..window ({self.window})")
        if not 2 <= self.levels <= 16:
            found.append(f"levels {self.levels} must be 2..16")
        elif self.levels ** self.sectors > 4096:
            found.append(f"levels ** sectors = {self.levels ** self.sectors} > 4096")
        if self.window * self.neurons > 100_000:
            found.append(f"window * neurons = {self.window * self.neurons} > 100,000")
        return found

    def label(self) -> str:
        return (f"N={self.neurons} W={self.window} S={self.sectors} L={self.levels}"
                + (" recurrent" if self.recurrent else ""))


def default_levels(sectors: int, wanted: int = 3) -> int:
    """The largest level count up to ``wanted`` with ``levels ** sectors`` within the 4,096 limit."""
    levels = wanted
    while levels > 2 and levels ** sectors > 4096:
        levels -= 1
    return levels


def sector_names(count: int) -> list[str]:
    """R C L for three sectors (Opportunist's), otherwise sa, sb, ... (letters only: `C3` in a
    situation window means sector C at level 3, so a sector name must not end in a digit)."""
    if count == 3:
        return ["R", "C", "L"]
    return ["s" + "abcdefghijklmnopqrstuvwxyzABCDEF"[k] for k in range(count)]


def stimulus_text(shape: Shape) -> str:
    names = sector_names(shape.sectors)
    span = max(shape.sectors - 1, 1)
    rising = [1 + (k * (shape.levels - 1)) // span for k in range(shape.sectors)]
    middle = (shape.levels + 1) // 2
    return "\n".join([
        "stimulus synthetic {",
        f"  window {shape.window}",
        "  sectors " + " ".join(names),
        "  proximity approaching " + " ".join(map(str, rising)),
        "  proximity straight    " + " ".join([str(middle)] * shape.sectors),
        "  proximity distancing  " + " ".join(map(str, reversed(rising))),
        f"  intensity max {shape.levels}",
        "}", ""])


def _layers(shape: Shape) -> list[list[str]]:
    hidden = shape.neurons - len(OUTPUTS)
    sizes = [hidden // shape.layers + (1 if k < hidden % shape.layers else 0) for k in range(shape.layers)]
    names: list[list[str]] = []
    count = 0
    for size in sizes:
        names.append([f"n{count + i}" for i in range(size)])
        count += size
    return names


def _structure(shape: Shape, layers: list[list[str]]) -> tuple[list[str], list[str], list[str]]:
    """Spec lines (behaviour .. actuation), circuit-file lines, and the table's columns."""
    rng = random.Random(shape.seed)
    sensors = [(f"b{s}", f"bearing {s}") for s in sector_names(shape.sectors)] + [("rng", "range")]
    half = shape.layers // 2
    spec = [
        "vehicle Synthetic", "",
        f'note origin "Generated by benchmarks/generate.py: {shape.label()}, seed {shape.seed}, '
        f'{shape.layers} layers, fan-in {shape.fan_in}."', "",
        f'import "{STIMULUS_PATH}"', f'import "{CIRCUIT_PATH}"', "",
        "behaviour {",
        '  requirement PERCEIVE "perceive the mate"', '  requirement FOLLOW "follow the mate"',
        '  requirement RETREAT "back off when the mate approaches"']
    for sid, motion, action in SCENARIOS:
        requirement = "RETREAT" if action == "(L-,R-)" else "FOLLOW"
        spec.append(f"  scenario {sid} {{ motion {motion} action {action} exercises PERCEIVE, {requirement} }}")
    spec += ["}", "", "partitions {", "  partition perception realizes PERCEIVE",
             "  partition horizontal within perception realizes FOLLOW",
             "  partition depth within perception realizes RETREAT"]
    for k in range(shape.layers):
        parent, requirement = ("horizontal", "FOLLOW") if k < half else ("depth", "RETREAT")
        spec.append(f"  partition layer{k} within {parent} realizes {requirement}")
    spec += ["}", "", "circuit {"]
    spec += [f"  sensor {sid} {kind}" for sid, kind in sensors]
    thresholds = []
    for k, layer in enumerate(layers):
        for n in layer:
            spec.append(f"  neuron {n} in layer{k}")
            thresholds.append(f"  set threshold {n} {rng.randint(1, 3)}")
    for o in OUTPUTS:
        spec.append(f"  neuron {o} in perception")
        thresholds.append(f"  set threshold {o} {rng.randint(1, 2)}")
    spec += ["  output " + ", ".join(OUTPUTS), "  readout >= 1", "}", "",
             "actuation exclusive {",
             "  case (L-,R-) when A and B traces RETREAT", "  case (L-,R+) when not B and C traces FOLLOW",
             "  case (L+,R-) when not B and D traces FOLLOW", "  otherwise (L+,R+) traces FOLLOW", "}", ""]
    synapses = []
    sources = [s for s, _ in sensors]
    stages = layers + [list(OUTPUTS)]
    for stage in stages:
        for target in stage:
            for source in rng.sample(sources, min(shape.fan_in, len(sources))):
                kind = "inhibitory" if rng.random() < 0.25 else "excitatory"
                synapses.append(f"  synapse {source} -> {target} {kind} weight {rng.randint(1, 3)} "
                                f"delay {rng.randint(0, 2)}")
        sources = stage
    if shape.recurrent:
        for k, layer in enumerate(layers):
            later = layers[k + 1] if k + 1 < len(layers) else []
            for target in layer:
                for pool in (layer, later):
                    if pool:
                        source = rng.choice(pool)
                        kind = "inhibitory" if rng.random() < 0.5 else "excitatory"
                        synapses.append(f"  synapse {source} -> {target} {kind} weight {rng.randint(1, 2)} "
                                        f"delay {rng.randint(1, 2)}")
    circuit = ["# Generated by benchmarks/generate.py; the numbers of the synthetic circuit.", "",
               "circuit {", *thresholds, "", *synapses, "}", ""]
    columns = [n for layer in layers for n in layer[:6]] + list(OUTPUTS)
    return spec, circuit, columns


def _synth_block(shape: Shape) -> list[str]:
    lines = ["synth {", "  thresholds 1..3", "  weights 1..3", "  delays 0..2", "  allow bearing, range -> layer0"]
    lines += [f"  allow layer{k} -> layer{k + 1}" for k in range(shape.layers - 1)]
    if shape.recurrent:
        lines += [f"  allow layer{k} -> layer{k} delay 1..2" for k in range(shape.layers)]
        lines += [f"  allow layer{k + 1} -> layer{k} delay 1..2" for k in range(shape.layers - 1)]
    lines += [f"  allow layer{shape.layers - 1} -> outputs", f'  output "{CIRCUIT_PATH}"', "}", ""]
    return lines


def vehicle_files(shape: Shape) -> dict[str, str]:
    """The spec directory for ``shape``: relative path -> text (the spec and its two model files)."""
    problems = shape.problems()
    if problems:
        raise ValueError(f"{shape.label()}: " + "; ".join(problems))
    layers = _layers(shape)
    spec, circuit, columns = _structure(shape, layers)
    files = {SPEC_NAME: "\n".join(spec), STIMULUS_PATH: stimulus_text(shape), CIRCUIT_PATH: "\n".join(circuit)}
    # the published table: what the circuit computes (the interpreter), a few cells perturbed
    from verifier.lang.loader import load_spec
    from verifier.concrete.semantics import compile_circuit, run_circuit
    from verifier.concrete.stimulus import scenario_inputs

    with tempfile.TemporaryDirectory() as tmp:
        vehicle = load_spec(write_files(Path(tmp), files))
    assert vehicle.stimulus is not None
    compiled = compile_circuit(vehicle.circuit)
    rng = random.Random(f"{shape.seed}/table")
    rows = []
    for s in vehicle.scenarios:
        final = run_circuit(compiled, scenario_inputs(vehicle.stimulus, vehicle.circuit, s.motion), shape.window).final
        cells = [final[c] for c in columns]
        if not shape.exact and rng.random() < 0.5:
            cells[rng.randrange(len(cells))] += 1
        rows.append(f"  row {s.id}: " + " ".join(str(v) if v else "." for v in cells) + f" | {sum(cells)}")
    table = ['table T "synthetic published final potentials" {', "  columns " + " ".join(columns),
             '  aggregate S "sum of the row" = sum(all)', *rows, "}", ""]
    files[SPEC_NAME] += "\n".join(table) + "\n" + "\n".join(_synth_block(shape))
    return files


def write_files(directory: Path, files: dict[str, str]) -> Path:
    """Write ``files`` below ``directory``; returns the spec's path."""
    for relative, text in files.items():
        path = directory / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, "utf-8")
    return directory / SPEC_NAME


def generate(directory: Path, shape: Shape) -> Path:
    """Write the spec directory for ``shape`` below ``directory``; returns the spec's path."""
    return write_files(directory, vehicle_files(shape))


def single_file_spec(shape: Shape) -> str:
    """The same vehicle as one self-contained spec text (the model files inlined, imports dropped)."""
    files = vehicle_files(shape)
    spec = "\n".join(line for line in files[SPEC_NAME].split("\n") if not line.startswith("import "))
    circuit = "\n".join(line for line in files[CIRCUIT_PATH].split("\n") if not line.startswith("#"))
    return spec + "\n" + files[STIMULUS_PATH] + "\n" + circuit


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out", help="directory to write the spec and models/ into")
    parser.add_argument("--neurons", type=int, default=100)
    parser.add_argument("--window", type=int, default=4)
    parser.add_argument("--sectors", type=int, default=3)
    parser.add_argument("--levels", type=int, help="proximity levels (default 3, fewer when 3 ** sectors > 4096)")
    parser.add_argument("--recurrent", action="store_true", help="add synapses within and back to each layer")
    parser.add_argument("--layers", type=int, default=4)
    parser.add_argument("--fan-in", type=int, default=3)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--exact", action="store_true", help="publish the table exactly as computed (synth finds it)")
    args = parser.parse_args()
    shape = Shape(args.neurons, args.window, args.sectors, args.levels or default_levels(args.sectors),
                  args.recurrent, args.seed, args.layers, args.fan_in, args.exact)
    try:
        spec = generate(Path(args.out), shape)
    except ValueError as error:
        print(f"generate.py: error: {error}", file=sys.stderr)
        return 2
    print(spec)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
