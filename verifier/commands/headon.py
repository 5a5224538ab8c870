"""``bvverify headon SPEC [--contract ID]... [--horizon H] [--start LO..HI] [--speed V] [--induction K]
[--save FILE] [--save-dir DIR]``: the spec's closed-loop contracts over every head-on mate motion of a class, in z3
(:mod:`verifier.sim.headon`).  Exit 0 every contract proved (bounded or unbounded), 1 some violated (its
counterexample replayed in the simulator), 3 otherwise; 2 for a usage or spec error."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

if TYPE_CHECKING:
    from verifier.commands.common import Subparsers

__all__ = ["add_headon_parser", "run_headon"]

MAX_HORIZON = 200
MAX_INDUCTION = 30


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
    from verifier.commands.common import add_models_option, positive_seconds

    command = subparsers.add_parser(
        "headon", help="prove the closed-loop contracts over every head-on mate motion of a class (z3)",
        description="Prove or refute the spec's closed-loop contracts for every mate motion on the vehicle's "
                    "heading line that starts LO..HI m ahead and moves at most V m/s, changing speed at tick "
                    "boundaries: bounded model checking in z3 up to H control ticks (distance, wheel speeds, the "
                    "window the body samples, the episodes and sums the contracts take), with the circuit's "
                    "decision on every head-on window computed by the interpreter, and k-induction for all "
                    "horizons where the claim is one of each tick (a clearance).  A counterexample is a .mate "
                    "motion the simulator replays with the same verdict and figures.",
        epilog="Verdict words: proved (bounded: up to H ticks; unbounded: every horizon, by k-induction), VIOLATED "
               "(a replayed counterexample), UNKNOWN (the design turns on a motion of the class, which leaves the "
               "line; a violation only beyond the body or at exact thresholds; no motion of the class exercises "
               "the contract; a time limit).  Exit 0 all proved, 1 some violated, 3 otherwise, 2 usage or spec "
               "error.")
    command.add_argument("spec")
    command.add_argument("--contract", action="append", metavar="ID",
                         help="a contract to decide (repeatable; default: every contract of the spec)")
    command.add_argument("--horizon", type=int, default=30, metavar="H",
                         help=f"control ticks of the bounded check (default 30, at most {MAX_HORIZON})")
    command.add_argument("--start", type=str, default=None, metavar="LO..HI",
                         help="the mate's start distance ahead, in m (default: 1.0 .. the farthest proximity radius)")
    command.add_argument("--speed", type=float, default=None, metavar="V",
                         help="the mate's largest speed along the line, m/s (default: the fuzzer's mate speed limit)")
    command.add_argument("--induction", type=int, default=10, metavar="K",
                         help=f"the deepest k-induction tried for an unbounded proof (default 10, at most "
                              f"{MAX_INDUCTION}, below H; 0: bounded only)")
    command.add_argument("--timeout", type=positive_seconds, default=120.0, metavar="SECONDS",
                         help="time limit per solver query (default 120); reached, the verdict is unknown")
    command.add_argument("--vehicle", metavar="FILE", help="the body (default models/vehicles/<vehicle name>.vehicle)")
    command.add_argument("--save", metavar="FILE",
                         help="write the first contract's counterexample (or the motion its unknown verdict rests on) "
                              "as a .mate file")
    command.add_argument("--save-dir", metavar="DIR",
                         help="write each counterexample (and each motion an unknown verdict rests on) as "
                              "DIR/headon-<contract>.mate")
    add_models_option(command)
    return command


def run_headon(args: argparse.Namespace, out: TextIO) -> int:
    """Decide and print the verdicts; exit like check (0 proved, 1 violated, 3 unknown)."""
    from verifier.commands.common import UsageError, cannot_write, not_an_input, writable_directory, writable_file
    from verifier.lang.files import replaced_directory, write_atomically
    from verifier.fuzz.families import limits_for
    from verifier.lang.loader import load_spec
    from verifier.results import Status
    from verifier.sim.behaviour import default_body_path, loaded_body
    from verifier.sim.headon import HeadOnClass, prove_headon
    from verifier.sim.vehicle import load_body

    if not 1 <= args.horizon <= MAX_HORIZON:
        raise UsageError(f"bvverify headon: error: --horizon must be 1..{MAX_HORIZON}, not {args.horizon}")
    if not 0 <= args.induction <= MAX_INDUCTION:
        raise UsageError(f"bvverify headon: error: --induction must be 0..{MAX_INDUCTION}, not {args.induction}")
    if args.speed is not None and not (math.isfinite(args.speed) and 0 <= args.speed <= 1000):
        raise UsageError(f"bvverify headon: error: --speed must be 0..1000 m/s, not {args.speed:g}")
    if args.save_dir:
        writable_directory("headon", args.save_dir)
    if args.save:
        writable_file("headon", args.save)
    vehicle = load_spec(args.spec, models=args.models)
    known = [c.id for c in vehicle.contracts]
    for name in args.contract or ():
        if name not in known:
            raise UsageError(f"bvverify headon: error: {args.spec} has no contract {name!r} (it has: "
                             f"{', '.join(known) or 'none'})")
    chosen = [c for c in vehicle.contracts if not args.contract or c.id in args.contract]
    if not chosen:
        raise UsageError(f"bvverify headon: error: {args.spec} declares no contract")
    body_path = Path(args.vehicle) if args.vehicle else default_body_path(vehicle)
    body = load_body(body_path) if args.vehicle else loaded_body(vehicle)
    not_an_input("headon", [args.save], vehicle, (str(body_path), "body"))
    start = _range(args.start) if args.start else (min(1.0, body.proximity_radii[-1]), body.proximity_radii[-1])
    speed = limits_for(body).max_speed if args.speed is None else args.speed
    klass = HeadOnClass(start, speed, args.horizon)
    induction = min(args.induction, args.horizon - 1)
    results = [prove_headon(vehicle, body, c, klass, induction, int(args.timeout * 1000)) for c in chosen]
    out.write(f"bvverify headon {args.spec}: {vehicle.name}, {klass.text(body.control_tick)}\n")
    saved: dict[str, str] = {}
    for contract, result in zip(chosen, results):
        word = {Status.PROVED: "proved", Status.VIOLATED: "VIOLATED"}.get(result.status, "UNKNOWN")
        extent = f" [{result.extent}]" if result.status is Status.PROVED else ""
        statistical = (" (the contract is statistical: this is its guarantees on every head-on motion, which "
                       "neither proves nor refutes its probability)" if contract.statistical is not None else "")
        out.write(f"  {word:<9} headon/{contract.id}{extent}  {result.message}{statistical}\n")
        if result.mate is not None:
            saved[f"headon-{contract.id}.mate"] = result.mate
            if not args.save_dir and not args.save:
                out.write("".join(f"    {line}\n" for line in result.mate.splitlines() if not line.startswith("#")))
    if args.save and saved:
        first = next(iter(saved.values()))
        try:
            write_atomically(Path(args.save), first)
        except OSError as error:
            raise cannot_write("headon", args.save, error) from None
        out.write(f"  saved the motion of {next(iter(saved))[len('headon-'):-len('.mate')]} to {args.save}; replay: "
                  f"bvverify sim {args.spec} --mate {args.save} -o DIR\n")
    if args.save_dir and saved:
        try:
            with replaced_directory(Path(args.save_dir)) as staging:
                for name, text in saved.items():
                    write_atomically(staging / name, text)
        except OSError as error:
            raise cannot_write("headon", args.save_dir, error) from None
        for name in saved:
            shown = Path(args.save_dir) / name
            out.write(f"  saved {shown}; replay: bvverify sim {args.spec} --mate {shown} -o DIR\n")
    counts = {status: sum(1 for r in results if r.status is status) for status in Status}
    unbounded = sum(1 for r in results if r.extent == "unbounded")
    out.write(f"summary: {counts[Status.PROVED]} proved ({unbounded} unbounded), {counts[Status.VIOLATED]} violated, "
              f"{len(results) - counts[Status.PROVED] - counts[Status.VIOLATED]} unknown\n")
    if counts[Status.VIOLATED]:
        return 1
    return 0 if counts[Status.PROVED] == len(results) else 3
