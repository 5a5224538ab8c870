"""``bvverify planar SPEC [--start LO..HI] [--bearing DEG] [--speed V] [--ring M] [--save-dir DIR]``: the spec's
``no-collision`` over every planar mate motion of a class, by a finite abstraction of the closed loop
(:mod:`verifier.sim.planar`).  Exit 0 proved (every horizon), 1 violated (a realised counterexample replayed in
the simulator), 3 unknown; 2 for a usage or spec error."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

if TYPE_CHECKING:
    from verifier.commands.common import Subparsers

__all__ = ["add_planar_parser", "run_planar"]


def add_planar_parser(subparsers: Subparsers) -> argparse.ArgumentParser:
    """Add the ``planar`` command to ``subparsers``."""
    from verifier.commands.common import add_models_option

    command = subparsers.add_parser(
        "planar", help="prove no-collision over every planar mate motion of a class (finite abstraction)",
        description="Prove or refute the spec's no-collision contract for every mate motion in the plane that starts "
                    "LO..HI m from the vehicle's start position within ±DEG of its start heading and moves at most "
                    "V m/s, for every horizon: reachability over a finite abstraction of the closed loop (the "
                    "mate's cell in the vehicle's frame, the wheel speeds) whose transitions over-approximate every "
                    "concrete tick.  An abstract counterexample is realised by a motion (written as a .mate file "
                    "the simulator replays with the same verdict) or shown spurious, never reported as a violation.  A circuit "
                    "that reads the tick context is not abstracted: a seeded adversarial search of motions of the "
                    "class may refute the contract, never prove it.",
        epilog="Verdict words: proved (every horizon), VIOLATED (a realised, replayed counterexample), UNKNOWN (every "
               "abstract counterexample tried was spurious, beyond the body or undecided; a circuit that reads the "
               "tick context or a body with a dead zone, searched and not refuted: a search never proves; another "
               "contract).  Exit 0 proved, 1 violated, 3 unknown, 2 usage or spec error.")
    command.add_argument("spec")
    command.add_argument("--contract", default="no-collision", metavar="ID",
                         help="the contract (a clearance of the whole run; default no-collision)")
    command.add_argument("--start", type=str, default=None, metavar="LO..HI",
                         help="the mate's start distance from the start position, in m (default: the fuzzer's least "
                              "start distance .. the farthest proximity radius)")
    command.add_argument("--bearing", type=float, default=180.0, metavar="DEG",
                         help="the mate starts within ±DEG of the start heading (default 180: anywhere around)")
    command.add_argument("--speed", type=float, default=None, metavar="V",
                         help="the mate's largest speed, m/s (default: the fuzzer's mate speed limit)")
    command.add_argument("--ring", type=float, default=None, metavar="M",
                         help="one grid of rings M m deep (sectors 2M wide, covering patches M/2) instead of the "
                              "default schedule (0.1 m, then 0.05 m halved within 1 m)")
    command.add_argument("--vehicle", metavar="FILE", help="the body (default models/vehicles/<vehicle name>.vehicle)")
    command.add_argument("--save-dir", metavar="DIR",
                         help="write the counterexample (or the motion an unknown verdict rests on) as "
                              "DIR/planar-<contract>.mate")
    add_models_option(command)
    return command


def run_planar(args: argparse.Namespace, out: TextIO) -> int:
    """Decide and print the verdict; exit like check (0 proved, 1 violated, 3 unknown)."""
    from verifier.commands.common import UsageError, cannot_write, writable_directory
    from verifier.commands.headon import _range
    from verifier.lang.files import replaced_directory, write_atomically
    from verifier.fuzz.families import limits_for
    from verifier.lang.loader import load_spec
    from verifier.results import Status
    from verifier.sim.behaviour import loaded_body
    from verifier.sim.planar import GRIDS, PlanarClass, PlanarGrid
    from verifier.sim.planar_paths import prove_planar
    from verifier.sim.vehicle import load_body

    if not (math.isfinite(args.bearing) and 0 < args.bearing <= 180):
        raise UsageError(f"bvverify planar: error: --bearing must be in (0, 180] degrees, not {args.bearing:g}")
    if args.speed is not None and not (math.isfinite(args.speed) and 0 <= args.speed <= 10):
        raise UsageError(f"bvverify planar: error: --speed must be 0..10 m/s, not {args.speed:g}")
    if args.ring is not None and not (math.isfinite(args.ring) and 0.01 <= args.ring <= 1):
        raise UsageError(f"bvverify planar: error: --ring must be 0.01..1 m, not {args.ring:g}")
    if args.save_dir:
        writable_directory("planar", args.save_dir)
    vehicle = load_spec(args.spec, models=args.models)
    contract = next((c for c in vehicle.contracts if c.id == args.contract), None)
    if contract is None:
        raise UsageError(f"bvverify planar: error: {args.spec} has no contract {args.contract!r}")
    body = load_body(Path(args.vehicle)) if args.vehicle else loaded_body(vehicle)
    limits = limits_for(body)
    start = (_range(args.start) if args.start else
             (limits.min_start_distance, body.proximity_radii[-1]))
    if start[0] > 100:
        raise UsageError(f"bvverify planar: error: --start wants LO..HI within 100 m, not {args.start}")
    speed = limits.max_speed if args.speed is None else args.speed
    klass = PlanarClass(start, math.radians(args.bearing), speed)
    grids = GRIDS if args.ring is None else (PlanarGrid(args.ring, 2 * args.ring, args.ring / 2),)
    result = prove_planar(vehicle, body, contract, klass, grids)
    word = {Status.PROVED: "proved", Status.VIOLATED: "VIOLATED"}.get(result.status, "UNKNOWN")
    out.write(f"bvverify planar {args.spec}: {vehicle.name}, {klass.text()}\n")
    out.write(f"  {word:<9} planar/{contract.id}  {result.message}\n")
    if result.mate is not None:
        if args.save_dir:
            name = f"planar-{contract.id}.mate"
            try:
                with replaced_directory(Path(args.save_dir)) as staging:
                    write_atomically(staging / name, result.mate)
            except OSError as error:
                raise cannot_write("planar", args.save_dir, error) from None
            shown = Path(args.save_dir) / name
            out.write(f"  saved {shown}; replay: bvverify sim {args.spec} --mate {shown} -o DIR\n")
        else:
            out.write("".join(f"    {line}\n" for line in result.mate.splitlines() if not line.startswith("#")))
    return {Status.PROVED: 0, Status.VIOLATED: 1}.get(result.status, 3)
