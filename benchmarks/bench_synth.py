"""Benchmark: `bvverify synth` for the Opportunist circuits, median of N runs, each run checked
against the committed circuit file (synthesis must reproduce it byte for byte).

Run:  .venv/bin/python benchmarks/bench_synth.py [--repeats N] [--repaired] [--before CHECKOUT]
Targets (issue 30): synth spec/opportunist.spec within 5 s, the repaired spec within 10 s, on a 2-core
machine; the import floor (``python -c "import z3, lark, networkx"``) is measured in the same run, its
runs interleaved with the synth runs.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SPECS = {
    "spec/opportunist.spec": "models/opportunist/circuit.bvm",
    "spec/opportunist_repaired.spec": "models/opportunist_repaired/circuit.bvm",
}


def synth_once(spec: str, committed: str, root: Path = ROOT) -> tuple[float, bool]:
    """Seconds of one whole `bvverify synth spec -o tmp` (start-up included) run in the checkout ``root`` (its
    own ``verifier`` package and spec), and whether the file it wrote is identical to that checkout's
    committed one."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "circuit.bvm"
        started = time.perf_counter()
        subprocess.run([sys.executable, "-m", "verifier", "synth", spec, "-o", str(out)], cwd=root,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
        seconds = time.perf_counter() - started
        same = out.is_file() and out.read_bytes() == (root / committed).read_bytes()
    return seconds, same


FLOOR: list[float] = []


def floor_once() -> float:
    """Seconds of ``python -c "import z3, lark, networkx"``: what any command costs before it does anything."""
    started = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import z3, lark, networkx"], cwd=ROOT, check=True)
    return time.perf_counter() - started


def report(spec: str, repeats: int, before: Path | None) -> list[str]:
    runs, earlier = [], []
    for _ in range(repeats):
        FLOOR.append(floor_once())
        if before is not None:
            earlier.append(synth_once(spec, SPECS[spec], before))
        runs.append(synth_once(spec, SPECS[spec]))
    lines = []
    for name, done in (("synth " + spec, runs), (f"  before ({before})", earlier)):
        if not done:
            continue
        times = [seconds for seconds, _ in done]
        identical = all(same for _, same in done)
        lines.append(f"{name:<40} {statistics.median(times):>9.3f} {min(times):>7.3f}   "
                     f"({repeats} runs; output identical to the committed circuit every time: {identical})")
    return lines


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--repaired", action="store_true", help="also time spec/opportunist_repaired.spec")
    parser.add_argument("--before", type=Path, metavar="CHECKOUT",
                        help="also time the same synth in another checkout (e.g. the main branch), interleaved")
    args = parser.parse_args()
    print(f"{'command':<40} {'median s':>9} {'min s':>7}   (cores: {os.cpu_count()})")
    print("\n".join(report("spec/opportunist.spec", args.repeats, args.before)))
    if args.repaired:
        print("\n".join(report("spec/opportunist_repaired.spec", args.repeats, args.before)))
    print(f"{'import floor (z3, lark, networkx)':<40} {statistics.median(FLOOR):>9.3f} {min(FLOOR):>7.3f}   "
          f"({len(FLOOR)} runs, interleaved)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
