"""Benchmark: `bvverify report` on the Opportunist specs and on synthetic specs with hundreds of neurons.

Run:  .venv/bin/python benchmarks/bench_report.py [--neurons 300] [--seed 1] [--keep DIR]

A synthetic spec is made by benchmarks/generate.py (layers of neurons in partitions inside a
horizontal and a depth partition, like Opportunist; three sectors and three levels, window 4 unless
--window; a table of the computed final potentials with a few cells perturbed), inlined into one
file.  The report skips what is above the limits in `verifier.report.data.REPORT_LIMITS` and says so; this
prints what it skipped.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))


def synthetic_spec(neurons: int = 300, seed: int = 1, window: int = 4, layers: int = 4, fan_in: int = 3) -> str:
    """A valid one-file spec with ``neurons`` neurons (four of them outputs) in ``layers`` hidden layers
    (benchmarks/generate.py, three sectors, three levels, no recurrent synapses)."""
    from generate import Shape, single_file_spec

    return single_file_spec(Shape(neurons=neurons, window=window, seed=seed, layers=layers, fan_in=fan_in))


def run(spec: Path, out: Path) -> tuple[int, float, dict[str, float]]:
    from verifier.obligations.runner import run_checks
    from verifier.lang.loader import load_spec
    from verifier.report.write import build_files, write_report

    phases: dict[str, float] = {}
    started = time.perf_counter()
    vehicle = load_spec(spec)
    phases["load"] = time.perf_counter() - started
    t = time.perf_counter()
    report = run_checks(vehicle)
    phases["check"] = time.perf_counter() - t
    t = time.perf_counter()
    files, code = build_files(vehicle, report)
    phases["render"] = time.perf_counter() - t
    t = time.perf_counter()
    write_report(files, out)
    phases["write"] = time.perf_counter() - t
    return code, time.perf_counter() - started, phases


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--neurons", type=int, action="append", help="synthetic sizes (default 60 and 300)")
    parser.add_argument("--window", type=int, default=4)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--keep", help="write the reports below this directory instead of a temporary one")
    args = parser.parse_args()
    sizes = args.neurons or [60, 300]
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(args.keep) if args.keep else Path(tmp)
        cases = [(ROOT / "spec/opportunist.spec", "opportunist"), (ROOT / "spec/opportunist_repaired.spec", "repaired")]
        for n in sizes:
            spec = base / f"synthetic-{n}.spec"
            spec.parent.mkdir(parents=True, exist_ok=True)
            spec.write_text(synthetic_spec(n, args.seed, args.window), "utf-8")
            cases.append((spec, f"synthetic-{n}"))
        print(f"{'spec':<22} {'exit':>4} {'total s':>8}  phases (s)                                      skipped")
        for spec, name in cases:
            out = base / "reports" / name
            code, total, phases = run(spec, out)
            doc = json.loads((out / "report.json").read_text("utf-8"))
            skipped = ", ".join(s["part"] for s in doc["report"]["skipped"]) or "-"
            size = sum(p.stat().st_size for p in out.iterdir()) // 1024
            print(f"{name:<22} {code:>4} {total:>8.2f}  " + " ".join(f"{k} {v:.2f}" for k, v in phases.items())
                  + f"  ({size} KiB)  {skipped}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
