"""``bvverify synth SPEC``: reconstruct the circuit's numbers with z3 and write (or ``--check``) the model file."""

from __future__ import annotations

import argparse
import io
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from verifier import limits
from verifier.commands.common import (EXIT_OK, EXIT_UNKNOWN, EXIT_VIOLATED, UsageError, add_models_option, cannot_read,
                                      cannot_write, not_an_input, positive_seconds, writable_file)
from verifier.errors import Diagnostic, SpecError
from verifier.lang.files import write_atomically

if TYPE_CHECKING:
    from verifier.commands.common import Subparsers
    from verifier.model import Vehicle
    from verifier.synth.circuit import SynthResult

__all__ = ["add_synth_parser", "run_synth"]


def add_synth_parser(subparsers: Subparsers) -> argparse.ArgumentParser:
    """Add the ``synth`` command to ``subparsers``."""
    synth: argparse.ArgumentParser = subparsers.add_parser(
        "synth", help="reconstruct the circuit's numbers from the spec's table with z3")
    synth.add_argument("spec")
    synth.add_argument("-o", "--output", help="where to write the circuit model (default: the synth block's output)")
    synth.add_argument("--check", action="store_true",
                       help="do not write; exit 1 if the file on disk differs from what synthesis gives")
    synth.add_argument("--no-minimise", dest="minimise", action="store_false",
                       help="take the first circuit found instead of the smallest (much faster)")
    synth.add_argument("--alternatives", type=_optima_cap, metavar="N",
                       help="do not write; list every circuit the minimisation could return (up to N optima per "
                            "layer; --timeout bounds the count, the check of each circuit listed comes after) and "
                            "the check verdicts that depend on which one it is (exit 1 if some do)")
    synth.add_argument("--timeout", type=positive_seconds, default=900.0, metavar="SECONDS",
                       help="overall time limit (default 900); reached gives 'unknown', exit 3")
    add_models_option(synth)
    return synth


def _optima_cap(text: str) -> int:
    """An argparse type: ``--alternatives N``, ``N`` in ``2..limits.ALTERNATIVES`` (each optimum of a layer is a
    solver query, and each adds whole circuits)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if not 2 <= value <= limits.ALTERNATIVES:
        raise argparse.ArgumentTypeError(f"{text!r} is not in 2..{limits.ALTERNATIVES}")
    return value


def run_synth(args: argparse.Namespace, real_out: TextIO) -> int:
    """Synthesize; write the circuit file (or compare it with ``--check``); return the exit code."""
    from verifier.lang.loader import load_for_synthesis, synthesis_output_path
    from verifier.synth.circuit import synthesize

    vehicle = load_for_synthesis(args.spec, models=args.models)
    if vehicle.synth is None:
        raise SpecError([Diagnostic(vehicle.span, "the spec has no synth block",
                                    ("add: synth { thresholds 1..3 weights 1..3 delays 0..2 allow ... }",))])
    if vehicle.stimulus is None:
        raise SpecError([Diagnostic(vehicle.span, "synthesis needs a stimulus model")])
    if args.alternatives is not None:
        return _run_alternatives(args, vehicle, real_out)
    target = Path(args.output) if args.output else synthesis_output_path(args.spec, args.models)
    if target is None:
        raise UsageError("bvverify synth: error: the synth block names no output file; pass -o FILE")
    if not args.check:
        writable_file("synth", target)
        not_an_input("synth", [target], vehicle)  # the circuit file it writes is not read
    result = synthesize(vehicle, timeout_s=args.timeout, minimise=args.minimise, progress=_progress)
    # messages are buffered and printed last, so a closed pipe cannot cost the written file
    out = io.StringIO()
    try:
        code = _synth_outcome(args, vehicle, result, target, out)
    finally:  # the result first, also when the file could not be written or read
        real_out.write(out.getvalue())
    return code


def _progress(text: str) -> None:  # plain lines on stderr, so stdout keeps only the result
    import sys

    sys.stderr.write(f"synth: {text}\n")
    sys.stderr.flush()


def _run_alternatives(args: argparse.Namespace, vehicle: Vehicle, real_out: TextIO) -> int:
    """``--alternatives N``: the reconstructions, whether the committed circuit is one, and the verdicts that
    depend on the choice.  Exit 1 if some verdict does, or if no circuit exists; 3 if none does but the count
    is not exact (or found no circuit); else 0."""
    from verifier.lang.loader import display_path, load_files, load_for_synthesis, load_spec, synthesis_output_path
    from verifier.synth.alternatives import alternatives, spread

    if args.check or args.output or not args.minimise:
        raise UsageError("bvverify synth: error: --alternatives writes nothing and lists the minimal circuits; "
                         "it does not go with --check, -o or --no-minimise")
    if vehicle.synth is not None and "intent" in vehicle.synth.requires:
        raise UsageError("bvverify synth: error: --alternatives does not go with `require intent` (synthesis "
                         "in rounds)")
    vehicle = load_for_synthesis(args.spec, simulations=True, models=args.models)  # every obligation of check, closed loop included
    committed_file = synthesis_output_path(args.spec, args.models)
    committed, unreadable = None, ""
    if committed_file is not None and committed_file.is_file():
        try:
            if display_path(committed_file) not in (f.file for f in load_files(args.spec, models=args.models)):
                unreadable = "the spec does not import it"
            else:
                committed = load_spec(args.spec, models=args.models).circuit
        except SpecError as error:
            first = error.diagnostics[0] if error.diagnostics else None
            detail = f"{first.span}: {first.message}" if first is not None and first.span else str(error)
            unreadable = f"it could not be loaded ({detail})"
    found = alternatives(vehicle, committed, args.alternatives, args.timeout, _progress)
    out = io.StringIO()
    if found.no_circuit:
        out.write(f"alternatives: no circuit within the template reproduces the table ({found.reason}); "
                  "bvverify synth without --alternatives gives the conflicting cells\n")
        real_out.write(out.getvalue())
        return EXIT_VIOLATED
    n = len(found.reconstructions)
    out.write(f"alternatives: {n} minimal reconstruction{'' if n == 1 else 's'} in {found.seconds:.1f} s"
              f"{' (every optimum of every layer counted)' if found.exact else f' (not all: {found.reason})'}\n")
    for count in found.counts:
        after = f" after {count.after}" if count.after else ""
        costs = (f" ({count.costs[0]} synapse{'' if count.costs[0] == 1 else 's'}, weight {count.costs[1]})"
                 if len(count.costs) == 2 else "")
        if count.backs_up:
            out.write(f"  layer {count.stage} ({', '.join(count.neurons)}){after}: no solution (synth backs up)\n")
            continue
        out.write(f"  layer {count.stage} ({', '.join(count.neurons)}){after}: "
                  f"{'' if count.exact else '>= '}{count.optima} optim{'um' if count.optima == 1 else 'a'}{costs}\n")
    where = display_path(committed_file) if committed_file is not None else "the circuit file"
    if unreadable:
        out.write(f"  the committed circuit file {where} is not compared: {unreadable}\n")
    elif committed is None:
        out.write("  no committed circuit file to compare\n")
    else:
        marked = [r.name for r in found.reconstructions if r.committed]
        out.write(f"  the committed circuit ({where}) is "
                  + (f"reconstruction {', '.join(marked)}\n" if marked
                     else "not among them\n" if found.exact else "not among those found\n"))
    if not found.reconstructions:
        out.write("unknown: no circuit was listed, so no verdict was compared\n")
        real_out.write(out.getvalue())
        return EXIT_UNKNOWN
    _progress(f"checking each of the {n} reconstructions")
    rows = spread(vehicle, found.reconstructions)
    varying = [row for row in rows if not row.same]
    out.write(f"check on each: {len(rows) - len(varying)} of {len(rows)} obligations have the same verdict on all "
              f"{n}\n")
    names = [r.name for r in found.reconstructions]
    for row in varying:
        groups: dict[str, list[str]] = {}
        for name, verdict in zip(names, row.verdicts):
            groups.setdefault(verdict, []).append(name)
        out.write(f"  {row.obligation}: " + "; ".join(f"{verdict} on {', '.join(group)}" for verdict, group in groups.items())
                  + "\n")
    if varying:
        out.write("these verdicts are findings about the reconstruction, not about the spec alone\n")
    elif found.exact:
        out.write("every verdict is the same on every circuit the minimisation can return\n")
    else:
        out.write("unknown: no verdict differs among these, but not every optimum was counted\n")
    real_out.write(out.getvalue())
    return EXIT_VIOLATED if varying else EXIT_OK if found.exact else EXIT_UNKNOWN


def _synth_outcome(args: argparse.Namespace, vehicle: Vehicle, result: SynthResult, target: Path, out: TextIO) -> int:
    from verifier.lang.loader import display_path
    from verifier.synth.circuit import SynthStatus, Unmet, render_circuit_file

    rounds = f", {result.rounds} intent round{'' if result.rounds == 1 else 's'}" if result.rounds else ""
    out.write(f"synthesis: {result.status} in {result.seconds:.1f} s ({result.queries} solver queries, "
              f"{result.retries} retries{rounds})\n")
    if result.status is SynthStatus.UNSAT:
        if result.unmet is Unmet.INTENT:
            if not result.windows and not result.conflicts:
                out.write(f"{result.reason}\n")
                return EXIT_VIOLATED
            out.write(f"{result.reason}; conflicting windows and cells (an unsat core):\n")
            for w in result.windows:
                out.write(f"  {w.what}: {w.window} -> {w.action}\n")
        elif result.unmet is Unmet.PERCEPTION:
            out.write(f"{result.reason}; conflicting cells (the row's outputs):\n")
        else:
            out.write("no circuit within the template's limits reproduces the table; conflicting cells "
                      "(an unsat core):\n")
        for c in result.conflicts:
            out.write(f"  {c.scenario}/{c.neuron} = {c.value}" + (f"  at {c.span}" if c.span else "") + "\n")
        return EXIT_VIOLATED
    if result.status is not SynthStatus.SAT or result.circuit is None:
        out.write(f"unknown: {result.reason}\n")
        return EXIT_UNKNOWN
    command = f"bvverify synth {args.spec}" + ("" if args.minimise else " --no-minimise")
    text = render_circuit_file(vehicle, result, command, minimised=args.minimise)
    summary = f"{len(result.circuit.synapses)} synapses; every published neuron cell reproduced"
    if vehicle.synth is not None and "perception" in vehicle.synth.requires:
        summary += "; every clearly classified window gives its scenario's intended action"
    if vehicle.synth is not None and "situations" in vehicle.synth.requires:
        summary += "; every situation's window gives its intended action"
    if vehicle.synth is not None and "intent" in vehicle.synth.requires:
        summary += (f"; every window of every intent gives its action (intent obligations proved, "
                    f"{result.intent_windows} intent window{'' if result.intent_windows == 1 else 's'} added)")
    summary += "\n"
    if args.check:
        out.write(summary)
        try:
            current = target.read_bytes() if target.exists() else None  # bytes: the file need not be UTF-8
        except OSError as error:
            raise cannot_read("synth", target, error) from None
        if current != text.encode("utf-8"):
            out.write(f"{display_path(target)} differs from what synthesis gives\n")
            return EXIT_VIOLATED
        out.write(f"{display_path(target)} is up to date\n")
        return EXIT_OK
    out.write(summary)
    try:
        write_atomically(target, text)
    except OSError as error:
        raise cannot_write("synth", target, error) from None
    out.write(f"wrote {display_path(target)}\n")
    return EXIT_OK
