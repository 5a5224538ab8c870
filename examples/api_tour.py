"""A notebook-style tour of bvverify's Python API (``verifier.api``); each ``# %%`` is a cell.

Run it from anywhere:  python examples/api_tour.py   (tests/test_api.py runs it too)
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from verifier.counterexamples import WrongAction
from verifier import api
from verifier.results import Status

ROOT = Path(__file__).resolve().parent.parent

# %% Load the published Opportunist and check every obligation.
vehicle = api.load(ROOT / "spec" / "opportunist.spec")
report = api.check(vehicle)
print(f"{vehicle.name}: {report.count(Status.PROVED)} proved, {report.count(Status.HOLDS)} held on simulated motions, "
      f"{report.count(Status.VIOLATED)} violated, {report.count(Status.UNKNOWN)} unknown "
      f"(bvverify check would exit {report.exit_code})")

# %% What does not hold: each obligation is a value with a status, a message and a counterexample.
for obligation in report.failing():
    print(f"  {obligation.status.value:<8} {obligation.id}: {obligation.message[:90]}")

# %% A counterexample is a typed value (verifier.counterexamples); to_json() is what check --json prints.
rld = report.get("action/RLD")
assert isinstance(rld.counterexample, WrongAction)
run = rld.counterexample.run  # the window replayed by the interpreter, step by step
for step in run.steps:
    spiking = ", ".join(step.spikes) or "none"
    print(f"  t={step.t} mate={step.where or 'out of view'} spikes: {spiking}")
print(f"  outputs {run.outputs} -> guards holding {list(run.guards_holding)}; intended {rld.counterexample.intended}")
assert rld.counterexample.to_json()["intended"] == rld.counterexample.intended

# %% The provenance says what the verdicts were computed from.
provenance = report.results.provenance
assert provenance is not None
print(f"bvverify {provenance.tool_version}, z3 {provenance.z3_version}, spec sha256 {provenance.spec.sha256[:16]}...")

# %% Simulate the closed loop against the paper's Fig. 5 motion.
run = api.simulate(vehicle, ROOT / "models" / "mates" / "suspicious.mate")
print(f"{len(run.trajectory.ticks)} ticks; closest approach {run.metrics['min_distance']:.2f} m")
for claim in run.claims:
    print(f"  {claim.status.value:<8} {claim.id}")

# %% Start a project of your own: bvverify init, then check it (here in a temporary directory).
with tempfile.TemporaryDirectory() as scratch:
    from verifier.cli import main

    here = os.getcwd()
    os.chdir(scratch)
    try:
        assert main(["init", "Demo"]) == 0
        demo = api.check("Demo/demo.spec")
    finally:
        os.chdir(here)
    print(f"Demo: exit code {demo.exit_code}, {len(demo.obligations)} obligations, all proved: {demo.exit_code == 0}")
