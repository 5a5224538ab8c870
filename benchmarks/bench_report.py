"""Benchmark: `bvverify report` on the Opportunist specs and on synthetic specs with hundreds of neurons.

Run:  .venv/bin/python benchmarks/bench_report.py [--neurons 300] [--seed 1] [--keep DIR]
      .venv/bin/python benchmarks/bench_report.py --processes 5 [--before CHECKOUT]

``--processes N``: instead, ``bvverify report SPEC -o DIR`` on both committed specs as whole processes, N runs
each interleaved with the import floor (``python -c "import z3, lark, networkx"``): median wall and CPU seconds
(user + system of the process and its children, ``dot`` included) and their ratios to the floor's; with
``--before CHECKOUT`` the same commands in that checkout (its own verifier package) too.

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


def process_once(argv: list[str], root: Path) -> tuple[float, float]:
    """Wall and CPU seconds (user + system, the children's included) of one process run in ``root``."""
    import resource
    import subprocess

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    subprocess.run(argv, cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def processes(repeats: int, before: Path | None) -> int:
    import statistics

    floor = [sys.executable, "-c", "import z3, lark, networkx"]
    runs: dict[str, tuple[list[str] | None, Path]] = {"import floor (z3, lark, networkx)": (floor, ROOT)}
    for spec in ("spec/opportunist.spec", "spec/opportunist_repaired.spec"):
        runs[f"report {spec}"] = (None, ROOT)
        if before is not None:
            runs[f"  before: report {spec}"] = (None, before.resolve())
    walls: dict[str, list[float]] = {name: [] for name in runs}
    cpus: dict[str, list[float]] = {name: [] for name in runs}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeats):  # interleaved: the machine's load hits every command alike
            for name, (argv, root) in runs.items():
                if argv is None:
                    spec = name.split("report ", 1)[1]
                    argv = [sys.executable, "-m", "verifier", "report", spec, "-o", f"{tmp}/{k}-{len(walls[name])}"]
                wall, cpu = process_once(argv, root)
                walls[name].append(wall)
                cpus[name].append(cpu)
    base_wall, base_cpu = (statistics.median(v["import floor (z3, lark, networkx)"]) for v in (walls, cpus))
    print(f"{'command':<48} {'wall s':>7} {'x floor':>8} {'CPU s':>7} {'x floor':>8}   ({repeats} runs each, medians)")
    for name in runs:
        wall, cpu = statistics.median(walls[name]), statistics.median(cpus[name])
        print(f"{name:<48} {wall:>7.3f} {wall / base_wall:>8.2f} {cpu:>7.3f} {cpu / base_cpu:>8.2f}")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--neurons", type=int, action="append", help="synthetic sizes (default 60 and 300)")
    parser.add_argument("--window", type=int, default=4)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--keep", help="write the reports below this directory instead of a temporary one")
    parser.add_argument("--processes", type=int, metavar="N",
                        help="time whole `report` processes on the committed specs beside the floor instead")
    parser.add_argument("--before", type=Path, metavar="CHECKOUT", help="with --processes: also in this checkout")
    args = parser.parse_args()
    if args.processes:
        return processes(args.processes, args.before)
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
