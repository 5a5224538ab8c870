"""Kill `bvverify report -o DIR` at random moments (SIGKILL by its own PID) and count what DIR held:
wholly old, wholly new, or mixed; and the temporary files the killed runs left (issue 15).

    python benchmarks/kill_report.py --kills 50 --seed 1

Temporary files are counted in three places after each kill: inside DIR (none may be there), beside
DIR (the run's temporary siblings ``.DIR.bvverify-*``, which the next run for DIR removes; after the
last kill one more run is made and none may remain), and in the system's temporary directory (none
may be there: nothing removes them later).  The runs get ``TMPDIR`` pointed at a fresh directory of
their own, so that other processes' files are not counted; the ``bvverify-*`` entries there are the
leftovers, and any other new entry is listed too (the parser's grammar cache, written once by the
first run and reused, is the one expected).
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from test_output_swap import REPO, report_sets, snapshot  # noqa: E402
from verifier.lang.files import OUTPUT_MARKER  # noqa: E402


def _report(spec: Path, target: Path, work: Path, env: dict[str, str]) -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-m", "verifier", "report", str(spec), "-o", str(target)], cwd=work,
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


@dataclass
class Kills:
    """What ``kills`` killed runs of `report -o DIR` left."""

    kills: int
    seconds_per_run: float
    states: collections.Counter[str] = field(default_factory=collections.Counter)
    mixed: list[list[str]] = field(default_factory=list)
    inside: int = 0
    """Temporary files inside DIR, summed over the kills."""
    beside: int = 0
    """Kills after which DIR had a temporary sibling (removed by the next run)."""
    sibling_kinds: collections.Counter[str] = field(default_factory=collections.Counter)
    beside_after_next_run: list[str] = field(default_factory=list)
    in_tmp: list[str] = field(default_factory=list)
    """``bvverify-*`` entries the runs left in TMPDIR."""
    other_in_tmp: list[str] = field(default_factory=list)
    """Other new entries in TMPDIR after the complete runs wrote the grammar cache."""
    final_whole: bool = False

    def temporary(self) -> int:
        return self.inside + len(self.beside_after_next_run) + len(self.in_tmp) + len(self.other_in_tmp)

    def summary(self) -> str:
        return (f"{self.kills} kills of report -o DIR: {self.states['old']} wholly old, {self.states['new']} wholly "
                f"new, {self.states['mixed']} mixed; temporary files: {self.inside} inside DIR after a kill, "
                f"{len(self.beside_after_next_run)} beside DIR after the next run, {len(self.in_tmp)} bvverify-* "
                f"and {len(self.other_in_tmp)} other in TMPDIR ({self.beside} kills left a temporary sibling beside "
                f"DIR until the next run, by kind {dict(sorted(self.sibling_kinds.items()))}; one complete run "
                f"{self.seconds_per_run:.1f} s; the next run's report whole and old: {self.final_whole})")


def kill_reports(kills: int, seed: int, work: Path, tmp: Path) -> Kills:
    """Run `report -o DIR` ``kills`` times with TMPDIR=``tmp``, killing it at a random moment; the counts."""
    env = {**os.environ, "TMPDIR": str(tmp)}
    for part in ("spec", "models"):
        shutil.copytree(REPO / part, work / part)
    spec = work / "spec" / "opportunist.spec"
    repaired = work / "spec" / "opportunist_repaired.spec"
    os.environ["TMPDIR"] = str(tmp)  # report_sets runs the complete reports with the same TMPDIR
    try:
        old, new = report_sets(spec, work / "complete")
    finally:
        del os.environ["TMPDIR"]
    assert old != new and set(old) and set(new)
    started = time.monotonic()
    _report(repaired, work / "timing", work, env).wait(timeout=300)
    result = Kills(kills, time.monotonic() - started)
    before = set(os.listdir(tmp))  # the grammar cache, written by the complete runs
    rng = random.Random(seed)
    target = work / "out"
    for _ in range(kills):
        shutil.rmtree(target, ignore_errors=True)
        shutil.copytree(work / "complete" / "opportunist.spec", target)  # the old report, whole
        process = _report(repaired, target, work, env)
        time.sleep(rng.uniform(0.5, 1.05) * result.seconds_per_run)
        os.kill(process.pid, signal.SIGKILL)
        process.wait()
        now = snapshot(target)
        result.inside += sum(1 for name in now if name.startswith(".") and name != OUTPUT_MARKER)
        siblings = [p.name for p in work.iterdir() if p.name.startswith(".out.")]
        result.beside += bool(siblings)
        result.sibling_kinds.update(name.split(".bvverify-", 1)[1].split("-", 1)[0] for name in siblings)
        state = "old" if now == old else "new" if now == new else "mixed"
        result.states[state] += 1
        if state == "mixed":
            result.mixed.append(sorted(now))
    # the next run cleans the killed runs' temporary siblings
    _report(spec, target, work, env).wait(timeout=300)
    result.final_whole = snapshot(target) == old
    result.beside_after_next_run = sorted(p.name for p in work.iterdir() if p.name.startswith(".out."))
    new_entries = sorted(set(os.listdir(tmp)) - before)  # nothing removes what a killed run left here
    result.in_tmp = [name for name in new_entries if name.startswith("bvverify-")]
    result.other_in_tmp = [name for name in new_entries if not name.startswith("bvverify-")]
    return result


def main() -> int:
    """Run the kills; print the counts; exit 1 if any directory was mixed or any temporary file was left."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--kills", type=int, default=50)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bvverify-kills-") as work, \
            tempfile.TemporaryDirectory(prefix="kill-report-tmpdir-") as tmp:
        result = kill_reports(args.kills, args.seed, Path(work), Path(tmp))
    print(result.summary())
    for names in result.mixed:
        print("mixed:", json.dumps(names))
    if result.in_tmp or result.other_in_tmp:
        print("left in TMPDIR:", json.dumps(result.in_tmp + result.other_in_tmp))
    return 1 if result.states["mixed"] or result.temporary() or not result.final_whole else 0


if __name__ == "__main__":
    sys.exit(main())
