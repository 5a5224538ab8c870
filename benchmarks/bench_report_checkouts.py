"""Benchmark: wall time of `bvverify report SPEC` in two or more checkouts, runs interleaved so that both
see the same machine load (issue 25: report draws the figures from check's own runs instead of
simulating every motion again).

Run:  .venv/bin/python benchmarks/bench_report_checkouts.py OLD_CHECKOUT NEW_CHECKOUT [--repeats 5]
          [--spec spec/opportunist_repaired.spec]

Each checkout needs its own .venv (./setup.sh).  Prints each checkout's median and every ratio to the
first checkout.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def one_run(checkout: Path, spec: str, extra: list[str]) -> float:
    with tempfile.TemporaryDirectory() as scratch:
        started = time.perf_counter()
        done = subprocess.run([str(checkout / ".venv" / "bin" / "bvverify"), "report", spec, "-o", f"{scratch}/r", *extra],
                              cwd=checkout, capture_output=True, text=True)
        elapsed = time.perf_counter() - started
    if done.returncode not in (0, 1):
        raise SystemExit(f"{checkout}: report exited {done.returncode}: {done.stderr[-500:]}")
    return elapsed


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("checkouts", nargs="+", type=Path)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--spec", default="spec/opportunist_repaired.spec")
    parser.add_argument("--beside", default=None, help="pass --beside SPEC to report")
    args = parser.parse_args()
    extra = ["--beside", args.beside] if args.beside else []
    times: dict[Path, list[float]] = {c: [] for c in args.checkouts}
    for checkout in args.checkouts:  # warm the file cache and the bytecode once
        one_run(checkout, args.spec, extra)
    for _ in range(args.repeats):
        for checkout in args.checkouts:
            times[checkout].append(one_run(checkout, args.spec, extra))
    first = statistics.median(times[args.checkouts[0]])
    print(f"bvverify report {args.spec} {' '.join(extra)}: median of {args.repeats} interleaved runs")
    for checkout in args.checkouts:
        median = statistics.median(times[checkout])
        runs = ", ".join(f"{t:.2f}" for t in times[checkout])
        print(f"  {checkout}: {median:.3f} s ({median / first:.2f}x the first)  [{runs}]")
    return 0


if __name__ == "__main__":
    sys.exit(main())
