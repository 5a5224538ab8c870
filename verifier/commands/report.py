"""``bvverify report SPEC [-o DIR]``: the check, then index.html, report.md and report.json in DIR.

Wired into :mod:`verifier.commands.main` with :func:`add_report_parser` and :func:`run_report`.  Exit code:
the check's (0 all proved, 1 something violated, 3 something unknown); bad input raises
:class:`verifier.errors.SpecError` or :class:`verifier.commands.common.UsageError`, which the main
command line turns into exit code 2.
"""

from __future__ import annotations

import argparse
import contextlib
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

if TYPE_CHECKING:
    from collections.abc import Sequence

    from verifier.commands.common import Subparsers
    from verifier.model import Vehicle
    from verifier.report.given_figures import GivenFigure
    from verifier.results import CheckReport
    from verifier.sim.behaviour import ClosedLoopRun


def add_report_parser(subparsers: Subparsers) -> argparse.ArgumentParser:
    """Add the ``report`` command to ``subparsers`` (the result of ``add_subparsers``)."""
    from verifier.commands.common import positive_seconds

    report = subparsers.add_parser(
        "report", help="check a spec and write a report a reviewer can read (HTML, Markdown, JSON)",
        description="Check SPEC and write DIR/index.html (self-contained), DIR/report.md (with .svg figures "
                    "next to it) and DIR/report.json. The exit code is the check's.")
    report.add_argument("spec")
    report.add_argument("-o", "--output", metavar="DIR", help="where to write the report (default: reports/<vehicle>/)")
    report.add_argument("--timeout", type=positive_seconds, default=10.0, metavar="SECONDS",
                        help="time limit per solver query (default 10); a limit reached gives 'unknown'")
    report.add_argument("--figure", action="append", default=[], metavar="FILE",
                        help="a simulation figure (.svg, .png, .jpg) to include (repeatable)")
    report.add_argument("--fuzz", metavar="FILE",
                        help="a `bvverify fuzz SPEC --json` document of the same spec: shown as the third kind of "
                             "evidence (fuzzed: examples, exercised, failures), apart from proofs and simulations")
    report.add_argument("--closed-loop", action="store_true",
                        help="also prove the closed-loop contracts over classes of motions (check --closed-loop): "
                             "their own kinds of evidence in the report, each counterexample motion written as "
                             "DIR/<id>.mate beside it")
    report.add_argument("--beside", metavar="SPEC",
                        help="another spec simulated on the same mate motions: each figure shows both trajectories "
                             "side by side, the caption both designs' speeds per episode")
    from verifier.commands.common import add_models_option

    add_models_option(report)
    return report


def run_report(args: argparse.Namespace, out: TextIO) -> int:
    from verifier.obligations.runner import check_vehicle
    from verifier.commands.common import UsageError
    from verifier.lang.files import check_output_directory, scratch_beside
    from verifier.lang.loader import display_path, load_spec
    from verifier.report.write import MAIN_FILES, build_files, slug, write_report

    given = _given_figures(args.figure)
    vehicle = load_spec(args.spec, models=args.models)
    target = Path(args.output) if args.output else Path("reports") / slug(vehicle.name)
    try:  # refused now, not after the job (README, "Where outputs go")
        check_output_directory(target, keep=lambda name: name not in MAIN_FILES)
    except OSError as error:
        raise _cannot_write(target, error) from None
    fuzz = _fuzz_document(args.fuzz, args.spec) if args.fuzz else None
    other = load_spec(args.beside, models=args.models) if args.beside else None
    if other is not None and not vehicle.simulations:
        raise UsageError(f"bvverify report: error: --beside {args.beside}: {args.spec} simulates no mate motion to "
                         "compare on (add simulate lines)")
    import sys

    def stage(text: str) -> None:  # plain progress lines on stderr; stdout keeps the summary
        sys.stderr.write(f"report: {text}\n")
        sys.stderr.flush()

    stage("checking every obligation")
    checked = check_vehicle(vehicle, timeout_s=args.timeout, closed_loop=args.closed_loop)
    report = checked.report
    summary = f"bvverify report {args.spec}: {_counts(report)}{_fuzzed(fuzz)}\n"
    with contextlib.ExitStack() as stack:
        scratch = None
        if vehicle.simulations:
            # The simulation figures are rendered beside DIR (a temporary sibling, as the report's own
            # staging directory is), not in /tmp: a run killed meanwhile leaves nothing there for good.
            try:
                scratch = stack.enter_context(scratch_beside(target))
            except OSError as error:
                out.write(summary)  # the result first, then why it could not be written
                raise _cannot_write(target, error) from None
            stage(f"drawing the {len(vehicle.simulations)} closed-loop run(s) of the check as figures")
        figures: list[Any] = [*given, *(_simulation_figures(vehicle, scratch, checked.runs) if scratch is not None else [])]
        if other is not None and scratch is not None:
            from verifier.report.beside import beside_figures

            stage(f"simulating {other.name} on the same motions")
            figures += beside_figures(vehicle, other, scratch, checked.runs)
        stage("drawing the diagrams and rendering HTML, Markdown and JSON")
        files, code = build_files(vehicle, report, figures, fuzz)
        if args.closed_loop:
            from verifier.obligations.closed_loop import motions

            files.update(motions(report.obligations))
    try:
        write_report(files, target)
    except OSError as error:
        out.write(summary)
        raise _cannot_write(target, error) from None
    out.write(summary)
    out.write(f"wrote {display_path(target / 'index.html')}, {display_path(target / 'report.md')}, "
              f"{display_path(target / 'report.json')} (+{len(files) - 3} figures)\n")
    return code


def _given_figures(paths: list[str]) -> list[GivenFigure]:
    """Every ``--figure`` file read and checked before the job (:mod:`verifier.report.given_figures`):
    an SVG that is not UTF-8 or not well-formed XML is a located error; scripts and event handlers
    are dropped, and a note on stderr says so."""
    import sys

    from verifier.commands.common import UsageError, cannot_read
    from verifier.errors import SpecError
    from verifier.report.given_figures import FIGURE_SUFFIXES, read_given_figure

    figures = []
    for figure in paths:
        path = Path(figure)
        if path.suffix.lower() not in FIGURE_SUFFIXES:
            raise UsageError(f"bvverify report: error: figure {figure}: use .svg, .png, .jpg or .gif")
        try:
            given = read_given_figure(path, figure)
        except SpecError:
            raise
        except FileNotFoundError:
            raise UsageError(f"bvverify report: error: figure {figure}: no such file") from None
        except OSError as error:
            raise cannot_read("report", figure, error) from None
        except ValueError:  # a NUL in the path
            raise UsageError(f"bvverify report: error: figure {figure!r}: the path contains a NUL byte") from None
        if given.dropped:
            shown = ", ".join(given.dropped[:5]) + (f" and {len(given.dropped) - 5} more" if len(given.dropped) > 5 else "")
            sys.stderr.write(f"bvverify report: note: figure {figure}: dropped what could run in the report: {shown}\n")
        figures.append(given)
    return figures


def _cannot_write(target: Path, error: OSError) -> Exception:
    from verifier.commands.common import cannot_write

    return cannot_write("report", target, error)


def _fuzz_document(path: str, spec: str) -> dict[str, Any]:
    """The ``bvverify fuzz --json`` document at ``path``, checked to be one, and of ``spec``."""
    import json

    from verifier.commands.common import UsageError
    from verifier.errors import SpecError
    from verifier.lang.loader import read_source

    from verifier.report.fuzz_input import fuzz_document_problem

    try:
        document = json.loads(read_source(Path(path), path, "a fuzz document"))
    except SpecError as error:
        raise UsageError(f"bvverify report: error: --fuzz {path}: not a readable JSON document ({error})") from None
    except (ValueError, RecursionError) as error:  # RecursionError: nested deeper than the JSON parser goes
        why = str(error) if isinstance(error, ValueError) else "nested too deeply"
        raise UsageError(f"bvverify report: error: --fuzz {path}: not a readable JSON document ({why})") from None
    problem = fuzz_document_problem(document)
    if problem is not None:
        raise UsageError(f"bvverify report: error: --fuzz {path}: not the output of bvverify fuzz --json: {problem}")
    try:
        same = Path(document["spec"]).resolve() == Path(spec).resolve()
    except (OSError, ValueError, RuntimeError):
        same = False
    if not same:
        raise UsageError(f"bvverify report: error: --fuzz {path} fuzzed {document['spec']!r}, not {spec}")
    return document


def _simulation_figures(vehicle: Vehicle, scratch: Path, runs: Sequence[ClosedLoopRun]) -> list[tuple[str, str]]:
    """The trajectory figure (SVG) of every mate motion the spec declares with ``simulate``, with its caption:
    the run ``check`` decided the contracts on, simulated here only where it made none (no universal contract)."""
    if not vehicle.simulations:
        return []
    from verifier.report.trajectory import trajectory_svg
    from verifier.sim.behaviour import closed_loop, loaded_body, loaded_mate
    from verifier.sim.contracts import samples

    body = loaded_body(vehicle)
    tick = body.control_tick
    checked = {run.mate.file: run for run in runs}
    paths = []
    for mate_file, _ in vehicle.simulations:
        run = checked.get(mate_file) or closed_loop(vehicle, body, loaded_mate(vehicle, mate_file), contracts=())
        mate, trajectory = run.mate, run.trajectory
        stem = Path(mate_file).stem
        svg = scratch / f"trajectory-{stem}.svg"
        svg.write_text(trajectory_svg(trajectory, mate, samples(trajectory, mate, body.axle_length),
                                      title=f"{vehicle.name} and mate '{stem}' (simulated, dt = {tick:g} s)"), "utf-8")
        paths.append((str(svg), f"The closed loop against the mate motion {mate_file} (the spec's simulate line), "
                                f"{mate.duration:.1f} s in ticks of {tick:g} s: vehicle red, mate black, as in "
                                f"the paper's Figs. 5-7. Replay: bvverify sim {vehicle.file} --mate {mate_file} -o DIR."))
    return paths


def _fuzzed(fuzz: dict[str, Any] | None) -> str:
    """What the ``--fuzz`` document found that is no pass, for the summary line (the exit code stays check's)."""
    from verifier.report.data import fuzz_findings

    return "".join(f"; {finding}" for finding in fuzz_findings(fuzz))


def _counts(report: CheckReport) -> str:
    from verifier.results import Status

    return (f"{report.count(Status.PROVED)} proved, {report.count(Status.HOLDS)} held, "
            f"{report.count(Status.VIOLATED)} violated, "
            f"{report.count(Status.UNKNOWN)} unknown")
