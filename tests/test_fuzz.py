"""bvverify fuzz: determinism, failures found and saved replayably, seeded mistakes caught, regressions."""

from __future__ import annotations

import io
import json
import re
import shutil
from pathlib import Path

import pytest
from conftest import drop_window_claims
from hypothesis import HealthCheck, given, settings

from verifier.cli import main
from verifier.commands.fuzz import default_database
from verifier.fuzz.properties import Context, check_motion, classify, properties_of
from verifier.fuzz.runner import without_local_constants
from verifier.fuzz.strategies import contract_motions, crossings, limits_for, mate_motions
from verifier.lang.loader import load_spec
from verifier.sim.behaviour import default_body_path
from verifier.sim.mate import load_mate, parse_mate
from verifier.sim.vehicle import load_body

REPO = Path(__file__).resolve().parent.parent
PUBLISHED = REPO / "spec" / "opportunist.spec"
REPAIRED = REPO / "spec" / "opportunist_repaired.spec"
REGRESSIONS = REPO / "tests" / "fuzz_regressions"
STATISTICAL = {"spec/opportunist_follower.spec": ("follow-slower",)}
"""Contracts whose guarantee is statistical: a failing run does not decide sim's exit code."""


def run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def _context(spec: Path, **kwargs: object) -> Context:
    vehicle = load_spec(str(spec))
    body = load_body(default_body_path(vehicle))
    return Context(vehicle, body, **kwargs)  # type: ignore[arg-type]


def test_same_seed_same_json(tmp_path: Path) -> None:
    first = run("fuzz", str(PUBLISHED), "--examples", "30", "--seed", "7", "--save", str(tmp_path / "a"), "--json")
    second = run("fuzz", str(PUBLISHED), "--examples", "30", "--seed", "7", "--save", str(tmp_path / "a"), "--json")
    assert first[0] == second[0] == 1
    assert first[1] == second[1]
    document = json.loads(first[1])
    assert [p["property"] for p in document["properties"]] == list(properties_of(load_spec(str(PUBLISHED))))
    assert [p["property"] for p in document["properties"]] == ["perception", "escape-faster", "follow-slower", "no-collision"]
    for prop in document["properties"]:
        assert 0 <= prop["passed"] <= prop["exercised"] <= prop["examples"]
        assert prop["failed"] == (1 if prop["status"] == "failed" else 0)
        assert prop["weakly_tested"] == (prop["status"] in ("passed", "not exercised")
                                         and prop["exercised"] < 0.5 * prop["examples"])
        assert (prop["status"] == "not exercised") == (prop["exercised"] == 0 and prop["failure"] is None)


def test_published_spec_fails_and_the_saved_motion_replays(tmp_path: Path) -> None:
    save = tmp_path / "failures"
    code, out, err = run("fuzz", str(PUBLISHED), "--examples", "80", "--seed", "1", "--property", "perception",
                         "--save", str(save))
    assert code == 1, out + err
    saved = save / "perception-seed1.mate"
    assert saved.is_file()
    text = saved.read_text()
    assert "# replay:  bvverify sim" in text and "fuzz-property: perception" in text
    # the saved file is a valid .mate and still fails the property
    assert check_motion("perception", _context(PUBLISHED), load_mate(saved)).failed
    code, out, err = run("sim", str(PUBLISHED), "--mate", str(saved), "-o", str(tmp_path / "out"))
    assert code in (0, 1, 3), err  # sim judges the contracts on the replay; perception is the fuzzer's own
    assert "ambiguous" in out
    assert (tmp_path / "out" / "metrics.json").is_file()


def _mutated_repaired(tmp_path: Path, old: str, new: str) -> Path:
    shutil.copytree(REPO / "models", tmp_path / "models")
    (tmp_path / "spec").mkdir()
    text = REPAIRED.read_text()
    assert old in text
    target = tmp_path / "spec" / "opportunist_repaired.spec"
    target.write_text(text.replace(old, new))
    drop_window_claims(target)  # a scenario's changed action would contradict the approach intent (exit 2)
    return target


@pytest.mark.parametrize("scenario,old,new", [
    # swap an intended action
    ("LRA", "motion left_to_right approaching action (L-,R-)", "motion left_to_right approaching action (L+,R-)"),
    # flip a guard
    ("RLD", "case (L-,R+) when not C and D and (A xor B)", "case (L-,R+) when not C and D and not (A xor B)"),
])
def test_seeded_mistake_is_caught_by_perception(tmp_path: Path, scenario: str, old: str, new: str) -> None:
    spec = _mutated_repaired(tmp_path, old, new)
    args = ["--examples", "60", "--seed", "3", "--property", "perception", "--scenario", scenario, "--json"]
    # the unmutated repaired design passes on this scenario's class within the same examples ...
    code, out, err = run("fuzz", str(REPAIRED), *args, "--save", str(tmp_path / "ok"))
    assert code == 0, out + err
    assert json.loads(out)["properties"][0]["exercised"] > 0
    # ... the mutated one fails, on that class
    code, out, err = run("fuzz", str(spec), *args, "--save", str(tmp_path / "bad"))
    assert code == 1, out + err
    failure = json.loads(out)["properties"][0]["failure"]
    assert failure["details"]["class"].split() == [m.motion.horizontal.value for m in load_spec(str(spec)).scenarios
                                                   if m.id == scenario] + [failure["details"]["class"].split()[1]]
    assert (tmp_path / "bad" / "perception-seed3.mate").is_file()


def test_database_is_off_by_default_and_never_inside_the_spec_tree(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    assert default_database() == tmp_path / "cache" / "bvverify" / "hypothesis"
    assert REPO not in default_database().parents
    code, _, err = run("fuzz", str(PUBLISHED), "--examples", "5", "--database", str(REPO / "spec" / "db"))
    assert code == 2 and "inside the spec's tree" in err
    code, _, err = run("fuzz", str(PUBLISHED), "--examples", "5", "--database", str(REPO / "models" / "db"))
    assert code == 2
    assert not (REPO / "spec" / "db").exists() and not (REPO / "models" / "db").exists()
    monkeypatch.chdir(tmp_path)
    code, _, _ = run("fuzz", str(PUBLISHED), "--examples", "5", "--property", "no-collision", "--database")
    assert code in (0, 1)
    assert (tmp_path / "cache" / "bvverify" / "hypothesis").is_dir()
    assert not (REPO / ".hypothesis" / "bvverify").exists()


@pytest.mark.parametrize("argv", [["--examples", "0"], ["--seed", "-1"], ["--mate-speed-factor", "0"],
                                  ["--property", "nope"], ["--scenario", "XYZ"]])
def test_bad_input_exits_2(argv: list[str]) -> None:
    assert run("fuzz", str(PUBLISHED), *argv)[0] == 2


_BODY = load_body(REPO / "models" / "vehicles" / "opportunist.vehicle")
_LIMITS = limits_for(_BODY)
_STIMULUS = load_spec(str(PUBLISHED)).stimulus


@settings(max_examples=40, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(mate_motions(_BODY, _LIMITS))
def test_generated_motions_are_valid_mate_files_within_limits(text: str) -> None:
    path = parse_mate(text, "<generated>")
    assert 1 <= len([line for line in text.splitlines() if re.match(r"(line|arc|turn|pause) ", line)]) - 1 <= 6
    for segment in path.segments:
        assert segment.speed <= _LIMITS.max_speed + 1e-3
    x, y, _ = path.start
    assert _LIMITS.min_start_distance - 1e-3 <= (x * x + y * y) ** 0.5 <= _LIMITS.max_start_distance + 1e-3


@settings(max_examples=40, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(crossings(_BODY, _STIMULUS, 1.0, _LIMITS))
def test_crossings_are_clearly_classified(text: str) -> None:
    context = _CONTEXT
    trajectory = context.simulate(parse_mate(text, "<crossing>"), text)
    assert classify(context, trajectory.ticks[0].track) is not None


_CONTEXT = _context(REPAIRED)


def _header(path: Path) -> dict[str, str]:
    fields = {}
    for line in path.read_text().splitlines():
        match = re.match(r"# fuzz-(\w+): (.*)", line)
        if match:
            fields[match.group(1)] = match.group(2).strip()
    return fields


def _state(outcome) -> str:  # type: ignore[no-untyped-def]
    if outcome.failed:
        return "fails"
    if outcome.exercised:
        return "passes"
    return "beyond-body" if outcome.details.get("beyond_body") else "not-exercised"


REPLAYED = sorted(REGRESSIONS.glob("*.mate")) + sorted((REPO / "reports" / "fuzz" / "failures").glob("*/*.mate"))
"""Every saved motion the repository keeps: the regressions, and the failures the committed reports show."""


@pytest.mark.parametrize("path", REPLAYED, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_a_replay_through_sim_gives_the_fuzz_verdict(path: Path, tmp_path: Path) -> None:
    # one closed-loop evaluation: `bvverify sim SPEC --mate FILE` on a saved motion prints the verdict
    # fuzz gave it (perception is the fuzzer's property, not a contract: its replay only has to run)
    fields = _header(path)
    outcome = check_motion(fields["property"], _context(REPO / fields["spec"]), load_mate(path))
    code, out, err = run("sim", str(REPO / fields["spec"]), "--mate", str(path), "-o", str(tmp_path / "out"))
    assert code in (0, 1, 3), err
    if fields["property"] == "perception":
        return
    line = next(line for line in out.splitlines() if f"behaviour/{fields['property']} " in line)
    status = line.split()[0]
    expected = {"fails": "violated", "passes": "holds", "beyond-body": "unknown", "not-exercised": "unknown"}
    assert status == expected[_state(outcome)], (line, outcome.message)
    if outcome.failed:
        assert code == 1 or fields["property"] in STATISTICAL.get(fields["spec"], ()), (code, line)
        # the same figures to the printed precision: the fuzz message is the sim message, motion name aside
        assert outcome.message.split(": ", 1)[1] in line, (outcome.message, line)
    closest = re.search(r"the closest approach is ([\d.]+) m at t = ([\d.]+) s", line)
    if closest:  # one run, one minimum distance: the contract's closest approach is sim's minimum distance
        minimum = re.search(r"minimum distance ([\d.]+) m at t = ([\d.]+) s", out)
        assert minimum is not None and minimum.groups() == closest.groups(), (minimum, line)


@pytest.mark.parametrize("path", sorted(REGRESSIONS.glob("*.mate")), ids=lambda p: p.name)
def test_regression(path: Path) -> None:
    fields = _header(path)
    outcome = check_motion(fields["property"], _context(REPO / fields["spec"]), load_mate(path))
    if fields["expect"] == "beyond-body":
        # the design fails it, but so does the flee witness: not held against the design, and not a pass
        assert not outcome.exercised and not outcome.failed and outcome.details.get("beyond_body"), outcome.message
        return
    if fields["expect"] == "not-exercised":
        # the closed loop gives the claim's premise no run to hold on: neither a pass nor a failure
        assert not outcome.exercised and not outcome.failed and not outcome.details.get("beyond_body"), outcome.message
        return
    assert fields["expect"] in ("fails", "passes")
    assert outcome.exercised
    assert outcome.failed is (fields["expect"] == "fails"), outcome.message


@pytest.mark.parametrize("name", ["escape-faster", "follow-slower"])
def test_contract_motions_are_drawn_inside_the_assumptions(name: str) -> None:
    # by construction: the mate starts in view and moves toward (approach) or away from (retreat) the
    # vehicle at a radial speed inside the contract's band, for at least its ticks
    vehicle = load_spec(str(REPAIRED))
    contract = next(c for c in vehicle.contracts if c.id == name)
    band = contract.clause("speed")
    assert band is not None and band.value is not None and band.high is not None
    seen = []

    @settings(max_examples=40, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(contract_motions(_BODY, contract, _LIMITS))
    def inside(text: str) -> None:
        path = parse_mate(text, "<generated>")
        x, y, _ = path.start
        distance = (x * x + y * y) ** 0.5
        assert distance <= _BODY.proximity_radii[-1]
        first = path.segments[0]
        assert first.kind in ("line", "arc") and first.phase == contract.episode
        assert first.t1 - first.t0 >= (contract.clause("ticks").value or 0)  # type: ignore[union-attr]
        vx, vy = first.velocity(0.0)
        radial = (vx * x + vy * y) / distance  # + away from the vehicle's start
        assert (radial > 0) is (contract.episode == "retreat")
        speed = (vx * vx + vy * vy) ** 0.5  # the speed assumption is on the mate's own speed
        assert band.value * _BODY.max_speed <= speed <= band.high * _BODY.max_speed + 1e-9
        seen.append(text)

    inside()
    assert seen


def test_a_seed_does_not_depend_on_literal_constants_in_local_modules() -> None:
    from hypothesis.internal.conjecture import providers

    original = providers._get_local_constants
    with without_local_constants():
        assert providers._get_local_constants is not original
        assert len(providers._get_local_constants()) == 0
    assert providers._get_local_constants is original


def test_a_property_exercised_by_few_examples_is_flagged_weak() -> None:
    from verifier.fuzz.runner import PropertyResult

    weak = PropertyResult("escape-faster", examples=10, exercised=4, passed=4)
    assert weak.weakly_tested()
    assert not PropertyResult("escape-faster", examples=10, exercised=5, passed=5).weakly_tested()


def test_the_text_summary_counts_each_property(tmp_path: Path) -> None:
    code, out, _ = run("fuzz", str(REPAIRED), "--examples", "20", "--seed", "2", "--property", "no-collision",
                       "--save", str(tmp_path))
    assert code in (0, 1)
    header = next(line for line in out.splitlines() if "examples" in line and "exercised" in line and "beyond body" in line)
    assert header.split()[:6] == ["property", "examples", "exercised", "passed", "failed", "beyond"]


def test_a_property_no_example_exercises_is_not_a_pass(tmp_path: Path) -> None:
    # issue 27: fuzz called "passed" what check calls unknown; now status "not exercised", exit 3
    spec = tmp_path / "spec.spec"
    text = REPAIRED.read_text("utf-8")
    assert "    assume ticks >= 5" in text
    spec.write_text(text.replace("    assume ticks >= 5", "    assume ticks >= 500"), "utf-8")  # no episode is long enough
    models = REPO / "models"
    code, document, _ = run("fuzz", str(spec), "--models", str(models), "--property", "escape-faster", "--examples", "5",
                            "--seed", "1", "--json")
    (prop,) = json.loads(document)["properties"]
    assert prop["exercised"] == 0 and prop["status"] == "not exercised" and code == 3, (code, prop)
    code, out, _ = run("fuzz", str(spec), "--models", str(models), "--property", "escape-faster", "--examples", "5",
                       "--seed", "1")
    assert code == 3 and re.search(r"^  UNKNOWN +escape-faster", out, re.M), out
