"""Head-on proofs (spec/SEMANTICS.md, *Head-on closed loop*): ``prove_headon`` of each contract of the published
and the repaired spec over every head-on motion starting 1..2 m ahead at up to 0.3 m/s, at several horizons, with
k-induction up to depth 10 for the clearance.  Prints, per spec, contract and horizon, the verdict, its extent
(bounded / unbounded, with k), the process CPU seconds (z3 and Python; the machine is shared, so CPU seconds are
the figure to compare) and the wall seconds.

    .venv/bin/python benchmarks/bench_headon.py [--horizons 10 20 30 40 60] [--specs ...]

No test times anything.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from verifier import api
from verifier.sim.behaviour import default_body_path
from verifier.sim.headon import HeadOnClass, prove_headon
from verifier.sim.vehicle import load_body

ROOT = Path(__file__).resolve().parent.parent
SPECS = ("spec/opportunist.spec", "spec/opportunist_repaired.spec")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--horizons", type=int, nargs="+", default=[10, 20, 30, 40, 60])
    parser.add_argument("--specs", nargs="+", default=list(SPECS))
    parser.add_argument("--induction", type=int, default=10)
    args = parser.parse_args()
    print("| spec | contract | H | verdict | extent | CPU s | wall s |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for spec in args.specs:
        vehicle = api.load(ROOT / spec)
        body = load_body(default_body_path(vehicle))
        for horizon in args.horizons:
            total_cpu = total_wall = 0.0
            for contract in vehicle.contracts:
                cpu, wall = time.process_time(), time.perf_counter()
                result = prove_headon(vehicle, body, contract, HeadOnClass((1.0, 2.0), 0.3, horizon),
                                      min(args.induction, horizon - 1))
                cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
                total_cpu, total_wall = total_cpu + cpu, total_wall + wall
                extent = result.extent + (f" (k = {result.induction})" if result.induction else "")
                word = "beyond the body" if "beyond the body" in result.message else result.status.value
                print(f"| {Path(spec).name} | {contract.id} | {horizon} | {word} | {extent} | {cpu:.1f} | {wall:.1f} |",
                      flush=True)
            print(f"| {Path(spec).name} | all three | {horizon} | | | {total_cpu:.1f} | {total_wall:.1f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
