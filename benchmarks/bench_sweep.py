"""Sweep throughput: cells per second serially, on 1 and on 2 local Dask workers, and per worker; then what
one cell's time is made of.

    python benchmarks/bench_sweep.py [--spec SPEC] [--vary KEY=LO:HI:N ...] [--examples N] [--workers 0,1,2]

Each configuration is one whole ``bvverify sweep`` process (start-up, loading, the one-tick check of every
cell, the LocalCluster's start and stop included), timed from outside, each writing a fresh table in a
temporary directory; the tables are compared byte for byte.  ``cells/s`` is cells over that wall time;
``per worker`` divides it by the workers (serial: 1).  The fixed cost of each configuration is the wall
time of a one-cell sweep without fuzzing; ``marginal`` is cells over the wall time less that.  ``CPU`` is
the processor time of the sweep and its worker processes per cell, beyond the fixed cost's: on a machine
shared with other jobs, what the wall-clock figures cannot show.  The breakdown times one cell's parts in this process
(the base body): the closed loop on each simulated motion, and the fuzz run of each contract (examples and
shrink calls).  It prints figures; no test times anything.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SPEC = "spec/opportunist_follower.spec"
VARY = ["speed_step=0.075:0.15:4", "axle_length=0.15:0.25:3", "seed=0,1"]


def _cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)  # every waited-for descendant: the sweep and its workers
    return usage.ru_utime + usage.ru_stime


def sweep(spec: str, vary: list[str], examples: int, workers: int, table: Path) -> tuple[float, float, str]:
    """Wall seconds, CPU seconds (the sweep process and its Dask workers) and the standard output of one sweep."""
    command = [sys.executable, "-m", "verifier", "sweep", spec, "-o", str(table), "--examples", str(examples),
               "--workers", str(workers), *(f"--vary={v}" for v in vary)]
    cpu = _cpu()
    started = time.perf_counter()
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    seconds = time.perf_counter() - started
    if done.returncode not in (0, 1, 3):
        raise SystemExit(f"bench_sweep: {' '.join(command)} exited {done.returncode}:\n{done.stderr}")
    return seconds, _cpu() - cpu, done.stdout


def breakdown(spec: str, examples: int) -> None:
    from verifier.fuzz.families import limits_for
    from verifier.fuzz.properties import Context, check_motion
    from verifier.fuzz.runner import run_property
    from verifier.lang.loader import load_spec
    from verifier.sim.behaviour import default_body_path
    from verifier.sim.mate import load_mate
    from verifier.sim.vehicle import load_body

    started = time.perf_counter()
    vehicle = load_spec(ROOT / spec)
    body = load_body(default_body_path(vehicle))
    print(f"one cell, base body, in this process (loading the spec: {time.perf_counter() - started:.2f} s, once per sweep)")
    context = Context(vehicle, body)
    total = 0.0
    for shown, _ in vehicle.simulations:
        mate_path = load_mate(str(ROOT / shown))
        started = time.perf_counter()
        for contract in vehicle.contracts:
            check_motion(contract.id, context, mate_path, key=shown)
        seconds = time.perf_counter() - started
        total += seconds
        print(f"  simulate {shown:<32} {seconds:6.2f} s  ({mate_path.duration:g} s of motion, every contract judged)")
    for contract in vehicle.contracts:
        result = run_property(contract.id, context, limits_for(body), examples, 0)
        total += result.seconds
        print(f"  fuzz     {contract.id:<32} {result.seconds:6.2f} s  ({result.examples} examples + "
              f"{result.shrink_calls} shrink calls{', failed' if result.failure else ''})")
    print(f"  total {total:.2f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--spec", default=SPEC)
    parser.add_argument("--vary", action="append", help=f"an axis (repeatable; default {' '.join(VARY)})")
    parser.add_argument("--examples", type=int, default=20)
    parser.add_argument("--workers", default="0,1,2", help="comma-separated worker counts (0: serial, no Dask)")
    args = parser.parse_args()
    vary = args.vary or VARY
    counts = [int(w) for w in args.workers.split(",")]
    print(f"{args.spec}: --vary {' --vary '.join(vary)} --examples {args.examples}")
    print(f"  load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} CPUs")
    tables = {}
    with tempfile.TemporaryDirectory() as scratch:
        cells = 0
        for workers in counts:
            table = Path(scratch) / f"w{workers}.csv"
            fixed, fixed_cpu, _ = sweep(args.spec, [], 0, workers, Path(scratch) / f"fixed{workers}.csv")
            seconds, cpu, out = sweep(args.spec, vary, args.examples, workers, table)
            tables[workers] = table.read_bytes()
            cells = int(out.split(" cell(s)")[0].rsplit(": ", 1)[1])
            rate = cells / seconds
            marginal = cells / (seconds - fixed) if seconds > fixed else float("nan")
            label = "serial (no Dask)" if workers == 0 else f"{workers} Dask worker(s)"
            print(f"  {label:<18} {cells} cells in {seconds:6.1f} s: {rate:5.2f} cells/s, "
                  f"{rate / max(1, workers):5.2f} per worker; fixed cost {fixed:4.1f} s, marginal "
                  f"{marginal:5.2f} cells/s, {marginal / max(1, workers):5.2f} per worker; CPU "
                  f"{(cpu - fixed_cpu) / cells:4.2f} s per cell beyond the fixed {fixed_cpu:4.1f} s")
    same = len(set(tables.values())) == 1
    print(f"  tables byte-identical across {', '.join(map(str, counts))} worker(s): {'yes' if same else 'NO'}")
    breakdown(args.spec, args.examples)


if __name__ == "__main__":
    main()
