"""One output policy (README, "Where outputs go"), issue 29 items 1 and 4.

Every special file, link and directory here is made in ``tmp_path``: never under /dev or a system
path.  Each test records the node (``os.lstat``: inode, type, link target, a directory's contents)
before the run and asserts it is exactly as it was after."""

from __future__ import annotations

import io
import json
import os
import re
import shutil
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from conftest import MINI_SPEC, REPO
from verifier.cli import main
from verifier.lang.files import MARKER_TEXT, OUTPUT_MARKER, replaced_directory, write_atomically

SYNTH = REPO / "tests" / "specs" / "synth"
REPORT_CODE = 1  # MINI_SPEC's check: some obligations violated (a verdict, not a write error)


def run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def node(path: Path) -> tuple[object, ...]:
    """What must not change: the inode, the type and permission bits, a link's target, a regular
    file's bytes, a directory's entries (recursively)."""
    info = os.lstat(path)
    if stat.S_ISLNK(info.st_mode):
        detail: object = os.readlink(path)
    elif stat.S_ISREG(info.st_mode):
        detail = path.read_bytes()
    elif stat.S_ISDIR(info.st_mode):
        detail = tuple((entry.name, node(Path(entry.path))) for entry in sorted(os.scandir(path), key=lambda e: e.name))
    else:
        detail = None
    return info.st_ino, info.st_mode, detail


@pytest.fixture()
def mini(tmp_path: Path) -> Path:
    """MINI_SPEC with the models it imports, in ``tmp_path``."""
    shutil.copytree(REPO / "models", tmp_path / "models")
    spec = tmp_path / "mini.spec"
    spec.write_text(MINI_SPEC, "utf-8")
    return spec


def dead_pid() -> int:
    return int(subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                              text=True, check=True).stdout)


class FifoReader:
    """A reader on a FIFO for the duration of a run (so that a write-through has somewhere to go).  It
    holds a writer of its own until the run ends, so that it does not see end-of-file before the run
    has opened the FIFO."""

    def __init__(self, fifo: Path):
        self.fd = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)  # opens at once, without a writer
        os.set_blocking(self.fd, True)
        self.holder = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
        self.data = b""
        self.thread = threading.Thread(target=self._read, daemon=True)

    def _read(self) -> None:
        while chunk := os.read(self.fd, 65536):
            self.data += chunk

    def __enter__(self) -> FifoReader:
        self.thread.start()
        return self

    def __exit__(self, *_: object) -> None:
        os.close(self.holder)
        self.thread.join(timeout=30)
        os.close(self.fd)


# Files: --junit, --sarif, synth -o ----------------------------------------------------------------

@pytest.mark.parametrize("flag", ["--junit", "--sarif"])
def test_a_ci_file_onto_a_fifo_is_written_through_and_the_fifo_stays(mini: Path, tmp_path: Path, flag: str) -> None:
    fifo = tmp_path / "results.fifo"
    os.mkfifo(fifo)
    before = node(fifo)
    with FifoReader(fifo) as reader:
        code, out, err = run("check", str(mini), "--only", "trace", flag, str(fifo))
    assert code == 0, err
    assert node(fifo) == before
    assert reader.data.lstrip().startswith(b"<?xml" if flag == "--junit" else b"{")


def test_a_fifo_nobody_reads_is_a_clear_error_not_a_hang(mini: Path, tmp_path: Path) -> None:
    fifo = tmp_path / "results.fifo"
    os.mkfifo(fifo)
    before = node(fifo)
    code, out, err = run("check", str(mini), "--only", "trace", "--sarif", str(fifo))
    assert code == 2 and "Traceback" not in err
    assert "proved" in out  # the results first
    assert f"bvverify check: error: cannot write {os.path.relpath(fifo)}: no process is reading it" in err
    assert node(fifo) == before


@pytest.mark.parametrize("flag", ["--junit", "--sarif"])
def test_a_ci_file_onto_a_symlink_writes_its_target_and_keeps_the_link(mini: Path, tmp_path: Path, flag: str) -> None:
    real = tmp_path / "elsewhere" / "results.xml"
    real.parent.mkdir()
    real.write_text("old\n")
    link = tmp_path / "link.xml"
    link.symlink_to(real)
    before = node(link)
    code, _, err = run("check", str(mini), "--only", "trace", flag, str(link))
    assert code == 0, err
    assert node(link) == before  # the same link, to the same target
    assert real.read_text() != "old\n" and sorted(os.listdir(real.parent)) == ["results.xml"]


def test_a_ci_file_onto_a_directory_is_refused_before_the_check(mini: Path, tmp_path: Path) -> None:
    directory = tmp_path / "results"
    directory.mkdir()
    (directory / "mine.txt").write_text("mine")
    before = node(directory)
    code, out, err = run("check", str(mini), "--junit", str(directory))
    assert (code, out) == (2, "")
    assert "cannot write" in err and "is a directory" in err and "Traceback" not in err
    assert node(directory) == before


def synth_project(tmp_path: Path) -> Path:
    shutil.copytree(SYNTH / "models", tmp_path / "models")
    spec = tmp_path / "tiny.spec"
    shutil.copy(SYNTH / "tiny.spec", spec)
    return spec


def test_synth_onto_a_fifo_is_written_through_and_the_fifo_stays(tmp_path: Path) -> None:
    spec = synth_project(tmp_path)
    fifo = tmp_path / "circuit.fifo"
    os.mkfifo(fifo)
    before = node(fifo)
    with FifoReader(fifo) as reader:
        code, out, err = run("synth", str(spec), "--no-minimise", "-o", str(fifo))
    assert code == 0, err
    assert node(fifo) == before
    assert b"synapse" in reader.data and "wrote" in out


def test_synth_onto_a_symlink_writes_its_target_and_keeps_the_link(tmp_path: Path) -> None:
    spec = synth_project(tmp_path)
    real = tmp_path / "kept" / "circuit.bvm"
    real.parent.mkdir()
    real.write_text("old\n")
    link = tmp_path / "circuit-link.bvm"
    link.symlink_to(real)
    before = node(link)
    code, _, err = run("synth", str(spec), "--no-minimise", "-o", str(link))
    assert code == 0, err
    assert node(link) == before
    assert "synapse" in real.read_text()


def test_synth_onto_a_directory_is_refused_before_synthesis(tmp_path: Path) -> None:
    spec = synth_project(tmp_path)
    directory = tmp_path / "out"
    directory.mkdir()
    before = node(directory)
    code, out, err = run("synth", str(spec), "-o", str(directory))
    assert (code, out) == (2, "")
    assert "bvverify synth: error: cannot write" in err and "is a directory" in err and "synth:" not in err[:6]
    assert node(directory) == before


def test_synth_write_failure_prints_the_result_first(tmp_path: Path) -> None:
    spec = synth_project(tmp_path)
    blocker = tmp_path / "file"
    blocker.write_text("a file, not a directory")
    code, out, err = run("synth", str(spec), "--no-minimise", "-o", str(blocker / "circuit.bvm"))
    assert code == 2
    assert out.startswith("synthesis: sat") and "wrote" not in out
    assert f"bvverify synth: error: cannot write {os.path.relpath(blocker / 'circuit.bvm')}:" in err
    assert ".tmp" not in err and "bvverify-" not in err


def test_a_loop_of_symlinks_is_an_error_and_the_links_stay(mini: Path, tmp_path: Path) -> None:
    first, second = tmp_path / "a.sarif", tmp_path / "b.sarif"
    first.symlink_to(second)
    second.symlink_to(first)
    before = (node(first), node(second))
    code, out, err = run("check", str(mini), "--only", "trace", "--sarif", str(first))
    assert code == 2 and "proved" in out and "cannot write" in err
    assert (node(first), node(second)) == before


def test_a_killed_synths_temporary_file_is_removed_by_the_next_synth(tmp_path: Path) -> None:
    spec = synth_project(tmp_path)
    target = tmp_path / "out" / "circuit.bvm"
    target.parent.mkdir()
    stale = target.parent / f".circuit.bvm.bvverify-{dead_pid()}-abcd1234.tmp"
    stale.write_text("half a circuit")
    assert run("synth", str(spec), "--no-minimise", "-o", str(target))[0] == 0
    assert os.listdir(target.parent) == ["circuit.bvm"]


def test_a_killed_writes_temporary_files_are_removed_by_the_next_write(tmp_path: Path) -> None:
    target = tmp_path / "circuit.bvm"
    dead, alive = dead_pid(), os.getppid()
    stale = tmp_path / f".circuit.bvm.bvverify-{dead}-abcd1234.tmp"
    live = tmp_path / f".circuit.bvm.bvverify-{alive}-abcd1234.tmp"  # a run still writing: left alone
    mine = tmp_path / ".circuit.bvm.notes.tmp"  # not of bvverify's naming: left alone
    old_naming = tmp_path / ".circuit.bvm.k2j4_x9a.tmp"  # an older bvverify's, without a PID: an hour old
    recent = tmp_path / ".circuit.bvm.p0q1r2s3.tmp"  # ... and one that may still be being written
    for path in (stale, live, mine, old_naming, recent):
        path.write_text("half")
    os.utime(old_naming, (0, os.stat(old_naming).st_mtime - 7200))
    write_atomically(target, "whole\n")
    assert sorted(os.listdir(tmp_path)) == sorted([target.name, live.name, mine.name, recent.name])


# Directories: report -o, sim -o, fuzz --save, check --trace-dir --------------------------------------

def test_report_onto_a_users_directory_without_the_marker_is_refused(mini: Path, tmp_path: Path) -> None:
    users = tmp_path / "mine"
    (users / "index.html").mkdir(parents=True)
    (users / "index.html" / "notes.txt").write_text("the user's")
    (users / "thesis.tex").write_text("\\documentclass{article}")
    before = node(users)
    code, out, err = run("report", str(mini), "-o", str(users))
    assert (code, out) == (2, "")
    assert "bvverify report: error: cannot write" in err and OUTPUT_MARKER in err and "Traceback" not in err
    assert node(users) == before
    assert sorted(os.listdir(tmp_path)) == ["mine", "mini.spec", "models"]


def test_report_keeps_a_users_directory_named_like_a_report_file_in_its_own_directory(mini: Path, tmp_path: Path) -> None:
    target = tmp_path / "out"
    assert run("report", str(mini), "-o", str(target))[0] == REPORT_CODE
    assert (target / OUTPUT_MARKER).read_text() == MARKER_TEXT
    (target / "index.html").unlink()
    (target / "index.html").mkdir()
    (target / "index.html" / "notes.txt").write_text("the user's")
    before = node(target)
    code, out, err = run("report", str(mini), "-o", str(target))
    assert (code, out) == (2, "")
    assert "index.html/" in err
    assert node(target) == before


def test_report_replaces_its_own_directory(mini: Path, tmp_path: Path) -> None:
    target = tmp_path / "out"
    assert run("report", str(mini), "-o", str(target))[0] == REPORT_CODE
    (target / "mine.txt").write_text("kept")
    code, out, _ = run("report", str(mini), "-o", str(target))
    assert code == REPORT_CODE and "wrote" in out
    assert (target / "mine.txt").read_text() == "kept" and (target / "index.html").is_file()


@pytest.mark.parametrize("where", [".", "..", "ancestor"])
def test_report_into_the_working_directory_or_an_ancestor_is_refused(mini: Path, tmp_path: Path,
                                                                     monkeypatch: pytest.MonkeyPatch, where: str) -> None:
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    output = str(tmp_path) if where == "ancestor" else where
    before = node(tmp_path)
    code, out, err = run("report", str(mini), "-o", output)
    assert (code, out) == (2, "")
    assert "is the working directory or contains it" in err
    assert node(tmp_path) == before and Path.cwd() == work


@pytest.mark.parametrize("where", [".", "ancestor"])
def test_trace_dir_into_the_working_directory_or_an_ancestor_is_refused(mini: Path, tmp_path: Path,
                                                                        monkeypatch: pytest.MonkeyPatch,
                                                                        where: str) -> None:
    work = tmp_path / "w"
    work.mkdir()
    (work / "notes.txt").write_text("mine")
    monkeypatch.chdir(work)
    before = node(tmp_path)
    code, out, err = run("check", str(mini), "--only", "trace", "--trace-dir", "." if where == "." else str(tmp_path))
    assert (code, out) == (2, "")
    assert "bvverify check: error: cannot write" in err and "working directory" in err
    assert "standard output" not in err
    assert node(tmp_path) == before and Path.cwd() == work


def test_trace_dir_onto_a_symlink_to_its_own_directory_keeps_the_link(mini: Path, tmp_path: Path) -> None:
    real = tmp_path / "traces"
    assert run("check", str(mini), "--only", "trace", "--trace-dir", str(real))[0] == 0
    link = tmp_path / "link"
    link.symlink_to(real)
    before = node(link)
    assert run("check", str(mini), "--only", "trace", "--trace-dir", str(link))[0] == 0
    assert node(link) == before and (real / OUTPUT_MARKER).is_file()


def test_sim_and_fuzz_onto_a_users_directory_are_refused_before_the_job(tmp_path: Path) -> None:
    users = tmp_path / "mine"
    users.mkdir()
    (users / "data.csv").write_text("1,2\n")
    before = node(users)
    spec, mate = str(REPO / "spec" / "opportunist.spec"), str(REPO / "models" / "mates" / "suspicious.mate")
    code, out, err = run("sim", spec, "--mate", mate, "-o", str(users))
    assert (code, out) == (2, "") and "bvverify sim: error: cannot write" in err and OUTPUT_MARKER in err
    code, out, err = run("fuzz", spec, "--examples", "1", "--seed", "1", "--save", str(users))
    assert (code, out) == (2, "") and "bvverify fuzz: error: cannot write" in err and OUTPUT_MARKER in err
    assert node(users) == before


def test_a_writable_directory_in_a_read_only_parent_is_written_inside(mini: Path, tmp_path: Path) -> None:
    parent = tmp_path / "locked"
    target = parent / "out"
    target.mkdir(parents=True)
    parent.chmod(0o555)
    try:
        if os.access(parent, os.W_OK):
            pytest.skip("running as root: permission bits do not stop root, so the parent is writable anyway "
                        "(test_the_swap_falls_back_to_writing_inside covers the fallback)")
        code, out, err = run("report", str(mini), "-o", str(target))
        assert code == REPORT_CODE, err
        assert (target / "index.html").is_file() and (target / OUTPUT_MARKER).is_file()
        assert sorted(os.listdir(parent)) == ["out"]
    finally:
        parent.chmod(0o755)


def test_the_swap_falls_back_to_writing_inside(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A sibling that cannot be made (EACCES: the parent is not writable) -> staging inside DIR."""
    import tempfile

    target = tmp_path / "out"
    target.mkdir()
    (target / OUTPUT_MARKER).write_text(MARKER_TEXT)
    (target / "old.txt").write_text("old")
    (target / "mine.txt").write_text("mine")
    real_mkdtemp = tempfile.mkdtemp

    def mkdtemp(prefix: str = "", dir: str | Path | None = None) -> str:  # noqa: A002 -- tempfile's name
        if dir is not None and Path(dir) == tmp_path:
            raise PermissionError(13, "Permission denied", str(dir))
        return real_mkdtemp(prefix=prefix, dir=dir)

    monkeypatch.setattr(tempfile, "mkdtemp", mkdtemp)
    stale = target / f".bvverify-new-{dead_pid()}-xyz"  # of a killed fallback run
    stale.mkdir()
    with replaced_directory(target, keep=lambda name: name != "old.txt") as staging:
        assert staging.parent == target
        write_atomically(staging / "new.txt", "new")
    assert sorted(os.listdir(target)) == sorted([OUTPUT_MARKER, "mine.txt", "new.txt"])
    assert sorted(os.listdir(tmp_path)) == ["out"]


def test_stale_staging_siblings_of_a_dead_run_are_removed_by_the_next_report(mini: Path, tmp_path: Path) -> None:
    target = tmp_path / "out"
    pid = dead_pid()
    for kind in ("new", "scratch"):
        stale = tmp_path / f".out.bvverify-{kind}-{pid}-abc"
        stale.mkdir()
        (stale / "half.svg").write_text("half")
    assert run("report", str(mini), "-o", str(target))[0] == REPORT_CODE
    assert sorted(os.listdir(tmp_path)) == ["mini.spec", "models", "out"]


# Results before write errors ---------------------------------------------------------------------------

def test_report_prints_its_result_before_the_write_error(mini: Path, tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("a file, not a directory")
    code, out, err = run("report", str(mini), "-o", str(blocker / "out"))
    assert code == 2
    assert re.fullmatch(rf"bvverify report {re.escape(str(mini))}: \d+ proved, \d+ held, \d+ violated, \d+ unknown\n", out), out
    assert "wrote" not in out
    assert f"bvverify report: error: cannot write {os.path.relpath(blocker / 'out')}:" in err
    assert "bvverify-" not in err and "Traceback" not in err
    assert blocker.read_text() == "a file, not a directory"


@pytest.mark.parametrize("flag", ["--trace-dir", "--junit", "--sarif"])
def test_check_prints_its_result_before_the_write_error(mini: Path, tmp_path: Path, flag: str) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, out, err = run("check", str(mini), "--only", "trace", flag, str(blocker / "out"))
    assert code == 2 and "proved" in out
    assert err == f"bvverify check: error: cannot write {os.path.relpath(blocker / 'out')}: Not a directory\n"


def test_sim_prints_its_result_before_the_write_error(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, out, err = run("sim", str(REPO / "spec" / "opportunist.spec"), "--mate",
                         str(REPO / "models" / "mates" / "suspicious.mate"), "-o", str(blocker / "out"), "--duration", "2")
    assert code == 2
    assert out.startswith("simulated Opportunist") and "minimum distance" in out and "wrote" not in out
    assert f"bvverify sim: error: cannot write {os.path.relpath(blocker / 'out')}:" in err and "bvverify-" not in err


@pytest.mark.parametrize("json_flag", [[], ["--json"]])
def test_fuzz_prints_its_result_before_the_save_error(tmp_path: Path, json_flag: list[str]) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, out, err = run("fuzz", str(REPO / "spec" / "opportunist.spec"), "--examples", "2", "--seed", "1",
                         "--save", str(blocker / "failures"), *json_flag)
    assert code == 2
    if json_flag:
        failed = [p for p in json.loads(out)["properties"] if p["failure"] is not None]
        assert failed and all(p["failure"]["saved"] is None for p in failed)
    else:
        assert out.startswith("fuzzed Opportunist") and "not saved:" in out and "      saved " not in out
    assert err == f"bvverify fuzz: error: cannot write {os.path.relpath(blocker / 'failures')}: Not a directory\n"


def test_synth_check_of_an_unreadable_file_says_cannot_read(tmp_path: Path) -> None:
    spec = synth_project(tmp_path)
    directory = tmp_path / "circuit-dir"
    directory.mkdir()
    code, out, err = run("synth", str(spec), "--no-minimise", "--check", "-o", str(directory))
    assert code == 2 and out.startswith("synthesis: sat")
    assert "cannot read" in err and "cannot write" not in err
