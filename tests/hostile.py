"""A mutation fuzzer of every input format, run through the command line (issue 15).

Inputs are derived from the committed files (specs, circuit and stimulus models, the body, the
mates) by byte flips, token swaps, truncation, huge numbers and float edge cases, deep nesting,
NUL bytes, BOM / CRLF / CR-only line ends and long lines.  Each input goes through
:func:`verifier.cli.main` in a forked child (so a hang can be stopped and memory measured) in a
scratch copy of ``spec/`` and ``models/``.  An outcome is acceptable when the exit code is
0..3, stderr has no traceback, and an exit 2 names a location ``file:line:col`` inside a file
for every error.  Used by tests/test_hostile_inputs.py (a small slice) and
benchmarks/fuzz_inputs.py (the long run).
"""

from __future__ import annotations

import hashlib
import io
import math
import os
import random
import re
import resource
import select
import shutil
import signal
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

FORMATS: dict[str, tuple[str, ...]] = {
    "spec": ("spec/opportunist.spec", "spec/opportunist_repaired.spec"),
    "circuit": ("models/opportunist/circuit.bvm", "models/opportunist_repaired/circuit.bvm"),
    "stimulus": ("models/stimulus/crossing.bvm",),
    "body": ("models/vehicles/opportunist.vehicle",),
    "mate": ("models/mates/suspicious.mate", "models/mates/following.mate", "models/mates/wandering.mate"),
    "follower": ("spec/opportunist_follower.spec", "models/opportunist_follower/circuit.bvm",
                 "models/stimulus/follow.bvm", "models/vehicles/follower.vehicle"),
}
"""Each format and the committed files its inputs are derived from.  ``follower``: the follower's own files (its
spec, its circuit with carried cells and per-tick sensors, the stimulus model with range-rate levels and wheel
levels, its body with forward and backward limits), whose inputs reach the carried-state fixpoint and the
per-tick channels."""
FOLLOWER = "spec/opportunist_follower.spec"

EDGE_NUMBERS = ("9" * 5000, "1" + "0" * 13, "1e300", "-1e308", "1e-320", "inf", "-inf", "nan", "+.5", "e1", ".",
                "-0", "0", "4000000", "64", "63", "17", "-1", "2147483648", "0x10", "1_000", "١٢")
WORDS = ("not", "and", "or", "xor", "(", ")", "{", "}", "import", "simulate", "window", "sectors", "intensity",
         "max", "circuit", "neuron", "synapse", "->", "output", "case", "when", "otherwise", "(L+,R-)", "line",
         "arc", "pause", "turn", "start", "speed", "phase", "=", "#", '"', '"models/x"', "situation", "_")
LOCATION = re.compile(r"^(?P<file>[^\n:]+):(?P<line>\d+):(?P<col>\d+): error: ", re.MULTILINE)


def _numbers(data: bytes) -> list[re.Match[bytes]]:
    return list(re.finditer(rb"-?[0-9]+(\.[0-9]+)?", data))


def _tokens(data: bytes) -> list[re.Match[bytes]]:
    return list(re.finditer(rb"\S+", data))


def _replace(data: bytes, match: re.Match[bytes], new: bytes) -> bytes:
    return data[: match.start()] + new + data[match.end():]


def mutate_once(data: bytes, rng: random.Random) -> bytes:
    """One random mutation of ``data``."""
    kind = rng.randrange(14)
    size = len(data)
    at = rng.randrange(size + 1)
    if kind == 0 and size:  # byte flip
        return data[:at % size] + bytes([rng.randrange(256)]) + data[at % size + 1:]
    if kind == 1:  # delete a range
        return data[:at] + data[at + rng.randrange(1, 40):]
    if kind == 2:  # truncate
        return data[:at]
    if kind in (3, 4):  # swap two tokens, or put one token in place of another
        tokens = _tokens(data)
        if len(tokens) >= 2:
            a, b = sorted(rng.sample(tokens, 2), key=lambda m: m.start())
            first = b.group() if kind == 3 else a.group()
            return data[: a.start()] + first + data[a.end(): b.start()] + a.group() + data[b.end():]
    if kind == 5:  # a number becomes an edge case
        numbers = _numbers(data)
        if numbers:
            return _replace(data, rng.choice(numbers), rng.choice(EDGE_NUMBERS).encode())
    if kind == 6:  # a word of some format inserted
        return data[:at] + b" " + rng.choice(WORDS).encode() + b" " + data[at:]
    if kind == 7:  # deep nesting or a long chain
        depth = rng.choice((50, 99, 100, 101, 1000, 100_000))
        piece = rng.choice((b"not " * depth + b"A", b"(" * depth + b"A" + b")" * depth,
                            b" and ".join([b"A"] * depth), b" or ".join([b"B", b"C"] * (depth // 2 + 1))))
        tokens = [t for t in _tokens(data) if t.group() in (b"A", b"B", b"C", b"D", b"0", b"1")]
        if tokens:
            return _replace(data, rng.choice(tokens), piece)
        return data[:at] + piece + data[at:]
    if kind == 8:  # NUL byte
        return data[:at] + b"\0" + data[at:]
    if kind == 9:  # byte-order mark
        return b"\xef\xbb\xbf" + data
    if kind == 10:  # CRLF or CR-only line ends
        return data.replace(b"\n", rng.choice((b"\r\n", b"\r")))
    if kind == 11:  # a long line
        return data[:at] + rng.choice((b"#", b"x", b"1", b'"')) * rng.choice((1000, 100_000)) + data[at:]
    if kind == 12:  # duplicate a line
        lines = data.split(b"\n")
        k = rng.randrange(len(lines))
        copies = rng.choice((1, 2, 50_000))
        # no more copies than reach MAX_INPUT_BYTES, where mutate() cuts: the same bytes after the cut, without
        # building 50,000 copies of a line of megabytes (135 GB: a MemoryError that stopped a long run)
        head = len(b"\n".join(lines[: k + 1]))
        copies = min(copies, (MAX_INPUT_BYTES - head) // (len(lines[k]) + 1) + 1)
        return b"\n".join(lines[: k + 1] + [lines[k]] * copies + lines[k + 1:])
    # a path becomes hostile
    strings = list(re.finditer(rb'"[^"\n]*"', data))
    if strings:
        return _replace(data, rng.choice(strings), rng.choice((b'"models/\0x"', b'"' + b"a" * 5000 + b'"',
                                                                 b'"/etc/passwd"', b'"models/../../x"', b'""')))
    return data


MAX_INPUT_BYTES = 8_000_000
"""A mutated input is cut here (four times the largest file limit): every reader stops one byte past
its limit, so the bytes cut never change an outcome, and a long line duplicated 50,000 times
(5 GB) cannot exhaust the memory of the process that generates or passes on the inputs."""


def mutate(data: bytes, rng: random.Random) -> bytes:
    """One to three mutations of ``data`` (at most :data:`MAX_INPUT_BYTES`)."""
    for _ in range(rng.choice((1, 1, 2, 3))):
        data = mutate_once(data, rng)[:MAX_INPUT_BYTES]
    return data


@dataclass(frozen=True, slots=True)
class Outcome:
    """What one input did; :attr:`problem` is None when it is acceptable."""

    code: int
    stderr: str
    seconds: float
    max_rss_mb: float
    hung: bool
    problem: str | None
    cpu_seconds: float = 0.0


def scratch_tree(directory: Path) -> Path:
    """A copy of ``spec/`` and ``models/`` in ``directory``, for mutating."""
    for part in ("spec", "models"):
        shutil.copytree(REPO / part, directory / part)
    return directory


def command(fmt: str, source: str, use_sim: bool) -> list[str]:
    """The command line an input of ``fmt`` (mutated from ``source``) is run with.

    A body or mate input is checked with ``--only behaviour``: loading reads the body and mate files
    (:func:`verifier.lang.loader.load_spec`), the behaviour obligations are the only part of ``check`` that
    parses and judges them (:func:`verifier.obligations.runner.run_checks`), and the
    solver obligations of the unchanged spec (about 0.5 s of CPU per input) would be the same for
    every input."""
    spec = "spec/opportunist_repaired.spec" if "repaired" in source else "spec/opportunist.spec"
    if fmt == "spec":
        spec = source
    if fmt == "follower":  # the table's obligations quantify over the reachable carried states: the fixpoint runs
        if source.endswith(".vehicle"):
            return (["sim", FOLLOWER, "--mate", "models/mates/following.mate", "-o", "sim-out", "--vehicle", source]
                    if use_sim else ["check", FOLLOWER, "--only", "behaviour"])
        return ["check", FOLLOWER, "--timeout", "2", "--only", "table"]
    if use_sim and fmt in ("body", "mate"):
        mate = source if fmt == "mate" else "models/mates/suspicious.mate"
        extra = ["--vehicle", source] if fmt == "body" else []
        return ["sim", spec, "--mate", mate, "-o", "sim-out", *extra]
    only = ["--only", "behaviour"] if fmt in ("body", "mate") else []
    return ["check", spec, "--timeout", "2", *only]


def judge(code: int, stderr: str, tree: Path) -> str | None:
    """Why an outcome is unacceptable, or None."""
    if "Traceback" in stderr:
        return "traceback"
    if code not in (0, 1, 2, 3):
        return f"exit code {code}"
    if code != 2:
        return None
    errors = [line for line in stderr.splitlines() if ": error: " in line]
    located = LOCATION.findall(stderr)
    if not errors:
        return "exit 2 without an error message"
    if len(located) != len(errors):
        return "unlocated error: " + next(line for line in errors if not LOCATION.match(line + "\n"))[:200]
    for file, line, column in located:
        path = tree / file
        if not path.is_file():
            return f"location in a file that does not exist: {file}"
        from verifier.text import normalise_text

        lines = normalise_text(path.read_bytes().decode("utf-8", errors="replace")).split("\n")
        if not 1 <= int(line) <= len(lines):
            return f"location {file}:{line}:{column} past the file's {len(lines)} lines"
        if not 1 <= int(column) <= len(lines[int(line) - 1]) + 1:
            return f"location {file}:{line}:{column} past the end of its line"
    return None


def _entry_point(argv: list[str]) -> str:
    """Run ``bvverify argv`` as the console script does (:func:`verifier.cli.entry`, ``sys.exit``
    and all) with ``sys.stdout``, ``sys.stderr`` and file descriptor 2 captured; ``"CODE\\nSTDERR"``.
    Whatever reaches the standard error -- through the ``err`` stream, ``sys.stderr`` directly
    (warnings, a thread's uncaught exception) or from C code -- is judged; an exception that escapes
    the entry point is reported as a traceback."""
    import sys
    import tempfile
    import traceback

    from verifier.cli import entry

    raw = tempfile.TemporaryFile()  # noqa: SIM115 -- unlinked already; lives until the child exits
    os.dup2(raw.fileno(), 2)
    err = io.StringIO()
    sys.stdout, sys.stderr, sys.argv = io.StringIO(), err, ["bvverify", *argv]
    code: object = 0
    try:
        entry()
    except SystemExit as exit_:
        code = exit_.code
    except BaseException:  # noqa: BLE001 -- what escapes the entry point is what the fuzzer looks for
        err.write(traceback.format_exc())
        code = 98
    number = code if isinstance(code, int) else 0 if code is None else 1
    raw.seek(0)
    return f"{number}\n{(err.getvalue() + raw.read().decode('utf-8', errors='replace'))[:20000]}"


def run_input(tree: Path, argv: list[str], timeout_s: float, memory_mb: int = 4096,
              wall_s: float | None = None) -> Outcome:
    """Run ``bvverify argv`` in ``tree`` in a forked child; stop it after ``timeout_s`` of CPU time.

    The limit is on the child's CPU time (``RLIMIT_CPU``), so that an input is not called a hang
    because other processes on a shared machine left it no processor; a child that stops using
    the processor without finishing (blocked) is stopped after ``wall_s`` of wall time (default
    the larger of 60 s and 6 x ``timeout_s``).  Either is a hang."""
    wall_s = wall_s if wall_s is not None else max(60.0, 6 * timeout_s)
    read_end, write_end = os.pipe()
    started = time.monotonic()
    pid = os.fork()
    if pid == 0:  # the child: the console script's entry point, its stderr and exit code into the pipe
        code = 99
        try:
            os.close(read_end)
            os.chdir(tree)
            limit = memory_mb * 1024 * 1024
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
            cpu = max(1, math.ceil(timeout_s))  # SIGXCPU at the soft limit, SIGKILL a second later
            resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 1))
            resource.setrlimit(resource.RLIMIT_CORE, (0, 0))  # SIGXCPU dumps no core in the tree
            payload = _entry_point(argv).encode("utf-8", errors="replace")
            code = 0
            with os.fdopen(write_end, "wb") as pipe:
                pipe.write(payload)
        finally:
            os._exit(0 if code != 99 else 99)
    os.close(write_end)
    chunks: list[bytes] = []
    blocked = False
    with os.fdopen(read_end, "rb") as pipe:
        while True:
            left = wall_s - (time.monotonic() - started)
            if left <= 0:
                blocked = True
                os.kill(pid, signal.SIGKILL)
                break
            ready, _, _ = select.select([pipe], [], [], min(left, 1.0))
            if ready:
                chunk = os.read(pipe.fileno(), 65536)
                if not chunk:
                    break
                chunks.append(chunk)
    _, status, usage = os.wait4(pid, 0)
    seconds = time.monotonic() - started
    cpu_s = usage.ru_utime + usage.ru_stime
    rss = usage.ru_maxrss / 1024
    text = b"".join(chunks).decode("utf-8", errors="replace")
    if blocked:
        return Outcome(-1, "", seconds, rss, True, f"hang (> {wall_s:g} s of wall time, {cpu_s:.1f} s of CPU)", cpu_s)
    head, _, stderr = text.partition("\n")
    if not head.isdigit():
        if os.WIFSIGNALED(status) and os.WTERMSIG(status) in (signal.SIGXCPU, signal.SIGKILL) and cpu_s >= timeout_s:
            return Outcome(-1, "", seconds, rss, True, f"hang (> {timeout_s:g} s of CPU)", cpu_s)
        return Outcome(-1, text, seconds, rss, False, f"the child died (status {status}): {text[:200]}", cpu_s)
    code = int(head)
    return Outcome(code, stderr, seconds, rss, False, judge(code, stderr, tree), cpu_s)


LAZY_IMPORTS = ("matplotlib", "matplotlib.figure", "matplotlib.lines", "matplotlib.backends.backend_agg", "networkx",
                "graphviz")
"""The libraries bvverify imports inside a function (``sim``'s and ``report``'s figures, the graph of
``trace`` and ``report``): importing matplotlib is about 0.35 s of every forked ``sim`` child otherwise."""


def warm() -> None:
    """Import every module of bvverify and the libraries it imports lazily (:data:`LAZY_IMPORTS`),
    build the (grammar-only, cached) parser and its lexer once, before forking, so that each forked
    child starts where a long-running process would (about 0.1 s less per input, 0.35 s less per
    ``sim``) and every child of a long run runs the same code, even if files of the working tree
    change meanwhile (a module imported lazily by a child would otherwise be read afresh, and could
    disagree with the ones imported here).  Nothing that depends on an input is cached: the parser's
    cache is keyed by nothing but the grammar, its lexer's (built at the first text it reads) by
    nothing but the grammar's terminals, and the committed spec it lexes here is parsed and thrown
    away (no command runs: a z3 query with a time limit starts a timer thread, which a forked child
    would not have)."""
    import importlib
    import pkgutil

    import verifier

    for module in pkgutil.walk_packages(verifier.__path__, "verifier."):
        if not module.name.endswith("__main__"):  # ``python -m verifier`` runs the command line
            importlib.import_module(module.name)
    for name in LAZY_IMPORTS:
        importlib.import_module(name)
    from verifier.lang.parser import _parser, parse_text

    _parser()
    parse_text((REPO / "spec" / "opportunist.spec").read_text("utf-8"), "spec/opportunist.spec")


@dataclass(frozen=True, slots=True)
class Input:
    """The ``index``-th input of a format: ``data`` in place of the committed file ``source``."""

    index: int
    source: str
    data: bytes
    argv: list[str]

    def key(self) -> bytes:
        """Equal for inputs that are byte-identical and run with the same command line."""
        return hashlib.sha256(repr((self.source, self.argv)).encode() + b"\0" + self.data).digest()


def inputs(fmt: str, count: int, seed: int, sim_every: int = 4) -> Iterator[Input]:
    """The ``count`` mutated inputs of ``fmt`` for ``seed``: the same sequence however they are run."""
    rng = random.Random(f"{fmt}:{seed}")
    originals = {source: (REPO / source).read_bytes() for source in FORMATS[fmt]}
    for k in range(count):
        source = FORMATS[fmt][k % len(FORMATS[fmt])]
        data = mutate(originals[source], rng)
        yield Input(k, source, data, command(fmt, source, use_sim=sim_every > 0 and k % sim_every == sim_every - 1))


def run_in_tree(tree: Path, item: Input, timeout_s: float) -> Outcome:
    """Run ``item`` in the scratch ``tree`` and put the committed file back afterwards (``timeout_s``
    of CPU time: :func:`run_input`)."""
    original = (REPO / item.source).read_bytes()
    (tree / item.source).write_bytes(item.data)
    try:
        return run_input(tree, item.argv, timeout_s)
    finally:
        (tree / item.source).write_bytes(original)
        shutil.rmtree(tree / "sim-out", ignore_errors=True)


def fuzz_format(fmt: str, count: int, seed: int, tree: Path, timeout_s: float, sim_every: int = 4,
                ) -> list[tuple[bytes, list[str], Outcome]]:
    """``count`` mutated inputs of ``fmt`` run in ``tree``; every input, argv and outcome."""
    return [(item.data, item.argv, run_in_tree(tree, item, timeout_s))
            for item in inputs(fmt, count, seed, sim_every)]
