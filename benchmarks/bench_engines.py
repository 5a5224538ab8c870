"""Benchmark: `bvverify check --engine smt` beside `--engine enumerate` (and `auto`), in the same run,
on both Opportunist specs and on synthetic specs, with the import floor (`python -c "import z3, lark"`).

Run:  nice .venv/bin/python benchmarks/bench_engines.py [--repeats 5] [--sizes 11:4,1000:4,100:8]

Each command is a whole process, `check SPEC --only KIND ...` over the seven solver kinds (the
behaviour simulations are left out: they are the same for every engine); runs are interleaved so
load on the machine hits every command alike.  Printed: median wall and CPU seconds (CPU of the child
process), x floor (CPU), and each command's exit code and obligation counts.  Synthetic specs are
made by benchmarks/bench_report.py's generator (N neurons, window W, 3 sectors, 3 levels).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
KINDS = ("table", "action", "perception", "situation", "determinism", "realizability", "coverage")


def timed(command: list[str]) -> tuple[float, float, int, str]:
    """Wall seconds, child CPU seconds, exit code and stdout of one run."""
    started = time.perf_counter()
    before = os.times()
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, check=False)
    after = os.times()
    cpu = (after.children_user - before.children_user) + (after.children_system - before.children_system)
    return time.perf_counter() - started, cpu, done.returncode, done.stdout


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--sizes", default="11:4,1000:4,100:8", help="synthetic N:W pairs")
    parser.add_argument("--engines", default="smt,enumerate,auto")
    args = parser.parse_args()
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_report import synthetic_spec

    python = sys.executable
    only = [a for k in KINDS for a in ("--only", k)]
    with tempfile.TemporaryDirectory() as tmp:
        specs = [("opportunist", "spec/opportunist.spec"), ("repaired", "spec/opportunist_repaired.spec")]
        for pair in args.sizes.split(","):
            n, w = (int(x) for x in pair.split(":"))
            path = Path(tmp) / f"synthetic-N{n}-W{w}.spec"
            path.write_text(synthetic_spec(n, 1, w), "utf-8")
            specs.append((f"N={n} W={w}", str(path)))
        commands: dict[str, list[str]] = {"floor: import z3, lark": [python, "-c", "import z3, lark"]}
        for name, spec in specs:
            for engine in args.engines.split(","):
                commands[f"{name} {engine}"] = [python, "-m", "verifier", "check", spec, "--json", "--engine", engine,
                                                *only]
        samples: dict[str, list[tuple[float, float]]] = {name: [] for name in commands}
        outcome: dict[str, str] = {}
        for _ in range(args.repeats):
            for name, command in commands.items():
                wall, cpu, code, out = timed(command)
                samples[name].append((wall, cpu))
                if out.startswith("{"):
                    summary = json.loads(out)["summary"]
                    outcome[name] = f"exit {code}: {summary['proved']}p {summary['violated']}v {summary['unknown']}u"
                else:
                    outcome[name] = f"exit {code}"
    floor = statistics.median(cpu for _, cpu in samples["floor: import z3, lark"])
    print(f"{'command':<32} {'wall s':>8} {'cpu s':>8} {'x floor':>8}   outcome   ({args.repeats} runs each, interleaved)")
    for name, values in samples.items():
        wall = statistics.median(w for w, _ in values)
        cpu = statistics.median(c for _, c in values)
        print(f"{name:<32} {wall:>8.3f} {cpu:>8.3f} {cpu / floor:>8.2f}   {outcome.get(name, '')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
