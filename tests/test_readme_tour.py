"""README's tour of the output is a transcript of the tool, not a memory of it (issue 27, item 7).

Every line of the tour (abridged where it says ``...``) must be found, fragment by fragment in order,
in one line of what ``bvverify check spec/opportunist.spec`` prints today: a quoted ``file:line:col``,
a count or a message that drifts fails this test instead of going stale."""

from __future__ import annotations

import io
import re
from pathlib import Path

import pytest

from verifier.cli import main

ROOT = Path(__file__).resolve().parent.parent
COMMAND = "$ bvverify check spec/opportunist.spec"


def _collapse(line: str) -> str:
    return re.sub(r"\s+", " ", line).strip()


def _tour() -> list[str]:
    text = (ROOT / "README.md").read_text("utf-8")
    block = text.split(COMMAND + "\n", 1)[1].split("```", 1)[0]
    return [line for line in block.splitlines() if line.strip()]


def _found(line: str, real: list[str]) -> bool:
    fragments = [f.strip(" ;") for f in _collapse(line).split("...")]
    fragments = [f for f in fragments if f]
    for candidate in real:
        at = 0
        for fragment in fragments:
            at = candidate.find(fragment, at)
            if at < 0:
                break
            at += len(fragment)
        else:
            return True
    return False


def test_every_line_of_the_tour_is_in_todays_output(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    out = io.StringIO()
    assert main(["check", "spec/opportunist.spec"], out=out, err=io.StringIO()) == 1
    real = [_collapse(line) for line in out.getvalue().splitlines()]
    tour = _tour()
    assert len(tour) > 20
    stale = [line for line in tour if not _found(line, real)]
    assert not stale, "README's tour differs from today's output:\n" + "\n".join(stale)
    quoted = re.findall(r"spec/opportunist\.spec:\d+:\d+", "\n".join(tour))
    assert quoted and all(any(q in line for line in real) for q in quoted), quoted
