"""What the reports say about behaviour obligations (issue 13).

A violated ``behaviour`` obligation shows its counterexample in words in every rendering (text
``-v``, Markdown, HTML, JUnit), saying that a negative escape speed is a vehicle driving toward the
mate; an ``unknown`` that the simulated motion never exercised is not glossed as a solver limit.
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import pytest

from conftest import copy_repaired, drop_expectations  # noqa: E402
from verifier.counterexamples import ContractFailure
from verifier.obligations.runner import run_checks
from verifier.cli import main
from verifier.lang.loader import load_spec
from verifier.report.terminal import render_behaviour_counterexample, unknown_note
from verifier.report.ci import junit_xml
from verifier.report.write import build_files
from verifier.results import Obligation, Status

REPO = Path(__file__).resolve().parent.parent
DRIVES_TOWARD = "the vehicle drives toward the mate at 0.148 m/s instead of escaping"


@pytest.fixture(scope="module")
def published() -> tuple:
    here = os.getcwd()
    os.chdir(REPO)
    try:
        vehicle = load_spec("spec/opportunist.spec")
        return vehicle, run_checks(vehicle, kinds=frozenset({"behaviour"}))
    finally:
        os.chdir(here)


def test_the_behaviour_counterexample_is_in_every_rendering(published: tuple, monkeypatch: pytest.MonkeyPatch) -> None:
    vehicle, report = published
    files, _ = build_files(vehicle, report)
    html, markdown = files["index.html"], files["report.md"]
    assert isinstance(html, str) and isinstance(markdown, str)
    section = html.split("<code>behaviour/escape-faster</code></h3>", 1)[1].split("<h3>", 1)[0]
    assert DRIVES_TOWARD in section and "approach episode 1-6 s" in section
    # the counterexample itself, not only the message: the broken guarantee and the closest approach
    counterexample = section.split("<p>Counterexample:</p>", 1)[1]
    broken = counterexample.split("broken: escape-faster: ", 1)[1].split("</li>", 1)[0]
    assert DRIVES_TOWARD in broken and "closest 0.150 m" in counterexample
    assert DRIVES_TOWARD in markdown.split("### VIOLATED `behaviour/escape-faster`", 1)[1]
    assert DRIVES_TOWARD in junit_xml(report)
    out = io.StringIO()
    monkeypatch.chdir(REPO)
    assert main(["check", "spec/opportunist.spec", "--only", "behaviour", "-v"], out=out, err=io.StringIO()) == 1
    assert "broken: escape-faster: " in out.getvalue() and DRIVES_TOWARD in out.getvalue()


def test_a_motion_that_never_exercised_the_claim_is_not_called_a_solver_limit(tmp_path: Path) -> None:
    spec = copy_repaired(tmp_path)
    drop_expectations(spec)  # an unknown follow-slower would be a stale expectation: this test is about unknowns
    (tmp_path / "models" / "mates" / "still.mate").write_text("start 0 3 0\npause 6\n", "utf-8")
    text = spec.read_text("utf-8")
    lines = [line for line in text.split("\n") if not line.strip().startswith("simulate ")]
    at = next(i for i, line in enumerate(lines) if line.strip().startswith("contract no-collision"))
    lines.insert(at, '  simulate "models/mates/still.mate"')
    spec.write_text("\n".join(lines), "utf-8")
    vehicle = load_spec(str(spec))
    report = run_checks(vehicle, kinds=frozenset({"behaviour"}))
    unknowns = [o for o in report.obligations if o.status is Status.UNKNOWN]
    assert [o.subject for o in unknowns] == ["escape-faster", "follow-slower"]
    assert all(o.message.startswith("not shown on any simulated motion") for o in unknowns)
    files, _ = build_files(vehicle, report)
    for name in ("index.html", "report.md"):
        text = files[name]
        assert isinstance(text, str)
        assert "a solver limit was reached" not in text, name
        assert text.count("the simulated motions never exercised the claim") == 2, name


def test_an_unknown_of_a_solver_obligation_still_says_solver_limit() -> None:
    o = Obligation(id="action/X", kind="action", subject="X", status=Status.UNKNOWN, message="no verdict: timeout")
    assert "solver limit" in unknown_note(o)
    o = Obligation(id="behaviour/c", kind="behaviour", subject="c", status=Status.UNKNOWN, message="beyond the body: ...")
    assert "solver" not in unknown_note(o)


def test_a_vehicle_that_backs_off_too_slowly_is_not_said_to_drive_toward_the_mate() -> None:
    from verifier.model import ContractClause
    from verifier.sim.contracts import Episode, _guarantee

    slow = Episode("approach", 0, 1, 0.0, 2.0, -0.3, 0.1, 1.0, True, 0.5, 1.0, 0.3)
    holds, text = _guarantee(ContractClause("escape-faster"), slow)
    assert not holds and "escapes at 0.100 m/s" in text and "toward" not in text
    toward = Episode("approach", 0, 1, 0.0, 2.0, -0.3, -0.1, 1.0, True, 0.5, 1.0, 0.3)
    assert "drives toward the mate at 0.100 m/s" in _guarantee(ContractClause("escape-faster"), toward)[1]
    rendered = "\n".join(render_behaviour_counterexample(ContractFailure(
        "m", "escape-faster", ("escape-faster",), (text,),
        {"kind": "approach", "from": 0.0, "to": 2.0, "ticks": 2, "min_distance": 0.5})))
    assert "broken: escape-faster: " + text in rendered
