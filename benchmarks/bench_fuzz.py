"""Fuzzing speed: examples per second (median of ``--repeats`` runs), on the published spec or ``--spec``.

    python benchmarks/bench_fuzz.py [--repeats N] [--examples N] [--seed S] [--spec SPEC]

Two figures per property:

* ``fuzz run``: what ``bvverify fuzz spec/opportunist.spec --examples N --seed S`` does
  (stops at the first failure and shrinks): calls per second, examples + shrink calls;
* ``steady state``: N generated examples, each simulated and checked, never stopping at a
  failure (generation + closed-loop simulation + check, no shrinking).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from hypothesis import HealthCheck, Phase, Verbosity, given, seed, settings

from verifier.fuzz.properties import Context, check_motion, properties_of
from verifier.fuzz.runner import run_property
from verifier.fuzz.strategies import limits_for, property_motions
from verifier.lang.loader import load_spec
from verifier.sim.behaviour import default_body_path
from verifier.sim.mate import parse_mate
from verifier.sim.vehicle import load_body

SPEC = Path(__file__).resolve().parent.parent / "spec" / "opportunist.spec"


def steady(name: str, context: Context, examples: int, seed_value: int) -> float:
    limits = limits_for(context.body)
    strategy = property_motions(name, context.body, context.controller.stimulus, context.tick, limits,
                                context.contracts.get(name), context.vehicle)
    count = 0

    def body(text: str) -> None:
        nonlocal count
        count += 1
        check_motion(name, context, parse_mate(text, "<bench>"), key=text)

    test = settings(max_examples=examples, database=None, deadline=None, suppress_health_check=list(HealthCheck),
                    phases=[Phase.generate], verbosity=Verbosity.quiet)(seed(seed_value)(given(strategy)(body)))
    started = time.perf_counter()
    test()
    return count / (time.perf_counter() - started)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--examples", type=int, default=300)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--spec", default=str(SPEC), help="the spec to fuzz (default: the published one)")
    args = parser.parse_args()
    vehicle = load_spec(args.spec)
    body = load_body(default_body_path(vehicle))
    print(f"{Path(args.spec).name}: median of {args.repeats} runs, {args.examples} examples per property, seed {args.seed}")
    for name in properties_of(vehicle):
        runs, rates = [], []
        for _ in range(args.repeats):
            context = Context(vehicle, body)  # fresh controller: cold decision memo
            result = run_property(name, context, limits_for(body), args.examples, args.seed)
            runs.append((result.examples + result.shrink_calls) / result.seconds)
            rates.append(steady(name, Context(vehicle, body), args.examples, args.seed))
        print(f"  {name:<14} fuzz run {statistics.median(runs):7.0f} calls/s   "
              f"steady state {statistics.median(rates):7.0f} examples/s")


if __name__ == "__main__":
    main()
