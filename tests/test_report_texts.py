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

from verifier.check import run_checks
from verifier.cli import main
from verifier.loader import load_spec
from verifier.render_text import render_behaviour_counterexample, unknown_note
from verifier.report.ci import junit_xml
from verifier.report.write import build_files
from verifier.results import Obligation, Status

REPO = Path(__file__).resolve().parent.parent
DRIVES_TOWARD = "drives toward the mate at 0.124 m/s"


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
    section = html.split("<code>behaviour/escape-faster/suspicious</code></h3>", 1)[1].split("<h3>", 1)[0]
    assert DRIVES_TOWARD in section and "shrinks at 0.174 m/s" in section
    assert DRIVES_TOWARD in markdown.split("### VIOLATED `behaviour/escape-faster/suspicious`", 1)[1]
    assert DRIVES_TOWARD in junit_xml(report)
    out = io.StringIO()
    monkeypatch.chdir(REPO)
    assert main(["check", "spec/opportunist.spec", "--only", "behaviour", "-v"], out=out, err=io.StringIO()) == 1
    assert DRIVES_TOWARD in out.getvalue()


def test_a_motion_that_never_exercised_the_claim_is_not_called_a_solver_limit(published: tuple) -> None:
    vehicle, report = published
    unknowns = [o for o in report.obligations if o.status is Status.UNKNOWN]
    assert len(unknowns) == 3 and all(o.message.startswith("not exercised") for o in unknowns)
    files, _ = build_files(vehicle, report)
    for name in ("index.html", "report.md"):
        text = files[name]
        assert isinstance(text, str)
        assert "a solver limit was reached" not in text, name
        assert text.count("the simulated motion never exercised the claim") == 3, name


def test_an_unknown_of_a_solver_obligation_still_says_solver_limit() -> None:
    o = Obligation("action/X", "action", "X", Status.UNKNOWN, "no verdict: timeout")
    assert "solver limit" in unknown_note(o)
    o = Obligation("behaviour/c/m", "behaviour", "c", Status.UNKNOWN, "beyond the body: ...")
    assert "solver" not in unknown_note(o)


def test_a_vehicle_that_backs_off_too_slowly_is_not_said_to_drive_toward_the_mate() -> None:
    cex = {"motion": "m.mate", "claim": "c", "from": 0.0, "to": 2.0, "ticks": 2, "ticks_failing": 1, "time": 1.0,
           "mean_mate_approach_speed": 0.3, "mean_vehicle_escape_speed": 0.1, "mean_range_rate": -0.2}
    text = "\n".join(render_behaviour_counterexample(cex))
    assert "backs off at only 0.100 m/s" in text and "toward" not in text
