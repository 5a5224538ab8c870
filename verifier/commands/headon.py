"""``bvverify headon SPEC [--horizon H] [--start LO..HI] [--speed V] [--save FILE]``: the spec's
``no-collision`` contract over every head-on mate motion of a class, by bounded model checking
(:mod:`verifier.sim.headon`).  Exit 0 proved (up to the horizon), 1 violated (the counterexample
replayed in the simulator), 3 unknown; 2 for a usage or spec error."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

if TYPE_CHECKING:
    from verifier.commands.common import Subparsers

__all__ = ["add_headon_parser", "run_headon"]

MAX_HORIZON = 200


def _range(text: str) -> tuple[float, float]:
    from verifier.commands.common import UsageError

    low, sep, high = text.partition("..")
    try:
        values = (float(low), float(high)) if sep else (float(text), float(text))
    except ValueError:
        raise UsageError(f"bvverify headon: error: --start wants LO..HI in metres, not {text!r}") from None
    if not all(math.isfinite(v) for v in values) or not 0 < values[0] <= values[1] <= 1000:
        raise UsageError(f"bvverify headon: error: --start wants 0 < LO <= HI <= 1000 m, not {text!r}")
    return values


def add_headon_parser(subparsers: Subparsers) -> argparse.ArgumentParser:
    """Add the ``headon`` command to ``subparsers``."""
    from verifier.commands.common import add_models_option

    command = subparsers.add_parser(
        "headon", help="prove no-collision over every head-on mate motion of a class (bounded model checking)",
        description="Prove the spec's no-collision contract for every mate motion on the vehicle's heading line "
                    "that starts LO..HI m ahead and moves at most V m/s, changing speed at tick boundaries, up to H "
                    "control ticks: z3 over the closed loop (distance, wheel speeds, the window the body samples) "
                    "with the circuit's decisions on every head-on window computed by the interpreter.  A "
                    "counterexample is written as a .mate file and replayed in the simulator.")
    command.add_argument("spec")
    command.add_argument("--horizon", type=int, default=20, metavar="H",
                         help=f"control ticks to cover (default 20, at most {MAX_HORIZON}); nothing is claimed after")
    command.add_argument("--start", type=str, default=None, metavar="LO..HI",
                         help="the mate's start distance ahead, in m (default: 1.0 .. the farthest proximity radius)")
    command.add_argument("--speed", type=float, default=None, metavar="V",
                         help="the mate's largest speed along the line, m/s (default: the fuzzer's mate speed limit)")
    command.add_argument("--contract", default="no-collision", metavar="ID",
                         help="the contract with the clearance guarantee (default no-collision)")
    command.add_argument("--vehicle", metavar="FILE", help="the body (default models/vehicles/<vehicle name>.vehicle)")
    command.add_argument("--save", metavar="FILE", help="write the counterexample (or the motion that leaves the "
                                                        "line) as a .mate file")
    add_models_option(command)
    return command


def run_headon(args: argparse.Namespace, out: TextIO) -> int:
    """Decide and print the verdict; exit like check (0 proved, 1 violated, 3 unknown)."""
    from verifier.commands.common import UsageError, cannot_write, not_an_input
    from verifier.lang.files import check_output_file, write_atomically
    from verifier.fuzz.families import limits_for
    from verifier.lang.loader import load_spec
    from verifier.results import Status
    from verifier.sim.behaviour import default_body_path, loaded_body
    from verifier.sim.headon import headon_no_collision
    from verifier.sim.vehicle import load_body

    if not 1 <= args.horizon <= MAX_HORIZON:
        raise UsageError(f"bvverify headon: error: --horizon must be 1..{MAX_HORIZON}, not {args.horizon}")
    if args.speed is not None and not (math.isfinite(args.speed) and 0 <= args.speed <= 1000):
        raise UsageError(f"bvverify headon: error: --speed must be 0..1000 m/s, not {args.speed:g}")
    if args.save:
        try:
            check_output_file(Path(args.save))
        except OSError as error:
            raise cannot_write("headon", args.save, error) from None
    vehicle = load_spec(args.spec, models=args.models)
    contract = next((c for c in vehicle.contracts if c.id == args.contract), None)
    if contract is None or not any(g.name == "clearance" for g in contract.guarantees):
        raise UsageError(f"bvverify headon: error: {args.spec} has no contract {args.contract!r} with a clearance "
                         f"guarantee")
    body_path = Path(args.vehicle) if args.vehicle else default_body_path(vehicle)
    body = load_body(body_path) if args.vehicle else loaded_body(vehicle)
    not_an_input("headon", [args.save], vehicle, (str(body_path), "body"))
    start = _range(args.start) if args.start else (min(1.0, body.proximity_radii[-1]), body.proximity_radii[-1])
    speed = limits_for(body).max_speed if args.speed is None else args.speed
    result = headon_no_collision(vehicle, body, contract, args.horizon, start, speed)
    word = {Status.PROVED: "proved", Status.VIOLATED: "VIOLATED", Status.UNKNOWN: "UNKNOWN"}[result.status]
    out.write(f"bvverify headon {args.spec}: {vehicle.name}, contract {contract.id}, {result.windows} head-on windows\n")
    out.write(f"  {word:<9} headon/{contract.id}  {result.message}\n")
    if result.mate is not None:
        if args.save:
            try:
                write_atomically(Path(args.save), result.mate)
            except OSError as error:
                raise cannot_write("headon", args.save, error) from None
            out.write(f"  saved the motion to {args.save}; replay: bvverify sim {args.spec} --mate {args.save} -o DIR\n")
        else:
            out.write("".join(f"    {line}\n" for line in result.mate.splitlines() if not line.startswith("#")))
    return {Status.PROVED: 0, Status.VIOLATED: 1}.get(result.status, 3)
