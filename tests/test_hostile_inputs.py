"""A fast slice of the hostile-input fuzzer (tests/hostile.py) over every input format: each mutated
input exits 0..3 through the command line, without a traceback, and every exit-2 error is located
inside a file.  The long run is benchmarks/fuzz_inputs.py."""

from __future__ import annotations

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
