"""Peak memory of ``bvverify sim`` against the tick count, up to its own limit (issue 29, item 3).

    python benchmarks/bench_sim_memory.py [--ticks 10000 100000 1000000] [--dt 0.01] [--keep DIR]

Each run is ``bvverify sim spec/opportunist.spec --mate models/mates/wandering.mate --dt DT --duration
TICKS*DT -o DIR`` in a subprocess of its own (so one run's memory is not another's); the peak resident
set size is read with ``resource.getrusage(RUSAGE_CHILDREN)`` after it (the largest child so far: the
runs go from small to large, so each row is that run's).  Prints ticks, wall seconds, peak RSS in MiB,
bytes per tick above the smallest run, and the size of the files written.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_once(ticks: int, dt: float, output: Path) -> tuple[float, float, int, int]:
    """Wall seconds, peak RSS in MiB, exit code and bytes written of one ``sim`` run of ``ticks`` ticks."""
    argv = [sys.executable, "-m", "verifier", "sim", "spec/opportunist.spec", "--mate", "models/mates/wandering.mate",
            "--dt", f"{dt:g}", "--duration", f"{ticks * dt:.6f}", "-o", str(output)]
    started = time.perf_counter()
    result = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, check=False)
    seconds = time.perf_counter() - started
    if result.returncode not in (0, 1, 3):
        raise SystemExit(f"sim exited {result.returncode}: {result.stderr[-2000:]}")
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    written = sum(path.stat().st_size for path in output.iterdir() if path.is_file())
    return seconds, peak, result.returncode, written


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--ticks", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    parser.add_argument("--dt", type=float, default=0.01)
    parser.add_argument("--keep", metavar="DIR", help="write the runs' outputs here (default: a temporary directory)")
    args = parser.parse_args()
    print("| ticks | wall s | peak RSS MiB | bytes/tick over the first row | output MB | exit |")
    print("|---|---|---|---|---|---|")
    first: tuple[int, float] | None = None
    with tempfile.TemporaryDirectory(prefix="bench-sim-memory-") as scratch:
        base = Path(args.keep) if args.keep else Path(scratch)
        for ticks in sorted(args.ticks):
            seconds, peak, code, written = run_once(ticks, args.dt, base / f"sim-{ticks}")
            per_tick = "-" if first is None else f"{(peak - first[1]) * 2**20 / (ticks - first[0]):.0f}"
            first = first or (ticks, peak)
            print(f"| {ticks} | {seconds:.1f} | {peak:.0f} | {per_tick} | {written / 1e6:.1f} | {code} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
