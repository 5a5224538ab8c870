"""Seeded mistakes in the closed loop (issue 28's acceptance), each on a copy of the repaired spec, each found by the
proofs over classes of motions with a motion `sim` replays to the same verdict.  The unmutated spec's verdict is
the other way, so no test passes vacuously.

* An escape slower than the mate's: the logic keeps its wheel speeds where it backed off (no ``otherwise``): the
  head-on escape-faster, *beyond the body* on the original, is violated (the flee witness escapes).  A body whose
  reverse is slower than the mate's assumed speed is, rightly, beyond the body: no design on it escapes.
* A design that drives forward on a centred rising window (``otherwise (L+,R+)``): the head-on no-collision,
  proved for every horizon on the original, is violated.
* A sensing radius that leaves the vehicle blind beyond 0.5 m: the perception has no minimum range (``d <= r_1`` is
  always the nearest level), so no radius makes a vehicle blind *below* a distance; what a radius can do is blind it
  beyond one.  On the repaired design, which backs off whatever it sees, that changes no head-on verdict (checked);
  on the published design it refutes nothing new either (it is refuted already)."""

from __future__ import annotations

import io
import re
import shutil
from pathlib import Path

import pytest

from verifier import api
from verifier.cli import main
from verifier.results import Status
from verifier.sim.headon import HeadOnClass, prove_headon
from verifier.sim.vehicle import load_body

ROOT = Path(__file__).resolve().parent.parent
SPEC = "spec/opportunist_repaired.spec"
KLASS = HeadOnClass((1.0, 2.0), 0.3, 10)


def _copy(directory: Path, edit_spec: tuple[str, str] | None = None, edit_body: tuple[str, str] | None = None) -> Path:
    shutil.copytree(ROOT / "models", directory / "models")
    (directory / "spec").mkdir()
    target = directory / SPEC
    text = (ROOT / SPEC).read_text("utf-8")
    if edit_spec is not None:
        assert edit_spec[0] in text
        text = text.replace(edit_spec[0], edit_spec[1])
    target.write_text(text, "utf-8")
    if edit_body is not None:
        body = directory / "models" / "vehicles" / "opportunist.vehicle"
        old = body.read_text("utf-8")
        assert re.search(edit_body[0], old, re.M)
        body.write_text(re.sub(edit_body[0], edit_body[1], old, flags=re.M), "utf-8")
    return target


def _headon(spec: Path, contract: str):  # type: ignore[no-untyped-def]
    vehicle = api.load(spec)
    body = load_body(spec.parent.parent / "models" / "vehicles" / "opportunist.vehicle")
    return prove_headon(vehicle, body, next(c for c in vehicle.contracts if c.id == contract), KLASS, induction=6)


def _replays_to(spec: Path, mate: str, contract: str, tmp: Path) -> str:
    saved = tmp / "motion.mate"
    saved.write_text(mate, "utf-8")
    out = io.StringIO()
    main(["sim", str(spec), "--mate", str(saved), "-o", str(tmp / "sim")], out=out, err=io.StringIO())
    return next(x for x in out.getvalue().splitlines() if f"behaviour/{contract} " in x).split()[0]


def test_an_escape_slower_than_the_mate_s_is_refuted(tmp_path: Path) -> None:
    original = _headon(_copy(tmp_path / "original"), "escape-faster")
    assert original.status is Status.UNKNOWN and "beyond the body" in original.message
    keeping = _copy(tmp_path / "keeping", ("  otherwise (L-,R-)                                  traces RETREAT, CAUTIOUS\n", ""))
    result = _headon(keeping, "escape-faster")
    assert result.status is Status.VIOLATED and result.mate is not None, result.message
    assert _replays_to(keeping, result.mate, "escape-faster", tmp_path) == "violated"


def test_a_body_slower_than_the_mate_is_beyond_the_body_not_the_design_s_fault(tmp_path: Path) -> None:
    slow = _copy(tmp_path / "slow", edit_body=(r"^max_speed    = 0\.30", "max_speed    = 0.30\nmax_backward = 0.10"))
    result = _headon(slow, "escape-faster")
    assert result.status is Status.UNKNOWN and "beyond the body" in result.message, result.message


def test_driving_forward_on_a_centred_rising_window_is_refuted(tmp_path: Path) -> None:
    original = _headon(_copy(tmp_path / "original"), "no-collision")
    assert original.status is Status.PROVED and original.extent == "unbounded"
    forward = _copy(tmp_path / "forward", ("otherwise (L-,R-)", "otherwise (L+,R+)"))
    result = _headon(forward, "no-collision")
    assert result.status is Status.VIOLATED and result.mate is not None, result.message
    assert _replays_to(forward, result.mate, "no-collision", tmp_path) == "violated"


@pytest.mark.parametrize("radii", ["0.1 0.25 0.5"])
def test_a_vehicle_blind_beyond_half_a_metre_that_backs_off_anyway_keeps_its_head_on_verdicts(radii: str,
                                                                                         tmp_path: Path) -> None:
    blind = _copy(tmp_path / "blind", edit_body=(r"^proximity_radii = .*$", f"proximity_radii = {radii}"))
    result = _headon(blind, "no-collision")
    assert result.status is Status.PROVED, result.message  # it backs off seeing nothing, too
