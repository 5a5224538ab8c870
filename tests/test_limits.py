"""Every input limit (verifier/limits.py): documented in spec/README.md, accepted exactly at the limit,
a located error (exit 2) one past it; and the reproducers of issue 15 (D1-D23) that were crashes."""

from __future__ import annotations

import re
from io import StringIO
from pathlib import Path

import pytest

from conftest import MINI_SPEC, REPO, edit_once
from verifier import limits
from verifier.cli import main
from verifier.errors import Diagnostic, SpecError, render_error
from verifier.lang.loader import load_spec
from verifier.lang.parser import parse_text
from verifier.sim.mate import parse_mate
from verifier.sim.vehicle import parse_body

LOCATED = re.compile(r"^(?P<file>[^:\n]+):(?P<line>\d+):(?P<col>\d+): error: (?P<message>.*)$", re.MULTILINE)


def run(*argv: str) -> tuple[int, str]:
    err = StringIO()
    code = main(list(argv), StringIO(), err)
    return code, err.getvalue()


def first_error(code: int, err: str) -> tuple[str, int, int, str]:
    assert code == 2, err
    assert "Traceback" not in err
    match = LOCATED.search(err)
    assert match, err
    return match["file"], int(match["line"]), int(match["col"]), match["message"]


def test_readme_lists_every_limit() -> None:
    readme = (REPO / "spec" / "README.md").read_text("utf-8")
    assert limits.markdown_table() in readme


def write_mini(project: Path, text: str = MINI_SPEC) -> Path:
    spec = project / "mini.spec"
    spec.write_text(text, "utf-8")
    return spec


def set_stimulus(project: Path, old: str, new: str) -> None:
    edit_once(project / "models" / "stimulus" / "crossing.bvm", old, new)


# The stimulus model: intensity, sectors, and the perception windows they multiply to ----------


def test_intensity_at_the_limit_of_the_class_windows_loads(project: Path) -> None:
    set_stimulus(project, "intensity max 3", "intensity max 16")  # 16^3 = 4096 windows per class
    assert limits.INTENSITY ** 3 == limits.CLASS_WINDOWS
    assert load_spec(write_mini(project)).stimulus is not None


def test_intensity_past_the_limit_is_located(project: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(project)
    set_stimulus(project, "intensity max 3", "intensity max 64")  # hung before: 64^3 solver queries
    file, line, col, message = first_error(*run("check", str(write_mini(project).name)))
    assert (file, line, col) == ("models/stimulus/crossing.bvm", 17, 17)
    assert f"1..{limits.INTENSITY}" in message


def test_many_sectors_are_refused_before_they_explode(project: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(project)
    set_stimulus(project, "window 4", "window 20")
    set_stimulus(project, "sectors R C L", "sectors R C L " + " ".join(f"S{k}" for k in range(10)))
    code, err = run("check", write_mini(project).name)
    first_error(code, err)
    assert re.search(r"^models/stimulus/crossing.bvm:17:17: error: intensity max 3 over 13 sectors gives 3\^13 "
                     r"windows per perception class", err, re.MULTILINE), err


def test_window_times_neurons_is_bounded(project: Path) -> None:
    stimulus = project / "models" / "stimulus" / "crossing.bvm"  # the longest window: few neurons, a small file
    stimulus.write_text(stimulus.read_text("utf-8").replace("window 4", f"window {limits.WINDOW}"), "utf-8")
    neurons = "\n".join(f"  neuron N{k} in p threshold 1" for k in range(limits.NEURON_STEPS // limits.WINDOW + 1))
    text = MINI_SPEC.replace("  output A\n", neurons + "\n  output A\n")
    with pytest.raises(SpecError, match="unrolls to"):
        load_spec(write_mini(project, text))


# Guards, numbers, paths -------------------------------------------------------------------------


@pytest.mark.parametrize(("names", "ok"), [(limits.GUARD_NAMES, True), (limits.GUARD_NAMES + 1, False)])
def test_guard_names_limit(project: Path, names: int, ok: bool) -> None:
    # a balanced guard: shallow enough for the depth limit, as many names as asked
    parts = ["A"] * names
    while len(parts) > 1:
        parts = [f"({a} and {b})" for a, b in zip(parts[::2], parts[1::2], strict=False)] + (
            [parts[-1]] if len(parts) % 2 else [])
    spec = write_mini(project, MINI_SPEC.replace("case (L-,R+) when A", f"case (L-,R+) when {parts[0]}"))
    if ok:
        load_spec(spec)
    else:
        with pytest.raises(SpecError, match=f"at most {limits.GUARD_NAMES}"):
            load_spec(spec)


@pytest.mark.parametrize("chain", ["and", "or", "xor"])
def test_a_long_chain_is_an_error_not_a_hang(project: Path, chain: str) -> None:
    guard = f" {chain} ".join(["A"] * 5_000)  # 50 times the depth limit
    with pytest.raises(SpecError, match="nested too deeply"):
        load_spec(write_mini(project, MINI_SPEC.replace("case (L-,R+) when A", f"case (L-,R+) when {guard}")))


def test_a_number_at_the_digit_limit_is_read(project: Path) -> None:
    text = MINI_SPEC.replace("row RLD: 1", "row RLD: " + "0" * 20 + "1" * limits.NUMBER_DIGITS)
    with pytest.raises(SpecError, match="out of range"):  # read (too large a cell), not refused as a literal
        load_spec(write_mini(project, text))


@pytest.mark.parametrize(("path", "message"), [
    ("models/\0x.bvm", "control character"),
    ("models/" + "a" * 300 + ".bvm", "longer than 255 bytes"),
    ("models/" + "a/" * 600 + "x.bvm", "characters; the limit is 1024"),
])
def test_hostile_import_paths_are_located(project: Path, monkeypatch: pytest.MonkeyPatch, path: str,
                                          message: str) -> None:
    monkeypatch.chdir(project)
    write_mini(project, MINI_SPEC.replace('import "models/stimulus/crossing.bvm"',
                                          f'import "models/stimulus/crossing.bvm"\nimport "{path}"'))
    file, line, col, text = first_error(*run("check", "mini.spec"))  # written above
    assert (file, line, col) == ("mini.spec", 3, 8)
    assert message in text


def test_a_path_at_the_length_limits_is_only_missing(project: Path) -> None:
    name = "a" * limits.PATH_COMPONENT_BYTES
    path = ("models/" + "b/" * 400)[: limits.PATH_CHARS - len(name) - 1] + "/" + name
    path = path.replace("//", "/b")
    assert len(path) <= limits.PATH_CHARS
    with pytest.raises(SpecError, match="no such file"):
        load_spec(write_mini(project, MINI_SPEC + f'import "{path}"\n'))


def test_an_unreadable_import_is_located_at_the_import(project: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import os

    if os.geteuid() == 0:
        pytest.skip("root reads every file")
    target = project / "models" / "stimulus" / "crossing.bvm"
    target.chmod(0)
    monkeypatch.chdir(project)
    file, line, _, message = first_error(*run("check", str(write_mini(project).name)))
    assert (file, line) == ("mini.spec", 2) and "cannot read" in message


def test_timeout_limit() -> None:
    code, err = run("check", "x.spec", "--timeout", str(limits.TIMEOUT_S * 10))
    assert code == 2 and "limit" in err and "Traceback" not in err


# Line ends: CR-only and BOM files are located where an editor shows the line -------------------


def test_cr_only_spec_parses_like_the_original(project: Path) -> None:
    spec = project / "mini.spec"
    spec.write_bytes(b"\xef\xbb\xbf" + MINI_SPEC.replace("\n", "\r").encode())
    assert load_spec(spec).name == "Mini"


def test_cr_only_mate_error_is_on_its_line() -> None:
    text = "start 0 0 0\rline 1 speed 2\rpause x\r"
    with pytest.raises(SpecError) as caught:
        parse_mate(text, "m.mate")
    (diagnostic,) = caught.value.diagnostics
    assert diagnostic.span is not None and (diagnostic.span.line, diagnostic.span.column) == (3, 7)
    assert "    pause x\n          ^" in render_error(caught.value)


def test_bom_body_missing_key_is_inside_the_file() -> None:
    body = (REPO / "models" / "vehicles" / "opportunist.vehicle").read_text("utf-8")
    text = "\ufeff" + "\r".join(line for line in body.split("\n") if not line.startswith("field_of_view"))
    with pytest.raises(SpecError) as caught:
        parse_body(text, "b.vehicle")
    lines = text[1:].split("\r")
    for diagnostic in caught.value.diagnostics:
        assert diagnostic.span is not None and 1 <= diagnostic.span.line <= len(lines)


# Mate and body numbers: finite, in range, with a bounded duration ------------------------------


@pytest.mark.parametrize("number", ["1e300", "-1e308", "inf", "nan", "e1", "1e7"])
def test_mate_numbers_out_of_range_are_located(number: str) -> None:
    with pytest.raises(SpecError) as caught:
        parse_mate(f"start 0 0 0\nline {number} speed 1\n", "m.mate")
    span = caught.value.diagnostics[0].span
    assert span is not None and (span.line, span.column) == (2, 6)


def test_plus_point_five_is_a_number() -> None:
    assert parse_mate("start 0 0 0\nline +.5 speed 1\n", "m.mate").duration == 0.5


def test_mate_duration_at_the_limit_parses_and_past_it_is_located() -> None:
    at = parse_mate(f"start 0 0 0\npause {limits.MATE_DURATION_S:g}\n", "m.mate")
    assert at.duration == limits.MATE_DURATION_S
    with pytest.raises(SpecError, match="lasts more than") as caught:
        parse_mate(f"start 0 0 0\npause {limits.MATE_DURATION_S:g}\npause 0.5\n", "m.mate")
    span = caught.value.diagnostics[0].span
    assert span is not None and span.line == 3


def test_pause_four_million_is_refused_not_simulated() -> None:
    with pytest.raises(SpecError, match="out of range"):
        parse_mate("start 0 0 0\npause 4000000\n", "m.mate")


def test_mate_statement_limit() -> None:
    at = "start 0 0 0\n" + "turn 1\n" * (limits.MATE_SEGMENTS - 2) + "pause 1\n"
    assert parse_mate(at, "m.mate").duration == 1
    with pytest.raises(SpecError, match=f"more than {limits.MATE_SEGMENTS} statements"):
        parse_mate(at + "pause 1\n", "m.mate")


def test_body_numbers_out_of_range_are_located() -> None:
    body = (REPO / "models" / "vehicles" / "opportunist.vehicle").read_text("utf-8")
    text = body.replace("start_x       = 0.0", "start_x       = 1e300")
    with pytest.raises(SpecError, match="start_x 1e300 is out of range") as caught:
        parse_body(text, "b.vehicle")
    span = caught.value.diagnostics[0].span
    assert span is not None and text.split("\n")[span.line - 1].startswith("start_x")


# Errors at the line that is wrong, not at a later one that is right (hostile run, seed 6161) -----


@pytest.mark.parametrize("start", ["start xxx 0.7 80", "start 0 0", "same 0.15 1.8 270"])
def test_a_broken_start_is_the_only_error_not_every_segment_after_it(start: str) -> None:
    text = f"# a mate\n{start}\nline 1.5 speed 0.15 phase retreat\npause 1\n"
    with pytest.raises(SpecError) as caught:
        parse_mate(text, "m.mate")
    assert [d.span.line for d in caught.value.diagnostics if d.span is not None] == [2]


def test_a_segment_before_any_start_is_still_an_error() -> None:
    with pytest.raises(SpecError, match="'line' before 'start'"):
        parse_mate("# no start\nline 1 speed 1\n", "m.mate")


def _the_body_error(old: str, new: str) -> tuple[str, Diagnostic]:
    """The committed body with one edit, and the only error reading it gives."""
    text = (REPO / "models" / "vehicles" / "opportunist.vehicle").read_text("utf-8").replace(old, new)
    with pytest.raises(SpecError) as caught:
        parse_body(text, "b.vehicle")
    (diagnostic,) = caught.value.diagnostics
    return text, diagnostic


def test_a_key_on_a_line_without_equals_is_wrong_there_and_not_also_missing() -> None:
    text, diagnostic = _the_body_error("initial_left  = 0.0", "initial_left  0.15 0.0")
    assert diagnostic.message == "expected 'key = value'"
    assert diagnostic.span is not None and text.split("\n")[diagnostic.span.line - 1].startswith("initial_left")


def test_a_wrong_max_speed_is_the_error_not_the_initial_speeds_it_would_bound() -> None:
    _, diagnostic = _the_body_error("max_speed    = 0.30", "max_speed    = -1")
    assert diagnostic.message == "max_speed must be > 0, got -1"


@pytest.mark.parametrize(("cut", "line", "column"), [("synapse bR", 22, 13), ("set threshold 1", 10, 18),
                                                    ("synapse bL  -> 3 excitatory weight 3 delay", 27, 45)])
def test_a_statement_cut_short_is_located_where_it_stops_not_at_the_next_line(cut: str, line: int, column: int) -> None:
    circuit = (REPO / "models" / "opportunist" / "circuit.bvm").read_text("utf-8").split("\n")
    whole = next(k for k, text in enumerate(circuit) if text.strip().startswith(cut))
    circuit[whole] = "  " + cut
    assert whole + 1 == line
    with pytest.raises(SpecError) as caught:
        parse_text("\n".join(circuit), "c.bvm")
    (diagnostic,) = caught.value.diagnostics
    assert diagnostic.span is not None and (diagnostic.span.line, diagnostic.span.column) == (line, column)
    assert diagnostic.message.endswith("at the end of this line")


@pytest.mark.parametrize(("text", "line", "column", "word"), [
    ("circuit {\n  set threshold 1 3\n  set threshold\n  set threshold 3 3\n}\n", 3, 16, "set"),
    ("circuit {\n  synapse 3 ->\n  synapse 5 -> B inhibitory weight 1 delay 1\n}\n", 2, 15, "synapse"),
], ids=["threshold", "synapse"])
def test_a_statement_that_reads_the_next_lines_keyword_as_a_name_is_located_where_it_stops(
        text: str, line: int, column: int, word: str) -> None:
    with pytest.raises(SpecError) as caught:
        parse_text(text, "c.bvm")
    (diagnostic,) = caught.value.diagnostics
    assert diagnostic.span is not None and (diagnostic.span.line, diagnostic.span.column) == (line, column)
    assert f"(its {word!r} was read as part of this line's statement)" in diagnostic.message


def test_a_guard_over_two_lines_is_not_moved_back_a_line() -> None:
    # the second line's first word is a name, not a keyword read as one: the error stays where it is
    text = "actuation exclusive {\n  case (L-,R+) when A and\n    B and and C\n}\n"
    with pytest.raises(SpecError) as caught:
        parse_text(text, "s.spec")
    (diagnostic,) = caught.value.diagnostics
    assert diagnostic.span is not None and diagnostic.span.line == 3


def test_a_stray_line_after_a_whole_declaration_is_located_at_itself() -> None:
    with pytest.raises(SpecError) as caught:
        parse_text("circuit {\n  neuron 1 threshold 2\n}\n}\n", "c.bvm")
    (diagnostic,) = caught.value.diagnostics
    assert diagnostic.span is not None and (diagnostic.span.line, diagnostic.span.column) == (4, 1)


def test_a_window_out_of_range_is_that_error_alone(project: Path) -> None:
    crossing = project / "models" / "stimulus" / "crossing.bvm"
    crossing.write_text(crossing.read_text("utf-8").replace("  window 4", "  window 4000000"), "utf-8")
    with pytest.raises(SpecError) as caught:  # not also "a window of 4000000 steps ... unrolls to", at the stimulus line
        load_spec(write_mini(project, MINI_SPEC))
    assert [d.message for d in caught.value.diagnostics] == ["window 4000000 is out of range 1..64"]


def test_sim_dt_limits(in_repo: Path, tmp_path: Path) -> None:
    for dt in ("1e-300", "1e300", "inf"):
        code, err = run("sim", "spec/opportunist.spec", "--mate", "models/mates/suspicious.mate", "-o",
                        str(tmp_path / "out"), "--dt", dt)
        assert code == 2 and "--dt must be" in err and "Traceback" not in err


def test_a_spec_and_its_imports_together_are_bounded(monkeypatch: pytest.MonkeyPatch) -> None:
    """The total source size (each file within SOURCE_BYTES, all of them within TOTAL_SOURCE_BYTES: a
    file of 2 MB once took 20 s to parse): past it, a located error at the import that would cross it."""
    spec = REPO / "spec" / "opportunist.spec"
    sizes = {p: p.stat().st_size for p in (spec, REPO / "models/stimulus/crossing.bvm",
                                           REPO / "models/opportunist/circuit.bvm")}
    monkeypatch.setattr(limits, "TOTAL_SOURCE_BYTES", sum(sizes.values()))
    assert load_spec(str(spec)).name == "Opportunist"  # exactly at the limit
    monkeypatch.setattr(limits, "TOTAL_SOURCE_BYTES", sum(sizes.values()) - 1)
    with pytest.raises(SpecError) as caught:
        load_spec(str(spec))
    (d,) = caught.value.diagnostics
    assert "would exceed" in d.message and d.span is not None and d.span.file.endswith("opportunist.spec")
    assert spec.read_text("utf-8").split("\n")[d.span.line - 1].startswith("import ")


# Errors that involve two files: at the file that is wrong, or at both ------------------------------


def test_an_imported_file_that_declares_nothing_is_the_error_not_what_the_spec_then_lacks(project: Path) -> None:
    (project / "models" / "stimulus" / "crossing.bvm").write_text("# emptied\n\n", "utf-8")
    code, err = run("check", str(write_mini(project)))
    file, line, column, message = first_error(code, err)
    assert (Path(file).name, line, column, message) == ("crossing.bvm", 1, 1, "this file declares nothing")
    assert err.count("error:") == 1, err  # no scenario, robust or intent line blamed for the empty import
    assert "imported at" in err and "mini.spec" in err


def test_a_sector_missing_from_the_stimulus_names_both_lines(project: Path) -> None:
    set_stimulus(project, "sectors R C L", "sectors X C L")
    code, err = run("check", str(write_mini(project)))
    file, _, _, message = first_error(code, err)
    assert file.endswith("mini.spec") and "is not a sector" in message
    assert re.search(r"the stimulus lists its sectors at [^\n]*crossing\.bvm:\d+:\d+", err), err


def _published_copy(directory: Path, rel: str, old: str, new: str) -> tuple[int, str]:
    """``check`` on a copy of spec/ and models/ in ``directory`` with one edit of the file ``rel``."""
    import shutil

    for folder in ("spec", "models"):
        shutil.copytree(REPO / folder, directory / folder)
    edit_once(directory / rel, old, new)
    return run("check", str(directory / "spec" / "opportunist.spec"))


def test_a_threshold_missing_from_the_circuit_file_names_that_file(in_repo: Path, tmp_path: Path) -> None:
    code, err = _published_copy(tmp_path, "models/opportunist/circuit.bvm", "  set threshold 1 ", "  # set threshold 1 ")
    _, _, _, message = first_error(code, err)
    assert message == "neuron '1' has no threshold"
    assert re.search(r"the thresholds are set in [^\n]*circuit\.bvm, which sets none for '1'", err), err


@pytest.mark.parametrize(("old", "new", "other"), [
    ("sectors R C L", "sectors R C L X", r"the sweep's sectors are listed at [^\n]*crossing\.bvm:\d+"),
    ("intensity max 3", "intensity max 2", r"the maximum intensity is stated at [^\n]*crossing\.bvm:\d+"),
], ids=["sectors", "intensity"])
def test_a_stimulus_pair_that_disagrees_names_both_lines(project: Path, old: str, new: str, other: str) -> None:
    set_stimulus(project, old, new)
    code, err = run("check", str(write_mini(project)))
    file, _, _, message = first_error(code, err)
    assert file.endswith("crossing.bvm") and message.startswith("proximity"), err
    assert re.search(other, err), err


def test_a_block_statement_at_the_top_level_asks_for_the_missing_opening_line() -> None:
    with pytest.raises(SpecError) as caught:
        parse_text("# the circuit { line was deleted\n  set threshold 1 3\n}\n", "c.bvm")
    (diagnostic,) = caught.value.diagnostics
    assert diagnostic.span is not None and diagnostic.span.line == 2
    assert diagnostic.notes == ("'set' starts a statement of a circuit block: is the block's opening line above it missing?",)


def test_a_name_the_circuit_file_uses_but_the_spec_no_longer_declares_names_the_spec(in_repo: Path, tmp_path: Path) -> None:
    code, err = _published_copy(tmp_path, "spec/opportunist.spec", "sensor bL bearing L", "sensor bX bearing L")
    file, _, _, message = first_error(code, err)
    assert file.endswith("circuit.bvm") and message == "synapse from unknown neuron or sensor 'bL'", err
    assert re.search(r"the sensors and neurons are declared in [^\n]*opportunist\.spec: if the name is right here", err)


def test_a_row_that_disagrees_with_the_columns_names_the_columns_line(in_repo: Path, tmp_path: Path) -> None:
    code, err = _published_copy(tmp_path, "spec/opportunist.spec", "columns 1 2 3 4 5 6 7 A B C D",
                                "columns 1 2 3 4 5 6 7 A B C")
    _, _, _, message = first_error(code, err)
    assert "cells; the table has 10 columns" in message, err
    assert re.search(r"the columns are listed at [^\n]*opportunist\.spec:\d+:\d+: one of the two lines is wrong", err)


def test_a_spec_and_its_imports_together_have_a_bounded_number_of_tokens(monkeypatch: pytest.MonkeyPatch) -> None:
    """TOTAL_TOKENS (issue 30: parsing costs per token, not per byte): exactly at it the spec loads; one below, the
    import that would cross it is a located error, and that file is not parsed."""
    from verifier.lang.parser import count_tokens

    spec = REPO / "spec" / "opportunist.spec"
    files = (spec, REPO / "models/stimulus/crossing.bvm", REPO / "models/opportunist/circuit.bvm")
    total = sum(count_tokens(p.read_text("utf-8")) for p in files)
    monkeypatch.setattr(limits, "TOTAL_TOKENS", total)
    assert load_spec(str(spec)).name == "Opportunist"
    monkeypatch.setattr(limits, "TOTAL_TOKENS", total - 1)
    with pytest.raises(SpecError) as caught:
        load_spec(str(spec))
    (d,) = caught.value.diagnostics
    assert d.message == "import 'models/opportunist/circuit.bvm': the spec and its imports would have more than " \
        f"{total - 1:,} tokens together"
    assert d.span is not None and d.span.file.endswith("opportunist.spec")
    assert spec.read_text("utf-8").split("\n")[d.span.line - 1] == 'import "models/opportunist/circuit.bvm"'


@pytest.mark.parametrize(("text", "tokens"), [
    ("", 0), ("# only a comment\n", 0), ('note "a # b" x', 3), ("synapse a -> b excitatory weight 12 delay 0", 10),
    ("case (L+,R-) when not a", 11), ("3a a3 _x é", 5)])
def test_tokens_are_counted_outside_comments_and_strings(text: str, tokens: int) -> None:
    from verifier.lang.parser import count_tokens

    assert count_tokens(text) == tokens


def test_a_file_has_at_most_as_many_tokens_as_bytes() -> None:
    """Why the spec itself is not counted against TOTAL_TOKENS: a file within SOURCE_BYTES cannot exceed it."""
    from verifier.lang.parser import count_tokens

    assert limits.SOURCE_BYTES <= limits.TOTAL_TOKENS
    assert count_tokens(",;" * 1000) == 2000  # every byte a token: the most there can be
