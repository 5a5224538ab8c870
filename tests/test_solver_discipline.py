"""Verdicts do not depend on the solver's random seed or on hash/dictionary order."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from verifier.obligations import solver
from verifier.lang.loader import load_spec

ROOT = Path(__file__).resolve().parent.parent
SPECS = ["spec/opportunist.spec", "spec/opportunist_repaired.spec"]
SOLVER = frozenset({"table", "action", "perception", "situation", "determinism", "realizability", "coverage"})


@pytest.mark.parametrize("spec", SPECS)
def test_verdicts_do_not_depend_on_the_solver_seed(spec: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    vehicle = load_spec(spec)
    verdicts = []
    for seed in (0, 1, 12345):
        obligations = solver.check_circuit_smt(vehicle, solver.SolverOptions(seed=seed))
        verdicts.append([(o.id, o.status) for o in obligations])
    assert verdicts[0] == verdicts[1] == verdicts[2]
    # 6 table + 6 action + 6 perception + determinism, realizability, coverage; + each situation and
    # intent, and exhaustive when claimed
    assert len(verdicts[0]) == 21 + len(vehicle.situations) + len(vehicle.intents) + (vehicle.exhaustive is not None) \
        + (len(vehicle.scenarios) if vehicle.robust is not None else 0)
    assert {"intent/approach", "exhaustive"} <= {oid for oid, _ in verdicts[0]}


def test_json_is_byte_identical_under_different_hash_seeds() -> None:
    outputs = []
    for hash_seed in ("0", "1", "4242"):
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        done = subprocess.run([sys.executable, "-m", "verifier", "check", SPECS[0], "--json"], cwd=ROOT, env=env,
                              capture_output=True, check=False)
        assert done.returncode == 1, done.stderr.decode()
        outputs.append(done.stdout)
    assert outputs[0] == outputs[1] == outputs[2]


def test_only_runs_the_queries_of_the_kinds_it_names(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    # --only table: the other solver checks are never called (each would raise here)
    from verifier.obligations import solver
    from verifier.obligations.runner import run_checks
    from verifier.lang.loader import load_spec

    def refuse(name: str):  # type: ignore[no-untyped-def]
        def run(*args, **kwargs):  # type: ignore[no-untyped-def]
            raise AssertionError(f"--only table ran {name}")
        return run

    for name in ("check_actions", "check_perception", "check_situations", "check_determinism",
                 "check_realizability", "check_coverage"):
        monkeypatch.setattr(solver, name, refuse(name))
    report = run_checks(load_spec(ROOT / "spec" / "opportunist.spec"), kinds=frozenset({"table"}))
    assert {o.kind for o in report.obligations} == {"table"} and len(report.obligations) == 6


@pytest.mark.parametrize("spec", ["spec/opportunist.spec", "spec/opportunist_repaired.spec"])
def test_counterexamples_do_not_depend_on_which_kinds_ran(spec: str) -> None:
    from verifier.obligations.runner import run_checks
    from verifier.lang.loader import load_spec
    from verifier.report.document import obligation_json

    vehicle = load_spec(ROOT / spec)
    full = [obligation_json(o) for o in run_checks(vehicle, kinds=SOLVER).obligations]
    alone = [obligation_json(o) for kind in sorted(SOLVER) for o in run_checks(vehicle, kinds=frozenset({kind})).obligations]
    key = (lambda o: o["id"])  # noqa: E731
    assert sorted(full, key=key) == sorted(alone, key=key)
    # canonical: the least failing window in the enumeration engine's order, which that engine finds by brute force
    for oid in ("determinism", *(f"situation/{q.id}" for q in vehicle.situations)):
        smt = next(o for o in full if o["id"] == oid)
        if smt["counterexample"] is None:
            continue
        kind = oid.split("/")[0]
        enumerated = next(obligation_json(o) for o in run_checks(vehicle, kinds=frozenset({kind}), engine="enumerate")
                          .obligations if o.id == oid)
        steps = (lambda o: [step.get("mate") for step in o["counterexample"]["steps"]])  # noqa: E731
        assert steps(smt) == steps(enumerated), oid


def test_the_checks_z3_parameters_are_restored_afterwards() -> None:
    import z3

    from verifier.obligations.runner import run_checks
    from verifier.lang.loader import load_spec
    from verifier.smt.steady import CHECK_PARAMS

    before = {name: z3.get_param(name) for name in CHECK_PARAMS}
    assert all(str(CHECK_PARAMS[name]) != value for name, value in before.items())  # the setting changes something
    run_checks(load_spec(Path(__file__).resolve().parent.parent / "spec" / "opportunist.spec"))
    assert {name: z3.get_param(name) for name in CHECK_PARAMS} == before  # synthesis after a check sees the default
