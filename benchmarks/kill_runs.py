"""Kill `bvverify report` and `bvverify synth` with SIGKILL at random moments and judge what each
killed run left (issue 29): the output wholly old or wholly new (never mixed, truncated or lost),
and no temporary file anywhere once the next run has finished.

    python benchmarks/kill_runs.py [--command report|synth ...] [--kills 50] [--at-write 10] [--seed 29]

``report spec/opportunist.spec -o out`` over the complete report of the repaired spec (old; the new
is the published spec's), and ``synth spec/opportunist.spec`` over its circuit file
(``models/opportunist/circuit.bvm``; old: the committed file with one more comment line, new: what
a complete run writes), each in a scratch copy of ``spec/`` and ``models/``, with ``TMPDIR`` a
fresh directory of its own.  A run's duration T is measured by two complete runs first (of the same
command over the same old output; both must write the same new output).  Each of ``--kills`` runs
is killed by its own PID at a moment drawn uniformly from 0 .. 1.05 T after its start (a run that
finished first counts as not killed).  ``--at-write`` more runs are killed inside the write itself,
which lasts a fraction of a millisecond for the circuit (a kill from outside, even on an inotify
event, arrives after it): each runs under an audit hook (:data:`HOOK`) that counts the run's
file-system events from the one that makes its temporary output (the figure scratch
``.out.bvverify-scratch-*`` and the staging ``.out.bvverify-new-*`` of the report, the
``.circuit.bvm.bvverify-*.tmp`` of the circuit) and SIGKILLs the process just before event number
k (k = N: at its exit, after them all); a counting run gives the number N of such events, and the k
are drawn without repetition from 0 .. N (every step once when ``--at-write`` > N).  ``left`` counts the kills after which a
temporary output was still there.

After each kill the output is compared with the old and new bytes (every file of a report
directory, hidden ones included, recursively) and the entries the run left in the scratch tree are
counted (a temporary sibling beside the output may stay until the next run).  After the last kill
one more complete run is made: its output must be the new one, and nothing may remain in the tree
or in TMPDIR that was not there before the kills (the complete runs leave the parser's grammar
cache in TMPDIR).  Exit 1 if any output was mixed, truncated or lost, or anything was left.
"""

from __future__ import annotations

import argparse
import collections
import os
import random
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
TIMEOUT_S = 1800.0
"""A complete run that takes longer is stopped (and the benchmark fails)."""
_IN_CREATE = 0x100


def listing(root: Path) -> set[str]:
    """Every path below ``root``, relative to it (directories end in /)."""
    found: set[str] = set()
    for directory, dirs, files in os.walk(root):
        base = Path(directory).relative_to(root)
        found.update(f"{base / d}/" for d in dirs)
        found.update(str(base / f) for f in files)
    return found


def contents(path: Path) -> dict[str, bytes] | bytes | None:
    """The bytes of a file, or of every file below a directory by relative path; None if missing."""
    if path.is_dir():
        return {name: (path / name).read_bytes() for name in sorted(listing(path)) if not name.endswith("/")}
    if path.exists():
        return path.read_bytes()
    return None


@dataclass(frozen=True)
class Job:
    """One command to kill: how to run it, where it writes, and how its temporary output is named."""

    name: str
    argv: list[str]
    output: str
    """The output, relative to the scratch tree."""
    temporary: tuple[str, str]
    """The directory (relative to the tree) and the name prefix of the run's temporary output."""

    def writing(self, tree: Path) -> bool:
        """Whether the temporary output exists in ``tree`` now."""
        directory, prefix = self.temporary
        return any(name.startswith(prefix) for name in os.listdir(tree / directory))


JOBS = {
    "report": Job("report", ["report", "spec/opportunist.spec", "-o", "out"], "out", (".", ".out.bvverify-"),),
    "synth": Job("synth", ["synth", "spec/opportunist.spec"], "models/opportunist/circuit.bvm",
                 ("models/opportunist", ".circuit.bvm.bvverify-")),
}


HOOK = """
import atexit, os, signal, sys
start, at, counted = os.environ["KILL_START"], int(os.environ["KILL_AT"]), [-1]

def hook(event, args):
    if not (event == "open" or event.startswith(("os.", "tempfile.", "shutil."))):
        return
    if counted[0] < 0:  # the write begins when this run makes its temporary output (not when it removes old ones)
        if not (event in ("tempfile.mkstemp", "tempfile.mkdtemp") and start in repr(args)):
            return
        counted[0] = 0
    counted[0] += 1
    if counted[0] - 1 == at:  # counted first: the kill's own audit event comes back here
        os.kill(os.getpid(), signal.SIGKILL)

def at_exit():
    count = counted[0]
    if at < 0:
        open(os.environ["KILL_COUNT"], "w").write(str(count))
    elif count <= at:  # the run ended before event ``at``: killed at its end, after its last write
        os.kill(os.getpid(), signal.SIGKILL)

atexit.register(at_exit)
sys.addaudithook(hook)
sys.argv = ["bvverify", *sys.argv[1:]]
from verifier.cli import entry
entry()
"""
"""``python -c HOOK ARGV...`` is ``bvverify ARGV...`` with an audit hook (:func:`sys.addaudithook`) that
counts the file-system events (``open``, ``os.*``, ``tempfile.*``, ``shutil.*``) from the one that
makes the run's temporary output (``tempfile.mkstemp`` or ``mkdtemp`` of a name with ``KILL_START``)
on, and kills the process with SIGKILL at the event numbered ``KILL_AT`` (before it happens), or at
its exit if there are fewer events; ``KILL_AT`` -1 writes the count to ``KILL_COUNT``."""


@dataclass
class Kills:
    """What the killed runs of one job left."""

    job: str
    seconds: list[float]
    """The complete runs' durations."""
    states: collections.Counter[str] = field(default_factory=collections.Counter)
    """old / new / not killed (finished first) / MIXED (neither old nor new: mixed, truncated or lost)."""
    at_write: collections.Counter[str] = field(default_factory=collections.Counter)
    """The same for the runs killed inside the write (``EXIT N``: one that exited instead), and ``caught``: the
    kills after which a temporary output was there."""
    left_after_kill: collections.Counter[str] = field(default_factory=collections.Counter)
    """The entries present in the tree after a kill, summed over the kills, by name (PID and random part cut)."""
    mixed: list[str] = field(default_factory=list)
    left_at_end: list[str] = field(default_factory=list)
    """Anything in the tree or TMPDIR after the final complete run that was not there before the kills."""
    final_whole: bool = False
    write_events: int = 0
    """The file-system events of a complete run from its first touch of the temporary output on."""

    def bad(self) -> bool:
        return bool(self.states["MIXED"] or self.at_write["MIXED"] or self.left_at_end or not self.final_whole
                    or any(state.startswith("EXIT") for state in self.at_write))

    def _errors(self) -> str:
        errors = {state: n for state, n in self.at_write.items() if state.startswith("EXIT")}
        return f", ERRORS {errors}" if errors else ""

    def summary(self) -> str:
        random_runs = sum(self.states.values())
        writing_runs = sum(self.at_write.values()) - self.at_write["caught"]
        return (f"{self.job}: {random_runs} runs killed at random moments: {self.states['old']} wholly old, "
                f"{self.states['new']} wholly new, {self.states['MIXED']} mixed, truncated or lost "
                f"({self.states['not killed']} finished first); {writing_runs} killed inside the write, before one "
                f"of its {self.write_events} file-system events or after them all ({self.at_write['caught']} with a "
                f"temporary output left): {self.at_write['old']} old, {self.at_write['new']} new, "
                f"{self.at_write['MIXED']} mixed{self._errors()}; present after "
                f"a kill (summed over the kills): {dict(sorted(self.left_after_kill.items()))}; left after the next "
                f"complete run: {len(self.left_at_end)}; its output the new one: {self.final_whole}; a complete run "
                f"{statistics.median(self.seconds):.1f} s (median of {len(self.seconds)})")


def _kind(name: str) -> str:
    """A left entry's name with its PID and random part cut: ``.out.bvverify-scratch-PID-XXXX/``."""
    return re.sub(r"-[0-9]+-[A-Za-z0-9_]+", "-PID-XXXX", name)


class Runner:
    """Runs of one job in a scratch tree with its own TMPDIR."""

    def __init__(self, job: Job, tree: Path, tmp: Path) -> None:
        self.job, self.tree, self.tmp = job, tree, tmp
        self.env = {**os.environ, "TMPDIR": str(tmp), "PYTHONPATH": str(REPO)}
        self.old: dict[str, bytes] | bytes | None = None
        self.new: dict[str, bytes] | bytes | None = None

    def start(self, kill_at: int | None = None, count: Path | None = None) -> subprocess.Popen[bytes]:
        """``bvverify ARGV`` in the tree; with ``kill_at``, under :data:`HOOK` (-1 with ``count``: counting)."""
        if kill_at is None:
            return subprocess.Popen([sys.executable, "-m", "verifier", *self.job.argv], cwd=self.tree, env=self.env,
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        env = {**self.env, "KILL_START": self.job.temporary[1], "KILL_AT": str(kill_at), "KILL_COUNT": str(count)}
        return subprocess.Popen([sys.executable, "-c", HOOK, *self.job.argv], cwd=self.tree, env=env,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def count_events(self) -> int:
        """The file-system events of a complete run from its first touch of the temporary output on."""
        self.reset()
        count = self.tmp.parent / f"{self.job.name}-events"
        code = self.start(kill_at=-1, count=count).wait(timeout=TIMEOUT_S)
        assert code in (0, 1) and self.state() == "new", "the counting run did not write the new output"
        return int(count.read_text())

    def complete(self) -> float:
        started = time.monotonic()
        process = self.start()
        try:
            code = process.wait(timeout=TIMEOUT_S)
        except subprocess.TimeoutExpired:
            os.kill(process.pid, signal.SIGKILL)
            process.wait()
            raise SystemExit(f"{self.job.name}: a complete run took more than {TIMEOUT_S:g} s") from None
        if code not in (0, 1):
            raise SystemExit(f"{self.job.name}: a complete run exited {code}")
        return time.monotonic() - started

    def reset(self) -> None:
        """Put the old output in place."""
        target = self.tree / self.job.output
        if isinstance(self.old, dict):
            shutil.rmtree(target, ignore_errors=True)
            for name, data in self.old.items():
                (target / name).parent.mkdir(parents=True, exist_ok=True)
                (target / name).write_bytes(data)
        else:
            assert isinstance(self.old, bytes)
            target.write_bytes(self.old)

    def state(self) -> str:
        now = contents(self.tree / self.job.output)
        return "old" if now == self.old else "new" if now == self.new else "MIXED"

    def state_after(self, process: subprocess.Popen[bytes]) -> str:
        """Kill ``process`` (by its PID) and judge the output; ``not killed`` if it had ended."""
        if process.poll() is not None:
            return "not killed"
        os.kill(process.pid, signal.SIGKILL)
        process.wait()
        return self.state()


def prepare(job: Job, work: Path) -> Runner:
    """A scratch tree for ``job`` with its old output in place."""
    tree = work / job.name
    tmp = work / f"{job.name}-tmpdir"
    tmp.mkdir()
    for part in ("spec", "models"):
        shutil.copytree(REPO / part, tree / part)
    runner = Runner(job, tree, tmp)
    if job.name == "report":  # old: the repaired spec's complete report
        subprocess.run([sys.executable, "-m", "verifier", "report", "spec/opportunist_repaired.spec", "-o", "out"],
                       cwd=tree, env=runner.env, capture_output=True, timeout=TIMEOUT_S, check=False)
        runner.old = contents(tree / "out")
    else:  # old: the committed circuit with one more comment line
        runner.old = b"# the old file of kill_runs.py\n" + (tree / job.output).read_bytes()
    runner.reset()
    return runner


def kill_job(job: Job, kills: int, at_write: int, seed: int, work: Path) -> Kills:
    """Kill ``kills`` runs of ``job`` at random moments and ``at_write`` while writing; the counts."""
    runner = prepare(job, work)
    seconds = [runner.complete()]
    runner.new = contents(runner.tree / job.output)
    assert runner.new is not None and runner.new != runner.old, "a complete run wrote nothing new"
    runner.reset()
    seconds.append(runner.complete())
    assert contents(runner.tree / job.output) == runner.new, "two complete runs wrote different outputs"
    result = Kills(job.name, seconds)
    before_tree, before_tmp = listing(runner.tree), listing(runner.tmp)
    rng = random.Random(f"{job.name}:{seed}")
    duration = statistics.median(seconds)

    def count_left() -> None:
        new = listing(runner.tree) - before_tree
        for name in new:  # the top entries only, not what a left directory holds
            if f"{Path(name).parent}/" not in new:
                result.left_after_kill[_kind(name)] += 1

    for _ in range(kills):
        runner.reset()
        process = runner.start()
        time.sleep(rng.uniform(0.0, 1.05) * duration)
        state = runner.state_after(process)
        result.states[state] += 1
        if state == "MIXED":
            result.mixed.append(f"at a random moment: {sorted(listing(runner.tree / job.output))[:20]}")
        count_left()
    events = runner.count_events() if at_write else 0
    result.write_events = events
    steps = (rng.sample(range(events + 1), min(at_write, events + 1))  # events: killed at the exit, after them all
             + [rng.randrange(events + 1) for _ in range(at_write - events - 1)])
    for step in steps:
        runner.reset()
        process = runner.start(kill_at=step)
        code = process.wait(timeout=TIMEOUT_S)
        state = runner.state() if code == -signal.SIGKILL else f"EXIT {code}"  # the hook always kills
        result.at_write["caught"] += job.writing(runner.tree)
        result.at_write[state] += 1
        if state == "MIXED":
            result.mixed.append(f"at write event {step}: {sorted(listing(runner.tree / job.output))[:20]}")
        count_left()
    # the next run cleans what the killed runs left
    runner.reset()
    seconds.append(runner.complete())
    result.final_whole = contents(runner.tree / job.output) == runner.new
    result.left_at_end = sorted(listing(runner.tree) - before_tree) + [
        f"TMPDIR/{name}" for name in sorted(listing(runner.tmp) - before_tmp)]
    return result


def main() -> int:
    """Kill the runs of each command; print the counts; exit 1 if any output was mixed or anything was left."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--command", action="append", choices=sorted(JOBS), help="(repeatable; default both)")
    parser.add_argument("--kills", type=int, default=50, help="runs killed at a random moment (default 50)")
    parser.add_argument("--at-write", type=int, default=10, help="runs killed while writing (default 10)")
    parser.add_argument("--seed", type=int, default=29)
    args = parser.parse_args()
    print(f"`python {' '.join(sys.argv)}`", flush=True)
    bad = False
    for name in args.command or ["report", "synth"]:
        with tempfile.TemporaryDirectory(prefix=f"bvverify-kills-{name}-") as work:
            result = kill_job(JOBS[name], args.kills, args.at_write, args.seed, Path(work))
        print(result.summary(), flush=True)
        for line in result.mixed:
            print(f"  MIXED {line}")
        for line in result.left_at_end:
            print(f"  left after the next run: {line}")
        bad = bad or result.bad()
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
