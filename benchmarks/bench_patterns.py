"""The ``intent`` and ``exhaustive`` proofs stay in the solver: timed on a stimulus model of 8 sectors,
4 proximity levels and a window of 8 steps ((1 + 8 * 4)^8, about 1.4 * 10^12 windows), with a synthetic
circuit (benchmarks/generate.py), beside the published spec and the import floor.

    .venv/bin/python benchmarks/bench_patterns.py [--runs 3] [--neurons 30]

The synthetic spec is generated with 2 levels (the loader's limit ``levels ** sectors <= 4096`` is for the
``perception`` obligation's class tracks, which this benchmark does not run) and its stimulus model is then
given 4 levels; two intents (rising -> back off; stays in the centre sector -> back off) and the exhaustive
claim are added.  Printed: per run the seconds of the two obligations, their verdicts, and the median.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import generate  # noqa: E402

from verifier import model as m  # noqa: E402
from verifier.obligations.solver import SolverOptions, check_circuit_smt  # noqa: E402
from verifier.lang.loader import load_spec  # noqa: E402


def _intent(name: str, steps: list[m.PatternStep], trend: m.Trend) -> m.Intent:
    return m.Intent(name, "", tuple(steps), trend, m.WheelAction.parse("(L-,R-)"), ())


def big_vehicle(neurons: int, directory: Path) -> m.Vehicle:
    spec = generate.generate(directory, generate.Shape(neurons=neurons, window=8, sectors=8, levels=2, seed=3))
    vehicle = load_spec(str(spec))
    assert vehicle.stimulus is not None
    stimulus = dataclasses.replace(vehicle.stimulus, max_intensity=4)
    centre = vehicle.stimulus.sectors[len(vehicle.stimulus.sectors) // 2]
    anything = [m.PatternStep("*", anything=True)] * 8
    stays = [m.PatternStep(f"{centre}|_", out_of_view=True, sectors=((centre, None),))] * 8
    intents = (_intent("approach", anything, m.Trend.RISING), _intent("centre", stays, m.Trend.ANY))
    return dataclasses.replace(vehicle, stimulus=stimulus, intents=intents, exhaustive=m.ExhaustiveClaim("all"))


def timed(vehicle: m.Vehicle) -> tuple[float, list[str]]:
    started = time.perf_counter()
    results = check_circuit_smt(vehicle, SolverOptions(timeout_s=60.0), frozenset({"intent", "exhaustive"}))
    return time.perf_counter() - started, [f"{o.id} {o.status.value}" for o in results]


def floor() -> float:
    started = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import z3, lark, networkx"], check=True)
    return time.perf_counter() - started


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--neurons", type=int, default=30)
    args = parser.parse_args()
    published = load_spec(str(ROOT / "spec" / "opportunist.spec"))
    with tempfile.TemporaryDirectory() as scratch:
        big = big_vehicle(args.neurons, Path(scratch))
        assert big.stimulus is not None
        windows = (1 + len(big.stimulus.sectors) * big.stimulus.max_intensity) ** big.stimulus.window
        print(f"synthetic: {args.neurons} neurons, {len(big.stimulus.sectors)} sectors, {big.stimulus.max_intensity} "
              f"levels, window {big.stimulus.window}: {windows:.2e} windows")
        rows = []
        for run in range(args.runs):
            floor_s = floor()
            small_s, small = timed(published)
            big_s, verdicts = timed(big)
            rows.append((floor_s, small_s, big_s))
            print(f"run {run + 1}: import floor {floor_s:.2f} s; published (10^4 windows) {small_s:.2f} s {small}; "
                  f"synthetic {big_s:.2f} s {verdicts}", flush=True)
    med = [statistics.median(r[k] for r in rows) for k in range(3)]
    print(f"median: floor {med[0]:.2f} s, published {med[1]:.2f} s, synthetic {med[2]:.2f} s "
          f"(target: synthetic under 10 s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
