"""Benchmark (issue 15): `bvverify check` on copies of spec/opportunist.spec whose stimulus window is
raised to 16, 32 and 64 steps (the window limit is 64, verifier/limits.py), in an earlier version of the
tree and in this one, interleaved run by run.

Run:  .venv/bin/python benchmarks/bench_windows.py [--before REF] [--windows 16 32 64] [--repeats N]

The copies are made in a temporary directory: spec/opportunist.spec and models/ copied, the line
``window 4`` of models/stimulus/crossing.bvm replaced.  ``--before`` (default ``43149a9``, the tree
before the speed-up of issue 15; ``none`` skips it) is exported with ``git archive``; both trees are
byte-compiled first.  Printed per window and version: the median wall seconds, the median CPU seconds
(user + system of the child; the target is CPU, the machine being shared), and how the verdicts of the
two versions compare (``--json``, obligation by obligation: equal documents, or the obligations whose
status or message differ).  A status ``unknown`` in the earlier version is its time limit (10 s per
query): then the later verdict is printed beside it.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
SPEC = "spec/opportunist.spec"
STIMULUS = "models/stimulus/crossing.bvm"
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_versions import _export  # noqa: E402  (one export of a tree at a commit)


def make_copy(window: int, target: Path) -> Path:
    """A project directory holding spec/opportunist.spec and models/ with the stimulus window ``window``."""
    (target / "spec").mkdir(parents=True)
    shutil.copy(ROOT / SPEC, target / SPEC)
    shutil.copytree(ROOT / "models", target / "models")
    stimulus = target / STIMULUS
    text = stimulus.read_text("utf-8")
    assert text.count("  window 4\n") == 1, "the stimulus model no longer has its 'window 4' line"
    stimulus.write_text(text.replace("  window 4\n", f"  window {window}\n"), "utf-8")
    return target


def _timed(command: list[str], cwd: Path, env: dict[str, str]) -> tuple[float, float, str]:
    """Wall seconds, CPU seconds of the child, and its standard output."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, done.stdout


def _window(obligation: dict[str, Any]) -> str:
    """A run counterexample's mate positions as ``_ R2 ...``, or what there is instead."""
    shown = obligation.get("counterexample")
    if not isinstance(shown, dict) or "steps" not in shown:
        return "none" if shown is None else "not a run"
    mates = [step.get("mate") for step in shown["steps"]]
    return " ".join("_" if m is None else f"{m['sector']}{m['proximity']}" for m in mates)


def _compare(before: dict[str, Any], now: dict[str, Any]) -> list[str]:
    old = {o["id"]: o for o in before["obligations"]}
    lines = []
    for o in now["obligations"]:
        b = old.pop(o["id"], None)
        if b is None:
            lines.append(f"    {o['id']}: only now ({o['status']})")
        elif b != o:
            what = ", ".join(k for k in o if b.get(k) != o[k])
            lines.append(f"    {o['id']}: {what} differ: before {b['status']}, now {o['status']}")
            if b.get("counterexample") != o.get("counterexample"):
                lines.append(f"      windows: before {_window(b)}, now {_window(o)}")
            if b["status"] == o["status"] and b["message"] != o["message"]:
                start = next((k for k, (x, y) in enumerate(zip(b["message"], o["message"])) if x != y),
                             min(len(b["message"]), len(o["message"])))
                start = max(0, start - 40)  # from just before where they part
                lines.append(f"      before: ...{b['message'][start:start + 200]}")
                lines.append(f"      now:    ...{o['message'][start:start + 200]}")
    lines += [f"    {oid}: only before ({b['status']})" for oid, b in old.items()]
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--before", default="43149a9", help="a git ref, or 'none'")
    parser.add_argument("--windows", type=int, nargs="+", default=[16, 32, 64])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bvverify-windows-") as scratch:
        trees = {"now": ROOT}
        if args.before != "none":
            trees["before"] = Path(scratch) / "before"
            _export(args.before, trees["before"])
        envs = {v: dict(os.environ, PYTHONPATH=str(tree)) for v, tree in trees.items()}
        for tree in trees.values():
            subprocess.run([sys.executable, "-m", "compileall", "-q", str(tree / "verifier")], check=True)
        copies = {w: make_copy(w, Path(scratch) / f"w{w}") for w in args.windows}
        wall: dict[tuple[str, int], list[float]] = {}
        cpu: dict[tuple[str, int], list[float]] = {}
        documents: dict[tuple[str, int], dict[str, Any]] = {}
        for run in range(args.repeats):
            for w in args.windows:
                for version in trees:
                    seconds, used, out = _timed([sys.executable, "-m", "verifier", "check", SPEC, "--json"],
                                                copies[w], envs[version])
                    wall.setdefault((version, w), []).append(seconds)
                    cpu.setdefault((version, w), []).append(used)
                    documents[(version, w)] = json.loads(out)
            print(f"run {run + 1}/{args.repeats} done", file=sys.stderr, flush=True)
    print(f"bvverify check spec/opportunist.spec at larger windows, {args.repeats} interleaved runs; "
          f"before = {args.before}, now = the working tree")
    print(f"{'window':>6} {'version':8} {'median wall s':>14} {'median CPU s':>13} {'obligations':>12}")
    for w in args.windows:
        for version in trees:
            count = len(documents[(version, w)]["obligations"])
            print(f"{w:6d} {version:8} {statistics.median(wall[(version, w)]):14.2f} "
                  f"{statistics.median(cpu[(version, w)]):13.2f} {count:12d}")
        if "before" in trees:
            differences = _compare(documents[("before", w)], documents[("now", w)])
            print("    verdicts: identical documents" if not differences else "    verdicts:")
            for line in differences:
                print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
