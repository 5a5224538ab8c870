"""Activity maxima (spec/SEMANTICS.md, *Activity bounds*) of both committed specs over runs of k windows:
max spikes per step, max rate, max total potential, each with its witness, and the solver time.

    .venv/bin/python benchmarks/bench_bounds.py [--windows 1,2] [--timeout 60]

Prints figures; no test times anything.  A range ``low..high`` means the solver limit was reached.
"""

from __future__ import annotations

import argparse
import time

from verifier.bounds import maximise
from verifier.loader import load_spec
from verifier.model import Quantity
from verifier.stimulus import situation_text

SPECS = ("spec/opportunist.spec", "spec/opportunist_repaired.spec")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--windows", default="1,2")
    parser.add_argument("--timeout", type=float, default=60.0)
    args = parser.parse_args()
    for spec in SPECS:
        vehicle = load_spec(spec)
        assert vehicle.stimulus is not None
        for k in (int(w) for w in args.windows.split(",")):
            steps = k * vehicle.stimulus.window
            for quantity in Quantity:
                started = time.perf_counter()
                found = maximise(vehicle, steps, (quantity,), timeout_s=args.timeout)[quantity]
                seconds = time.perf_counter() - started
                figure = str(found.low) if found.exact else f"{found.low}..{found.high} ({found.reason})"
                print(f"{spec}  {steps:>3} steps  {quantity.value:<16} {figure:<12} {found.reached.where():<14} "
                      f"{situation_text(found.witness)}  [{found.queries} queries, {seconds:.2f} s]")

if __name__ == "__main__":
    main()
