"""``bvverify report SPEC --beside OTHER``: both designs on the same mate motions, per-episode figures."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from verifier import api
from verifier.report.beside import episode_rows, side_by_side_svg
from verifier.sim.behaviour import closed_loop, default_body_path, loaded_body
from verifier.sim.mate import load_mate
from verifier.sim.run import simulate_closed_loop, tick_figures
from verifier.sim.vehicle import load_body

from io import StringIO

from verifier.commands.main import main

REPO = Path(__file__).resolve().parent.parent
REPAIRED = REPO / "spec" / "opportunist_repaired.spec"
PUBLISHED = REPO / "spec" / "opportunist.spec"
FOLLOWING = "models/mates/following.mate"


def run(*argv: str) -> tuple[int, str, str]:
    out, err = StringIO(), StringIO()
    code = main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def test_the_episode_rows_are_the_runs_own_means() -> None:
    vehicle = api.load(REPAIRED)
    body_file = default_body_path(vehicle)
    body = load_body(body_file)
    mate = load_mate(REPO / FOLLOWING)
    rows, svg = episode_rows(vehicle, closed_loop(vehicle, body, mate, contracts=()))
    assert [r.kind for r in rows] == ["retreat", "approach", "retreat"]  # Fig. 6: away, briefly back, away
    trajectory = simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick)
    figures = tick_figures(trajectory, mate)
    for row in rows:
        ticks = [f for f in figures if row.start - 1e-9 <= f["time"] < row.end - 1e-9]
        assert ticks
        assert math.isclose(row.vehicle_speed, sum(f["vehicle_radial_speed"] for f in ticks) / len(ticks))
        assert (row.mate_speed > 0) == (row.kind == "retreat")
    ET.fromstring(svg)


def test_two_figures_side_by_side_are_one_svg() -> None:
    vehicle = api.load(REPAIRED)
    _, left = episode_rows(vehicle, closed_loop(vehicle, loaded_body(vehicle), load_mate(REPO / FOLLOWING), contracts=()))
    both = side_by_side_svg(left, left)
    root = ET.fromstring(both)
    assert float(root.get("width", "0")) == 2 * float(ET.fromstring(left).get("width", "0"))
    assert len([c for c in root if c.tag.endswith("svg")]) == 2


def test_report_beside_shows_both_designs_per_motion(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(REPO)  # the spec's simulate lines are shown relative to the checkout
    code, out, err = run("report", str(REPAIRED), "--beside", str(PUBLISHED), "-o", str(tmp_path / "r"))
    assert code == 0, out + err
    page = (tmp_path / "r" / "index.html").read_text("utf-8")
    for mate in ("suspicious", "following", "wandering"):
        assert f"Both designs against the mate motion models/mates/{mate}.mate" in page
    assert "OpportunistRepaired moves away" in page and "Opportunist " in page
