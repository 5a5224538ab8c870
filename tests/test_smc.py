"""Statistical guarantees (spec/SEMANTICS.md, *Statistical guarantees*): the Clopper-Pearson decision,
the seeded distribution, the ``statistical/ID`` obligation, the parser's located errors, and fuzz and
sim keeping a statistical contract's counterexamples apart."""

from __future__ import annotations

import dataclasses
import io
import json
import math
import re
from pathlib import Path

import jsonschema
import pytest

from conftest import copy_repaired, drop_expectations
from verifier.fuzz import smc
from verifier.cli import main
from verifier.fuzz.families import limits_for
from verifier.fuzz.sampling import sampled_motions
from verifier.fuzz.statistical import check_statistical, estimate_contract
from verifier.lang.loader import load_spec
from verifier.model import StatisticalClaim, Vehicle
from verifier.report.document import schema
from verifier.results import Status
from verifier.sim.behaviour import default_body_path
from verifier.sim.mate import parse_mate
from verifier.sim.vehicle import load_body

FOLLOW_LINE = "    guarantee in-view >= 0.6       # the mate in view on at least 60 % of the episode's ticks\n"


# the decision ---------------------------------------------------------------------------------------

def test_clopper_pearson_against_known_values() -> None:
    assert smc.lower_bound(29, 29, 0.95) == pytest.approx(0.9018, abs=1e-4)  # alpha ** (1 / n)
    assert smc.lower_bound(29, 29, 0.95) == pytest.approx(0.05 ** (1 / 29), abs=1e-9)
    assert smc.lower_bound(0, 10, 0.95) == 0.0
    assert smc.upper_bound(10, 10, 0.95) == 1.0
    assert smc.upper_bound(0, 10, 0.95) == pytest.approx(1 - 0.05 ** (1 / 10), abs=1e-9)  # 0.2589
    # 5 of 10: the one-sided 95 % bounds are the two-sided 90 % interval, [0.2224, 0.7776]
    assert smc.lower_bound(5, 10, 0.95) == pytest.approx(0.22244, abs=1e-4)
    assert smc.upper_bound(5, 10, 0.95) == pytest.approx(0.77756, abs=1e-4)
    # 371 of 400 at 99 %: the bounds put alpha in each tail
    low, high = smc.lower_bound(371, 400, 0.99), smc.upper_bound(371, 400, 0.99)
    tail_above = sum(math.comb(400, j) * low ** j * (1 - low) ** (400 - j) for j in range(371, 401))
    tail_below = sum(math.comb(400, j) * high ** j * (1 - high) ** (400 - j) for j in range(0, 372))
    assert tail_above == pytest.approx(0.01, rel=1e-6) and tail_below == pytest.approx(0.01, rel=1e-6)
    for k in (0, 3, 17, 40):
        assert smc.lower_bound(k, 40, 0.9) == pytest.approx(1 - smc.upper_bound(40 - k, 40, 0.9), abs=1e-9)


def test_the_decision_rule() -> None:
    assert smc.fewest_samples(0.9, 0.95) == 29
    assert smc.decide(28, 28, 0.9, 0.95).verdict == "unknown"  # too few runs, all successes
    assert smc.decide(29, 29, 0.9, 0.95).verdict == "proved"
    assert smc.decide(0, 29, 0.9, 0.95).verdict == "violated"
    assert smc.decide(360, 400, 0.9, 0.95).verdict == "unknown"  # the estimate on P: undecided
    assert smc.decide(0, 0, 0.9, 0.95).verdict == "unknown"  # no runs: never a pass


# the distribution ----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def repaired() -> Vehicle:
    return load_spec("spec/opportunist_repaired.spec")


def _statistical(vehicle: Vehicle, contract_id: str, probability: float = 0.9, confidence: float = 0.95,
                 samples: int = 60, seed: int = 1) -> Vehicle:
    """``vehicle`` with ``contract_id`` made statistical (the committed spec keeps its contracts as they are)."""
    claim = StatisticalClaim(probability, confidence, samples, seed)
    return dataclasses.replace(vehicle, contracts=tuple(dataclasses.replace(c, statistical=claim) if c.id == contract_id
                                                        else c for c in vehicle.contracts))


def _first(stream: object, count: int) -> list[str]:
    return [next(stream) for _ in range(count)]  # type: ignore[call-overload]


def test_same_seed_same_motions(repaired: Vehicle) -> None:
    body = load_body(default_body_path(repaired))
    contract = next(c for c in repaired.contracts if c.id == "follow-slower")
    limits = limits_for(body)
    first = _first(sampled_motions(body, contract, limits, 7), 30)
    assert first == _first(sampled_motions(body, contract, limits, 7), 30)
    assert first != _first(sampled_motions(body, contract, limits, 8), 30)
    assert len(set(first)) == 30


@pytest.mark.parametrize("contract_id", ["follow-slower", "escape-faster"])
def test_sampled_motions_start_inside_the_assumptions(repaired: Vehicle, contract_id: str) -> None:
    """Every draw starts in view, moves along the episode's direction with a radial speed inside the
    ``speed`` band, for at least ``ticks`` + 1 s (spec/SEMANTICS.md: the distribution)."""
    body = load_body(default_body_path(repaired))
    contract = next(c for c in repaired.contracts if c.id == contract_id)
    band, ticks = contract.clause("speed"), contract.clause("ticks")
    assert band is not None and ticks is not None and band.value is not None and band.high is not None
    x0, y0, h0 = body.start
    for k, text in enumerate(_first(sampled_motions(body, contract, limits_for(body), 3), 200)):
        mate = parse_mate(text, f"#{k}")
        first = mate.segments[0]
        assert first.kind in ("line", "arc") and first.phase == contract.episode
        assert first.t1 - first.t0 >= (ticks.value or 0) + 1 - 0.01  # the text rounds lengths and speeds
        x, y, _ = mate.pose_at(0.0)
        ux, uy = mate.velocity_at(0.0)
        distance = math.hypot(x - x0, y - y0)
        bearing = math.atan2(y - y0, x - x0) - h0
        bearing = (bearing + math.pi) % (2 * math.pi) - math.pi
        assert distance <= body.proximity_radii[-1] and abs(bearing) <= body.field_of_view / 2  # in view
        radial = ((x - x0) * ux + (y - y0) * uy) / distance
        speed = radial if contract.episode == "retreat" else -radial
        assert band.value * body.max_speed < speed < band.high * body.max_speed


# the obligation ------------------------------------------------------------------------------------

def test_a_design_that_never_follows_is_violated(repaired: Vehicle) -> None:
    vehicle = _statistical(repaired, "follow-slower", samples=60)
    (obligation,) = check_statistical(vehicle)
    assert obligation.id == "statistical/follow-slower" and obligation.status is Status.VIOLATED
    details = obligation.details or {}
    assert details["evidence"] == "statistical" and details["successes"] == 0 and details["runs"] == 60
    assert details["upper"] < 0.9 and obligation.counterexample is not None
    assert "0/60" in obligation.message and "Clopper-Pearson" in obligation.message
    redrawn = details["redrawn"]
    assert isinstance(redrawn, dict) and details["draws"] == 60 + redrawn["not_exercised"] + redrawn["beyond_body"]
    assert (f"{redrawn['not_exercised'] + redrawn['beyond_body']} redrawn (not exercised {redrawn['not_exercised']}, "
            f"beyond the body {redrawn['beyond_body']})") in obligation.message


def test_too_few_samples_is_unknown_and_enough_holds(repaired: Vehicle) -> None:
    vehicle = _statistical(repaired, "escape-faster", samples=10)
    few = estimate_contract(vehicle, load_body(default_body_path(vehicle)),
                            next(c for c in vehicle.contracts if c.id == "escape-faster"))
    assert few.estimate.successes == few.estimate.runs == 10  # every run a success, and still:
    (unknown,) = check_statistical(vehicle)
    assert unknown.status is Status.UNKNOWN and "never a pass" in unknown.message and "29" in unknown.message
    (held,) = check_statistical(_statistical(repaired, "escape-faster", samples=60))
    assert held.status is Status.HOLDS and "not a proof" in held.message and "statistically" in held.message


def test_a_low_claim_on_few_failing_runs_is_unknown(repaired: Vehicle) -> None:
    (obligation,) = check_statistical(_statistical(repaired, "follow-slower", probability=0.05, samples=5))
    assert obligation.status is Status.UNKNOWN  # 0/5: upper bound 0.45 is above 0.05


def test_same_seed_same_verdict(repaired: Vehicle) -> None:
    vehicle = _statistical(repaired, "follow-slower", samples=30, seed=4)
    assert check_statistical(vehicle) == check_statistical(vehicle)
    other = check_statistical(_statistical(repaired, "follow-slower", samples=30, seed=5))
    assert other[0].details != check_statistical(vehicle)[0].details  # another seed, other draws


# the command line ----------------------------------------------------------------------------------

def _spec_with(tmp_path: Path, line: str) -> Path:
    spec = copy_repaired(tmp_path)
    drop_expectations(spec)  # a statistical contract carries no expected finding (a located error)
    text = spec.read_text("utf-8")
    assert FOLLOW_LINE in text
    spec.write_text(text.replace(FOLLOW_LINE, FOLLOW_LINE + f"    {line}\n"), "utf-8")
    return spec


def _inserted_line() -> int:
    """The line the probability line is inserted at: the one after the committed spec's FOLLOW_LINE."""
    lines = (Path(__file__).resolve().parent.parent / "spec" / "opportunist_repaired.spec").read_text("utf-8").split("\n")
    return next(n for n, text in enumerate(lines, start=1) if text + "\n" == FOLLOW_LINE) + 1


def _run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize(("line", "message"), [
    ("probability >= 1", "probability 1 is outside (0, 1)"),
    ("probability >= 0", "probability 0 is outside (0, 1)"),
    ("probability >= 1.5 confidence 0.9", "probability 1.5 is outside (0, 1)"),
    ("probability <= 0.9", "probability >= P, not probability <= P"),
    ("probability >= 0.9 confidence 1", "confidence 1 is outside (0, 1)"),
    ("probability >= 0.9 confidence 0", "confidence 0 is outside (0, 1)"),
    ("probability >= 0.9 samples 0", "samples 0 is outside 1 .. 10,000"),
    ("probability >= 0.9 samples 10001", "samples 10001 is outside 1 .. 10,000"),
    ("probability >= 0.9 seed 4294967296", "seed 4294967296 is outside"),
    ("probability >= 0.9 samples 5 samples 6", "samples given twice"),
    ("probability >= 0.9 samples -3", "samples -3 is outside"),
    ("probability >= 0.9 samples 2.5", "unexpected"),
    ("probability >= 0.9 probability >= 0.8", "more than one probability line"),
])
def test_bad_numbers_are_located_errors(tmp_path: Path, line: str, message: str) -> None:
    spec = _spec_with(tmp_path, line)
    code, _, err = _run("check", str(spec), "--only", "trace")
    assert code == 2, err
    assert re.search(rf"opportunist_repaired\.spec:{_inserted_line()}:\d+: error: ", err), err
    assert message in err and "Traceback" not in err


def test_check_decides_the_statistical_obligation_and_says_it_is_statistical(tmp_path: Path) -> None:
    spec = _spec_with(tmp_path, "probability >= 0.9 confidence 0.95 samples 40 seed 1")
    code, out, _ = _run("check", str(spec), "--only", "behaviour", "--only", "statistical")
    assert code == 1
    assert "statistical/follow-slower" in out and "behaviour/follow-slower" not in out  # decided statistically only
    assert re.search(r"statistical +0 hold, 1 violated, 0 unknown -- estimated on sampled motions .*not a proof\), "
                     r"40 sampled run\(s\)", out), out
    assert _run("check", str(spec), "--only", "behaviour", "--only", "statistical")[1] == out  # deterministic
    code, document, _ = _run("check", str(spec), "--only", "statistical", "--json")
    jsonschema.validate(json.loads(document), schema())
    (obligation,) = json.loads(document)["obligations"]
    assert obligation["kind"] == "statistical" and obligation["details"]["evidence"] == "statistical"
    assert obligation["location"].endswith(f"opportunist_repaired.spec:{_inserted_line()}:5")


def test_fuzz_shows_statistical_counterexamples_apart(tmp_path: Path) -> None:
    spec = _spec_with(tmp_path, "probability >= 0.9")
    code, out, _ = _run("fuzz", str(spec), "--property", "follow-slower", "--examples", "5", "--seed", "1",
                        "--save", str(tmp_path / "found"))
    assert code == 0, out  # a counterexample to a statistical guarantee refutes nothing
    assert "stat-cx" in out and "refutes nothing unless the estimate falls below P" in out
    code, document, _ = _run("fuzz", str(spec), "--property", "follow-slower", "--examples", "5", "--seed", "1",
                             "--save", str(tmp_path / "found"), "--json")
    (entry,) = json.loads(document)["properties"]
    assert code == 0 and entry["status"] == "counterexample" and entry["statistical"] is True
    # its failures refute nothing alone, so they do not end the search: every example is run and counted
    # (the repaired design never follows: each exercised example fails), and the first is kept unshrunk
    assert entry["examples"] == 5 and entry["failed"] == entry["exercised"] >= 2, entry
    assert entry["passed"] == 0 and entry["shrink_calls"] == 0 and entry["failure"]["shrunk"] is False, entry
    # the same contract without its probability line is a failure that makes fuzz exit 1
    plain = copy_repaired(tmp_path / "plain")
    drop_expectations(plain)  # the committed spec expects this failure (an expected finding would exit 0)
    assert _run("fuzz", str(plain), "--property", "follow-slower", "--examples", "5", "--seed", "1",
                "--save", str(tmp_path / "found2"))[0] == 1


def test_a_statistical_contract_cannot_also_expect_a_finding(tmp_path: Path) -> None:
    spec = copy_repaired(tmp_path)  # its follow-slower expects a violation
    text = spec.read_text("utf-8")
    spec.write_text(text.replace(FOLLOW_LINE, FOLLOW_LINE + "    probability >= 0.9\n"), "utf-8")
    code, _, err = _run("check", str(spec), "--only", "trace")
    assert code == 2 and "a statistical guarantee carries no expected finding" in err, err
