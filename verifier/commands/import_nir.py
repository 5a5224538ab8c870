"""``bvverify import-nir FILE [-o OUT]``: a NIR graph of the supported node kinds as a ``.bvm`` circuit file."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from verifier.commands.common import EXIT_OK, UsageError

if TYPE_CHECKING:
    from verifier.commands.common import Subparsers

__all__ = ["add_import_nir_parser", "run_import_nir"]

IMPORT_NIR_DESCRIPTION = """\
Read a NIR graph (nir.read: a .nir file as bvverify export --nir or a NIR toolchain writes it) and
write the circuit it holds as a .bvm model file: every sensor, neuron (partition, threshold, carry),
synapse, the outputs and the readout, in one circuit block that a spec imports in place of its own.
Supported nodes: Input (one: the sensors), Output (one: the output neurons), IF (r = 1, v_reset = 0,
integer thresholds), Linear and Affine with zero bias (integer weights: one synapse per nonzero entry)
and Delay (integer steps), populations of any size.  A graph bvverify wrote comes back as the same
circuit (ids, kinds, partitions and orders from its metadata); for any other graph the names are
derived from the node names, and the header says so.  The mapping: spec/SEMANTICS.md, *NIR*.
"""
IMPORT_NIR_EPILOG = """\
exit codes:
  0  the circuit is written
  2  the file is no NIR graph of the supported kinds (the message names the node and why), OUT cannot
     be written, or nir is not installed (pip install 'bvverify[nir]')
  4  internal error: a bug in bvverify (bvverify --debug ... shows the traceback)
"""


def add_import_nir_parser(subparsers: Subparsers) -> argparse.ArgumentParser:
    """Add the ``import-nir`` command to ``subparsers``."""
    command: argparse.ArgumentParser = subparsers.add_parser(
        "import-nir", help="write the circuit of a NIR graph as a .bvm model file", description=IMPORT_NIR_DESCRIPTION,
        epilog=IMPORT_NIR_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    command.add_argument("file", metavar="FILE", help="the NIR graph (.nir, HDF5)")
    command.add_argument("-o", "--output", metavar="OUT",
                         help="the .bvm file to write (replaced); default: standard output")
    return command


def run_import_nir(args: argparse.Namespace, out: TextIO) -> int:
    """Read the graph, write the circuit text.  Exit 0, or 2 for a graph that is no circuit."""
    from verifier.lang.files import display_path, write_atomically

    try:
        from verifier.nir.bvm import circuit_text
        from verifier.nir.graph import NirError, graph_circuit, read_graph
    except ImportError as error:
        raise UsageError(f"bvverify import-nir: error: needs the nir package ({error}); "
                         "install it with: pip install 'bvverify[nir]'") from None
    shown = display_path(Path(args.file))
    try:
        converted = graph_circuit(read_graph(args.file))
    except NirError as error:
        raise UsageError(f"bvverify import-nir: error: {shown}: {error}") from None
    except OSError as error:
        raise UsageError(f"bvverify import-nir: error: cannot read {shown}: {error.strerror or error}") from None
    except ValueError:  # a NUL byte in the path
        raise UsageError(f"bvverify import-nir: error: cannot read {shown!r}: the path contains a NUL byte") from None
    pairs = [(s.source, s.target) for s in converted.circuit.synapses]
    repeated = next((pair for k, pair in enumerate(pairs) if pair in pairs[:k]), None)
    if repeated is not None:
        raise UsageError(f"bvverify import-nir: error: {shown}: two synapses connect {repeated[0]} to {repeated[1]}; "
                         "a .bvm circuit has at most one synapse per ordered pair (add their weights, if their delays agree)")
    header = [f"Imported by `bvverify import-nir {shown}` (spec/SEMANTICS.md, *NIR*); regenerate instead of editing.",
              *(f"note: {w}" for w in converted.warnings)]
    text = circuit_text(converted.circuit, header)
    if args.output is None:
        out.write(text)
        return EXIT_OK
    try:
        write_atomically(Path(args.output), text)
    except OSError as error:
        raise UsageError(f"bvverify import-nir: error: cannot write {args.output}: {error.strerror or error}") from None
    circuit = converted.circuit
    out.write(f"wrote {display_path(Path(args.output))}: {len(circuit.sensors)} sensors, {len(circuit.neurons)} neurons, "
              f"{len(circuit.synapses)} synapses, outputs {', '.join(circuit.outputs)}\n")
    for warning in converted.warnings:
        out.write(f"note: {warning}\n")
    return EXIT_OK
