"""Verdicts do not depend on the solver's random seed or on hash/dictionary order."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from verifier import checks
from verifier.loader import load_spec

ROOT = Path(__file__).resolve().parent.parent
SPECS = ["spec/opportunist.spec", "spec/opportunist_repaired.spec"]


@pytest.mark.parametrize("spec", SPECS)
def test_verdicts_do_not_depend_on_the_solver_seed(spec: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    vehicle = load_spec(spec)
    verdicts = []
    for seed in (0, 1, 12345):
        obligations = checks.check_circuit(vehicle, checks.SolverOptions(seed=seed))
        verdicts.append([(o.id, o.status) for o in obligations])
    assert verdicts[0] == verdicts[1] == verdicts[2]
    # 6 table + 6 action + 6 perception + determinism, realizability, coverage; + each situation
    assert len(verdicts[0]) == 21 + len(vehicle.situations)


def test_json_is_byte_identical_under_different_hash_seeds() -> None:
    outputs = []
    for hash_seed in ("0", "1", "4242"):
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        done = subprocess.run([sys.executable, "-m", "verifier", "check", SPECS[0], "--json"], cwd=ROOT, env=env,
                              capture_output=True, check=False)
        assert done.returncode == 1, done.stderr.decode()
        outputs.append(done.stdout)
    assert outputs[0] == outputs[1] == outputs[2]
