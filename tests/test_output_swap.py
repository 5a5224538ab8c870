"""Whole outputs or the old ones: verifier.lang.files.replaced_directory, and `report -o DIR` killed at
random moments (SIGKILL by its own PID) leaves DIR wholly old or wholly new, with no temporary files."""

from __future__ import annotations

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import REPO
from verifier.lang.files import MARKER_TEXT, OUTPUT_MARKER, replaced_directory, write_atomically

KILLS = 10


def snapshot(directory: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir())}


def test_the_new_set_replaces_the_old_and_other_files_stay(tmp_path: Path) -> None:
    target = tmp_path / "out"
    target.mkdir()
    (target / "a.txt").write_text("old a")
    (target / "mine.txt").write_text("the user's")
    (target / OUTPUT_MARKER).write_text(MARKER_TEXT)  # bvverify made it
    with replaced_directory(target, keep=lambda name: name != "a.txt") as staging:
        write_atomically(staging / "b.txt", "new b")
    assert snapshot(target) == {"b.txt": b"new b", "mine.txt": b"the user's", OUTPUT_MARKER: MARKER_TEXT.encode()}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_failure_leaves_the_old_set(tmp_path: Path) -> None:
    target = tmp_path / "out"
    target.mkdir()
    (target / "a.txt").write_text("old a")
    (target / OUTPUT_MARKER).write_text(MARKER_TEXT)
    with pytest.raises(RuntimeError), replaced_directory(target) as staging:
        write_atomically(staging / "a.txt", "new a")
        raise RuntimeError("the run failed")
    assert snapshot(target) == {"a.txt": b"old a", OUTPUT_MARKER: MARKER_TEXT.encode()}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_stale_siblings_of_a_killed_run_are_cleaned_or_put_back(tmp_path: Path) -> None:
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)
    stale = tmp_path / f".out.bvverify-new-{pid}-abc"
    stale.mkdir()
    (stale / "half.txt").write_text("half")
    old = tmp_path / f".out.bvverify-old-{pid}-def"  # killed between the two renames: out is missing
    old.mkdir()
    (old / "a.txt").write_text("old a")
    (old / OUTPUT_MARKER).write_text(MARKER_TEXT)  # bvverify's own directory, swapped out
    with pytest.raises(RuntimeError), replaced_directory(tmp_path / "out"):
        raise RuntimeError("stop before swapping")
    assert snapshot(tmp_path / "out") == {"a.txt": b"old a", OUTPUT_MARKER: MARKER_TEXT.encode()}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def report_sets(spec: Path, directory: Path) -> tuple[dict[str, bytes], dict[str, bytes]]:
    """The complete report of the published spec (old) and of the repaired one (new)."""
    sets = []
    for name in ("opportunist.spec", "opportunist_repaired.spec"):
        target = directory / name
        subprocess.run([sys.executable, "-m", "verifier", "report", str(spec.parent / name), "-o", str(target)],
                       cwd=spec.parent.parent, capture_output=True, check=False, timeout=300)
        sets.append(snapshot(target))
    return sets[0], sets[1]


def kill_report_at_random(kills: int, seed: int, work: Path) -> list[str]:
    """Run `report -o DIR` ``kills`` times, killing it at a random moment; each time, what DIR held."""
    for part in ("spec", "models"):
        subprocess.run(["cp", "-r", str(REPO / part), str(work / part)], check=True)
    spec = work / "spec" / "opportunist.spec"
    old, new = report_sets(spec, work / "complete")
    assert old != new and set(old) != set() and set(new) != set()
    started = time.monotonic()
    subprocess.run([sys.executable, "-m", "verifier", "report", str(work / "spec" / "opportunist_repaired.spec"),
                    "-o", str(work / "timing")], cwd=work, capture_output=True, timeout=300)
    duration = time.monotonic() - started
    rng = random.Random(seed)
    seen = []
    target = work / "out"
    for _ in range(kills):
        shutil.rmtree(target, ignore_errors=True)
        shutil.copytree(work / "complete" / "opportunist.spec", target)  # the old report, whole
        process = subprocess.Popen([sys.executable, "-m", "verifier", "report",
                                    str(work / "spec" / "opportunist_repaired.spec"), "-o", str(target)],
                                   cwd=work, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.5, 1.05) * duration)
        os.kill(process.pid, signal.SIGKILL)
        process.wait()
        now = snapshot(target)
        assert not [name for name in now if name.startswith(".") and name != OUTPUT_MARKER], sorted(now)
        seen.append("old" if now == old else "new" if now == new else "MIXED: " + json.dumps(sorted(now)))
    # the next run cleans the killed runs' temporary siblings
    subprocess.run([sys.executable, "-m", "verifier", "report", str(spec), "-o", str(target)], cwd=work,
                   capture_output=True, timeout=300)
    assert snapshot(target) == old
    assert sorted(p.name for p in work.iterdir() if p.name.startswith(".out.")) == []
    return seen


def test_killed_report_leaves_a_whole_directory(tmp_path: Path) -> None:
    seen = kill_report_at_random(KILLS, seed=15, work=tmp_path)
    assert all(state in ("old", "new") for state in seen), seen
