"""Random closed-loop runs of a planar class, for the soundness test of the planar abstraction
(tests/test_planar.py) and its on-demand 10^4-run version (benchmarks/bench_planar.py).

A run's mate starts anywhere in the class's start region and then follows random pieces -- straight lines,
arcs, turns on the spot and pauses, at speeds up to the class's -- some of them aimed at the vehicle, so that
runs come close and collide as well as wander off."""

from __future__ import annotations

import math
import random

from verifier.sim.contracts import samples
from verifier.sim.mate import parse_mate
from verifier.sim.planar import Abstraction, unsound_steps
from verifier.sim.run import simulate_closed_loop


def random_mate(rng: random.Random, abstraction: Abstraction, seconds: float) -> str:
    """A ``.mate`` text of the class, ``seconds`` long."""
    klass, body = abstraction.klass, abstraction.body
    x0, y0, h0 = body.start
    rho = rng.uniform(*klass.start)
    phi = h0 + rng.uniform(-klass.bearing, klass.bearing)
    x, y = x0 + rho * math.cos(phi), y0 + rho * math.sin(phi)
    toward = math.degrees(math.atan2(y0 - y, x0 - x))
    heading = toward + rng.uniform(-60, 60) if rng.random() < 0.6 else rng.uniform(-180, 180)
    lines = [f"start {x:.6f} {y:.6f} {heading:.4f}"]
    left = seconds
    while left > 1e-6:
        span = min(left, rng.choice([0.25, 0.5, 1.0, rng.uniform(0.1, 3.0)]))
        speed = klass.speed * rng.choice([1.0, 1.0, rng.random()])
        kind = rng.random()
        if kind < 0.15 or speed < 1e-3:
            lines.append(f"pause {span:.6f}")
        elif kind < 0.55:
            if rng.random() < 0.5:
                lines.append(f"turn {rng.uniform(-180, 180):.4f}")
            lines.append(f"line {speed * span:.6f} speed {speed:.6f}")
        else:
            radius = rng.uniform(0.2, 3.0)
            angle = math.degrees(speed * span / radius) * rng.choice([-1, 1])
            lines.append(f"arc {radius:.6f} {angle:.6f} speed {speed:.6f}")
        left -= span
    return "\n".join(lines) + "\n"


def check_runs(abstraction: Abstraction, runs: int, seed: int, seconds: float = 12.0) -> tuple[int, int, list[str]]:
    """``runs`` random runs, each checked to be a path of the abstraction: (runs that came within the clearance,
    ticks checked, the problems found)."""
    rng = random.Random(seed)
    collided = ticks = 0
    problems: list[str] = []
    for k in range(runs):
        text = random_mate(rng, abstraction, seconds)
        mate = parse_mate(text, f"run{k}")
        trajectory = simulate_closed_loop(abstraction.vehicle, abstraction.body, mate, seconds, abstraction.dt,
                                          controller=abstraction.controller)
        run_samples = samples(trajectory, mate, abstraction.body.axle_length)
        if min(s.distance for s in run_samples) <= abstraction.clearance:
            collided += 1
        ticks += len(trajectory.ticks)
        problems += [f"run {k} ({text!r}): {p}" for p in unsound_steps(abstraction, trajectory, run_samples)]
    return collided, ticks, problems
