"""``bvverify sweep SPEC -o TABLE.csv --vary KEY=LO:HI:N ... [--examples N] [--workers N | --scheduler ADDRESS]
[--heatmap X,Y [--heatmap-output FILE]] [@SWEEP_FILE]``.

Wired into :mod:`verifier.commands.main`.  The library is :mod:`verifier.sweep`; this module validates the
command line, resumes from an earlier table or journal, shows progress on standard error, writes the
table (and the heat map) atomically and decides the exit code: 0 every contract held in every cell, 1
some contract failed in some cell, 3 none failed but some was not exercised in some cell (statistical
contracts and declared expected findings do not decide it, as in ``sim`` and ``fuzz``).
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

if TYPE_CHECKING:
    from verifier.commands.common import Subparsers
    from verifier.model import Vehicle
    from verifier.sweep.cell import Plan
    from verifier.sweep.grid import Axis, GridCell
    from verifier.sweep.table import CsvRow, Journal

__all__ = ["add_sweep_parser", "run_sweep"]

DEFAULT_EXAMPLES = 20

_DESCRIPTION = """\
Run the spec's closed loop over a grid of bodies and fuzz settings: in each cell, every contract is judged on the
spec's simulated motions (its `simulate` lines) and fuzzed with the cell's seed, on the spec's body with the
cell's values.  Writes one CSV row per cell and contract (schema: spec/README.md, "Sweeps"), sorted by cell, the
same bytes whatever the number of workers; a killed sweep resumes from the cells already computed (TABLE.journal).
"""

_EPILOG = """\
axes (--vary, repeatable; the cells are their product, the last fastest):
  KEY=LO:HI:N      N evenly spaced values from LO to HI (both included)
  KEY=V1,V2,...    these values
  body keys        axle_length max_speed speed_step initial_left initial_right start_x start_y
                   start_heading field_of_view max_forward max_backward control_tick min_range
  fuzz settings    seed mate_speed_factor max_turn_rate max_segment_seconds

execution: a Dask LocalCluster of one single-threaded worker process per core (default), --workers N of
them, --scheduler ADDRESS for a running cluster (its workers need the same bvverify installed), or
--workers 0: serially in this process, without Dask.

sweep file: @FILE reads more arguments from FILE, split at white space, '#' starting a comment, e.g.
  --vary speed_step=0.075:0.15:4   # m/s per tick
  --vary axle_length=0.1:0.3:5
  --heatmap speed_step,axle_length

exit codes: 0 every contract held in every cell; 1 some contract failed in some cell; 2 the command line or
the spec is wrong; 3 none failed, but some contract was not exercised in some cell; 4 internal error.
"""


def add_sweep_parser(subparsers: Subparsers) -> argparse.ArgumentParser:
    """Add the ``sweep`` command to ``subparsers``."""
    sweep = subparsers.add_parser(
        "sweep", help="the closed loop over a grid of bodies, mate limits and seeds, on Dask (evidence, not proof)",
        description=_DESCRIPTION, epilog=_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
        fromfile_prefix_chars="@")
    sweep.convert_arg_line_to_args = _sweep_file_line  # type: ignore[method-assign, assignment]
    sweep.add_argument("spec")
    sweep.add_argument("-o", "--output", required=True, metavar="TABLE", help="the CSV table to write")
    sweep.add_argument("--vary", action="append", default=[], metavar="KEY=LO:HI:N",
                       help="an axis of the grid (repeatable; see below)")
    sweep.add_argument("--examples", type=int, default=DEFAULT_EXAMPLES, metavar="N",
                       help=f"fuzz examples per contract and cell (default {DEFAULT_EXAMPLES}; 0: the simulated motions only)")
    sweep.add_argument("--seed", type=int, default=0, metavar="S", help="fuzz seed when no axis varies it (default 0)")
    sweep.add_argument("--mate-speed-factor", type=float, default=None, metavar="F",
                       help="fuzz: mate max speed = F x the faster wheel limit, when no axis varies it (default 1)")
    sweep.add_argument("--max-turn-rate", type=float, default=None, metavar="DEG",
                       help="fuzz: mate max turn rate on arcs, deg/s, when no axis varies it (default 60)")
    sweep.add_argument("--max-segment-seconds", type=float, default=None, metavar="S",
                       help="fuzz: longest segment, when no axis varies it (default 8)")
    sweep.add_argument("--vehicle", metavar="FILE", help="the base body (default models/vehicles/<vehicle name>.vehicle)")
    where = sweep.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, metavar="N",
                       help="local Dask worker processes (default: one per core); 0: serially, without Dask")
    where.add_argument("--scheduler", metavar="ADDRESS", help="run on the Dask cluster at ADDRESS (tcp://host:port)")
    sweep.add_argument("--heatmap", metavar="X,Y", help="also draw a heat map of each contract over axes X and Y")
    sweep.add_argument("--heatmap-output", metavar="FILE", help="the heat map PNG (default: TABLE with .png)")
    from verifier.commands.common import add_models_option

    add_models_option(sweep)
    return sweep


def _sweep_file_line(line: str) -> list[str]:
    """One line of a sweep file (``bvverify sweep SPEC @FILE``): its arguments, split at white space, after
    dropping a ``#`` comment."""
    return line.split("#", 1)[0].split()


class _Progress:
    """Cells done, failures so far and the time left, on standard error: one line rewritten on a terminal,
    else a line at most every few seconds (and the last)."""

    def __init__(self, stream: TextIO, total: int, resumed: int):
        self.stream, self.total, self.resumed = stream, total, resumed
        self.tty = stream.isatty()
        self.started = time.monotonic()
        self.shown = 0.0
        self.done = self.failing = 0

    def __call__(self, failed: bool) -> None:
        self.done += 1
        self.failing += failed
        now = time.monotonic()
        last = self.done == self.total - self.resumed
        if not last and now - self.shown < (0.2 if self.tty else 5.0):
            return
        self.shown = now
        elapsed = now - self.started
        left = (self.total - self.resumed - self.done) * elapsed / self.done
        text = (f"sweep: {self.resumed + self.done}/{self.total} cells"
                + (f" ({self.resumed} resumed)" if self.resumed else "")
                + f", {self.failing} with a failed contract, {elapsed:.0f} s, ETA {left:.0f} s")
        self.stream.write(("\r" + text.ljust(78) + ("\n" if last else "")) if self.tty else text + "\n")
        self.stream.flush()


def _heatmap_axes(args: argparse.Namespace, axes: list[Axis]) -> tuple[str, str] | None:
    from verifier.commands.common import UsageError

    if args.heatmap is None:
        if args.heatmap_output is not None:
            raise UsageError("bvverify sweep: error: --heatmap-output needs --heatmap X,Y")
        return None
    names = [n.strip() for n in args.heatmap.split(",")]
    varied = [a.key for a in axes]
    if len(names) != 2 or names[0] == names[1]:
        raise UsageError(f"bvverify sweep: error: --heatmap {args.heatmap!r}: expected two different axes X,Y")
    missing = [n for n in names if n not in varied]
    if missing:
        raise UsageError(f"bvverify sweep: error: --heatmap {args.heatmap!r}: {', '.join(missing)} is not an axis of "
                         f"this sweep; the axes: {', '.join(varied) or 'none (give --vary)'}")
    return names[0], names[1]


def _validate(args: argparse.Namespace) -> None:
    from verifier.commands.common import UsageError

    if args.examples < 0:
        raise UsageError("bvverify sweep: error: --examples must be at least 0")
    if args.seed < 0:
        raise UsageError("bvverify sweep: error: --seed must be >= 0")
    if args.workers is not None and args.workers < 0:
        raise UsageError("bvverify sweep: error: --workers must be at least 0 (0: serially, without Dask)")


def run_sweep(args: argparse.Namespace, out: TextIO) -> int:
    """Run ``bvverify sweep`` (module docstring)."""
    from verifier.commands.common import cannot_write, not_an_input
    from verifier.lang.files import display_path
    from verifier.lang.loader import load_spec
    from verifier.obligations.provenance import tool_version
    from verifier.sweep.execute import cores
    from verifier.sweep.table import Journal, fingerprint_of, pending, read_done

    _validate(args)
    axes, cells = _grid(args)
    heatmap = _heatmap_axes(args, axes)
    table = Path(args.output)
    picture = Path(args.heatmap_output) if args.heatmap_output else table.with_suffix(".png")
    _check_outputs(table, picture if heatmap else None)
    vehicle = load_spec(args.spec, models=args.models)
    not_an_input("sweep", [table, picture if heatmap else None], vehicle,
                 *([(args.vehicle, "body")] if args.vehicle else []))
    plan = _plan(args, vehicle, cells)
    fingerprint = fingerprint_of(plan)
    done = read_done(table, fingerprint)
    todo = pending(cells, done, fingerprint)
    where = ("serially" if args.workers == 0 else f"on the Dask scheduler {args.scheduler}" if args.scheduler
             else f"on a Dask LocalCluster of {args.workers or cores()} worker(s)")
    started = time.monotonic()
    try:
        journal = Journal(table, fingerprint)
    except OSError as error:
        raise cannot_write("sweep", table.with_name(table.name + ".journal"), error) from None
    complete = False
    try:
        _compute(args, plan, todo, journal, done, fingerprint, _Progress(sys.stderr, len(cells), len(cells) - len(todo)))
        text = _write(args, vehicle, axes, cells, done, fingerprint, table, picture if heatmap else None, heatmap)
        complete = True
    finally:
        journal.close(remove=complete)
    return _summary(out, args, vehicle, cells, todo, text, where, time.monotonic() - started, tool_version(),
                    [display_path(table)] + ([display_path(picture)] if heatmap else []))


def _grid(args: argparse.Namespace) -> tuple[list[Axis], tuple[GridCell, ...]]:
    """The axes of ``--vary`` and the cells, the fuzz settings no axis varies fixed by their options."""
    from verifier.commands.common import UsageError
    from verifier.sweep.grid import SweepError, cells_of, parse_vary

    try:
        axes = [parse_vary(text) for text in args.vary]
        fixed = {"seed": float(args.seed)}
        for key, value in (("mate_speed_factor", args.mate_speed_factor), ("max_turn_rate", args.max_turn_rate),
                           ("max_segment_seconds", args.max_segment_seconds)):
            if value is not None:
                fixed[key] = value
        return axes, cells_of(axes, fixed)
    except SweepError as error:
        raise UsageError(str(error) if str(error).startswith("bvverify") else f"bvverify sweep: error: {error}") from None


def _check_outputs(table: Path, picture: Path | None) -> None:
    """Refuse now, not after the sweep, what the output policy refuses (README, "Where outputs go")."""
    from verifier.commands.common import UsageError, writable_file

    for path in [table] + ([picture] if picture is not None else []):
        writable_file("sweep", path)
    if picture is not None:
        if picture.resolve() == table.resolve():
            raise UsageError("bvverify sweep: error: the heat map and the table would be the same file; give --heatmap-output")
        try:
            import matplotlib  # noqa: F401  (fail before the sweep, not after)
        except ImportError:
            from verifier.sweep.heatmap import HEATMAP_INSTALL_HINT

            raise UsageError(f"bvverify sweep: error: {HEATMAP_INSTALL_HINT}") from None


def _plan(args: argparse.Namespace, vehicle: Vehicle, cells: Sequence[GridCell]) -> Plan:
    """What the cells share, after every cell's body has been run one tick (a body the closed loop refuses: exit 2)."""
    from verifier.commands.common import UsageError
    from verifier.lang.files import display_path
    from verifier.sim.behaviour import default_body_path
    from verifier.sim.mate import load_mate
    from verifier.sim.run import Controller
    from verifier.sim.vehicle import load_body, read_text
    from verifier.sweep.cell import Plan, check_cell
    from verifier.sweep.grid import SweepError, check_fuzz_settings

    if not vehicle.contracts:
        raise UsageError(f"bvverify sweep: error: {args.spec} has no contract to sweep (contract lines of its behaviour block)")
    if not vehicle.simulations and args.examples == 0:
        raise UsageError(f"bvverify sweep: error: {args.spec} has no simulate line and --examples is 0: nothing would run")
    body_path = Path(args.vehicle) if args.vehicle else default_body_path(vehicle)
    load_body(body_path)  # the base body itself is valid (located errors)
    shown = display_path(body_path)
    plan = Plan(vehicle, read_text(body_path, shown), shown,
                tuple((mate, load_mate(mate)) for mate, _ in vehicle.simulations), args.examples)
    controller = Controller(vehicle)
    try:
        for cell in cells:
            check_cell(plan, cell, controller)
            check_fuzz_settings(cell)
    except SweepError as error:
        raise UsageError(str(error)) from None
    return plan


def _compute(args: argparse.Namespace, plan: Plan, todo: Sequence[GridCell], journal: Journal, done: dict[str, list[CsvRow]],
             fingerprint: str, progress: _Progress) -> None:
    """Compute the cells of ``todo`` where the options say, each result journaled as it arrives."""
    from verifier.commands.common import UsageError
    from verifier.sweep.cell import versions
    from verifier.sweep.execute import run_on_dask, run_serially
    from verifier.sweep.grid import SweepError
    from verifier.sweep.table import rows_of

    results = (run_serially(plan, todo) if args.workers == 0 else
               run_on_dask(plan, todo, workers=args.workers, scheduler=args.scheduler))
    try:
        with contextlib.closing(results):  # an error here stops the cluster's remaining tasks at once
            for result in results:
                if result.versions != versions():
                    raise SweepError(f"bvverify sweep: error: the worker {result.worker} runs {result.versions}, "
                                     f"this client {versions()}: the same cell could give other figures; install "
                                     "the same versions on every worker")
                rows = rows_of(result, fingerprint)
                journal.add(result, rows, done)
                progress(any(r["verdict"] == "failed" for r in rows))
    except SweepError as error:
        raise UsageError(str(error)) from None


def _write(args: argparse.Namespace, vehicle: Vehicle, axes: Sequence[Axis], cells: Sequence[GridCell],
           done: dict[str, list[CsvRow]], fingerprint: str, table: Path, picture: Path | None,
           heatmap: tuple[str, str] | None) -> str:
    """Write the table (and the heat map) atomically; return the table's text."""
    from verifier.commands.common import cannot_write
    from verifier.lang.files import write_atomically
    from verifier.sweep.table import table_text

    text = table_text(axes, cells, done, fingerprint)
    try:
        write_atomically(table, text)
    except OSError as error:
        raise cannot_write("sweep", table, error) from None
    if picture is not None and heatmap is not None:
        from verifier.sweep.heatmap import heatmap_png

        title = f"{vehicle.name} ({args.spec}): contracts held over {heatmap[0]} x {heatmap[1]}"
        png = heatmap_png(list(csv.DictReader(io.StringIO(text))), heatmap[0], heatmap[1], title)
        try:
            write_atomically(picture, png)
        except OSError as error:
            raise cannot_write("sweep", picture, error) from None
    return text


def _summary(out: TextIO, args: argparse.Namespace, vehicle: Vehicle, cells: Sequence[GridCell], todo: Sequence[GridCell],
             text: str, where: str, seconds: float, version: str, written: list[str]) -> int:
    """The summary on ``out``: per contract, in how many cells it held, failed, was not exercised; the exit code."""
    rows = list(csv.DictReader(io.StringIO(text)))
    computed = len(todo)
    rate = f", {computed / seconds:.2f} cells/s" if computed and seconds > 0 else ""
    out.write(f"swept {vehicle.name} ({args.spec}) with bvverify {version}: {len(cells)} cell(s), {computed} computed "
              f"{where} in {seconds:.1f} s{rate}, {len(cells) - computed} resumed\n")
    judged = {c.id for c in vehicle.contracts if c.statistical is None and c.expectation is None}
    for contract in vehicle.contracts:
        mine = [r for r in rows if r["contract"] == contract.id]
        counts = {v: sum(r["verdict"] == v for r in mine) for v in ("held", "failed", "counterexample", "not-exercised")}
        margins = [float(r["margin"]) for r in mine if r["margin"]]
        broken = (f"a counterexample in {counts['counterexample']}" if contract.statistical is not None
                  else f"failed in {counts['failed']}")
        note = (" (a statistical guarantee: runs show counterexamples, bvverify check decides it; not in the exit code)"
                if contract.statistical is not None else
                " (an expected finding: not in the exit code)" if contract.expectation is not None else "")
        out.write(f"  {contract.id:<16} held in {counts['held']}, {broken}, not exercised in {counts['not-exercised']}"
                  + (f"; tightest margin {min(margins):.4g}" if margins else "") + note + "\n")
    out.write("wrote " + ", ".join(written) + "\n")
    decided = [r for r in rows if r["contract"] in judged]
    if any(r["verdict"] == "failed" for r in decided):
        return 1
    return 3 if any(r["verdict"] == "not-exercised" for r in decided) else 0
