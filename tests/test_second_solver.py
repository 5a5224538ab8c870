"""Verdict-only queries over a domain beyond enumeration go to yices first (verifier/obligations/solver.py,
``_Session.second_solver``): same verdicts as z3 alone, the message names the solver that decided, and
the Opportunist checks (10^4 windows) never start a process."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from verifier.obligations import solver
from verifier.concrete import batched as en
from verifier import model as m
from verifier.lang.loader import load_spec
from verifier.results import Status
from verifier.smt import smtlib

ROOT = Path(__file__).resolve().parent.parent


def _long_and_unreachable() -> m.Vehicle:
    """The published Opportunist read over a window of 7 steps (10^7 windows, beyond enumeration), with
    the backing-off case made contradictory (A and not A): (L-,R-) is then selected by no output state,
    and no output is silent, so only a solver over the whole domain shows it unreachable."""
    vehicle = load_spec(ROOT / "spec" / "opportunist.spec")
    assert vehicle.stimulus is not None
    never = m.BinOp("and", m.Ref("A"), m.Not(m.Ref("A")))
    cases = tuple(replace(c, guard=never) if str(c.action) == "(L-,R-)" else c for c in vehicle.actuation.cases)
    return replace(vehicle, stimulus=replace(vehicle.stimulus, window=7),
                   actuation=replace(vehicle.actuation, cases=cases))


def test_the_threshold_is_the_enumeration_limit() -> None:
    assert solver.SECOND_SOLVER_FROM == en.MAX_WINDOWS


def test_small_domains_never_ask_it(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse() -> None:
        raise AssertionError("the second solver was looked up for a domain of 10^4 windows")
    monkeypatch.setattr(smtlib, "find_solver", refuse)
    vehicle = load_spec(ROOT / "spec" / "opportunist.spec")
    session = solver._Session(vehicle, solver.SolverOptions())
    assert session.second_solver() is None
    assert solver.check_realizability(vehicle, session=session).status is Status.VIOLATED


def test_same_verdict_with_and_without_it(monkeypatch: pytest.MonkeyPatch) -> None:
    vehicle = _long_and_unreachable()
    installed = smtlib.find_solver()
    with_it = solver.check_realizability(vehicle)
    monkeypatch.setattr(smtlib, "find_solver", lambda: None)
    without = solver.check_realizability(vehicle)
    assert with_it.status is without.status is Status.VIOLATED
    unreachable = [u.action for u in with_it.counterexample.unreachable]  # type: ignore[union-attr]
    assert "(L-,R-)" in unreachable
    assert unreachable == [u.action for u in without.counterexample.unreachable]  # type: ignore[union-attr]
    assert "decided by" not in without.message
    if installed is None:
        pytest.skip("yices is not installed: only z3's half of the comparison ran")
    assert f"decided by {installed.label}" in with_it.message
