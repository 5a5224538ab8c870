"""Benchmark: `bvverify check` (or `report`, with ``--command report``) on both Opportunist specs, in an
earlier version of the tree and in this one, interleaved run by run with the import floor
(`python -c "import z3, lark, networkx"`), so that the ratios compare like with like on a shared machine.

Run:  .venv/bin/python benchmarks/bench_versions.py [--before REF ...] [--repeats N]

``--before`` (default ``29903b1``, the tree when issue 14 was filed; repeatable, e.g. ``--before 29903b1
--before 43149a9`` for the filing and the start of the speed-up side by side) is exported with ``git
archive`` into a temporary directory and imported from there (``PYTHONPATH``); every tree is byte-compiled
first, so none pays for compiling its sources.  Printed: per variant the median wall seconds and the median
of the per-run ratios to the floor measured in the same run, and the same for CPU seconds (user + system of
the child: on a machine shared with other work the CPU figures vary less).  The versions check different
sets of obligations (later ones have more); the obligation counts are printed beside them.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SPECS = ("spec/opportunist.spec", "spec/opportunist_repaired.spec")


def _timed(command: list[str], cwd: Path, env: dict[str, str]) -> tuple[float, float]:
    """Wall seconds and CPU seconds (user + system) of one run of ``command``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    subprocess.run(command, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _obligations(tree: Path, env: dict[str, str], spec: str) -> int:
    done = subprocess.run([sys.executable, "-m", "verifier", "check", spec, "--json"], cwd=tree, env=env,
                          capture_output=True, text=True, check=False)
    return len(json.loads(done.stdout)["obligations"])


def _export(ref: str, target: Path) -> None:
    archive = subprocess.run(["git", "archive", ref], cwd=ROOT, capture_output=True, check=True).stdout
    tar_path = target.parent / f"{target.name}.tar"
    tar_path.write_bytes(archive)
    with tarfile.open(tar_path) as tar:
        tar.extractall(target, filter="data")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--before", action="append", metavar="REF",
                        help="a git ref to compare (repeatable; default 29903b1)")
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--command", choices=("check", "report"), default="check",
                        help="the command timed (report: into a scratch directory, as `report SPEC -o DIR`)")
    args = parser.parse_args()
    refs = args.before or ["29903b1"]
    with tempfile.TemporaryDirectory(prefix="bvverify-bench-") as scratch:
        trees: dict[str, Path] = {}
        for ref in refs:
            trees[ref] = Path(scratch) / f"tree-{ref.replace('/', '_')}"
            _export(ref, trees[ref])
        trees["now"] = ROOT
        envs = {v: dict(os.environ, PYTHONPATH=str(tree)) for v, tree in trees.items()}
        for tree in trees.values():
            subprocess.run([sys.executable, "-m", "compileall", "-q", str(tree / "verifier")], check=True)
        counts = {(v, s): _obligations(trees[v], envs[v], s) for v in trees for s in SPECS}
        wall: dict[str, list[float]] = {"floor": []}
        cpu: dict[str, list[float]] = {"floor": []}
        wall_ratio: dict[str, list[float]] = {}
        cpu_ratio: dict[str, list[float]] = {}
        for run in range(args.repeats):
            floor_wall, floor_cpu = _timed([sys.executable, "-c", "import z3, lark, networkx"], ROOT, envs["now"])
            wall["floor"].append(floor_wall)
            cpu["floor"].append(floor_cpu)
            for spec in SPECS:
                for version in trees:
                    key = f"{version} {Path(spec).stem}"
                    command = [sys.executable, "-m", "verifier", args.command, spec]
                    if args.command == "report":
                        command += ["-o", str(Path(scratch) / "report")]
                    seconds, used = _timed(command, trees[version], envs[version])
                    wall.setdefault(key, []).append(seconds)
                    cpu.setdefault(key, []).append(used)
                    wall_ratio.setdefault(key, []).append(seconds / floor_wall)
                    cpu_ratio.setdefault(key, []).append(used / floor_cpu)
            print(f"run {run + 1}/{args.repeats} done", file=sys.stderr, flush=True)
    print(f"bvverify {args.command}, {args.repeats} interleaved runs; before = {', '.join(refs)}, now = the working tree")
    print(f"{'variant':40} {'wall s':>7} {'x floor':>8} {'CPU s':>7} {'x floor':>8} {'obligations':>12}")
    print(f"{'floor (import z3, lark, networkx)':40} {statistics.median(wall['floor']):7.3f} {1.0:8.2f} "
          f"{statistics.median(cpu['floor']):7.3f} {1.0:8.2f}")
    for key in wall:
        if key == "floor":
            continue
        version, stem = key.split(" ", 1)
        count = counts[(version, f"spec/{stem}.spec")]
        print(f"{key:40} {statistics.median(wall[key]):7.3f} {statistics.median(wall_ratio[key]):8.2f} "
              f"{statistics.median(cpu[key]):7.3f} {statistics.median(cpu_ratio[key]):8.2f} {count:12d}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
