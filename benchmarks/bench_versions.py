"""Benchmark: `bvverify check` on both Opportunist specs, in an earlier version of the tree and in this one,
interleaved run by run with the import floor (`python -c "import z3, lark, networkx"`), so that the ratios
compare like with like on a shared machine.

Run:  .venv/bin/python benchmarks/bench_versions.py [--before REF] [--repeats N]

``--before`` (default ``29903b1``, the tree when issue 14 was filed) is exported with ``git archive`` into a
temporary directory and imported from there (``PYTHONPATH``); both trees are byte-compiled first, so neither
pays for compiling its sources.  Printed: per variant the median seconds and the median of the per-run
ratios to the floor measured in the same run.  The two versions check different sets of obligations (the
later one has more); the obligation counts are printed beside them.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SPECS = ("spec/opportunist.spec", "spec/opportunist_repaired.spec")


def _timed(command: list[str], cwd: Path, env: dict[str, str]) -> float:
    started = time.perf_counter()
    subprocess.run(command, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    return time.perf_counter() - started


def _obligations(tree: Path, env: dict[str, str], spec: str) -> int:
    done = subprocess.run([sys.executable, "-m", "verifier", "check", spec, "--json"], cwd=tree, env=env,
                          capture_output=True, text=True, check=False)
    return len(json.loads(done.stdout)["obligations"])


def _export(ref: str, target: Path) -> None:
    archive = subprocess.run(["git", "archive", ref], cwd=ROOT, capture_output=True, check=True).stdout
    tar_path = target.parent / "before.tar"
    tar_path.write_bytes(archive)
    with tarfile.open(tar_path) as tar:
        tar.extractall(target, filter="data")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--before", default="29903b1")
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bvverify-bench-") as scratch:
        before = Path(scratch) / "before"
        _export(args.before, before)
        envs = {"before": dict(os.environ, PYTHONPATH=str(before)), "now": dict(os.environ, PYTHONPATH=str(ROOT))}
        trees = {"before": before, "now": ROOT}
        for tree in trees.values():
            subprocess.run([sys.executable, "-m", "compileall", "-q", str(tree / "verifier")], check=True)
        counts = {(v, s): _obligations(trees[v], envs[v], s) for v in trees for s in SPECS}
        rows: dict[str, list[float]] = {"floor": []}
        ratios: dict[str, list[float]] = {}
        for run in range(args.repeats):
            floor = _timed([sys.executable, "-c", "import z3, lark, networkx"], ROOT, envs["now"])
            rows["floor"].append(floor)
            for spec in SPECS:
                for version in ("before", "now"):
                    key = f"{version} {Path(spec).stem}"
                    seconds = _timed([sys.executable, "-m", "verifier", "check", spec], trees[version], envs[version])
                    rows.setdefault(key, []).append(seconds)
                    ratios.setdefault(key, []).append(seconds / floor)
            print(f"run {run + 1}/{args.repeats} done", file=sys.stderr, flush=True)
    print(f"bvverify check, {args.repeats} interleaved runs; before = {args.before}, now = the working tree")
    print(f"{'variant':32} {'median s':>9} {'x floor':>8} {'obligations':>12}")
    print(f"{'floor (import z3, lark, networkx)':32} {statistics.median(rows['floor']):9.3f} {1.0:8.2f}")
    for key, values in rows.items():
        if key == "floor":
            continue
        version, stem = key.split(" ", 1)
        count = counts[(version, f"spec/{stem}.spec")]
        print(f"{key:32} {statistics.median(values):9.3f} {statistics.median(ratios[key]):8.2f} {count:12d}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
