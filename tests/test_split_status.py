"""Issue 14 (items 2 and 5): synthesis ends with a typed status and says what is unmet in a field, not in
its message; the parsers split into helpers keep their located errors."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from verifier import limits
from verifier.errors import SpecError
from verifier.lang.loader import load_for_synthesis
from verifier.sim.mate import parse_mate
from verifier.sim.vehicle import parse_body
from verifier.synth.circuit import SynthStatus, Unmet, synthesize

ROOT = Path(__file__).resolve().parent.parent
TINY = ROOT / "tests" / "specs" / "synth" / "tiny.spec"
BODY = next((ROOT / "models").rglob("*.vehicle"))


def test_the_status_prints_as_the_word_it_always_was() -> None:
    assert [f"{s}" for s in SynthStatus] == ["sat", "unsat", "unknown"]
    assert SynthStatus.UNSAT == "unsat" and str(SynthStatus.UNKNOWN) == "unknown"


def tiny(directory: Path, old: str = "", new: str = "") -> Path:
    (directory / "spec").mkdir()
    (directory / "models").mkdir()
    text = TINY.read_text("utf-8")
    assert not old or text.count(old) == 1
    spec = directory / "spec" / "tiny.spec"
    spec.write_text(text.replace(old, new), "utf-8")
    return spec


def test_a_circuit_found_is_sat_with_nothing_unmet(tmp_path: Path) -> None:
    result = synthesize(load_for_synthesis(tiny(tmp_path)), timeout_s=30, minimise=False)
    assert result.status is SynthStatus.SAT and result.unmet is None and result.circuit is not None


def test_cells_in_conflict_are_unsat_with_the_cells_unmet(tmp_path: Path) -> None:
    # with RLS's X at 3, no X within the template reproduces X's cells together (an unsat core of them)
    result = synthesize(load_for_synthesis(tiny(tmp_path, "  row RLS: 1 0", "  row RLS: 3 0")), timeout_s=30,
                        minimise=False)
    assert result.status is SynthStatus.UNSAT and result.unmet is Unmet.CELLS
    assert result.conflicts and not result.reason.startswith("require perception")


def test_a_table_against_require_perception_is_unsat_with_perception_unmet(tmp_path: Path) -> None:
    shutil.copytree(ROOT / "models", tmp_path / "models")
    (tmp_path / "spec").mkdir()
    spec = tmp_path / "spec" / "opportunist.spec"
    text = (ROOT / "spec" / "opportunist.spec").read_text("utf-8")
    old = '  output "models/opportunist/circuit.bvm"'
    assert not old or text.count(old) == 1
    spec.write_text(text.replace(old, "  require perception\n" + old), "utf-8")
    result = synthesize(load_for_synthesis(spec))
    assert result.status is SynthStatus.UNSAT and result.unmet is Unmet.PERCEPTION
    assert result.queries == 0 and [c.scenario for c in result.conflicts] == ["RLD"] * 4


def diagnostics(error: pytest.ExceptionInfo[SpecError]) -> list[tuple[int, int, str]]:
    return [(d.span.line, d.span.column, d.message) for d in error.value.diagnostics if d.span is not None]


def test_a_key_given_without_a_value_is_not_also_missing() -> None:
    text = BODY.read_text("utf-8")
    lines = text.split("\n")
    index = next(i for i, line in enumerate(lines) if line.startswith("axle_length"))
    lines[index] = "axle_length ="
    with pytest.raises(SpecError) as error:
        parse_body("\n".join(lines), "b.vehicle")
    assert [m for _, _, m in diagnostics(error)] == ["missing value for 'axle_length'"]
    assert diagnostics(error)[0][:2] == (index + 1, len("axle_length =") + 1)


def test_mate_statements_keep_their_located_errors() -> None:
    text = ("start 0 0 0\n"
            "line 1 speed 1 phase 9x\n"   # a bad name still tags the segment: the line is read on
            "line 1 sped 1   # comment\n"
            "arc 1 0 speed 1 phase\n"     # 'phase' without a name drops the statement
            "pause\n"
            "turn 10 20\n"
            "fly 1\n")
    with pytest.raises(SpecError) as error:
        parse_mate(text, "m.mate")
    assert diagnostics(error) == [
        (2, 22, "bad phase name '9x'"),
        (3, 8, "expected 'speed', got 'sped'"),
        (4, 17, "'phase' needs a name"),
        (5, 6, "missing arguments for 'pause'"),
        (6, 9, "too many words for 'turn'"),
        (7, 1, "unknown statement 'fly'"),
    ]


def test_the_statement_past_the_limit_is_located_at_its_keyword() -> None:
    text = "start 0 0 0\n" + "  pause 0.5\n" * limits.MATE_SEGMENTS
    with pytest.raises(SpecError) as error:
        parse_mate(text, "m.mate")
    assert diagnostics(error) == [(limits.MATE_SEGMENTS + 1, 3, f"more than {limits.MATE_SEGMENTS} statements")]
