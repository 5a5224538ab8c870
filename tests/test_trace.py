"""Trace obligations name the orphans: each broken link makes exactly its obligation violated."""

from __future__ import annotations

import json
from io import StringIO
from pathlib import Path

import pytest

from conftest import MINI_SPEC
from verifier.counterexamples import Orphans
from verifier.cli import main
from verifier.lang.loader import load_spec
from verifier.results import Status
from verifier.obligations.trace import check_trace

# (obligation, orphan, edits to MINI_SPEC)
ORPHANS = [
    (
        "requirements-realized",
        "STAY",
        [
            ('  requirement GO "go toward the mate"', '  requirement GO "go toward the mate"\n  requirement STAY "stay"'),
            ("exercises GO", "exercises GO, STAY"),
        ],
    ),
    (
        "requirements-exercised",
        "STAY",
        [
            ('  requirement GO "go toward the mate"', '  requirement GO "go toward the mate"\n  requirement STAY "stay"'),
            ("partition p realizes GO", "partition p realizes GO, STAY"),
        ],
    ),
    ("partitions-realized", "q", [("  partition p realizes GO", "  partition p realizes GO\n  partition q within p")]),
    (
        "outputs-read",
        "B",
        [("  output A", "  neuron B in p threshold 1\n  synapse bR -> B excitatory weight 1 delay 1\n  output A, B")],
    ),
    ("cases-traced", "otherwise", [("otherwise (L+,R+) traces GO", "otherwise (L+,R+)")]),
    ("sensors-used", "bL", [("  sensor bR bearing R", "  sensor bR bearing R\n  sensor bL bearing L")]),
    (
        "neurons-placed",
        "A",
        [
            ("neuron A in p threshold 1", "neuron A threshold 1\n  neuron H in p threshold 1"),
            ("  output A", "  synapse bR -> H excitatory weight 1 delay 1\n  synapse H -> A excitatory weight 1 delay 1\n  output A"),
        ],
    ),
    ("neurons-fed", "H", [("  output A", "  neuron H in p threshold 1\n  synapse H -> A excitatory weight 1 delay 1\n  output A")]),
    (
        "neurons-reach-outputs",
        "H",
        [("  output A", "  neuron H in p threshold 1\n  synapse bR -> H excitatory weight 1 delay 1\n  output A")],
    ),
    ("scenarios-traced", "RLD", [(" exercises GO }", " }")]),
    (
        "scenarios-tabled",
        "LRD",
        [("  scenario RLD", "  scenario LRD { motion left_to_right distancing action (L+,R+) exercises GO }\n  scenario RLD")],
    ),
]


def write_spec(project: Path, edits: list[tuple[str, str]]) -> Path:
    text = MINI_SPEC
    for old, new in edits:
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    spec = project / "spec" / "vehicle.spec"
    spec.parent.mkdir(exist_ok=True)
    spec.write_text(text, "utf-8")
    return spec


def test_mini_spec_is_fully_traced(project: Path) -> None:
    obligations = check_trace(load_spec(write_spec(project, [])))
    assert len(obligations) == 12
    assert all(o.status is Status.PROVED for o in obligations), [o.message for o in obligations]


@pytest.mark.parametrize(("name", "orphan", "edits"), ORPHANS, ids=[f"{n}-{o}" for n, o, _ in ORPHANS])
def test_orphan_is_named(project: Path, name: str, orphan: str, edits: list[tuple[str, str]]) -> None:
    obligations = {o.subject: o for o in check_trace(load_spec(write_spec(project, edits)))}
    target = obligations[name]
    assert target.status is Status.VIOLATED, target.message
    assert target.id == f"trace/{name}" and target.kind == "trace"
    assert orphan in target.message
    assert target.counterexample == Orphans((orphan,))
    assert target.counterexample.to_json() == {"orphans": [orphan]}
    others = [o.subject for o in obligations.values() if o.status is not Status.PROVED and o.subject != name]
    # dropping RLD's exercises leaves GO exercised by nothing (a case tracing it does not count)
    expected = ["requirements-exercised"] if name == "scenarios-traced" else []
    assert others == expected, f"only {name} should fail, not {others}"


def test_orphans_through_the_cli(project: Path) -> None:
    edits = [
        ("  sensor bR bearing R", "  sensor bR bearing R\n  sensor bL bearing L"),
        ("otherwise (L+,R+) traces GO", "otherwise (L+,R+)"),
    ]
    spec = write_spec(project, edits)
    out, err = StringIO(), StringIO()
    code = main(["check", str(spec), "--json", "--only", "trace"], out=out, err=err)
    assert code == 1, err.getvalue()
    document = json.loads(out.getvalue())
    by_id = {o["id"]: o for o in document["obligations"]}
    assert {o["kind"] for o in document["obligations"]} == {"trace"}
    assert by_id["trace/sensors-used"]["status"] == "violated"
    assert by_id["trace/sensors-used"]["counterexample"] == {"orphans": ["bL"]}
    assert "bL" in by_id["trace/sensors-used"]["message"]
    assert by_id["trace/cases-traced"]["status"] == "violated"
    assert "otherwise" in by_id["trace/cases-traced"]["message"]
    assert document["summary"]["violated"] == 2


def test_a_case_tracing_a_requirement_it_cannot_realize_is_caught(tmp_path: Path) -> None:
    # issue 12's mistake: a turn traced to RETREAT, whose scenarios all back off; located at the case line
    from conftest import copy_repaired, edit_once
    from verifier.obligations.runner import run_checks

    clean = {o.id: o for o in run_checks(load_spec(copy_repaired(tmp_path / "a")), kinds=frozenset({"trace"})).obligations}
    assert clean["trace/consistency"].status is Status.PROVED
    spec = copy_repaired(tmp_path / "b")
    edit_once(spec, "case (L+,R-) when A and not B and C and not E          traces FOLLOW",
              "case (L+,R-) when A and not B and C and not E          traces RETREAT")
    found = {o.id: o for o in run_checks(load_spec(spec), kinds=frozenset({"trace"})).obligations}
    consistency = found["trace/consistency"]
    assert consistency.status is Status.VIOLATED
    assert consistency.message.endswith("(L+,R-) traces RETREAT, whose scenarios intend (L-,R-)")
    lines = spec.read_text("utf-8").split("\n")
    line = next(i for i, text in enumerate(lines, 1) if "traces RETREAT" in text and "(L+,R-)" in text)
    assert consistency.span is not None and consistency.span.line == line
