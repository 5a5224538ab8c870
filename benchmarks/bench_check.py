"""Benchmark: a whole `bvverify check` on both Opportunist specs beside the interpreter-plus-imports
floor (`python -c "import z3, lark, networkx"`), measured in the same run, and one `bvverify synth`.

Run:  .venv/bin/python benchmarks/bench_check.py [--repeats N] [--synth-repeats N] [--no-synth] [--before CHECKOUT]
Targets (issue 3): check within 0.5 s and within 2x the floor (the follower, issue 26: within 2x); synth within 10 s on 2 cores
(the synth line is the median of --synth-repeats runs; benchmarks/bench_synth.py times it alone).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def timed(command: list[str], root: Path = ROOT) -> float:
    started = time.perf_counter()
    subprocess.run(command, cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    return time.perf_counter() - started


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=11)
    parser.add_argument("--synth-repeats", type=int, default=3)
    parser.add_argument("--no-synth", action="store_true")
    parser.add_argument("--before", type=Path, metavar="CHECKOUT",
                        help="also time each check in this checkout (its own verifier package and specs), interleaved")
    args = parser.parse_args()
    python = sys.executable
    commands = {
        "floor: import z3, lark, networkx": [python, "-c", "import z3, lark, networkx"],
        "check spec/opportunist.spec": [python, "-m", "verifier", "check", "spec/opportunist.spec"],
        "check spec/opportunist_repaired.spec": [python, "-m", "verifier", "check", "spec/opportunist_repaired.spec"],
    }
    if (ROOT / "spec" / "opportunist_follower.spec").is_file():  # issue 26: within 2x the floor
        commands["check spec/opportunist_follower.spec"] = [python, "-m", "verifier", "check",
                                                            "spec/opportunist_follower.spec"]
    roots = {name: ROOT for name in commands}
    if args.before is not None:
        for name in [n for n in commands if n.startswith("check ")]:
            roots[f"  before: {name}"] = args.before.resolve()
            commands[f"  before: {name}"] = commands[name]
    samples: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(args.repeats):  # interleaved, so load on the machine hits every command alike
        for name, command in commands.items():
            samples[name].append(timed(command, roots[name]))
    floor = statistics.median(samples["floor: import z3, lark, networkx"])
    print(f"{'command':<40} {'median s':>9} {'min s':>7} {'x floor':>8}   ({args.repeats} runs each, interleaved)")
    for name, values in samples.items():
        median = statistics.median(values)
        print(f"{name:<40} {median:>9.3f} {min(values):>7.3f} {median / floor:>8.2f}")
    if not args.no_synth:
        sys.path.insert(0, str(ROOT / "benchmarks"))
        from bench_synth import report

        print("\n".join(report("spec/opportunist.spec", args.synth_repeats, None)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
