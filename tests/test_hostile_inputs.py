"""A fast slice of the hostile-input fuzzer (tests/hostile.py) over every input format: each mutated
input exits 0..3 through the command line, without a traceback, and every exit-2 error is located
inside a file.  The long run is benchmarks/fuzz_inputs.py."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import hostile

PER_FORMAT = 8
HANG_S = 120.0
"""Not a timing test: only an input that never finishes is stopped (and fails)."""


@pytest.mark.parametrize("fmt", sorted(hostile.FORMATS))
def test_mutated_inputs_are_handled(fmt: str, tmp_path: Path) -> None:
    tree = hostile.scratch_tree(tmp_path)
    results = hostile.fuzz_format(fmt, PER_FORMAT, seed=20240615, tree=tree, timeout_s=HANG_S, sim_every=PER_FORMAT)
    problems = [(argv, outcome.problem, outcome.stderr[-500:]) for _, argv, outcome in results if outcome.problem]
    assert problems == []
    assert len(results) == PER_FORMAT


def test_the_judge_catches_what_it_must(tmp_path: Path) -> None:
    (tmp_path / "f.spec").write_text("one\ntwo\n")
    assert hostile.judge(1, "Traceback (most recent call last):", tmp_path) == "traceback"
    assert hostile.judge(4, "", tmp_path) == "exit code 4"
    assert hostile.judge(2, "bvverify: error: f.spec: cannot read\n", tmp_path).startswith("unlocated")
    assert hostile.judge(2, "f.spec:9:1: error: past the end\n", tmp_path).startswith("location f.spec:9:1 past")
    assert hostile.judge(2, "f.spec:2:1: error: fine\n", tmp_path) is None


def test_mutations_are_deterministic_and_change_the_input() -> None:
    import random

    original = (hostile.REPO / "spec" / "opportunist.spec").read_bytes()
    first = [hostile.mutate(original, random.Random(k)) for k in range(20)]
    assert first == [hostile.mutate(original, random.Random(k)) for k in range(20)]
    assert sum(1 for data in first if data != original) >= 18


def test_inputs_are_the_same_however_they_are_run() -> None:
    items = list(hostile.inputs("mate", 12, seed=3))
    assert [item.index for item in items] == list(range(12))
    assert [(i.source, i.data, i.argv) for i in items] == [(i.source, i.data, i.argv)
                                                         for i in hostile.inputs("mate", 12, seed=3)]
    assert [item.argv[0] for item in items].count("sim") == 3
    assert len({item.key() for item in items}) == len({(i.source, i.data, tuple(i.argv)) for i in items})


def test_a_report_killed_while_drawing_its_figures_leaves_nothing_in_the_temporary_directory(tmp_path: Path) -> None:
    """The figures are drawn in a temporary sibling of DIR (which the next run removes), not in /tmp."""
    for part in ("spec", "models"):
        shutil.copytree(hostile.REPO / part, tmp_path / part)
    tmp = tmp_path / "tmpdir"
    tmp.mkdir()
    env = {**os.environ, "TMPDIR": str(tmp)}
    argv = [sys.executable, "-m", "verifier", "report", "spec/opportunist.spec", "-o", "out"]
    process = subprocess.Popen(argv, cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    scratch: list[str] = []
    deadline = time.monotonic() + HANG_S
    while not scratch and process.poll() is None and time.monotonic() < deadline:
        scratch = [name for name in os.listdir(tmp_path) if name.startswith(".out.bvverify-scratch-")]
        time.sleep(0.002)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    assert scratch, "the run ended before it drew its figures"
    assert [name for name in os.listdir(tmp) if name.startswith("bvverify-")] == []
    subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, check=False, timeout=HANG_S)
    assert sorted(name for name in os.listdir(tmp_path) if name.startswith(".out.")) == []
    assert (tmp_path / "out" / "index.html").is_file()
    assert [name for name in os.listdir(tmp) if not name.startswith(".lark_cache")] == []
