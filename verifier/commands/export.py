"""``bvverify export --smt2 DIR SPEC``: every solver query of a spec as a self-contained SMT-LIB2 file;
``bvverify export SPEC --nir FILE``: the spec's circuit as a NIR graph (spec/SEMANTICS.md, *NIR*)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from verifier.commands.common import EXIT_OK, UsageError, add_models_option, positive_seconds
from verifier.results import KIND_ORDER, SOLVER_KINDS

if TYPE_CHECKING:
    from verifier.commands.common import Subparsers

__all__ = ["add_export_parser", "run_export"]

DESCRIPTION = """\
--smt2 DIR: ask z3 every query `bvverify check` asks for the solver obligations (table, action, perception,
situation, determinism, realizability, coverage) and write each as DIR/<obligation>.qNNN.smt2:
one self-contained SMT-LIB2 script (QF_LIA, z3's answer as :status, (check-sat)), the obligation
id with '/' as '.'.  DIR/index.json maps every file to its obligation, query number and z3's
answer (sat, unsat, or unknown at the time limit), and lists every obligation with its verdict.
DIR is replaced whole; files in it other than *.smt2 and index.json are kept.  Any SMT-LIB2
solver can re-check the answers (check --confirm does so with yices above the enumeration limit).

--nir FILE: write the spec's circuit as a NIR graph (Neuromorphic Intermediate Representation, HDF5,
read by nir.read and the NIR toolchains: snnTorch, Norse, Lava, Rockpool, Sinabs, Spyx, ...): one
Input (the sensors), one IF node per neuron, a Linear (and a Delay, for a delay of 1 step or more)
per synapse, one Output (the output neurons).  What NIR cannot express -- the floor at 0, integer
potentials, u >= threshold and the soft reset, the readout of final potentials, carried state -- is
kept in the nodes' metadata and printed as warnings (spec/SEMANTICS.md, *NIR*).  Needs the nir
package (pip install 'bvverify[nir]').  bvverify import-nir reads the file back.
"""
EXPORT_EPILOG = """\
exit codes:
  0  the files are written (whatever z3 answered: an export is not a verdict)
  2  the spec or the command line is wrong, or DIR cannot be written
  4  internal error: a bug in bvverify (bvverify --debug ... shows the traceback)
"""


def add_export_parser(subparsers: Subparsers) -> argparse.ArgumentParser:
    """Add the ``export`` command to ``subparsers``."""
    export: argparse.ArgumentParser = subparsers.add_parser(
        "export", help="write every solver query of a spec as an SMT-LIB2 file, or its circuit as a NIR graph",
        description=DESCRIPTION, epilog=EXPORT_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    target = export.add_mutually_exclusive_group(required=True)
    target.add_argument("--smt2", metavar="DIR",
                        help="the directory to write the .smt2 files and index.json to (replaced whole)")
    target.add_argument("--nir", metavar="FILE", help="the file to write the circuit's NIR graph to (HDF5, replaced)")
    export.add_argument("spec")
    export.add_argument("--timeout", type=positive_seconds, default=None, metavar="SECONDS",
                        help="z3's time limit per query (default 10), as for check; a limit reached is recorded as unknown")
    export.add_argument("--only", action="append", metavar="KIND", choices=[k for k in KIND_ORDER if k in SOLVER_KINDS],
                        help="export only the queries of obligations of this kind (repeatable)")
    add_models_option(export)
    return export


def _ours(name: str) -> bool:
    return name.endswith(".smt2") or name == "index.json"


def run_export(args: argparse.Namespace, out: TextIO) -> int:
    """Write the queries (or the NIR graph); say what was written.  Exit 0 (an export is not a verdict)."""
    if args.nir is not None:
        return _export_nir(args, out)
    from verifier.obligations.confirm import capture_queries, smt2_files
    from verifier.lang.files import check_output_directory, display_path, replaced_directory, write_atomically
    from verifier.lang.loader import load_spec

    vehicle = load_spec(args.spec, models=args.models)
    directory = Path(args.smt2)
    try:  # refused now, not after solving (README, "Where outputs go")
        check_output_directory(directory, keep=lambda name: not _ours(name))
    except OSError as error:
        raise UsageError(f"bvverify export: error: cannot write {args.smt2}: {error.strerror or error}") from None
    timeout = 10.0 if args.timeout is None else args.timeout
    captured = capture_queries(vehicle, timeout, frozenset(args.only) if args.only else None)
    files = smt2_files(vehicle, captured, timeout)
    try:
        with replaced_directory(directory, keep=lambda name: not _ours(name)) as staging:
            for name, text in files.items():
                write_atomically(staging / name, text)
    except OSError as error:
        raise UsageError(f"bvverify export: error: cannot write {args.smt2}: {error.strerror or error}") from None
    answers = [q.z3 for c in captured for q in c.queries]
    counts = ", ".join(f"{answers.count(word)} {word}" for word in ("sat", "unsat", "unknown") if word in answers)
    out.write(f"wrote {len(answers)} SMT-LIB2 queries of {len(captured)} obligations to "
              f"{display_path(directory)}{'/' if not str(args.smt2).endswith('/') else ''} "
              f"(z3: {counts or 'no queries'}; index.json maps each file to its obligation)\n")
    return EXIT_OK


def _export_nir(args: argparse.Namespace, out: TextIO) -> int:
    from verifier.lang.files import OutputRefused, check_output_file, display_path, write_atomically
    from verifier.lang.loader import load_spec

    if args.only or args.timeout is not None:
        raise UsageError("bvverify export: error: --only and --timeout are options of --smt2, not of --nir")
    try:
        from verifier.nir.graph import circuit_graph, graph_bytes
    except ImportError as error:
        raise UsageError(f"bvverify export: error: --nir needs the nir package ({error}); "
                         "install it with: pip install 'bvverify[nir]'") from None
    vehicle = load_spec(args.spec, models=args.models)
    path = Path(args.nir)
    try:
        check_output_file(path)
    except OutputRefused as error:
        raise UsageError(f"bvverify export: error: {error}") from None
    try:
        converted = circuit_graph(vehicle.circuit)
    except ValueError as error:
        raise UsageError(f"bvverify export: error: {args.spec}: the circuit cannot be exported: {error}") from None
    try:
        write_atomically(path, graph_bytes(converted.graph))
    except OSError as error:
        raise UsageError(f"bvverify export: error: cannot write {args.nir}: {error.strerror or error}") from None
    circuit = vehicle.circuit
    delays = sum(1 for s in circuit.synapses if s.delay)
    out.write(f"wrote {display_path(path)}: NIR graph of {vehicle.name}'s circuit, {len(converted.graph.nodes)} nodes "
              f"(1 Input of {len(circuit.sensors)} sensors, {len(circuit.neurons)} IF, {len(circuit.synapses)} Linear "
              f"synapses, {delays} Delay, {len(circuit.outputs)} readout Linear, 1 Output)\n")
    for warning in converted.warnings:
        out.write(f"warning: {warning}\n")
    return EXIT_OK
