"""The command line's contract: ``check --json``, ``--help``, ``trace``."""

from __future__ import annotations

import functools
import json
from io import StringIO
from pathlib import Path

import pytest

from conftest import REPO
from verifier.cli import main

SPEC = "spec/opportunist.spec"
STATUSES = {"proved", "holds", "violated", "unknown", "expected"}


def run(*argv: str) -> tuple[int, str, str]:
    out, err = StringIO(), StringIO()
    code = main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


@functools.cache
def check_json() -> tuple[int, str, str]:
    import os

    cwd = os.getcwd()
    os.chdir(REPO)
    try:
        return run("check", SPEC, "--json")
    finally:
        os.chdir(cwd)


@pytest.fixture
def document() -> dict:  # type: ignore[type-arg]
    code, out, err = check_json()
    assert err == ""
    return json.loads(out)


def test_check_json_exit_code_is_1() -> None:
    code, _, _ = check_json()
    assert code == 1  # the published design has violations


def test_check_json_top_level(document: dict) -> None:  # type: ignore[type-arg]
    assert {"spec", "vehicle", "summary", "obligations"} <= set(document)
    assert document["spec"] == SPEC
    assert document["vehicle"] == "Opportunist"
    assert set(document["summary"]) == STATUSES
    assert document["exit_code"] == 1


def test_check_json_obligations(document: dict) -> None:  # type: ignore[type-arg]
    obligations = document["obligations"]
    assert obligations
    ids = [o["id"] for o in obligations]
    assert len(ids) == len(set(ids)), "obligation ids are unique"
    for o in obligations:
        assert {"id", "kind", "subject", "status", "message", "counterexample"} <= set(o), o
        assert isinstance(o["id"], str) and o["id"]
        assert isinstance(o["kind"], str) and o["kind"]
        assert isinstance(o["subject"], str)
        assert o["status"] in STATUSES
        assert isinstance(o["message"], str) and o["message"]
        assert o["counterexample"] is None or isinstance(o["counterexample"], dict)
        if o["status"] == "violated":
            assert o["counterexample"] is not None, o["id"]


def test_check_json_summary_counts_statuses(document: dict) -> None:  # type: ignore[type-arg]
    counts = {s: sum(1 for o in document["obligations"] if o["status"] == s) for s in STATUSES}
    assert document["summary"] == counts
    assert document["summary"]["violated"] > 0


def test_check_json_trace_obligations(document: dict) -> None:  # type: ignore[type-arg]
    trace = {o["id"]: o for o in document["obligations"] if o["kind"] == "trace"}
    for name in [
        "requirements-realized",
        "requirements-exercised",
        "partitions-realized",
        "neurons-placed",
        "sensors-used",
        "neurons-fed",
        "neurons-reach-outputs",
        "outputs-read",
        "cases-traced",
        "scenarios-traced",
        "scenarios-tabled",
    ]:
        assert f"trace/{name}" in trace
        assert trace[f"trace/{name}"]["status"] == "proved"  # the published spec is fully traced


def test_check_json_known_violations(document: dict) -> None:  # type: ignore[type-arg]
    violated = {o["id"] for o in document["obligations"] if o["status"] == "violated"}
    assert {"table/RLA", "table/LRA", "action/RLD", "action/LRD", "determinism", "realizability"} <= violated


def test_check_json_is_deterministic(in_repo: Path) -> None:
    first = run("check", SPEC, "--json")
    second = run("check", SPEC, "--json")
    assert first[1].encode() == second[1].encode()
    assert first[0] == second[0] == 1


def test_check_text_exit_code_and_summary(in_repo: Path) -> None:
    code, out, err = run("check", SPEC)
    assert code == 1
    assert err == ""
    document = json.loads(check_json()[1])
    s = document["summary"]
    held = f"{s['holds']} hold{'s' if s['holds'] == 1 else ''}"
    assert f"summary: {s['proved']} proved, {held}, {s['violated']} violated, {s['unknown']} unknown" in out


@pytest.mark.parametrize("argv", [["--help"], ["check", "--help"]])
def test_help_documents_exit_codes(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(*argv)
    out += capsys.readouterr().out  # argparse prints help to sys.stdout, not to main's ``out``
    assert code == 0
    assert "exit codes" in out
    for line in (
        "0  every obligation proved",
        "1  some obligation violated",
        "2  the spec or the command line",
        "3  nothing violated",
    ):
        assert line in out
    assert "--json" in out


def test_trace_names_dependents(in_repo: Path) -> None:
    code, out, err = run("trace", SPEC, "A")
    assert code == 0, err
    assert out.startswith("neuron A\n")
    dependents = out.split("what depends on it")[1]
    assert "cases: (L+,R-), (L-,R+), (L-,R-)" in dependents
    assert "scenarios: LRA, LRD, LRS, RLA, RLD, RLS" in dependents
    assert "requirements: CAUTIOUS, FOLLOW, PERCEIVE, RETREAT" in dependents
    depends_on = out.split("what depends on it")[0]
    assert "sensors:" in depends_on and "neurons:" in depends_on


def test_trace_neuron_5(in_repo: Path) -> None:
    code, out, _ = run("trace", SPEC, "5")
    assert code == 0
    assert out.startswith("neuron 5\n")
    depends, dependents = out.split("what depends on it")
    # computed here from the circuit itself: 5's direct inputs, and what its spikes reach
    from verifier.lang.loader import load_spec

    circuit = load_spec(SPEC).circuit
    inputs = {s.source for s in circuit.synapses if s.target == "5"}
    reached, frontier = set(), {"5"}
    while frontier:
        frontier = {s.target for s in circuit.synapses if s.source in frontier} - reached - {"5"}
        reached |= frontier
    sensors = {x.id for x in circuit.sensors}
    assert f"sensors: {', '.join(sorted(inputs & sensors))}" in depends
    assert f"neurons: {', '.join(sorted(inputs - sensors))}" in depends
    assert f"neurons: {', '.join(sorted(reached))}" in dependents
    assert "scenarios: LRA, LRD, LRS, RLA, RLD, RLS" in dependents  # every scenario reads an output 5 reaches
    assert "requirements: CAUTIOUS, FOLLOW, PERCEIVE, RETREAT" in dependents


def test_trace_unknown_item_exits_2(in_repo: Path) -> None:
    code, out, err = run("trace", SPEC, "NOPE")
    assert code == 2
    assert "NOPE" in err
    assert "Traceback" not in err
    assert out == ""


@pytest.mark.parametrize("name", ["check", "sim", "sweep", "import-nir"])
def test_a_commands_own_subparser_is_the_whole_command_lines(name: str) -> None:
    """``main`` builds only the named command's subparser (issue 30: start-up); its help, and so its options and
    their parsing, are those of the whole command line's."""
    from verifier.commands.main import build_parser

    def help_of(parser: object) -> str:
        sub = next(a for a in parser._actions if a.dest == "command")  # type: ignore[attr-defined]
        return str(sub.choices[name].format_help())

    assert help_of(build_parser(name)) == help_of(build_parser())


def test_check_only_trace_imports_no_other_command_and_no_simulator() -> None:
    """``check --only KIND`` imports neither the other commands' modules nor the simulator (whose contracts
    it does not check): the provenance finds the body file through the loader (issue 30: start-up)."""
    import subprocess
    import sys

    script = ("import sys\nfrom verifier.commands.main import main\nfrom io import StringIO\n"
              f"code = main(['check', {SPEC!r}, '--only', 'trace', '--json'], out=StringIO())\n"
              "print(code, sorted(m for m in sys.modules if m.startswith(('verifier.commands.', 'verifier.sim'))))")
    done = subprocess.run([sys.executable, "-c", script], cwd=REPO, capture_output=True, text=True, check=True)
    assert done.stdout.split(" ", 1) == ["0", "['verifier.commands.check', 'verifier.commands.common', "
                                         "'verifier.commands.main']\n"]


def _json_values() -> object:
    from hypothesis import strategies as st

    scalars = (st.none() | st.booleans() | st.integers() | st.floats() | st.text()
               | st.sampled_from(["é", "\u2028", "\x00\x1f\"\\", "\ud800"]))
    keys = st.text() | st.integers() | st.floats() | st.booleans() | st.none()
    return st.recursive(scalars, lambda inner: st.lists(inner, max_size=4) | st.tuples(inner, inner)
                        | st.dictionaries(keys, inner, max_size=4) | st.dictionaries(st.text(max_size=3), st.integers(),
                                                                                        max_size=4), max_leaves=30)


def test_dumps_is_json_dumps_indented_byte_for_byte() -> None:
    """``report.document.dumps`` writes what ``json.dumps(indent=2, ensure_ascii=False)`` writes (issue 30: its
    own encoder, for speed), on random documents with every kind of value and key json accepts."""
    from hypothesis import given, settings

    from verifier.report.document import dumps

    @settings(max_examples=300, deadline=None)
    @given(_json_values())
    def same(document: object) -> None:
        assert dumps(document) == json.dumps(document, indent=2, ensure_ascii=False) + "\n"  # type: ignore[arg-type]

    same()


def test_dumps_refuses_what_json_refuses() -> None:
    from verifier.report.document import dumps

    for bad in ({"a": object()}, {(1, 2): 3}, [{1j: 0}]):
        with pytest.raises(TypeError):
            json.dumps(bad)
        with pytest.raises(TypeError):
            dumps(bad)  # type: ignore[arg-type]


def test_the_console_scripts_quick_exit_still_runs_exit_handlers_and_writes_everything() -> None:
    """``entry`` freezes the collector's objects before exiting (issue 30: the collector's walk at exit was a tenth
    of ``check``), rather than leaving by ``os._exit``: the atexit handlers run, the output is whole and the exit code
    is the command's."""
    import subprocess
    import sys

    script = ("import atexit, sys\natexit.register(lambda: sys.stderr.write('handler ran\\n'))\n"
              f"sys.argv = ['bvverify', 'check', {SPEC!r}, '--only', 'trace', '--json']\n"
              "from verifier.cli import entry\nentry()")
    done = subprocess.run([sys.executable, "-c", script], cwd=REPO, capture_output=True, text=True, check=False)
    expected = subprocess.run([sys.executable, "-m", "verifier", "check", SPEC, "--only", "trace", "--json"], cwd=REPO,
                              capture_output=True, text=True, check=False)
    assert done.returncode == expected.returncode == 0
    assert done.stdout == expected.stdout and json.loads(done.stdout)["summary"]["violated"] == 0
    assert done.stderr == "handler ran\n"
