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


# Hypothesis-generated mutations, in-process (issue 29, item 5) -------------------------------------------
#
# Each format's committed file is mutated by a Hypothesis strategy (seeded and derandomized: the same
# inputs every run, and a failure shrinks to a small mutation) and read the way bvverify reads it: a
# spec, circuit or stimulus file through ``verifier.cli.main`` in-process (``trace``: load, resolve,
# validate, no solver), a mate or body file through ``api.simulate`` on the already loaded spec (20 s of
# closed loop).  Each outcome: exit 0..3 (a SpecError is exit 2), no traceback, every error located
# inside a file (tests/hostile.py's judge), and no file of the tree changed but the mutated one.

import contextlib  # noqa: E402
import hashlib  # noqa: E402
from collections.abc import Iterator  # noqa: E402

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

GENERATED = {"spec": 150, "circuit": 150, "stimulus": 150, "mate": 300, "body": 300}
"""Examples per format per run (about 40 s in all on a loaded 2-core machine)."""
_PIECES = [word.encode() for word in hostile.WORDS] + [number.encode() for number in hostile.EDGE_NUMBERS]
_KINDS = ("flip", "delete", "truncate", "insert", "number", "swap", "line", "ends", "nul", "nesting", "path")


@st.composite
def mutated(draw: st.DrawFn, original: bytes) -> bytes:
    """``original`` after one to three mutations drawn by Hypothesis (the kinds of tests/hostile.py, sizes
    kept small so that an example takes milliseconds)."""
    data = original
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(_KINDS))
        at = draw(st.integers(0, len(data)))
        if kind == "flip" and data:
            at %= len(data)
            data = data[:at] + bytes([draw(st.integers(0, 255))]) + data[at + 1:]
        elif kind == "delete":
            data = data[:at] + data[at + draw(st.integers(1, 40)):]
        elif kind == "truncate":
            data = data[:at]
        elif kind == "insert":
            piece = draw(st.one_of(st.sampled_from(_PIECES), st.binary(max_size=12),
                                   st.text(max_size=8).map(lambda text: text.encode("utf-8", "surrogatepass"))))
            data = data[:at] + b" " + piece + b" " + data[at:]
        elif kind == "number" and hostile._numbers(data):
            numbers = hostile._numbers(data)
            match = numbers[draw(st.integers(0, len(numbers) - 1))]
            new = draw(st.one_of(st.sampled_from(hostile.EDGE_NUMBERS), st.integers(-10**15, 10**15).map(str),
                                 st.just("0" * 5000 + "1"), st.floats(allow_nan=True).map(repr)))
            data = hostile._replace(data, match, new.encode())
        elif kind == "swap" and len(hostile._tokens(data)) >= 2:
            tokens = hostile._tokens(data)
            i, j = sorted(draw(st.lists(st.integers(0, len(tokens) - 1), min_size=2, max_size=2, unique=True)))
            a, b = tokens[i], tokens[j]
            data = data[:a.start()] + b.group() + data[a.end():b.start()] + a.group() + data[b.end():]
        elif kind == "line":
            lines = data.split(b"\n")
            k = draw(st.integers(0, len(lines) - 1))
            copies = draw(st.sampled_from((0, 2, 3, 100)))
            data = b"\n".join(lines[:k] + [lines[k]] * copies + lines[k + 1:])
        elif kind == "ends":
            data = draw(st.sampled_from((b"\xef\xbb\xbf" + data, data.replace(b"\n", b"\r\n"), data.replace(b"\n", b"\r"))))
        elif kind == "nul":
            data = data[:at] + b"\0" + data[at:]
        elif kind == "nesting":
            depth = draw(st.sampled_from((2, 99, 100, 101, 1000)))
            piece = draw(st.sampled_from((b"not " * depth + b"A", b"(" * depth + b"A" + b")" * depth,
                                          b" and ".join([b"A"] * depth))))
            data = data[:at] + piece + data[at:]
        elif kind == "path":
            strings = list(hostile.re.finditer(rb'"[^"\n]*"', data))
            if strings:
                match = strings[draw(st.integers(0, len(strings) - 1))]
                data = hostile._replace(data, match, draw(st.sampled_from(
                    (b'"models/\0x"', b'"' + b"a" * 300 + b'"', b'"/etc/passwd"', b'"models/../../x"', b'""',
                     b'"models/mates"', b'"spec/opportunist.spec"'))))
    return data


def _fingerprint(tree: Path) -> dict[str, str]:
    """Every file of ``tree`` (relative path -> its bytes' digest)."""
    return {str(path.relative_to(tree)): hashlib.sha256(path.read_bytes()).hexdigest()
            for path in sorted(tree.rglob("*")) if path.is_file()}


@contextlib.contextmanager
def _in(directory: Path) -> Iterator[None]:
    before = os.getcwd()
    os.chdir(directory)
    try:
        yield
    finally:
        os.chdir(before)


def _outcome_of_spec_formats(argv: list[str]) -> tuple[int, str]:
    import io

    from verifier.cli import main

    err = io.StringIO()
    return main(argv, out=io.StringIO(), err=err), err.getvalue()


def _outcome_of_sim_formats(vehicle: object, mate: str, body: str) -> tuple[int, str]:
    from verifier import api
    from verifier.errors import SpecError, render_error

    try:
        api.simulate(vehicle, mate, body=body, duration=20.0)  # type: ignore[arg-type]
    except SpecError as error:
        return 2, render_error(error) + "\n"
    return 0, ""


@pytest.mark.parametrize("fmt", sorted(GENERATED))
def test_generated_mutations_exit_0_to_3_located_and_touch_nothing(fmt: str, tmp_path_factory: pytest.TempPathFactory,
                                                                   ) -> None:
    from verifier import api

    tree = hostile.scratch_tree(tmp_path_factory.mktemp(f"generated-{fmt}"))
    source = hostile.FORMATS[fmt][0]
    original = (tree / source).read_bytes()
    spec = source if fmt == "spec" else "spec/opportunist.spec"
    with _in(tree):
        vehicle = api.load(spec) if fmt in ("mate", "body") else None
    before = _fingerprint(tree)
    seen: list[int] = []

    @settings(max_examples=GENERATED[fmt], derandomize=True, database=None, deadline=None,
              suppress_health_check=list(HealthCheck))
    @given(mutated(original))
    def handled(data: bytes) -> None:
        (tree / source).write_bytes(data)
        try:
            with _in(tree):
                if fmt in ("mate", "body"):
                    mate = source if fmt == "mate" else "models/mates/suspicious.mate"
                    body = source if fmt == "body" else "models/vehicles/opportunist.vehicle"
                    code, stderr = _outcome_of_sim_formats(vehicle, mate, body)
                else:
                    code, stderr = _outcome_of_spec_formats(["trace", spec, "FOLLOW"])
            problem = hostile.judge(code, stderr, tree)
            assert problem is None, (problem, stderr[-800:])
            assert _fingerprint(tree) == {**before, source: hashlib.sha256(data).hexdigest()}
            seen.append(code)
        finally:
            (tree / source).write_bytes(original)

    handled()
    assert len(seen) >= GENERATED[fmt] // 2 and 2 in seen
