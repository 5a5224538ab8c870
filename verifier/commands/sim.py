"""``bvverify sim SPEC --mate FILE -o DIR [--vehicle FILE] [--duration S] [--dt S]``.

Wired into :mod:`verifier.commands.main`.  Errors are raised as :class:`verifier.errors.SpecError`
(located) or :class:`verifier.commands.common.UsageError`, which the main command line prints (exit 2);
the exit code otherwise is that of ``check`` for the contract verdicts on this run.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from verifier import limits
from verifier.sim.behaviour import DEFAULT_DT

if TYPE_CHECKING:
    from verifier.commands.common import Subparsers

__all__ = ["add_sim_parser", "run_sim"]

MAX_TICKS = limits.SIM_TICKS
PROGRESS_MIN_TICKS = 50_000


def add_sim_parser(subparsers: Subparsers) -> argparse.ArgumentParser:
    """Add the ``sim`` command to ``subparsers`` (from ``ArgumentParser.add_subparsers``)."""
    sim = subparsers.add_parser(
        "sim", help="closed-loop kinematic simulation against a scripted mate (evidence, not proof)",
        description="Simulate the spec's circuit and wheel logic driving a differential-drive body against a "
                    "scripted mate; write trajectory.csv, samples.csv, trajectory.vcd, trajectory.png, trajectory.svg and "
                    "metrics.json; print the spec's contract verdicts on the run and exit like check.")
    sim.add_argument("spec")
    sim.add_argument("--mate", required=True, metavar="FILE", help="the mate's path (a .mate file, models/mates/)")
    sim.add_argument("-o", "--output", required=True, metavar="DIR", help="directory for the six output files")
    sim.add_argument("--vehicle", metavar="FILE",
                     help="the body (a .vehicle file; default models/vehicles/<vehicle name>.vehicle)")
    sim.add_argument("--duration", type=float, metavar="S",
                     help="simulated seconds (default: until the mate's script ends)")
    sim.add_argument("--dt", type=float, default=None, metavar="S",
                     help=f"control tick in seconds; the circuit's window is sampled within each tick "
                          f"(default: the body's control_tick, {DEFAULT_DT:g} unless its file gives one)")
    from verifier.commands.common import add_models_option

    add_models_option(sim)
    return sim


class _Progress:
    """A one-line text progress bar on a TTY."""

    def __init__(self, stream: TextIO):
        self.stream = stream
        self.last = -1

    def __call__(self, done: int, total: int) -> None:
        percent = 100 * done // total
        if percent == self.last:
            return
        self.last = percent
        filled = percent * 30 // 100
        self.stream.write(f"\rsimulating [{'#' * filled}{'.' * (30 - filled)}] {percent:3d}% {done}/{total} ticks")
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()


def run_sim(args: argparse.Namespace, out: TextIO) -> int:
    """Run ``bvverify sim``; print a short summary and the spec's contract verdicts on this run
    to ``out``; return the exit code of ``check`` for those verdicts (0 all hold, 1 one is violated,
    3 none violated but one unknown, e.g. not exercised)."""
    from verifier.commands.common import UsageError, cannot_write, writable_directory
    from verifier.lang.files import replaced_directory
    from verifier.lang.loader import display_path, load_spec
    from verifier.errors import render_diagnostic
    from verifier.results import CheckReport
    from verifier.sim.behaviour import closed_loop, loaded_body
    from verifier.sim.contracts import run_metrics, tag_warnings
    from verifier.sim.mate import load_mate
    from verifier.sim.output import INSTALL_HINT, write_all
    from verifier.sim.vehicle import load_body

    low, high = limits.DT_S
    if args.dt is not None and not (math.isfinite(args.dt) and low <= args.dt <= high):
        raise UsageError(f"bvverify sim: error: --dt must be a number of seconds in {low:g}..{high:g}, got {args.dt:g}")
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        raise UsageError("bvverify sim: error: --duration must be a positive number of seconds")
    if args.duration is not None and args.duration > limits.MATE_DURATION_S:
        raise UsageError(f"bvverify sim: error: --duration must be at most {limits.MATE_DURATION_S:g} s")
    vehicle = load_spec(args.spec, models=args.models)
    target = Path(args.output)
    writable_directory("sim", target)
    body = load_body(Path(args.vehicle)) if args.vehicle else loaded_body(vehicle)
    mate_path = load_mate(args.mate)
    dt: float = body.control_tick if args.dt is None else args.dt
    duration = args.duration if args.duration is not None else mate_path.duration
    ticks = math.ceil(duration / dt - 1e-9)
    if ticks > MAX_TICKS:
        raise UsageError(f"bvverify sim: error: {ticks} ticks is more than the limit of {MAX_TICKS}; "
                         f"raise --dt or lower --duration")
    try:
        import matplotlib  # noqa: F401  (fail before simulating, not after)
    except ImportError:
        raise UsageError(f"bvverify sim: error: {INSTALL_HINT}") from None
    progress = _Progress(sys.stderr) if ticks >= PROGRESS_MIN_TICKS and sys.stderr.isatty() else None
    started = time.perf_counter()
    run = closed_loop(vehicle, body, mate_path, duration, dt, progress=progress)
    trajectory, verdicts = run.trajectory, run.claims
    seconds = time.perf_counter() - started
    figures, run_samples = run_metrics(trajectory, mate_path, body.axle_length)
    figures["contracts"] = [{"id": o.id, "status": o.status.value, "message": o.message} for o in verdicts]
    failure, written = None, []
    try:
        with replaced_directory(target) as staging:  # the six files whole, or the old ones
            written = [target / path.name for path in write_all(trajectory, mate_path, figures, run_samples, staging,
                                                                        vehicle.stimulus.sectors if vehicle.stimulus else ())]
    except OSError as error:  # raised after the summary
        failure = cannot_write("sim", target, error)
    for warning in tag_warnings(mate_path, body, trajectory.dt):
        sys.stderr.write(render_diagnostic(warning, {}) + "\n")

    out.write(f"simulated {vehicle.name} with body {body.file} against mate {mate_path.file}: "
              f"{duration:g} s in {len(trajectory.ticks)} ticks of {dt:g} s ({seconds:.2f} s)\n")
    actions = ", ".join(f"{name} {count}" for name, count in sorted(figures["actions"].items()))
    out.write(f"  wheel actions: {actions}\n")
    if figures["ambiguous_ticks"] or figures["none_ticks"]:
        out.write(f"  logic ambiguous on {figures['ambiguous_ticks']} ticks, no action on {figures['none_ticks']}: "
                  f"{trajectory.rule}\n")
    out.write(f"  minimum distance {figures['min_distance']:.3f} m at t = {figures['time_of_min_distance']:g} s "
              f"(over every sub-step sample); mate never in view on {figures['mate_out_of_view_ticks']} ticks\n")
    for name, phase in figures["phases"].items():
        if not phase["ticks"]:
            continue
        out.write(f"  phase {name}: {phase['ticks']} ticks, mate radial {phase['mean_mate_radial_speed']:+.3f} m/s, "
                  f"vehicle radial {phase['mean_vehicle_radial_speed']:+.3f} m/s, range rate "
                  f"{phase['mean_range_rate']:+.3f} m/s, min distance {phase['min_distance']:.3f} m\n")
    statistical = {c.id for c in vehicle.contracts if c.statistical is not None}
    for obligation in verdicts:
        note = (" (a statistical guarantee: one run refutes or proves nothing, and does not decide the exit code; "
                f"bvverify check decides statistical/{obligation.subject})" if obligation.subject in statistical else "")
        out.write(f"  {obligation.status.value:<8}  {obligation.id}  {obligation.message}{note}\n")
    if failure is not None:
        raise failure
    out.write("wrote " + ", ".join(display_path(path) for path in written) + "\n")
    universal = tuple(o for o in verdicts if o.subject not in statistical)
    return CheckReport(vehicle.file, vehicle.name, universal).exit_code
