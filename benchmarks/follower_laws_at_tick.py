"""The omniscient laws of reference_follower.py at the follower's 0.25 s tick, on the follower body, judged with
the published contracts' tick counts read as ticks and as seconds (``follower_design.scaled``).

    nice -n 5 .venv/bin/python benchmarks/follower_laws_at_tick.py gap|mpc [N]

A quick port (the module's DT set to 0.25): the laws were designed and tuned at 1 s, so their failures here
bound nothing; see benchmarks/results/follower_spec.md, "Assumptions".
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT))

import follower_design as fd  # noqa: E402
import reference_follower as rf  # noqa: E402

from verifier.sim.vehicle import load_body  # noqa: E402


def main() -> None:
    law_name = sys.argv[1]
    examples = int(sys.argv[2]) if len(sys.argv) > 2 else 100
    rf.DT = 0.25
    body = load_body(ROOT / "models" / "vehicles" / "follower.vehicle")
    bench = rf.Bench(examples, 1, "published")
    published = list(bench.vehicle.contracts)
    for reading in ("ticks", "seconds"):
        contracts = published if reading == "ticks" else [fd.scaled(c, 0.25) for c in published]
        judged = rf.Bench(examples, 1, "published")
        judged.vehicle = dataclasses.replace(judged.vehicle, contracts=tuple(contracts))
        # the same motions for both readings: drawn per published contract, with the published body
        motions = {new.id: bench.motions(old, bench.published) for old, new in zip(published, contracts)}
        judged.motions = lambda contract, _body, motions=motions: motions[contract.id]  # type: ignore[method-assign]
        started = time.perf_counter()
        cells, failures, total = judged.evaluate(body, rf.make_laws(3)[law_name])
        bad = len({f.mate.name for f in failures})
        print(law_name, reading, [rf.cell_text(cells[c.id]) for c in contracts], f"{bad}/{total}",
              f"{time.perf_counter() - started:.0f} s", flush=True)


if __name__ == "__main__":
    main()
