"""The long run of the hostile-input fuzzer (issue 15): mutated spec, circuit, stimulus, body,
mate and follower files through the command line, one table row per format.

    python benchmarks/fuzz_inputs.py --per-format 10000 --seed 1 [--jobs 2] [--timeout 10] [--format spec ...]
                                     [--deadline SECONDS] [--table FILE] [--keep DIR]

Each input runs in a forked child with a per-input limit of CPU time (a hang is counted and stopped;
the CPU time, not the wall time, so that a shared machine's load makes no false hangs; a child
that blocks is stopped after 6 x the limit of wall time) and an address-space limit; the
mutations and the acceptance rules are in tests/hostile.py.
The inputs are generated from the seed alone, in the parent, in order; ``--jobs N`` runs them in
N worker processes (each with its own scratch tree, each forking one child per input from a
process that has already imported the commands), and the results are taken back in input order.
An input byte-identical to an earlier one of the same format and command line is not run again:
it counts as tried, with the earlier outcome, and the table says how many inputs were distinct.
``--deadline`` stops starting new inputs after that many seconds (the formats run in the order
given, so the table then says exactly how many of each were tried); ``--table`` rewrites the
table to FILE after every format and every 500 inputs.  Failing inputs are written to --keep DIR
(default: not kept) for reproduction.
"""

from __future__ import annotations

import argparse
import collections
import multiprocessing
import multiprocessing.pool
import os
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from multiprocessing.pool import AsyncResult
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import hostile  # noqa: E402

import verifier.cli  # noqa: E402,F401  (imported once, before forking)

HEADER = ("| format | tried | distinct | exit 0/1/2/3 | exit 4 | tracebacks | hangs | unlocated or misplaced | other "
          "| max RSS MB | max CPU s | max wall s | total s |")
RULE = "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
LOCATED = ("unlocated", "location", "exit 2 without")

_tree: Path | None = None
"""The scratch tree of this worker process."""


def _start_worker(base: str) -> None:
    global _tree
    _tree = hostile.scratch_tree(Path(tempfile.mkdtemp(prefix=f"worker-{os.getpid()}-", dir=base)))


def _run(item: hostile.Input, timeout_s: float) -> hostile.Outcome:
    assert _tree is not None
    outcome = hostile.run_in_tree(_tree, item, timeout_s)
    return outcome if outcome.problem else replace(outcome, stderr="")  # only a problem's stderr is kept


@dataclass
class Row:
    """The counts of one format."""

    fmt: str
    tried: int = 0
    distinct: int = 0
    codes: collections.Counter[int] = field(default_factory=collections.Counter)
    tracebacks: int = 0
    hangs: int = 0
    located: int = 0
    other: int = 0
    max_rss_mb: float = 0.0
    max_cpu_s: float = 0.0
    max_s: float = 0.0
    started: float = field(default_factory=time.monotonic)
    total_s: float = 0.0

    def add(self, outcome: hostile.Outcome, duplicate: bool) -> None:
        self.tried += 1
        self.distinct += not duplicate
        self.codes[outcome.code] += 1
        problem = outcome.problem or ""
        if outcome.hung:
            self.hangs += 1
        elif problem == "traceback":
            self.tracebacks += 1
        elif problem.startswith(LOCATED):
            self.located += 1
        elif problem:
            self.other += 1
        self.max_rss_mb = max(self.max_rss_mb, outcome.max_rss_mb)
        self.max_cpu_s = max(self.max_cpu_s, outcome.cpu_seconds)
        self.max_s = max(self.max_s, outcome.seconds)
        self.total_s = time.monotonic() - self.started

    def bad(self) -> bool:
        return bool(self.tracebacks or self.hangs or self.located or self.other)

    def line(self) -> str:
        codes = "/".join(str(self.codes[c]) for c in range(4))
        return (f"| {self.fmt} | {self.tried} | {self.distinct} | {codes} | {self.codes[4]} | {self.tracebacks} | "
                f"{self.hangs} | "
                f"{self.located} | {self.other} | {self.max_rss_mb:.0f} | {self.max_cpu_s:.1f} | {self.max_s:.1f} | "
                f"{self.total_s:.0f} |")


def fuzz(fmt: str, args: argparse.Namespace, pool: multiprocessing.pool.Pool, deadline: float,
         report: Callable[[Row], None]) -> Row:
    """Run the inputs of ``fmt`` on ``pool`` (at most ``args.jobs * 4`` outstanding); a row of counts."""
    row = Row(fmt)
    seen: dict[bytes, hostile.Outcome] = {}
    pending: collections.deque[tuple[hostile.Input, bytes, AsyncResult[hostile.Outcome] | None]] = collections.deque()

    def finish_one() -> None:
        item, key, result = pending.popleft()
        if result is None:  # byte-identical to an earlier input, which finished before it
            row.add(seen[key], duplicate=True)
            return
        outcome = result.get()
        seen[key] = outcome
        row.add(outcome, duplicate=False)
        if outcome.problem and args.keep:
            keep = Path(args.keep)
            keep.mkdir(parents=True, exist_ok=True)
            name = f"{fmt}-{args.seed}-{item.index}"
            (keep / f"{name}.input").write_bytes(item.data)
            (keep / f"{name}.txt").write_text(f"{item.source}\n{item.argv}\n{outcome.problem}\n{outcome.stderr}")
        if row.tried % 500 == 0:
            report(row)

    submitted: set[bytes] = set()
    for item in hostile.inputs(fmt, args.per_format, args.seed, args.sim_every):
        if time.monotonic() >= deadline:
            break
        key = item.key()
        if key in submitted:
            pending.append((item, key, None))
        else:
            submitted.add(key)
            pending.append((item, key, pool.apply_async(_run, (item, args.timeout))))
        while len(pending) > args.jobs * 4:
            finish_one()
    while pending:
        finish_one()
    return row


def main(per_format: int = 1000, timeout: float = 10.0, argv: list[str] | None = None) -> int:
    """Fuzz each format; print the table; exit 1 if any input was unacceptable (``per_format`` and
    ``timeout``: the defaults of ``--per-format`` and ``--timeout``)."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--per-format", type=int, default=per_format, metavar="N")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--timeout", type=float, default=timeout, metavar="SECONDS",
                        help=f"CPU seconds per input (default {timeout:g}; a blocked input: 6 x that of wall time)")
    parser.add_argument("--sim-every", type=int, default=4, metavar="K",
                        help="every K-th body/mate input runs `sim` instead of `check` (default 4)")
    parser.add_argument("--format", action="append", choices=list(hostile.FORMATS),
                        help="(repeatable, run in the order given; default all)")
    parser.add_argument("--jobs", type=int, default=1, metavar="N", help="worker processes (default 1)")
    parser.add_argument("--deadline", type=float, default=None, metavar="SECONDS",
                        help="start no input after this many seconds of the whole run")
    parser.add_argument("--table", metavar="FILE", help="keep the table (so far) in FILE")
    parser.add_argument("--keep", metavar="DIR", help="write each unacceptable input here")
    args = parser.parse_args(argv)
    command = " ".join(["python", sys.argv[0], *sys.argv[1:]])
    title = (f"hostile-input fuzz: up to {args.per_format} inputs per format, seed {args.seed}, "
             f"{args.timeout:g} s of CPU per input, {args.jobs} job(s)")
    print(title, flush=True)
    started = time.monotonic()
    deadline = started + args.deadline if args.deadline else float("inf")
    rows: list[Row] = []

    def table(current: Row | None = None) -> str:
        lines = [row.line() for row in rows] + ([current.line()] if current is not None else [])
        stopped = "" if time.monotonic() < deadline else f"\n(stopped at the deadline of {args.deadline:g} s)"
        return (f"{title}\n\n`{command}`\n\n{HEADER}\n{RULE}\n" + "\n".join(lines)
                + f"\n\nwall time so far: {time.monotonic() - started:.0f} s{stopped}\n")

    def report(current: Row) -> None:
        if args.table:
            Path(args.table).write_text(table(current))

    hostile.warm()
    with tempfile.TemporaryDirectory(prefix="bvverify-fuzz-") as base, \
            multiprocessing.get_context("fork").Pool(args.jobs, _start_worker, (base,)) as pool:
        for fmt in args.format or list(hostile.FORMATS):
            if time.monotonic() >= deadline:
                break
            rows.append(fuzz(fmt, args, pool, deadline, report))
            print(rows[-1].line(), flush=True)
            if args.table:
                Path(args.table).write_text(table())
    print()
    print(table(), end="")
    if args.table:
        Path(args.table).write_text(table())
    return 1 if any(row.bad() for row in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
