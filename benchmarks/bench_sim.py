"""Closed-loop simulation speed: control ticks per second, one run and a batch, and what limits it.

    python benchmarks/bench_sim.py [--repeats N] [--batch N]

Prints the median of ``--repeats`` timings of:

* one run: spec/opportunist.spec against models/mates/wandering.mate looped for 600 s
  at dt 0.05 s (12 000 ticks), cold (fresh controller: every distinct track goes
  through sensor_inputs -> simulate -> output_values -> select) and warm (the
  controller's track -> decision memo already filled);
* a batch of ``--batch`` independent runs (the mate's start shifted per run, 60 s each at
  dt 0.05 s), sharing one controller as a batch would;

the uncached decision rate (what a tick costs when its track is new), then a short
cProfile of the cold single run (top functions by own time).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import math
import pstats
import statistics
import time
from pathlib import Path

from verifier.lang.loader import load_spec
from verifier.sim.mate import parse_mate
from verifier.sim.run import Controller, simulate_closed_loop
from verifier.sim.vehicle import load_body

ROOT = Path(__file__).resolve().parents[1]


def wandering(dx: float = 0.0, dy: float = 0.0, laps: int = 1) -> str:
    arcs = "arc 1.2 100 speed 0.15 phase wander\narc 1.4 80 speed 0.15 phase wander\n" \
           "arc 1.1 110 speed 0.15 phase wander\narc 1.3 70 speed 0.15 phase wander\n"
    return f"start {1.2 + dx!r} {dy!r} 90\n" + arcs * laps


def main() -> None:
    options = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    options.add_argument("--repeats", type=int, default=5)
    options.add_argument("--batch", type=int, default=100)
    args = options.parse_args()

    vehicle = load_spec(ROOT / "spec" / "opportunist.spec")
    body = load_body(ROOT / "models" / "vehicles" / "opportunist.vehicle")
    dt = 0.05
    long_mate = parse_mate(wandering(laps=12), "wandering-x12.mate")
    duration = 600.0
    ticks = math.ceil(duration / dt - 1e-9)

    def one(controller: Controller | None) -> float:
        start = time.perf_counter()
        simulate_closed_loop(vehicle, body, long_mate, duration, dt, controller=controller)
        return time.perf_counter() - start

    cold = statistics.median(one(None) for _ in range(args.repeats))
    shared = Controller(vehicle)
    one(shared)
    warm = statistics.median(one(shared) for _ in range(args.repeats))
    print(f"one run, {ticks} ticks (dt {dt:g} s, {duration:g} s simulated), median of {args.repeats}:")
    print(f"  cold controller: {ticks / cold:12,.0f} ticks/s  ({cold * 1e3:.1f} ms)")
    print(f"  warm controller: {ticks / warm:12,.0f} ticks/s  ({warm * 1e3:.1f} ms); "
          f"{len(shared.cache)} distinct tracks memoised")

    mates = [parse_mate(wandering(0.05 * math.cos(k), 0.05 * math.sin(k)), f"w{k}.mate") for k in range(args.batch)]
    batch_ticks = args.batch * math.ceil(60.0 / dt - 1e-9)

    def batch() -> float:
        controller = Controller(vehicle)
        start = time.perf_counter()
        for mate in mates:
            simulate_closed_loop(vehicle, body, mate, 60.0, dt, controller=controller)
        return time.perf_counter() - start

    batch_time = statistics.median(batch() for _ in range(args.repeats))
    print(f"batch of {args.batch} independent runs, {batch_ticks} ticks, one shared controller, "
          f"median of {args.repeats}:")
    print(f"  {batch_ticks / batch_time:12,.0f} ticks/s  ({batch_time:.2f} s)")

    # The cold path: a track not seen before goes through the circuit.  Every track of the
    # input domain, each once, on a fresh controller (no memo hits).
    import itertools

    stimulus = vehicle.stimulus
    assert stimulus is not None
    positions = [(None, 0)] + [(s, level) for s in stimulus.sectors for level in range(1, stimulus.max_intensity + 1)]
    tracks = list(itertools.product(positions, repeat=stimulus.window))

    def decisions() -> float:
        controller = Controller(vehicle)
        start = time.perf_counter()
        for track in tracks:
            controller.decide(track)
        return time.perf_counter() - start

    decide_time = statistics.median(decisions() for _ in range(args.repeats))
    print(f"uncached decisions (sensor_inputs -> simulate -> output_values -> select), all {len(tracks)} "
          f"tracks of the input domain:")
    print(f"  {len(tracks) / decide_time:12,.0f} decisions/s  ({decide_time * 1e3:.0f} ms); an upper bound on the "
          f"memo's cost per run")

    profile = cProfile.Profile()
    profile.enable()
    simulate_closed_loop(vehicle, body, long_mate, duration, dt)
    profile.disable()
    text = io.StringIO()
    pstats.Stats(profile, stream=text).sort_stats("tottime").print_stats(8)
    print("profile of one cold run (top 8 by own time):")
    for line in text.getvalue().splitlines():
        if line.strip() and ("{" in line or ".py" in line or "ncalls" in line):
            print("  " + line.strip())


if __name__ == "__main__":
    main()
