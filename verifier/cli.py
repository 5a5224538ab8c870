"""The ``bvverify`` command line.  Only this module prints or decides exit codes.

Exit codes: 0 all obligations proved; 1 some obligation violated (or synthesis
found no circuit); 2 the spec or the command line is wrong; 3 nothing violated
but something unknown (a solver limit was reached); 4 an internal error (a bug in
bvverify: a short message, the traceback only under ``--debug``; ``check --confirm``: the two
engines disagree).
"""

from __future__ import annotations

import argparse
import io
import math
import os
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

from verifier import __version__, limits
from verifier.errors import BvverifyError, Diagnostic, SpecError, render_error
from verifier.files import write_atomically
from verifier.results import KIND_ORDER

EXIT_OK, EXIT_VIOLATED, EXIT_USAGE, EXIT_UNKNOWN, EXIT_INTERNAL = 0, 1, 2, 3, 4
REPORT_TO = "the bvverify issue tracker (bvverify's repository)"

EPILOG = """\
exit codes:
  0  every obligation proved
  1  some obligation violated (synth: no circuit exists within the limits)
  2  the spec or the command line is wrong (errors as file:line:col: error: ...)
  3  nothing violated, but some obligation is unknown (a solver limit was reached, or a
     simulated motion never exercised a behaviour claim)
  4  internal error: a bug in bvverify, never a verdict (bvverify --debug ... shows the traceback;
     check --confirm: the two engines disagree on a verdict)

--json prints one document: {"spec", "vehicle", "summary": {"proved", "violated", "unknown"},
"exit_code", "obligations": [{"id", "kind", "subject", "status", "message", "counterexample",
"location", "requirements", "details"}], "provenance": {"tool", "version", "z3", "spec": {"path",
"sha256"}, "models": [{"path", "role", "sha256"}]}}.  The provenance has no date: the same inputs
give the same bytes.  With --confirm each obligation also has "confirmed" (true: re-derived by
enumeration; false: not confirmed, or the engines disagree; null: not a solver verdict) and
"confirmation" (why), and the document a "confirmation" summary.
"""


class UsageError(BvverifyError):
    """The command line is wrong; the message says how."""


class EngineDisagreement(BvverifyError):
    """``check --confirm``: z3 and the enumeration engine reached different verdicts (a bug in bvverify)."""


def positive_seconds(text: str) -> float:
    """An argparse type: a finite, positive number of seconds (rejects nan, inf, 0, negatives)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive number of seconds")
    if value > limits.TIMEOUT_S:
        raise argparse.ArgumentTypeError(f"{text!r} is more than the limit of {limits.TIMEOUT_S:g} seconds")
    return value


class _Print(Exception):
    """Raised by ``--version``: text for standard output, then exit 0 (so tests capture it through ``out``)."""


class _Version(argparse.Action):
    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS, **kwargs: Any) -> None:
        super().__init__(option_strings, dest=dest, nargs=0, default=argparse.SUPPRESS,
                         help="print bvverify's version and the z3 version it uses, and exit")

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:
        from verifier.provenance import tool_version, z3_version

        raise _Print(f"bvverify {tool_version()} (z3 {z3_version()})\n")


def existing_directory(text: str) -> str:
    """An argparse type: a directory that exists (``--models DIR``)."""
    if not Path(text).is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is not a directory")
    return text


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(f"{self.prog}: error: {message}")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="bvverify", description="Formal verification of Braitenberg vehicles driven by "
                     "spiking neural networks.", epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--debug", action="store_true",
                        help="on an internal error (exit 4), print the Python traceback")
    parser.add_argument("--version", action=_Version)
    # not required: a bare `bvverify` prints the usage (exit 2) instead of an argparse error
    sub = parser.add_subparsers(dest="command", required=False, parser_class=_Parser, metavar="COMMAND")

    init = sub.add_parser("init", help="write a new vehicle project NAME/ that `check` accepts as written",
                          description="Write NAME/<name>.spec and NAME/models/ (stimulus model, circuit numbers, "
                                      "simulation body, one mate motion): the smallest vehicle for which every "
                                      "obligation holds. Then: bvverify check NAME/<name>.spec")
    init.add_argument("name", help="the vehicle's name (a letter, then letters, digits or _); also the directory")

    check = sub.add_parser("check", help="prove (or refute) every obligation of a spec", epilog=EPILOG,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    check.add_argument("spec")
    check.add_argument("--json", action="store_true", help="print one JSON document instead of text")
    check.add_argument("-v", "--verbose", action="store_true", help="show every counterexample step by step")
    check.add_argument("--timeout", type=positive_seconds, default=10.0, metavar="SECONDS",
                       help="time limit per solver query (default 10); a limit reached gives 'unknown'")
    check.add_argument("--junit", metavar="FILE", help="also write the results as JUnit XML (one testcase per obligation)")
    check.add_argument("--sarif", metavar="FILE", help="also write the results as SARIF 2.1.0, located at the spec lines")
    check.add_argument("--engine", choices=("auto", "smt", "enumerate"), default="smt",
                       help="what decides the solver obligations: smt (z3, the default), enumerate (every window, "
                       "numpy; unknown above its limits) or auto (enumeration where it is cheaper)")
    check.add_argument("--confirm", action="store_true",
                       help="re-derive every z3 verdict by enumeration and compare; a disagreement is an internal "
                       "error (exit 4); says which verdicts it could not confirm and why")
    check.add_argument("--only", action="append", metavar="KIND",
                       choices=list(KIND_ORDER),
                       help="check only obligations of this kind (repeatable)")

    trace = sub.add_parser("trace", help="impact analysis: what an item depends on and what depends on it")
    trace.add_argument("spec")
    trace.add_argument("item", help="an id (neuron 5, output A, requirement FOLLOW, case '(L-,R+)', ...)")

    synth = sub.add_parser("synth", help="reconstruct the circuit's numbers from the spec's table with z3")
    synth.add_argument("spec")
    synth.add_argument("-o", "--output", help="where to write the circuit model (default: the synth block's output)")
    synth.add_argument("--check", action="store_true",
                       help="do not write; exit 1 if the file on disk differs from what synthesis gives")
    synth.add_argument("--no-minimise", dest="minimise", action="store_false",
                       help="take the first circuit found instead of the smallest (much faster)")
    synth.add_argument("--timeout", type=positive_seconds, default=300.0, metavar="SECONDS",
                       help="overall time limit (default 300); reached gives 'unknown', exit 3")
    from verifier.fuzz.cli import add_fuzz_parser
    from verifier.report.cli import add_report_parser
    from verifier.sim.cli import add_sim_parser

    add_sim_parser(sub)
    add_fuzz_parser(sub)
    add_report_parser(sub)
    for name in ("check", "trace", "synth", "sim", "fuzz", "report"):
        sub.choices[name].add_argument(
            "--models", metavar="DIR", type=existing_directory,
            help="resolve the spec's models/... paths against DIR (default: the nearest models/ directory "
                 "in the spec's directory or above it)")
    return parser


def _models(args: argparse.Namespace) -> Any:
    """The ``--models DIR`` search rule for the duration of one command."""
    from verifier.loader import models_directory

    return models_directory(getattr(args, "models", None))


def _init(args: argparse.Namespace, out: TextIO) -> int:
    from verifier.loader import display_path
    from verifier.scaffold import check_name, skeleton_files, write_skeleton

    problem = check_name(args.name)
    if problem is not None:
        raise UsageError(f"bvverify init: error: {problem}")
    target = Path(args.name)
    if target.exists() and (not target.is_dir() or any(target.iterdir())):
        raise UsageError(f"bvverify init: error: {display_path(target)} exists and is not an empty directory")
    try:
        write_skeleton(target, args.name)
    except OSError as error:
        raise UsageError(f"bvverify init: error: cannot write {display_path(target)}: {error.strerror or error}") from None
    spec = target / next(iter(skeleton_files(args.name)))
    out.write(f"wrote {display_path(target)}/ ({len(skeleton_files(args.name))} files)\n"
              f"next: bvverify check {display_path(spec)}\n")
    return EXIT_OK


def _check(args: argparse.Namespace, out: TextIO) -> int:
    from verifier.check import run_checks
    from verifier.loader import load_spec

    if args.confirm and args.engine != "smt":
        raise UsageError("bvverify check: error: --confirm re-derives z3's verdicts by enumeration; "
                         "it needs --engine smt (the default)")
    vehicle = load_spec(args.spec)
    report = run_checks(vehicle, timeout_s=args.timeout, kinds=frozenset(args.only) if args.only else None,
                        engine=args.engine)
    code, confirmation = report.exit_code, None
    if args.confirm:
        from verifier.confirm import confirm_report

        confirmation = confirm_report(vehicle, report)
        code = EXIT_INTERNAL if confirmation.disagreements else code
    if args.junit or args.sarif:
        from verifier.report.ci import write_junit, write_sarif

        try:
            if args.junit:
                write_junit(report, Path(args.junit))
            if args.sarif:
                write_sarif(report, vehicle, Path(args.sarif))
        except OSError as error:
            raise UsageError(f"bvverify check: error: cannot write {error.filename}: {error.strerror}") from None
    if report.warnings:
        from verifier.errors import render_diagnostic

        for warning in report.warnings:
            sys.stderr.write(render_diagnostic(warning, {}) + "\n")
    if args.json:
        from verifier.report_json import dumps, report_json

        document = report_json(report)
        if confirmation is not None:
            from verifier.confirm import confirmation_json

            document = confirmation_json(document, confirmation, code)
        out.write(dumps(document))
    else:
        from verifier.render_text import render_report

        out.write(render_report(report, verbose=args.verbose))
        if confirmation is not None:
            from verifier.confirm import render_confirmation

            out.write(render_confirmation(confirmation, verbose=args.verbose))
    if confirmation is not None and confirmation.disagreements:
        raise EngineDisagreement("; ".join(f"{c.id}: {c.note}" for c in confirmation.disagreements))
    return code


def _trace(args: argparse.Namespace, out: TextIO) -> int:
    from verifier.loader import load_spec
    from verifier.trace import find_item, impact, split

    vehicle = load_spec(args.spec)
    keys = find_item(vehicle, args.item)
    if not keys:
        raise UsageError(f"bvverify trace: error: {args.spec} has no item {args.item!r}")
    for key in keys:
        kind, name = split(key)
        result = impact(vehicle, key)
        out.write(f"{kind} {name}\n")
        for title, groups in (("depends on", result.depends_on),
                              ("what depends on it (affected if it changes)", result.dependents)):
            out.write(f"  {title}:\n")
            for group, names in groups.items():
                out.write(f"    {group}s: {', '.join(names)}\n")
            if not groups:
                out.write("    nothing\n")
    return EXIT_OK


def _synth(args: argparse.Namespace, real_out: TextIO) -> int:
    from verifier.loader import load_for_synthesis, synthesis_output_path
    from verifier.synth import synthesize

    vehicle = load_for_synthesis(args.spec)
    if vehicle.synth is None:
        raise SpecError([Diagnostic(vehicle.span, "the spec has no synth block",
                                    ("add: synth { thresholds 1..3 weights 1..3 delays 0..2 allow ... }",))])
    if vehicle.stimulus is None:
        raise SpecError([Diagnostic(vehicle.span, "synthesis needs a stimulus model")])
    target = Path(args.output) if args.output else synthesis_output_path(args.spec)
    if target is None:
        raise UsageError("bvverify synth: error: the synth block names no output file; pass -o FILE")
    result = synthesize(vehicle, timeout_s=args.timeout, minimise=args.minimise)
    # messages are buffered and printed last, so a closed pipe cannot cost the written file
    out = io.StringIO()
    code = _synth_outcome(args, vehicle, result, target, out)
    real_out.write(out.getvalue())
    return code


def _synth_outcome(args: argparse.Namespace, vehicle: Any, result: Any, target: Path, out: TextIO) -> int:
    from verifier.loader import display_path
    from verifier.synth import render_circuit_file

    out.write(f"synthesis: {result.status} in {result.seconds:.1f} s ({result.queries} solver queries, "
              f"{result.retries} retries)\n")
    if result.status == "unsat":
        if result.reason.startswith("require perception"):
            out.write(f"{result.reason}; conflicting cells (the row's outputs):\n")
        else:
            out.write("no circuit within the template's limits reproduces the table; conflicting cells "
                      "(an unsat core):\n")
        for c in result.conflicts:
            out.write(f"  {c.scenario}/{c.neuron} = {c.value}" + (f"  at {c.span}" if c.span else "") + "\n")
        return EXIT_VIOLATED
    if result.status != "sat" or result.circuit is None:
        out.write(f"unknown: {result.reason}\n")
        return EXIT_UNKNOWN
    command = f"bvverify synth {args.spec}" + ("" if args.minimise else " --no-minimise")
    text = render_circuit_file(vehicle, result, command, minimised=args.minimise)
    summary = f"{len(result.circuit.synapses)} synapses; every published neuron cell reproduced"
    if vehicle.synth is not None and "perception" in vehicle.synth.requires:
        summary += "; every clearly classified window gives its scenario's intended action"
    if vehicle.synth is not None and "situations" in vehicle.synth.requires:
        summary += "; every situation's window gives its intended action"
    summary += "\n"
    if args.check:
        current = target.read_bytes() if target.is_file() else None  # bytes: the file need not be UTF-8
        out.write(summary)
        if current != text.encode("utf-8"):
            out.write(f"{display_path(target)} differs from what synthesis gives\n")
            return EXIT_VIOLATED
        out.write(f"{display_path(target)} is up to date\n")
        return EXIT_OK
    write_atomically(target, text)
    out.write(summary)
    out.write(f"wrote {display_path(target)}\n")
    return EXIT_OK


def _report(args: argparse.Namespace, out: TextIO) -> int:
    from verifier.report.cli import run_report

    return run_report(args, out)


def _sim(args: argparse.Namespace, out: TextIO) -> int:
    from verifier.sim.cli import run_sim

    return run_sim(args, out)


def _fuzz(args: argparse.Namespace, out: TextIO) -> int:
    from verifier.fuzz.cli import run_fuzz

    return run_fuzz(args, out)


def main(argv: Sequence[str] | None = None, out: TextIO | None = None, err: TextIO | None = None) -> int:
    """Run one command; return its exit code (tests call this directly).

    Nothing escapes: a user's mistake is exit 2, any other exception an internal error, exit 4
    (:func:`_internal_error`), with the traceback only when ``--debug`` is given.
    """
    arguments = list(argv) if argv is not None else sys.argv[1:]
    debug = "--debug" in arguments  # a global flag, honoured anywhere, even when the rest is wrong
    arguments = [a for a in arguments if a != "--debug"]
    err = err or sys.stderr
    try:
        return _run(arguments, out or sys.stdout, err)
    except Exception as error:  # the last resort: never a traceback unless asked for
        return _internal_error(error, err, debug)


def _run(arguments: list[str], out: TextIO, err: TextIO) -> int:
    try:
        parser = _parser()
        args = parser.parse_args(arguments)
        if args.command is None:
            err.write(parser.format_help())
            return EXIT_USAGE
        handler = {"check": _check, "trace": _trace, "synth": _synth, "sim": _sim, "report": _report,
                   "fuzz": _fuzz, "init": _init}[args.command]
        with _models(args):
            return handler(args, out)
    except _Print as text:
        out.write(str(text))
        return EXIT_OK
    except SpecError as error:
        err.write(render_error(error) + "\n")
        return EXIT_USAGE
    except UsageError as error:
        err.write(f"{error}\n")
        return EXIT_USAGE
    except EngineDisagreement as error:
        err.write(f"bvverify: internal error: the two engines disagree on {error}\n"
                  "this is a bug in bvverify, not in the spec; please report it with the spec\n")
        return EXIT_INTERNAL
    except SystemExit as exit_:  # --help
        return int(exit_.code or 0) if isinstance(exit_.code, int) else EXIT_USAGE
    except BrokenPipeError:
        return EXIT_OK
    except KeyboardInterrupt:
        err.write("bvverify: interrupted\n")
        return 130
    except OSError as error:  # the environment, not bvverify: a file or stream that cannot be used
        where = f"{error.filename}" if error.filename else "standard output"
        err.write(f"bvverify: error: cannot write {where}: {error.strerror or error}\n")
        return EXIT_USAGE


def _internal_error(error: BaseException, err: TextIO, debug: bool) -> int:
    """Report a bug in bvverify: one short message, the traceback only under ``--debug``; exit 4."""
    message = (f"bvverify: internal error: {type(error).__name__}: {error}\n"
               f"  this is a bug in bvverify {__version__}, not in your input; please report it to {REPORT_TO}\n"
               f"  with the command line and the input files"
               + ("" if debug else " (bvverify --debug ... adds the traceback)") + "\n")
    try:
        if debug:
            err.write("".join(traceback.format_exception(error)))
        err.write(message)
    except Exception:  # noqa: S110 -- stderr itself is unusable; the exit code still says it
        pass
    return EXIT_INTERNAL


def entry() -> None:
    """The console script: run :func:`main` on the real streams and exit with its code."""
    if sys.stdout is None or sys.stderr is None:  # started with a closed stream
        _reopen_closed_streams()
    code = main()
    try:
        sys.stdout.flush()
    except BrokenPipeError:  # the reader went away: say nothing more at exit
        _silence_stdout()
    except (OSError, ValueError) as error:
        _silence_stdout()
        sys.stderr.write(f"bvverify: error: cannot write standard output: {getattr(error, 'strerror', None) or error}\n")
        code = EXIT_USAGE
    sys.exit(code)


def _reopen_closed_streams() -> None:
    """Give a stream closed at start-up (``bvverify ... >&-``) a sink, so that writing to it fails
    cleanly (exit 2) instead of raising on ``None``."""
    if sys.stdout is None:
        sys.stdout = open(os.devnull, "w", encoding="utf-8")  # noqa: SIM115 -- lives until exit
    if sys.stderr is None:
        sys.stderr = open(os.devnull, "w", encoding="utf-8")  # noqa: SIM115


def _silence_stdout() -> None:
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
