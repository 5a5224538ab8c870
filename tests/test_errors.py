"""Every broken spec gives one located error (exit 2, no traceback); command-line mistakes exit 2 too.

Each ``tests/specs/broken/*.spec`` has exactly one mistake; its first line names the expected error:
``# expect: [FILE:]LINE:COL: substring-of-message`` (FILE, relative to the spec's directory, when the
error is in an imported file).
"""

from __future__ import annotations

import re
from io import StringIO
from pathlib import Path

import pytest

from conftest import MINI_SPEC, REPO
from verifier.cli import main

BROKEN = REPO / "tests" / "specs" / "broken"
BROKEN_SPECS = sorted(BROKEN.glob("*.spec"))
EXPECT = re.compile(r"# expect: (?:(?P<file>[^:\s]+):)?(?P<line>\d+):(?P<col>\d+): (?P<message>.+)")


def run(*argv: str) -> tuple[int, str, str]:
    out, err = StringIO(), StringIO()
    code = main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def expectation(spec: Path) -> tuple[str, int, int, str]:
    first = spec.read_text("utf-8").split("\n", 1)[0]
    match = EXPECT.fullmatch(first)
    assert match, f"{spec.name}: first line must be '# expect: LINE:COL: message', not {first!r}"
    rel = spec.relative_to(REPO).parent
    file = (rel / match["file"]).as_posix() if match["file"] else spec.relative_to(REPO).as_posix()
    return file, int(match["line"]), int(match["col"]), match["message"].strip()


def test_there_are_enough_broken_specs() -> None:
    assert len(BROKEN_SPECS) >= 12
    messages = [expectation(s)[3] for s in BROKEN_SPECS]
    assert len(set(messages)) >= 12, "each broken spec should exercise a distinct mistake"


@pytest.mark.parametrize("spec", BROKEN_SPECS, ids=lambda p: p.stem)
def test_broken_spec_reports_one_located_error(spec: Path, in_repo: Path) -> None:
    file, line, col, message = expectation(spec)
    path = spec.relative_to(REPO).as_posix()
    code, out, err = run("check", path)
    assert code == 2, err
    assert out == ""
    assert "Traceback" not in err
    assert err.startswith(f"{file}:{line}:{col}: error:"), err
    first = err.splitlines()[0]
    assert message in first, err
    lines = err.splitlines()
    # the source line, then a caret under the column
    source_text = (REPO / file).read_text("utf-8").split("\n")[line - 1]
    assert lines[1] == "    " + source_text.expandtabs(1), err
    assert re.fullmatch(" " * (4 + col - 1) + r"\^~*", lines[2]), err
    assert lines[-1] == "1 error", err
    assert sum(1 for x in lines if ": error: " in x) == 1, err


def test_three_independent_mistakes_are_reported_at_once(project: Path) -> None:
    text = (
        MINI_SPEC.replace("synapse bR -> A", "synapse bR -> Z")  # unknown neuron
        .replace("realizes GO", "realizes GO, STAY")  # missing requirement
        .replace("row RLD: 1", "row RLD: 1\n  row LRX: 0")
    )  # row for no scenario
    spec = project / "three.spec"
    spec.write_text(text, "utf-8")
    code, _, err = run("check", str(spec))
    assert code == 2
    assert "Traceback" not in err
    assert err.rstrip().endswith("3 errors"), err
    located = [x for x in err.splitlines() if ": error: " in x]
    assert len(located) == 3, err
    assert "synapse into unknown neuron 'Z'" in located[1]
    assert "requirement 'STAY', which does not exist" in located[0]
    assert "row 'LRX' is not a scenario" in located[2]
    # in source order
    positions = [tuple(int(n) for n in x.split(": error:")[0].split(":")[-2:]) for x in located]
    assert positions == sorted(positions)


def test_nonexistent_spec(tmp_path: Path) -> None:
    missing = tmp_path / "nope.spec"
    code, out, err = run("check", str(missing))
    assert code == 2
    assert "no such file" in err and "nope.spec" in err
    assert "Traceback" not in err and out == ""


def test_directory_instead_of_spec(tmp_path: Path) -> None:
    code, _, err = run("check", str(tmp_path))
    assert code == 2
    assert "is a directory" in err
    assert "Traceback" not in err


def test_non_utf8_file_gives_located_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "latin1.spec").write_bytes('vehicle X\nnote a "caf\u00e9 \u00e9t\u00e9"\n'.encode("latin-1"))
    code, _, err = run("check", "latin1.spec")
    assert code == 2
    assert err.startswith("latin1.spec:2:12: error: the file is not valid UTF-8"), err
    assert "^" in err.splitlines()[2]
    assert "Traceback" not in err


def test_non_utf8_column_counts_characters(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mixed.spec").write_bytes(b'vehicle X\nnote a "\xc3\xa9\xff"\n')  # é (2 bytes) then a bad byte
    code, _, err = run("check", "mixed.spec")
    assert code == 2
    assert err.startswith("mixed.spec:2:10: error:"), err


def test_error_in_imported_file_is_located_there(project: Path) -> None:
    (project / "models" / "bad.bvm").write_text("circuit {\n  neuron 1 threshold\n}\n", "utf-8")
    spec = project / "s.spec"
    spec.write_text(
        MINI_SPEC.replace('import "models/stimulus/crossing.bvm"', 'import "models/stimulus/crossing.bvm"\nimport "models/bad.bvm"'),
        "utf-8",
    )
    code, _, err = run("check", str(spec))
    assert code == 2
    assert re.match(r".*bad\.bvm:2:21: error: unexpected '\}' on line 3; expected a number at the end of this line",
                    err), err  # the line that stops short, just after its last word


def test_huge_number_is_a_located_error(project: Path) -> None:
    spec = project / "s.spec"
    spec.write_text(MINI_SPEC.replace("threshold 1", "threshold " + "9" * 5000), "utf-8")
    code, _, err = run("check", str(spec))
    assert code == 2
    assert ":12:27: error: number 999999999999... has 5000 digits" in err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    "argv",
    [
        ["frob"],
        [],
        ["check"],
        ["check", "spec/opportunist.spec", "--timeout", "-1"],
        ["check", "spec/opportunist.spec", "--timeout", "0"],
        ["check", "spec/opportunist.spec", "--timeout", "soon"],
        ["check", "spec/opportunist.spec", "--only", "everything"],
        ["check", "spec/opportunist.spec", "--no-such-flag"],
        ["trace", "spec/opportunist.spec"],
    ],
    ids=lambda a: " ".join(a) or "(nothing)",
)
def test_bad_command_line_exits_2(argv: list[str], in_repo: Path) -> None:
    code, out, err = run(*argv)
    assert code == 2
    assert "Traceback" not in err
    assert "error" in err
    assert out == ""


def test_timeout_nan_exits_2(in_repo: Path) -> None:
    code, _, err = run("check", "spec/opportunist.spec", "--timeout", "nan")
    assert code == 2


@pytest.mark.parametrize(
    ("guard", "ok"),
    [
        ("not " * 100 + "A", True),
        ("not " * 101 + "A", False),
        (" and ".join(["A"] * 101), True),
        (" and ".join(["A"] * 102), False),
        ("not (A and " * 60 + "A" + ")" * 60, False),
        ("not " * 5000 + "A", False),
        (" or ".join(["A"] * 5000), False),
    ],
    ids=["not-100", "not-101", "and-101", "and-102", "mixed-120", "not-5000", "or-5000"],
)
def test_guard_depth_limit(project: Path, guard: str, ok: bool) -> None:
    spec = project / "s.spec"
    spec.write_text(MINI_SPEC.replace("when A traces", f"when {guard} traces"), "utf-8")
    code, _, err = run("check", str(spec), "--only", "trace")
    assert "Traceback" not in err
    if ok:
        assert code == 0, err
    else:
        assert code == 2
        assert ":17:21: error: the guard is nested too deeply" in err.splitlines()[0], err


def test_long_zero_delay_chain_is_not_a_cycle(project: Path) -> None:
    n = 1200  # deeper than Python's default recursion limit
    chain = "\n".join(f"  neuron n{i} in p threshold 1" for i in range(n))
    chain += "\n" + "\n".join(f"  synapse n{i} -> n{i + 1} excitatory weight 1 delay 0" for i in range(n - 1))
    spec = project / "s.spec"
    spec.write_text(MINI_SPEC.replace("  output A", chain + "\n  output A"), "utf-8")
    code, _, err = run("check", str(spec), "--only", "trace")
    assert code == 1, err  # resolves; trace obligations flag the unfed, unread chain
    closed = spec.read_text("utf-8").replace("  output A", "  synapse n1199 -> n0 excitatory weight 1 delay 0\n  output A")
    spec.write_text(closed, "utf-8")
    code, _, err = run("check", str(spec))
    assert code == 2
    assert "a cycle of zero-delay synapses: n0 -> n1 -> n2" in err
    assert err.rstrip().endswith("\n1 error")


def test_zero_delay_cycle_reached_from_outside_is_reported_once(project: Path) -> None:
    spec = project / "s.spec"
    spec.write_text(
        MINI_SPEC.replace(
            "  output A",
            "  neuron H in p threshold 1\n  neuron X in p threshold 1\n"
            "  synapse A -> H excitatory weight 1 delay 0\n"
            "  synapse H -> A excitatory weight 1 delay 0\n"
            "  synapse X -> A excitatory weight 1 delay 0\n  output A",
        ),
        "utf-8",
    )
    code, _, err = run("check", str(spec))
    assert code == 2
    assert "Traceback" not in err
    assert "a cycle of zero-delay synapses: A -> H -> A" in err
    assert err.rstrip().endswith("\n1 error"), err


def test_self_loop_with_zero_delay(project: Path) -> None:
    spec = project / "s.spec"
    spec.write_text(MINI_SPEC.replace("  output A", "  synapse A -> A inhibitory weight 1 delay 0\n  output A"), "utf-8")
    code, _, err = run("check", str(spec))
    assert code == 2
    assert ":14:3: error: a cycle of zero-delay synapses: A -> A" in err


@pytest.mark.parametrize("output", ['"../../outside.bvm"', '"models/../../outside.bvm"', '"/tmp/outside.bvm"'])
def test_synth_output_outside_the_tree(project: Path, output: str) -> None:
    (project / "spec").mkdir()
    spec = project / "spec" / "s.spec"
    spec.write_text(MINI_SPEC + f"synth {{\n  allow bearing -> p\n  output {output}\n}}\n", "utf-8")
    code, out, err = run("synth", str(spec))
    assert code == 2
    assert ":26:10: error: synth output" in err and "lies outside the allowed tree" in err, err
    assert "Traceback" not in err
    assert not (project.parent / "outside.bvm").exists()
