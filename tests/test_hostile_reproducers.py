"""The reproducers of issue 29 (items 2 and 3): each gives a clear, located error (``file:line:col``, or the
option's name) or correct output; never exit 4, a traceback or a hang.

Every FIFO, device node and link is made in ``tmp_path``, never under /dev or a system path.  A command
that could block runs in a subprocess with a timeout, so that a regression fails instead of hanging
the suite."""

from __future__ import annotations

import errno
import io
import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import MINI_SPEC, REPO
from verifier.cli import main

HANG_S = 60.0
ZEROS = "0" * 5000


def run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def run_process(*argv: str, cwd: Path, env: dict[str, str] | None = None,
                stderr: int | None = subprocess.PIPE) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "verifier", *argv], cwd=cwd, capture_output=stderr is subprocess.PIPE,
                          stdout=None if stderr is subprocess.PIPE else subprocess.PIPE,
                          stderr=None if stderr is subprocess.PIPE else stderr,
                          text=True, timeout=HANG_S, env={**os.environ, **(env or {})}, check=False)


@pytest.fixture()
def tree(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """``spec/`` and ``models/`` copied into ``tmp_path`` (the working directory) and MINI_SPEC as mini.spec."""
    for part in ("spec", "models"):
        shutil.copytree(REPO / part, tmp_path / part)
    (tmp_path / "mini.spec").write_text(MINI_SPEC, "utf-8")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def replace_in(path: Path, old: str, new: str) -> None:
    text = path.read_text("utf-8")
    assert old in text
    path.write_text(text.replace(old, new, 1), "utf-8")


def assert_clean(code: int, err: str, expected: int | tuple[int, ...] = 2) -> None:
    assert code in (expected if isinstance(expected, tuple) else (expected,)), err
    assert "Traceback" not in err and "internal error" not in err, err


# Numbers of more than 4,300 digits with at most 12 significant ones ---------------------------------


def test_an_integer_with_5000_leading_zeros_is_its_value(tree: Path) -> None:
    circuit = tree / "models" / "opportunist" / "circuit.bvm"
    replace_in(circuit, "set threshold 1 3", f"set threshold 1 {ZEROS}3")
    code, out, err = run("check", "spec/opportunist.spec", "--only", "behaviour", "--timeout", "5")
    assert_clean(code, err, (0, 1, 3))


def test_a_neuron_named_by_5000_digits_is_a_located_error(tree: Path) -> None:
    circuit = tree / "models" / "opportunist" / "circuit.bvm"
    replace_in(circuit, "set threshold 1 3", f"set threshold {ZEROS}1 3")
    code, _, err = run("check", "spec/opportunist.spec", "--only", "behaviour")
    assert_clean(code, err)
    assert err.startswith("models/opportunist/circuit.bvm:10:17: error: threshold for unknown neuron")


def test_a_window_with_5000_leading_zeros_is_its_value(tree: Path) -> None:
    replace_in(tree / "models" / "stimulus" / "crossing.bvm", "window 4", f"window {ZEROS}4")
    code, _, err = run("check", "mini.spec", "--timeout", "5")
    assert_clean(code, err, (0, 1, 3))


def test_a_situation_level_of_5000_digits_is_a_located_error(tree: Path) -> None:
    from verifier.lang.resolve import _level

    assert _level(ZEROS + "3") == 3
    assert _level("9" * 5000) > 10**11
    spec = tree / "spec" / "opportunist_repaired.spec"
    replace_in(spec, "{ window C C C C ", "{ window C" + "9" * 5000 + " C C C ")
    code, _, err = run("check", "spec/opportunist_repaired.spec", "--only", "trace")
    assert_clean(code, err)
    assert err.startswith("spec/opportunist_repaired.spec:178:14: error: ")
    assert "proximity level 999999999999... is outside 1..3" in err
    replace_in(spec, "{ window C" + "9" * 5000 + " C C C ", "{ window C" + ZEROS + "3 C C C ")
    code, _, err = run("check", "spec/opportunist_repaired.spec", "--only", "trace")
    assert_clean(code, err, (0, 1, 3))


def test_numbers_in_names_sort_without_converting_them() -> None:
    from verifier.obligations.trace import _natural

    names = ["10", "9", ZEROS + "1", "x", "2" * 5000]
    assert sorted(names, key=_natural) == [ZEROS + "1", "9", "10", "2" * 5000, "x"]


@pytest.mark.parametrize(("file", "old", "new"), [
    ("models/mates/suspicious.mate", "line 1.2 speed", f"line {ZEROS}1.2 speed"),
    ("models/mates/suspicious.mate", "line 1.2 speed", f"line 1.2{ZEROS} speed"),
    ("models/vehicles/opportunist.vehicle", "axle_length  = 0.20", f"axle_length  = {ZEROS}0.20"),
])
def test_a_mate_or_body_number_of_5000_digits_is_read(tree: Path, file: str, old: str, new: str) -> None:
    replace_in(tree / file, old, new)
    code, out, err = run("sim", "spec/opportunist.spec", "--mate", "models/mates/suspicious.mate", "-o", "sim-out")
    assert_clean(code, err, (0, 1, 3))
    assert "simulated Opportunist" in out


# Never block: inputs that are not regular files ---------------------------------------------------


@pytest.mark.parametrize("role", ["spec", "import", "mate", "body", "fuzz", "figure-svg", "figure-png"])
def test_a_fifo_as_an_input_is_refused_without_blocking(tree: Path, role: str) -> None:
    fifo = tree / ("input.svg" if role == "figure-svg" else "input.png" if role == "figure-png" else "input")
    os.mkfifo(fifo)
    argv = {"spec": ["check", "input"],
            "mate": ["sim", "mini.spec", "--mate", "input", "-o", "out"],
            "body": ["sim", "mini.spec", "--mate", "models/mates/suspicious.mate", "--vehicle", "input", "-o", "out"],
            "fuzz": ["report", "mini.spec", "--fuzz", "input", "-o", "out"],
            "figure-svg": ["report", "mini.spec", "--figure", "input.svg", "-o", "out"],
            "figure-png": ["report", "mini.spec", "--figure", "input.png", "-o", "out"]}.get(role)
    if role == "import":
        fifo.unlink()
        os.mkfifo(tree / "models" / "fifo.bvm")
        (tree / "mini.spec").write_text(MINI_SPEC.replace('import "models/stimulus/crossing.bvm"',
                                                          'import "models/stimulus/crossing.bvm"\nimport "models/fifo.bvm"'))
        argv = ["check", "mini.spec"]
    assert argv is not None
    before = os.lstat(tree / "models" / "fifo.bvm" if role == "import" else fifo)
    result = run_process(*argv, cwd=tree)
    assert_clean(result.returncode, result.stderr)
    assert "FIFO" in result.stderr
    if role == "import":
        assert result.stderr.startswith("mini.spec:3:8: error: models/fifo.bvm: cannot read: is a FIFO")
    after = os.lstat(tree / "models" / "fifo.bvm" if role == "import" else fifo)
    assert (before.st_ino, before.st_mode) == (after.st_ino, after.st_mode)
    assert not (tree / "out").exists()


def test_read_regular_refuses_what_is_not_a_regular_file(tmp_path: Path) -> None:
    from verifier.text import NotRegularFile, read_regular

    os.mkfifo(tmp_path / "fifo")
    with pytest.raises(NotRegularFile, match="FIFO"):
        read_regular(tmp_path / "fifo", 10)
    with pytest.raises(IsADirectoryError):
        read_regular(tmp_path, 10)
    (tmp_path / "f").write_bytes(b"x" * 100)
    assert read_regular(tmp_path / "f", 10) == b"x" * 11  # one byte past the limit says "too large"


# An old DIR/report.json that is nested, of the wrong shape, a FIFO or a link to a device -----------


def _old_report(tmp_path: Path) -> Path:
    target = tmp_path / "report"
    target.mkdir()
    (target / ".bvverify-output").write_text("")
    (target / "index.html").write_text("old")
    (target / "stale.svg").write_text("listed by the old report")
    return target


def _device(path: Path) -> bool:
    """A character device node like the zero device, made at ``path`` (in tmp_path); False if not allowed."""
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, 5))
    except (PermissionError, OSError):
        return False
    return True


@pytest.mark.parametrize("kind", ["deep", "list", "files-not-a-list", "files-dict", "report-a-string", "fifo",
                                  "device-link", "not-utf8"])
def test_an_old_report_json_of_any_shape_or_kind_is_ignored(tmp_path: Path, kind: str) -> None:
    from verifier.report.write import _previous_files, write_report

    target = _old_report(tmp_path)
    old = target / "report.json"
    if kind == "deep":
        old.write_text("[" * 100_000 + "]" * 100_000)
    elif kind == "list":
        old.write_text('[{"report": {"files": ["stale.svg"]}}]')
    elif kind == "files-not-a-list":
        old.write_text('{"report": {"files": 7}}')
    elif kind == "files-dict":
        old.write_text('{"report": {"files": {"a": 1}}}')
    elif kind == "report-a-string":
        old.write_text('{"report": "files"}')
    elif kind == "fifo":
        os.mkfifo(old)
    elif kind == "not-utf8":
        old.write_bytes(b'{"report": {"files": ["\xff"]}}')
    else:
        device = tmp_path / "zero"
        if not _device(device):
            pytest.skip("cannot make a device node here")
        os.symlink(device, old)
    assert _previous_files(target) == []
    written = write_report({"index.html": "new", "report.md": "new", "report.json": "{}"}, target)
    assert (target / "index.html").read_text() == "new" and len(written) == 3
    assert (target / "stale.svg").exists()  # not listed by a readable old report: kept


def test_an_old_report_json_that_is_a_fifo_after_the_whole_check(tmp_path: Path) -> None:
    """The end-to-end reproducer: a report run onto a directory whose report.json is a FIFO finishes."""
    shutil.copytree(REPO / "models", tmp_path / "models")
    (tmp_path / "mini.spec").write_text(MINI_SPEC)
    target = _old_report(tmp_path)
    os.mkfifo(target / "report.json")
    result = run_process("report", "mini.spec", "-o", "report", cwd=tmp_path)
    assert_clean(result.returncode, result.stderr, 1)
    assert json.loads((target / "report.json").read_text())["report"]["files"]
    assert stat.S_ISREG(os.lstat(target / "report.json").st_mode)


# report --fuzz F: nested or wrong-shaped JSON, a NUL in "spec" ---------------------------------------


@pytest.mark.parametrize(("document", "says"), [
    ("[" * 100_000 + "]" * 100_000, "not a readable JSON document (nested too deeply)"),
    ('{"spec": "mini.spec", "properties": [' + "[" * 50 + "]" * 50 + "]}", "nested more than 32 levels deep"),
    ('{"spec": "mini.spec", "properties": [7]}', "properties[0] is not an object"),
    ('{"spec": "mini.spec", "properties": {}}', '"properties" is not a list'),
    ('{"spec": "mini\\u0000.spec", "properties": []}', '"spec" is not a path'),
    ('{"spec": 5, "properties": []}', '"spec" is not a path'),
    ('{"spec": "mini.spec", "seed": "x", "properties": []}', '"seed" is not a whole number'),
    ('{"spec": "mini.spec", "properties": [{"property": "p", "status": "failed", "examples": 1, "exercised": 1,'
     ' "passed": 0, "failed": 1, "beyond_body": 0, "failure": {"figure": "big"}}]}',
     "properties[0].failure.figure is not a finite number"),
    ('{"spec": "mini.spec", "properties": [{"property": "p", "status": "failed", "examples": "1"}]}',
     "properties[0].examples is not a whole number"),
    ('{"spec": "other.spec", "properties": []}', "fuzzed 'other.spec', not mini.spec"),
    ("\xff", "not a readable JSON document"),
])
def test_a_fuzz_document_of_the_wrong_shape_is_an_error_naming_the_field(tree: Path, document: str, says: str) -> None:
    (tree / "f.json").write_bytes(document.encode("utf-8") if document != "\xff" else b"\xff")
    code, out, err = run("report", "mini.spec", "--fuzz", "f.json", "-o", "out")
    assert_clean(code, err)
    assert err.startswith("bvverify report: error: --fuzz f.json") and says in err, err
    assert not (tree / "out").exists() and out == ""


def test_the_committed_fuzz_documents_have_the_shape() -> None:
    from verifier.report.fuzz_input import fuzz_document_problem

    for path in sorted((REPO / "reports" / "fuzz").glob("*.json")):
        assert fuzz_document_problem(json.loads(path.read_text("utf-8"))) is None, path


# report --figure: a non-UTF-8 SVG, scripts and event handlers ---------------------------------------

EVIL_SVG = ('<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="10" height="10" '
            'id="t" onload="alert(1)"><script>alert(2)</script><rect width="5" height="5" ONCLICK="x()"/>'
            '<a xlink:href=" java&#9;script:alert(3)"><text>a &amp; b</text></a><foreignObject><div>html</div>'
            '</foreignObject><set attributeName="onmouseover" to="alert(4)"/>'
            '<![CDATA[><img src=x onerror=alert(5)>]]><!-- <script>alert(6)</script> --></svg>')


def test_safe_svg_drops_scripts_handlers_and_script_links() -> None:
    from verifier.report.given_figures import safe_svg

    cleaned, dropped = safe_svg(EVIL_SVG, "evil.svg")
    assert "alert(1)" not in cleaned and "<script" not in cleaned and "ONCLICK" not in cleaned
    assert "alert(3)" not in cleaned and "foreignObject" not in cleaned and "alert(4)" not in cleaned
    assert "<img" not in cleaned and "&lt;img src=x onerror=alert(5)&gt;" in cleaned and "alert(6)" not in cleaned
    assert cleaned.startswith('<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" '
                              'width="10" height="10" id="t">')
    assert '<rect width="5" height="5"/>' in cleaned and "<text>a &amp; b</text>" in cleaned
    assert len(dropped) == 6
    import xml.etree.ElementTree as ET

    ET.fromstring(cleaned)  # still well-formed


def test_an_svg_that_declares_entities_is_refused_at_the_declaration() -> None:
    from verifier.errors import SpecError
    from verifier.report.given_figures import safe_svg

    with pytest.raises(SpecError) as caught:
        safe_svg('<?xml version="1.0"?>\n<!DOCTYPE svg [\n  <!ENTITY a "aaaa">\n]>\n<svg>&a;</svg>', "e.svg")
    assert str(caught.value.diagnostics[0].span) == "e.svg:3:3"


@pytest.mark.parametrize(("content", "says"), [
    (b'<svg xmlns="http://www.w3.org/2000/svg">\n  <text>\xff</text></svg>', "f.svg:2:9: error: the file is not valid UTF-8"),
    (b'<svg>\n<rect></svg>', "f.svg:2:9: error: the figure is not well-formed XML: mismatched tag"),
    (b'<html><script/></html>', "f.svg:1:1: error: the figure's root element is <html>, not <svg>"),
    (b'', "f.svg:1:1: error: the figure is not well-formed XML: no element found"),
])
def test_a_bad_svg_figure_is_a_located_error_before_the_job(tree: Path, content: bytes, says: str) -> None:
    (tree / "f.svg").write_bytes(content)
    code, out, err = run("report", "mini.spec", "--figure", "f.svg", "-o", "out")
    assert_clean(code, err)
    assert err.startswith(says), err
    assert out == "" and not (tree / "out").exists()


def test_a_given_svg_is_inlined_without_what_could_run(tree: Path) -> None:
    (tree / "evil.svg").write_text(EVIL_SVG, "utf-8")
    (tree / 'a"b<c>.png').write_bytes(b"\x89PNG\r\n\x1a\n")
    code, out, err = run("report", "mini.spec", "--figure", "evil.svg", "--figure", 'a"b<c>.png', "-o", "out")
    assert_clean(code, err, 1)
    page = (tree / "out" / "index.html").read_text("utf-8")
    for fragment in ("alert(1)", "alert(2)", "alert(3)", "alert(4)", "<img src=x", "alert(6)", "onload", "ONCLICK"):
        assert fragment not in page and fragment not in (tree / "out" / "figure-1.svg").read_text("utf-8")
    assert 'id="figure-1-t"' in page
    assert 'alt="a&quot;b&lt;c&gt;.png"' in page


# fuzz options out of range name the option ---------------------------------------------------------


@pytest.mark.parametrize(("option", "value"), [("--max-turn-rate", "1e-300"), ("--max-turn-rate", "1e300"),
                                               ("--max-turn-rate", "nan"), ("--mate-speed-factor", "1e-300"),
                                               ("--mate-speed-factor", "inf"), ("--max-segment-seconds", "1e9"),
                                               ("--max-segment-seconds", "0.1")])
def test_a_fuzz_option_out_of_range_is_an_error_naming_it(tree: Path, option: str, value: str) -> None:
    code, out, err = run("fuzz", "mini.spec", "--examples", "1", option, value)
    assert_clean(code, err)
    assert err.startswith(f"bvverify fuzz: error: {option} must be a number in "), err
    assert "<perception>" not in err and len(err) < 200


def test_motions_drawn_at_the_edges_of_the_option_ranges_are_valid_mate_files() -> None:
    from hypothesis import HealthCheck, given, settings

    from verifier.commands.fuzz import OPTION_RANGES
    from verifier.fuzz.strategies import limits_for, mate_motions
    from verifier.sim.mate import parse_mate
    from verifier.sim.vehicle import load_body

    body = load_body(REPO / "models" / "vehicles" / "opportunist.vehicle")
    for pick in (0, 1):
        limits = limits_for(body, OPTION_RANGES["--mate-speed-factor"][pick], OPTION_RANGES["--max-turn-rate"][pick],
                            OPTION_RANGES["--max-segment-seconds"][pick])

        @settings(max_examples=30, deadline=None, database=None, derandomize=True,
                  suppress_health_check=list(HealthCheck))
        @given(mate_motions(body, limits))
        def valid(text: str) -> None:
            parse_mate(text, "<generated>")

        valid()


# The standard streams: an encoding without the characters, a full or closed stderr -----------------


def test_an_ascii_only_output_encoding_escapes_instead_of_failing(tree: Path) -> None:
    result = run_process("check", "spec/opportunist.spec", "--timeout", "5", cwd=tree, env={"PYTHONIOENCODING": "ascii"})
    assert_clean(result.returncode, result.stderr, (0, 1, 3))
    assert "\\u03a3" in result.stdout  # the sigma of the table's aggregate, escaped
    missing = run_process("check", "caf\u00e9.spec", cwd=tree, env={"PYTHONIOENCODING": "ascii"})
    assert_clean(missing.returncode, missing.stderr)
    assert missing.stderr.startswith("bvverify: error: caf\\xe9.spec: no such file")


class _FullStream(io.StringIO):
    def write(self, text: str) -> int:
        raise OSError(errno.ENOSPC, "No space left on device")


@pytest.mark.parametrize(("argv", "expected"), [(["check", "missing.spec"], 2), (["fuzz", "x", "--examples", "0"], 2),
                                                (["--version"], 0)])
def test_a_full_stderr_keeps_the_exit_code(argv: list[str], expected: int, tmp_path: Path,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(argv, out=io.StringIO(), err=_FullStream()) == expected


def test_an_internal_error_on_a_full_stderr_is_still_exit_4(monkeypatch: pytest.MonkeyPatch) -> None:
    import verifier.commands.main as command_line

    def broken(*_: object) -> int:
        raise RuntimeError("a bug")

    monkeypatch.setattr(command_line, "_run", broken)
    assert main(["check", "x"], out=io.StringIO(), err=_FullStream()) == 4


def test_a_closed_stderr_pipe_keeps_the_exit_code(tree: Path) -> None:
    read, write = os.pipe()
    os.close(read)
    try:
        result = run_process("check", "missing.spec", cwd=tree, stderr=write)
        progress = run_process("report", "mini.spec", "-o", "out", cwd=tree, stderr=write)
    finally:
        os.close(write)
    assert result.returncode == 2
    assert progress.returncode == 1  # its progress lines go nowhere; the report is written
    assert (tree / "out" / "index.html").is_file()


# sweep -o FIFO: the table was read back (to resume) before it was written, so the run blocked ----


def test_a_sweep_table_that_is_a_fifo_is_written_through_without_reading_it(tree: Path) -> None:
    import threading

    fifo = tree / "table.csv"
    os.mkfifo(fifo)
    before = os.lstat(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()), daemon=True)
    reader.start()  # a reader, as `--output >(cat)` has: the write at the end goes through
    result = run_process("sweep", "spec/opportunist.spec", "-o", "table.csv", "--examples", "0", "--workers", "0",
                         cwd=tree)
    reader.join(HANG_S)
    assert_clean(result.returncode, result.stderr, 1)
    assert got and got[0].startswith(b"cell,") and got[0].count(b"\n") == 4  # the header and three contracts
    after = os.lstat(fifo)
    assert (before.st_ino, before.st_mode) == (after.st_ino, after.st_mode)
    assert not (tree / "table.csv.journal").exists()  # nothing beside a table written through


def test_a_sweep_journal_that_is_a_fifo_is_refused_before_the_sweep(tree: Path) -> None:
    os.mkfifo(tree / "table.csv.journal")
    result = run_process("sweep", "spec/opportunist.spec", "-o", "table.csv", "--examples", "0", "--workers", "0",
                         cwd=tree)
    assert_clean(result.returncode, result.stderr)
    assert result.stderr == "bvverify sweep: error: cannot write table.csv.journal: is a FIFO, not a regular file\n"
    assert stat.S_ISFIFO(os.lstat(tree / "table.csv.journal").st_mode) and not (tree / "table.csv").exists()


# An output file that is one of the run's inputs replaced it (check spec --sarif spec) ---------------


@pytest.mark.parametrize(("argv", "victim", "says"), [
    (["check", "spec/opportunist.spec", "--sarif", "spec/opportunist.spec"], "spec/opportunist.spec",
     "is the spec spec/opportunist.spec this run reads"),
    (["check", "spec/opportunist.spec", "--junit", "link.xml"], "models/stimulus/crossing.bvm",
     "is the import models/stimulus/crossing.bvm this run reads"),
    (["check", "spec/opportunist.spec", "--junit", "models/mates/following.mate"], "models/mates/following.mate",
     "is the mate models/mates/following.mate this run reads"),
    (["synth", "spec/opportunist.spec", "-o", "models/stimulus/crossing.bvm"], "models/stimulus/crossing.bvm",
     "is the import models/stimulus/crossing.bvm this run reads"),
    (["headon", "spec/opportunist_repaired.spec", "--save", "models/vehicles/opportunist.vehicle"],
     "models/vehicles/opportunist.vehicle", "is the body models/vehicles/opportunist.vehicle this run reads"),
    (["sweep", "spec/opportunist.spec", "-o", "spec/opportunist.spec", "--examples", "0", "--workers", "0"],
     "spec/opportunist.spec", "is the spec spec/opportunist.spec this run reads"),
])
def test_an_output_onto_an_input_of_the_run_is_refused_before_the_job(tree: Path, argv: list[str], victim: str,
                                                                       says: str) -> None:
    os.symlink(tree / victim, tree / "link.xml")
    before = (tree / victim).read_bytes()
    code, out, err = run(*argv)
    assert_clean(code, err)
    output = next(argv[k + 1] for k, word in enumerate(argv) if word in ("--sarif", "--junit", "-o", "--save"))
    assert err == f"bvverify {argv[0]}: error: cannot write {output}: {says}; give another file\n"
    assert (tree / victim).read_bytes() == before and (tree / "link.xml").is_symlink()
    assert out == ""  # refused before the job: nothing was checked, synthesized or simulated


# sweep @FILE: argparse's reading blocked on a FIFO, failed on bytes not UTF-8 (exit 4), recursed forever ----


@pytest.mark.parametrize(("kind", "says"), [
    ("fifo", "bvverify sweep: error: args: cannot read: is a FIFO, not a regular file (give an argument file as a "
             "regular file)"),
    ("not-utf8", "args:1:1: error: the file is not valid UTF-8"),
    ("itself", "bvverify sweep: error: @args: argument files nested more than 8 deep"),
    ("directory", "bvverify sweep: error: args: is a directory, not an argument file"),
])
def test_a_sweep_argument_file_is_read_as_every_input_is(tree: Path, kind: str, says: str) -> None:
    args = tree / "args"
    if kind == "fifo":
        os.mkfifo(args)
    elif kind == "not-utf8":
        args.write_bytes(b"\xff--examples 0\n")
    elif kind == "itself":
        args.write_text("--examples 0  # and again:\n@args\n")
    else:
        args.mkdir()
    result = run_process("sweep", "spec/opportunist.spec", "-o", "table.csv", "@args", "--workers", "0", cwd=tree)
    assert_clean(result.returncode, result.stderr)
    assert result.stderr.startswith(says + "\n"), result.stderr
    assert not (tree / "table.csv").exists()


def test_a_sweep_argument_file_still_gives_its_arguments(tree: Path) -> None:
    (tree / "args").write_text("--examples 0   # none\n@more\n")
    (tree / "more").write_text("--workers 0\n")
    code, out, err = run("sweep", "spec/opportunist.spec", "-o", "table.csv", "@args")
    assert_clean(code, err, 1)
    assert "serially" in out and (tree / "table.csv").read_text().count("\n") == 4


# headon: a violation at the run's end (the horizon's last tick) was an internal error ---------------


def test_a_headon_violation_at_the_end_of_the_horizon_is_replayed_and_agrees(tree: Path) -> None:
    """z3's gaps of the last tick include the run's end; the replay (which runs on past it) samples that
    moment as the first sub-step of the tick after, which the comparison left out (exit 4).  (Since issue 28 the
    repaired design's collision from 0.21 m is beyond the body -- the flee witness collides too -- so the
    published design, which drives into the mate, is the case: its violation ends the two-tick horizon.)"""
    code, out, err = run("headon", "spec/opportunist.spec", "--horizon", "2", "--start", "0.21..0.22",
                         "--contract", "no-collision")
    assert_clean(code, err, 1)
    assert "VIOLATED  headon/no-collision" in out and "after 2 ticks" in out and "the simulator agrees" in out, out
    code, out, err = run("headon", "spec/opportunist_repaired.spec", "--horizon", "1", "--start", "0.21..0.22")
    assert_clean(code, err, 3)  # a horizon of one tick: no decision takes effect within it (was a z3 exception)
    assert "beyond the body" in out, out


# init NAME too long for a file name: half a project written, or an error without the command's name ---------


@pytest.mark.parametrize("length", [248, 300])
def test_init_refuses_a_name_too_long_for_its_files_before_writing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                                   length: int) -> None:
    monkeypatch.chdir(tmp_path)
    code, _, err = run("init", "A" * length)
    assert_clean(code, err)
    assert err == f"bvverify init: error: a vehicle name is at most 247 characters (its body file is NAME.vehicle), not {length}\n"
    assert os.listdir(tmp_path) == []


def test_init_writes_a_project_for_the_longest_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    code, _, err = run("init", "A" * 247)
    assert_clean(code, err, 0)
    assert (tmp_path / ("A" * 247) / "models" / "vehicles" / ("a" * 247 + ".vehicle")).is_file()


def test_an_output_with_a_name_of_255_bytes_is_written_and_its_stale_temporaries_cleaned(tmp_path: Path) -> None:
    """The temporary file ``.NAME.bvverify-PID-XXXXXXXX.tmp`` of such a name did not fit a file name
    (ENAMETOOLONG after the whole job): a long name's temporaries begin with a cut of it and a hash."""
    from verifier.lang.files import replaced_directory, write_atomically

    name = "é" * 100 + "x" * 55  # 255 bytes
    write_atomically(tmp_path / name, "one\n")
    write_atomically(tmp_path / name, "two\n")
    assert (tmp_path / name).read_text() == "two\n" and os.listdir(tmp_path) == [name]
    with replaced_directory(tmp_path / (name[:-1] + "d")) as staging:
        write_atomically(staging / "f", "in a directory\n")
    assert sorted(os.listdir(tmp_path)) == sorted([name, name[:-1] + "d"])
    from verifier.lang.files import _stem

    stale = f".{_stem(name)}.bvverify-{2**22 + 1}-abcd1234.tmp"  # a killed write's (PID above Linux's limit: gone)
    (tmp_path / stale).write_text("half")
    write_atomically(tmp_path / name, "three\n")
    assert sorted(os.listdir(tmp_path)) == sorted([name, name[:-1] + "d"])


# A file of /proc or /sys as an input: "regular" to stat, but a read can block (/proc/kmsg) -------------


def test_a_kernel_file_is_refused_as_an_input_and_a_descriptor_of_a_regular_file_is_read(tmp_path: Path) -> None:
    from verifier.text import NotRegularFile, read_regular

    with pytest.raises(NotRegularFile, match="a file of the kernel"):
        read_regular("/proc/self/status", 100)  # never /proc/kmsg itself: reading it consumes the kernel's log
    (tmp_path / "f").write_text("spec text")
    with open(tmp_path / "f", "rb") as handle:  # as `check /dev/stdin < f` gives it
        assert read_regular(f"/proc/self/fd/{handle.fileno()}", 100) == b"spec text"
