"""``bvverify check SPEC``: prove (or refute) every obligation; text, ``--json``, JUnit, SARIF."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from verifier import limits
from verifier.commands.common import (EPILOG, EXIT_INTERNAL, EngineDisagreement, UsageError, add_models_option,
                                      cannot_write, not_an_input, positive_seconds, writable_directory, writable_file)
from verifier.results import KIND_ORDER

if TYPE_CHECKING:
    from verifier.model import Vehicle
    from verifier.results import CheckReport
    from verifier.commands.common import Subparsers

__all__ = ["add_check_parser", "run_check"]


def add_check_parser(subparsers: Subparsers) -> argparse.ArgumentParser:
    """Add the ``check`` command to ``subparsers``."""
    check: argparse.ArgumentParser = subparsers.add_parser(
        "check", help="prove (or refute) every obligation of a spec", epilog=EPILOG,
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
                       "numpy; unknown above its limits) or auto (z3, then enumeration for what z3 leaves unknown)")
    check.add_argument("--robustness", action="store_true",
                       help="also print, per class, the action its crossing selects at each mate speed of the spec's "
                       "robust range (default 1/3 .. 2 sectors per step)")
    check.add_argument("--confirm", action="store_true",
                       help="re-derive every z3 verdict by enumeration (above 10^6 windows: yices re-solves z3's queries) "
                       "and compare; a disagreement is an internal error (exit 4); says which verdicts it could not "
                       "confirm and why")
    check.add_argument("--activity", type=_windows, metavar="K",
                       help="decide the bounds block's limits over every run of K windows, never reset (the runaway "
                       "analysis), instead of over one window; z3 unrolls all K windows, so it costs far more: "
                       "seconds to minutes per limit (tens of seconds for K = 2 on an 11-neuron circuit), against "
                       "milliseconds for one window by enumeration")
    check.add_argument("--only", action="append", metavar="KIND", choices=list(KIND_ORDER),
                       help="check only obligations of this kind (repeatable); only their queries run")
    check.add_argument("--trace-dir", metavar="DIR",
                       help="write each violated obligation's step-by-step run as DIR/<id>.vcd (GTKWave) and .csv, "
                            "and each closed-loop proof's motion as DIR/<id>.mate")
    check.add_argument("--closed-loop", action="store_true",
                       help="also prove the closed-loop contracts over classes of motions: headon/ID for every "
                            "head-on motion (z3, 30 ticks, k-induction), planar/ID (no-collision) for every planar "
                            "motion (finite abstraction); about 10 s per spec, so asked for (--only headon / planar "
                            "runs one kind)")
    add_models_option(check)
    return check


def _check_activity(windows: int, vehicle: Vehicle) -> None:
    """``--activity K`` needs a bounds block, and its run must stay within the unrolling limits."""
    if vehicle.bounds is None or vehicle.stimulus is None:
        raise UsageError("bvverify check: error: --activity decides the limits of a bounds block, and the spec "
                         "has none")
    steps = windows * vehicle.stimulus.window
    if steps > limits.BOUND_STEPS:
        raise UsageError(f"bvverify check: error: --activity {windows}: {steps} steps, more than the limit of "
                         f"{limits.BOUND_STEPS}")
    for count, what, limit in ((len(vehicle.circuit.neurons), "neurons", limits.NEURON_STEPS),
                               (len(vehicle.circuit.synapses), "synapses", limits.SYNAPSE_STEPS)):
        if steps * count > limit:
            raise UsageError(f"bvverify check: error: --activity {windows}: a run of {steps} steps over {count} "
                             f"{what} unrolls to {steps * count} {what[:-1]}-steps, more than the limit of {limit}")


def _windows(text: str) -> int:
    """An argparse type: ``--activity K``, ``K`` windows in ``1..limits.BOUND_STEPS`` (the run is checked
    against the unrolling limit of the spec's window once the spec is loaded)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if not 1 <= value <= limits.BOUND_STEPS:
        raise argparse.ArgumentTypeError(f"{text!r} is not in 1..{limits.BOUND_STEPS}")
    return value


def run_check(args: argparse.Namespace, out: TextIO) -> int:
    """Run ``bvverify check``; return its exit code (0, 1, 3; 4 when --confirm finds a disagreement)."""
    from verifier.obligations.runner import run_checks
    from verifier.lang.loader import load_spec

    if args.confirm and args.engine != "smt":
        raise UsageError("bvverify check: error: --confirm re-derives z3's verdicts by enumeration; "
                         "it needs --engine smt (the default)")
    if args.robustness and args.json:
        raise UsageError("bvverify check: error: --robustness prints a table; it cannot go with --json "
                         "(report.json of bvverify report has the same table)")
    vehicle = load_spec(args.spec, models=args.models)
    _check_outputs(args)
    not_an_input("check", [args.junit, args.sarif], vehicle)
    from verifier.concrete.stimulus import needs_tick_context

    if (args.confirm or args.engine == "enumerate") and needs_tick_context(vehicle):
        raise UsageError(f"bvverify check: error: {'--confirm' if args.confirm else '--engine enumerate'} needs the "
                         "enumeration engine, which does not model the tick context (the circuit of "
                         f"{args.spec} reads a rate or wheel sensor or carries a neuron, or an intent names the range "
                         "rate): use --engine smt")
    if args.activity is not None:
        _check_activity(args.activity, vehicle)
    report = run_checks(vehicle, timeout_s=args.timeout, kinds=frozenset(args.only) if args.only else None,
                        engine=args.engine, activity=args.activity, closed_loop=args.closed_loop)
    code, confirmation = report.exit_code, None
    if args.confirm:
        from verifier.obligations.confirm import confirm_report

        confirmation = confirm_report(vehicle, report, timeout_s=args.timeout)
        code = EXIT_INTERNAL if confirmation.disagreements else code
    failure = _write_outputs(args, report, vehicle)  # raised after the results are printed
    if report.warnings:
        from verifier.errors import render_diagnostic

        for warning in report.warnings:
            sys.stderr.write(render_diagnostic(warning, {}) + "\n")
    if args.json:
        from verifier.report.document import dumps, report_json

        document = report_json(report)
        if confirmation is not None:
            from verifier.obligations.confirm import confirmation_json

            document = confirmation_json(document, confirmation, code)
        out.write(dumps(document))
    else:
        from verifier.report.terminal import render_report

        out.write(render_report(report, verbose=args.verbose))
        if args.robustness and vehicle.stimulus is not None:
            from verifier.obligations.explain import robustness_table
            from verifier.report.terminal import render_robustness
            from verifier.concrete.semantics import compile_circuit

            out.write(render_robustness(*robustness_table(vehicle, compile_circuit(vehicle.circuit))))
        if confirmation is not None:
            from verifier.obligations.confirm import render_confirmation

            out.write(render_confirmation(confirmation, verbose=args.verbose))
    if confirmation is not None and confirmation.disagreements:
        if failure is not None:
            sys.stderr.write(f"{failure}\n")
        raise EngineDisagreement("; ".join(f"{c.id}: {c.note}" for c in confirmation.disagreements))
    if failure is not None:
        raise failure
    return code


def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse, before any solving, the outputs the output policy forbids (README, "Where outputs go")."""

    for path in (args.junit, args.sarif):
        if path:
            writable_file("check", path)
    if args.trace_dir:
        writable_directory("check", args.trace_dir)


def _write_outputs(args: argparse.Namespace, report: CheckReport, vehicle: Vehicle) -> UsageError | None:
    """Write ``--junit``, ``--sarif`` and ``--trace-dir``; the error of the first that fails, else None."""
    path = ""
    try:
        if args.junit:
            from verifier.report.ci import write_junit

            path = args.junit
            write_junit(report, Path(path))
        if args.sarif:
            from verifier.report.ci import write_sarif

            path = args.sarif
            write_sarif(report, vehicle, Path(path))
        if args.trace_dir:
            path = args.trace_dir
            _write_traces(report, vehicle, Path(path))
    except OSError as error:
        return cannot_write("check", path, error)
    return None


def _write_traces(report: CheckReport, vehicle: Vehicle, directory: Path) -> None:
    """``--trace-dir``: every violated run counterexample as VCD and CSV, and every violated closed-loop
    contract's run tick by tick (:mod:`verifier.sim.traces`), the directory swapped in whole."""
    from verifier.lang.files import replaced_directory, write_atomically
    from verifier.report.traces import trace_files
    from verifier.sim.traces import closed_loop_trace, trace_csv, trace_vcd

    actions = sorted({str(case.action) for case in vehicle.actuation.cases})
    files = trace_files(report.obligations, report.spec, actions)
    for o in report.obligations:
        trace = closed_loop_trace(vehicle, o)
        if trace is not None:
            stem = o.id.replace("/", "__")
            files[f"{stem}.csv"] = trace_csv(trace)
            files[f"{stem}.vcd"] = trace_vcd(trace, report.spec)
    from verifier.obligations.closed_loop import motions

    files.update(motions(report.obligations))
    with replaced_directory(directory) as staging:
        for name, text in files.items():
            write_atomically(staging / name, text)
