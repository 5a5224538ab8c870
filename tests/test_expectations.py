"""Expected findings (``expect violated [on check|fuzz] "reason"``, spec/SEMANTICS.md *Expected findings*).

The repaired spec declares two: ``follow-slower`` (a proven limit of the paper's family, judged by check and
fuzz) and ``no-collision`` ``on fuzz`` (the blind reversal only fuzzing shows).  Each test edits a copy of
that spec or reads the outputs, so it fails when the feature breaks: a stale expectation must exit 1, a
dropped one too, and every output must show an expected finding apart.
"""

from __future__ import annotations

import io
import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from checkjson import by_id, check_json
from conftest import copy_repaired
from verifier.cli import main

ROOT = Path(__file__).resolve().parent.parent
REPAIRED = ROOT / "spec" / "opportunist_repaired.spec"
PUBLISHED = ROOT / "spec" / "opportunist.spec"
FOLLOW_EXPECT = re.compile(r'\n    # an expected finding \(note closed_loop\).*?\n    expect violated "[^"]*"', re.S)


def run(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(args), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def edited(tmp_path: Path, old: str | re.Pattern[str], new: str) -> Path:
    """A copy of the repaired spec with one edit (which must apply exactly once)."""
    spec = copy_repaired(tmp_path)
    text = spec.read_text("utf-8")
    changed, count = (old.subn(new, text) if isinstance(old, re.Pattern) else (text.replace(old, new), text.count(old)))
    assert count == 1, f"the edit applies {count} times"
    spec.write_text(changed, "utf-8")
    return spec


@pytest.fixture(scope="module")
def repaired() -> tuple[int, dict]:
    return check_json(REPAIRED)


def test_the_repaired_spec_exits_0_with_its_expected_finding_shown_apart() -> None:
    code, out, _ = run("check", str(REPAIRED))
    assert code == 0, out
    summary = next(line for line in out.splitlines() if line.startswith("summary:"))
    assert summary == "summary: 45 proved, 2 hold, 0 violated, 0 unknown, 1 expected finding, still as stated"
    assert re.search(r"^  expected  behaviour/follow-slower +fails on the simulated motion suspicious", out, re.M)
    assert re.search(r"^  expected   behaviour/follow-slower: No design of the paper's family can meet escape-faster "
                     r"and follow-slower together \(tests/test_closed_loop_limits.py", out, re.M)
    # the finding only fuzzing shows: check keeps its own verdict and says who judges the expectation
    assert re.search(r"^  holds     behaviour/no-collision ", out, re.M)
    assert re.search(r"^  on fuzz    behaviour/no-collision: expected violated, judged by bvverify fuzz only "
                     r"\(holds on check's simulated motions\): Seeing nothing", out, re.M)
    assert "simulation 2 hold, 0 violated, 0 unknown, 1 expected" in out


def test_json_gives_the_expected_status_and_the_reason(repaired: tuple[int, dict]) -> None:
    code, document = repaired  # check_json validates against verifier/check.schema.json
    assert code == document["exit_code"] == 0
    assert document["summary"] == {"proved": 45, "holds": 2, "violated": 0, "unknown": 0, "expected": 1}
    follow = by_id(document)["behaviour/follow-slower"]
    assert follow["status"] == "expected" and follow["counterexample"]["guarantees"] == ["follow-toward", "in-view"]
    assert follow["expectation"]["outcome"] == "holds" and follow["expectation"]["scopes"] == ["check", "fuzz"]
    assert "tests/test_closed_loop_limits.py" in follow["expectation"]["reason"]
    collision = by_id(document)["behaviour/no-collision"]
    assert collision["status"] == "holds" and collision["expectation"]["outcome"] == "not judged"
    assert collision["expectation"]["scopes"] == ["fuzz"]
    assert all(o["expectation"] is None for o in document["obligations"] if o["kind"] != "behaviour")


def test_an_expectation_that_no_longer_holds_is_stale_and_exits_1(tmp_path: Path) -> None:
    # escape-faster holds on Fig. 5: expecting it violated is a stale expectation, a violation of its own
    spec = edited(tmp_path, "    guarantee escape-faster\n    exercises RETREAT\n",
                  '    guarantee escape-faster\n    exercises RETREAT\n    expect violated "it used to drive at the mate"\n')
    code, document = check_json(spec)
    assert code == 1
    escape = by_id(document)["behaviour/escape-faster"]
    assert escape["status"] == "violated" and escape["expectation"]["outcome"] == "stale"
    assert escape["message"].startswith("stale expectation: the spec expects this contract violated (it used to "
                                        "drive at the mate), but check's simulated motions now find that it holds: holds on")
    assert escape["counterexample"] == {"stale_expectation": True, "expected": "violated", "found": "holds",
                                        "reason": "it used to drive at the mate", "decider": "check",
                                        "message": escape["message"].split("find that it holds: ", 1)[1].split(
                                            "; if the design changed", 1)[0]}
    code, out, _ = run("check", str(spec))
    assert code == 1
    assert "summary: 45 proved, 1 holds, 1 violated, 0 unknown, 1 expected finding, still as stated, 1 stale expectation" in out
    assert "  stale      behaviour/escape-faster: expected violated, now holds" in out


def test_dropping_the_expectation_brings_back_the_violation(tmp_path: Path) -> None:
    spec = edited(tmp_path, FOLLOW_EXPECT, "")
    code, document = check_json(spec)
    assert code == 1
    follow = by_id(document)["behaviour/follow-slower"]
    assert follow["status"] == "violated" and follow["expectation"] is None
    assert document["summary"] == {"proved": 45, "holds": 2, "violated": 1, "unknown": 0, "expected": 0}


def test_a_fuzz_only_expectation_is_not_judged_by_check_but_a_check_scope_is(tmp_path: Path) -> None:
    # the same expectation on check's motions, where no-collision holds, is stale: the scope is what spares it
    spec = edited(tmp_path, 'expect violated on fuzz "Seeing', 'expect violated on check "Seeing')
    code, document = check_json(spec)
    assert code == 1
    collision = by_id(document)["behaviour/no-collision"]
    assert collision["status"] == "violated" and collision["expectation"]["outcome"] == "stale"


def test_sarif_suppresses_an_expected_finding_in_source(tmp_path: Path) -> None:
    sarif, junit = tmp_path / "out.sarif", tmp_path / "out.xml"
    code, _, _ = run("check", str(REPAIRED), "--sarif", str(sarif), "--junit", str(junit))
    assert code == 0
    results = {r["properties"]["obligation"]: r for r in json.loads(sarif.read_text("utf-8"))["runs"][0]["results"]}
    follow = results["behaviour/follow-slower"]
    assert follow["kind"] == "fail"
    (suppression,) = follow["suppressions"]
    assert suppression["kind"] == "inSource" and suppression["status"] == "accepted"
    assert suppression["justification"].startswith("No design of the paper's family can meet escape-faster")
    declared = next(i for i, line in enumerate(REPAIRED.read_text("utf-8").splitlines(), 1)
                    if line.strip().startswith('expect violated "No design'))
    assert suppression["location"]["physicalLocation"]["region"]["startLine"] == declared
    assert [o for o, r in results.items() if "suppressions" in r] == ["behaviour/follow-slower"]
    assert not [o for o, r in results.items() if r["kind"] == "fail" and "suppressions" not in r]
    # JUnit: a skipped test case with the reason, counted by the suite
    suite = ET.parse(junit).getroot().find("testsuite")
    assert suite is not None and suite.get("skipped") == "1" and suite.get("failures") == "0"
    case = next(c for c in suite.iter("testcase") if c.get("name") == "behaviour/follow-slower")
    skipped = case.find("skipped")
    assert skipped is not None and case.find("failure") is None
    assert skipped.get("message", "").startswith("expected finding: No design of the paper's family")


def test_the_published_spec_declares_no_expectation_and_still_exits_1() -> None:
    code, document = check_json(PUBLISHED)
    assert code == 1
    assert document["summary"] == {"proved": 23, "holds": 0, "violated": 21, "unknown": 0, "expected": 0}
    assert all(o["expectation"] is None for o in document["obligations"])
    assert "expect" not in re.sub(r'"[^"]*"|#[^\n]*', "", PUBLISHED.read_text("utf-8")).split()


def test_fuzz_shows_an_expected_finding_apart_and_exits_0(tmp_path: Path) -> None:
    code, out, _ = run("fuzz", str(REPAIRED), "--property", "follow-slower", "--examples", "5", "--seed", "1",
                       "--save", str(tmp_path / "saved"))
    assert code == 0, out
    assert re.search(r"^  expected follow-slower ", out, re.M)
    assert re.search(r"^      expected finding found again \(declared at \S+opportunist_repaired\.spec:\d+:\d+\), "
                     r"not a failure: No design of the paper's family", out, re.M), out
    code, out, _ = run("fuzz", str(REPAIRED), "--property", "follow-slower", "--examples", "5", "--seed", "1",
                       "--save", str(tmp_path / "saved"), "--json")
    assert code == 0
    (prop,) = json.loads(out)["properties"]
    assert prop["status"] == "expected" and prop["failed"] == 1 and prop["expectation"]["outcome"] == "holds"
    # without the expectation the same failure fails the run
    spec = edited(tmp_path / "copy", FOLLOW_EXPECT, "")
    code, out, _ = run("fuzz", str(spec), "--property", "follow-slower", "--examples", "5", "--seed", "1",
                       "--save", str(tmp_path / "saved2"))
    assert code == 1 and re.search(r"^  FAILED  follow-slower ", out, re.M)


def test_fuzz_calls_an_expected_finding_it_does_not_find_stale(tmp_path: Path) -> None:
    spec = edited(tmp_path, "    guarantee escape-faster\n    exercises RETREAT\n",
                  '    guarantee escape-faster\n    exercises RETREAT\n    expect violated on fuzz "it used to"\n')
    code, out, _ = run("fuzz", str(spec), "--property", "escape-faster", "--examples", "5", "--seed", "1",
                       "--save", str(tmp_path / "saved"))
    assert code == 1, out
    assert re.search(r"^  STALE   escape-faster ", out, re.M)
    assert "stale expectation (declared at " in out and "fuzzing found no failure in 5 examples with seed 1" in out


@pytest.mark.parametrize(("old", "new", "message"), [
    ('expect violated on fuzz "Seeing', 'expect violated on fuzz "x"\n    expect violated on fuzz "Seeing',
     "contract 'no-collision' has more than one expect line"),
    ('expect violated on fuzz "Seeing', 'expect proved on fuzz "Seeing', "contract 'no-collision': cannot expect 'proved'"),
    ('expect violated on fuzz "Seeing', 'expect violated on fuzzing "Seeing',
     "contract 'no-collision': unknown scope 'fuzzing' of the expectation"),
    (FOLLOW_EXPECT, '\n    expect violated "  "', "contract 'follow-slower': the expected finding gives no reason"),
    (FOLLOW_EXPECT, "\n    expect violated", "contract 'follow-slower': the expected finding gives no reason"),
])
def test_a_misused_expectation_is_a_located_error(tmp_path: Path, old: str | re.Pattern[str], new: str,
                                                  message: str) -> None:
    spec = edited(tmp_path, old, new)
    code, out, err = run("check", str(spec))
    assert code == 2 and out == ""
    assert re.search(r"^\S*opportunist_repaired\.spec:\d+:\d+: error: " + re.escape(message), err, re.M), err
    assert "Traceback" not in err


def test_an_expectation_on_check_needs_a_simulated_motion(tmp_path: Path) -> None:
    spec = edited(tmp_path, 'expect violated on fuzz "Seeing', 'expect violated on check "Seeing')
    text = spec.read_text("utf-8")
    spec.write_text("\n".join(line for line in text.split("\n") if not line.strip().startswith("simulate ")), "utf-8")
    code, _, err = run("check", str(spec))
    assert code == 2
    assert "error: contract 'no-collision': check judges this expectation on the simulated motions, but the spec " \
           "simulates none" in err
