"""Shared helpers: the repository root and a small, valid, self-contained spec."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent

# A minimal valid vehicle: every construct it uses resolves, every trace obligation holds.
MINI_SPEC = """\
vehicle Mini
import "models/stimulus/crossing.bvm"
behaviour {
  requirement GO "go toward the mate"
  scenario RLD { motion right_to_left distancing action (L-,R+) exercises GO }
}
partitions {
  partition p realizes GO
}
circuit {
  sensor bR bearing R
  neuron A in p threshold 1
  synapse bR -> A excitatory weight 1 delay 0
  output A
}
actuation exclusive {
  case (L-,R+) when A traces GO
  otherwise (L+,R+) traces GO
}
table T {
  columns A
  row RLD: 1
}
"""


def copy_repaired(directory: Path, circuit: Path | None = None, caution: bool = True) -> Path:
    """``models/`` and spec/opportunist_repaired.spec copied into ``directory`` (the circuit
    replaced by ``circuit`` when given; without its caution module when not ``caution``, see
    :func:`strip_caution`); returns the copied spec."""
    shutil.copytree(REPO / "models", directory / "models")
    if circuit is not None:
        shutil.copy(circuit, directory / "models" / "opportunist_repaired" / "circuit.bvm")
    (directory / "spec").mkdir()
    spec = directory / "spec" / "opportunist_repaired.spec"
    shutil.copy(REPO / "spec" / "opportunist_repaired.spec", spec)
    if not caution:
        strip_caution(spec)
    return spec


def drop_expectations(path: Path) -> None:
    """The spec without its ``expect violated`` lines (and the comment line above each): for tests of the
    raw closed-loop verdicts on an edited copy, where an expectation would turn them into expected or stale."""
    import re

    text = path.read_text("utf-8")
    path.write_text(re.sub(r'\n    # an expected finding[^\n]*(\n    #[^\n]*)*\n    expect violated[^"]*"[^"]*"', "", text),
                    "utf-8")
    assert "expect violated" not in re.sub(r'note [^"]*"[^"]*"', "", path.read_text("utf-8"))


CAUTION_INTENTS = ("staying", "reversing", "mixed")


def strip_caution(path: Path) -> None:
    """The repaired design without its caution module (note repair_caution): no caution neurons, partition,
    import or output E, no ``and not E`` in the turn guards, and without the three intents only the module
    meets (so its claims over every window are those of the circuit synthesized to Table 1 alone, with the
    approach intent).  For the seeded mistakes in the synthesized circuit that the module would mask: a base
    circuit that turns on a head-on approach is harmless once E vetoes every turn but a clean sweep."""
    import re

    text = path.read_text("utf-8")
    text, neurons = re.subn(r"(?m)^[ \t]*neuron \w+ in caution[ \t]*\n", "", text)
    assert neurons == 10, neurons
    for old, new in (('import "models/opportunist_repaired/caution.bvm"\n', ""),
                     ("  output A, B, C, D, E\n", "  output A, B, C, D\n"),
                     (" and not E  traces FOLLOW", "        traces FOLLOW"),  # the guards as they were, spaced
                     (" and not E          traces FOLLOW", "                traces FOLLOW")):
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    text, lines = re.subn(r"(?m)^[ \t]*(partition caution|exclude caution)[^\n]*\n", "", text)
    assert lines == 2, lines
    for intent in CAUTION_INTENTS:
        text, dropped = re.subn(rf'(?m)^[ \t]*intent {intent}\s[^{{]*\{{[^}}]*\}}[ \t]*\n', "", text)
        assert dropped == 1, intent
    path.write_text(text, "utf-8")


def drop_window_claims(path: Path) -> None:
    """Remove the spec's ``exhaustive`` claim and its ``intent`` blocks (with the comment lines just above
    them): for tests of other obligations whose seeded mistake (a scenario's or a situation's action
    changed) would otherwise contradict an intent, which is a located error before any check runs."""
    import re

    text = path.read_text("utf-8")
    text, claims = re.subn(r'(?m)^(?:[ \t]*#[^\n]*\n)*[ \t]*exhaustive(?:\s+"[^"]*")*[ \t]*\n', "", text)
    text, intents = re.subn(r'(?m)^(?:[ \t]*#[^\n]*\n)*[ \t]*intent\s[^{]*\{[^}]*\}[ \t]*\n', "", text)
    assert claims <= 1 and intents >= 1, (claims, intents)
    path.write_text(text, "utf-8")


def edit_once(path: Path, old: str, new: str) -> None:
    """Replace the one occurrence of ``old`` in ``path`` by ``new`` (fails if not exactly one, so an
    edit can never silently miss)."""
    text = path.read_text("utf-8")
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times in {path}"
    path.write_text(text.replace(old, new), "utf-8")


@pytest.fixture
def project(tmp_path: Path) -> Path:
    """A temporary project directory with its own models/stimulus/crossing.bvm."""
    target = tmp_path / "models" / "stimulus"
    target.mkdir(parents=True)
    shutil.copy(REPO / "models" / "stimulus" / "crossing.bvm", target / "crossing.bvm")
    return tmp_path


@pytest.fixture
def in_repo(monkeypatch: pytest.MonkeyPatch) -> Path:
    """Run with the repository root as working directory (paths in messages are relative to it)."""
    monkeypatch.chdir(REPO)
    return REPO
