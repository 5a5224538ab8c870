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


def copy_repaired(directory: Path, circuit: Path | None = None) -> Path:
    """``models/`` and spec/opportunist_repaired.spec copied into ``directory`` (the circuit
    replaced by ``circuit`` when given); returns the copied spec."""
    shutil.copytree(REPO / "models", directory / "models")
    if circuit is not None:
        shutil.copy(circuit, directory / "models" / "opportunist_repaired" / "circuit.bvm")
    (directory / "spec").mkdir()
    spec = directory / "spec" / "opportunist_repaired.spec"
    shutil.copy(REPO / "spec" / "opportunist_repaired.spec", spec)
    return spec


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
