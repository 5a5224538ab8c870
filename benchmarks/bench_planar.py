"""The planar abstraction (spec/SEMANTICS.md, *Planar abstraction*): ``prove_planar`` of no-collision on the published
and the repaired spec over every planar motion starting 0.4..2 m away anywhere around at up to 0.3 m/s, and over
slow mates (0.05 .. 0.3 m/s) starting in the field of view; then the soundness check on 10^4 random closed-loop
runs per design on the coarse grid (and --fine-runs on the fine one).  Prints verdicts, grid sizes, reachable
states, process CPU and wall seconds.  A spec whose circuit reads the tick context (the follower) gets the seeded
adversarial search instead (column *searched*: the motions it simulated) and no soundness check.

    .venv/bin/python benchmarks/bench_planar.py [--runs 10000] [--fine-runs 1000] [--skip-soundness]
                                                [--specs SPEC ...]

No test times anything.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from planar_runs import check_runs  # noqa: E402

from verifier import api  # noqa: E402
from verifier.concrete.stimulus import reads_context  # noqa: E402
from verifier.sim.behaviour import default_body_path  # noqa: E402
from verifier.sim.planar import GRIDS, PlanarClass, abstract  # noqa: E402
from verifier.sim.planar_paths import prove_planar  # noqa: E402
from verifier.sim.vehicle import load_body  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SPECS = ("spec/opportunist.spec", "spec/opportunist_repaired.spec")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10_000)
    parser.add_argument("--fine-runs", type=int, default=1_000)
    parser.add_argument("--skip-soundness", action="store_true")
    parser.add_argument("--specs", nargs="+", default=list(SPECS))
    args = parser.parse_args()
    classes = [("anywhere around, 0.3 m/s", PlanarClass((0.4, 2.0), math.pi, 0.3))] + [
        (f"in view, {v:g} m/s", PlanarClass((0.4, 2.0), math.radians(45), v)) for v in (0.05, 0.1, 0.2, 0.3)]
    print("| spec | class | verdict | cells | reachable states | spurious | searched | CPU s | wall s |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for spec in args.specs:
        vehicle = api.load(ROOT / spec)
        body = load_body(default_body_path(vehicle))
        contract = next(c for c in vehicle.contracts if c.id == "no-collision")
        for name, klass in classes:
            cpu, wall = time.process_time(), time.perf_counter()
            result = prove_planar(vehicle, body, contract, klass)
            cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
            print(f"| {Path(spec).name} | {name} | {result.status.value} | {result.cells} | {result.states} | "
                  f"{result.spurious} | {result.searched} | {cpu:.1f} | {wall:.1f} |", flush=True)
    if args.skip_soundness:
        return 0
    print()
    print("| spec | grid | runs | ticks | runs within the clearance | not a path of the abstraction | CPU s |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    failed = False
    for spec in args.specs:
        vehicle = api.load(ROOT / spec)
        body = load_body(default_body_path(vehicle))
        if reads_context(vehicle.circuit):
            continue  # not abstracted: nothing to hold runs to
        for label, grid, runs in (("coarse", GRIDS[0], args.runs), ("fine", GRIDS[1], args.fine_runs)):
            abstraction = abstract(vehicle, body, classes[0][1], 0.2, grid)
            cpu = time.process_time()
            collided, ticks, problems = check_runs(abstraction, runs, seed=2028)
            print(f"| {Path(spec).name} | {label} | {runs} | {ticks} | {collided} | {len(problems)} | "
                  f"{time.process_time() - cpu:.1f} |", flush=True)
            for problem in problems[:3]:
                print(f"    {problem}")
            failed = failed or bool(problems)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
