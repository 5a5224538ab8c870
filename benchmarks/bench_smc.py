"""Statistical guarantees: the design's estimate beside the omniscient reference laws', on one distribution,
and the closed-loop throughput that decides where statistical model checking runs.

    nice -n 15 .venv/bin/python benchmarks/bench_smc.py [--spec SPEC] [--contract ID] [--laws gap,mpc]
        [--probability P] [--confidence C] [--samples N] [--seed S] [--horizon H]

The contract (default ``follow-slower`` of spec/opportunist_repaired.spec) is given the statistical
guarantee ``probability >= P confidence C samples N seed S`` (defaults 0.9, 0.95, 400, 1) unless the
spec already declares one (then the spec's numbers are used and the options ignored).  Each
controller -- the spec's design, then each law of benchmarks/reference_follower.py (``gap``, ``mpc``
by default: same body, same four actions, one tick of latency, the mate's true position and
velocity) -- is judged by ``verifier.fuzz.statistical.estimate_contract``, the code ``bvverify check``
runs for ``statistical/ID``: the same seeded stream of motions (the k-th draw is the same motion for
every controller), each run judged by ``verifier.sim.contracts.judge``, a run that does not exercise
the contract redrawn.  Which draws are redrawn depends on the controller (the episodes are cut by the
geometry of each run), so the counted runs are the same stream, not always the same motions; the
table says how many were redrawn for each.

Prints, per controller: k/n, the estimate, the one-sided Clopper-Pearson bounds, the verdict, the
draws and redraws, and closed-loop runs per second (wall clock; the design's controller memoises its
decisions per track, as in ``check``).  Throughput of the design's runs is what places the statistical
obligations in ``bvverify check`` (spec/README.md, *Statistical guarantees*).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from reference_follower import Reference, make_laws  # noqa: E402
from verifier.fuzz import smc  # noqa: E402
from verifier.fuzz.statistical import estimate_contract  # noqa: E402
from verifier.lang.loader import load_spec  # noqa: E402
from verifier.model import STATISTICAL_DEFAULTS, StatisticalClaim  # noqa: E402
from verifier.sim.behaviour import default_body_path  # noqa: E402
from verifier.sim.mate import MatePath  # noqa: E402
from verifier.sim.run import Controller  # noqa: E402
from verifier.sim.vehicle import load_body  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--spec", default=str(ROOT / "spec" / "opportunist_repaired.spec"))
    parser.add_argument("--contract", default="follow-slower")
    parser.add_argument("--laws", default="gap,mpc", help="reference laws beside the design (default gap,mpc)")
    parser.add_argument("--probability", type=float, default=0.9)
    parser.add_argument("--confidence", type=float, default=STATISTICAL_DEFAULTS["confidence"])
    parser.add_argument("--samples", type=int, default=STATISTICAL_DEFAULTS["samples"])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--horizon", type=int, default=3, help="mpc depth in ticks (default 3)")
    args = parser.parse_args()
    vehicle = load_spec(args.spec)
    contracts = {c.id: c for c in vehicle.contracts}
    if args.contract not in contracts:
        parser.error(f"no contract {args.contract!r} in {args.spec}; its contracts: {', '.join(contracts)}")
    contract = contracts[args.contract]
    if contract.statistical is None:
        claim = StatisticalClaim(args.probability, args.confidence, args.samples, args.seed)
        contract = dataclasses.replace(contract, statistical=claim)
        vehicle = dataclasses.replace(vehicle, contracts=tuple(contract if c.id == contract.id else c
                                                               for c in vehicle.contracts))
    assert contract.statistical is not None
    body = load_body(default_body_path(vehicle))
    laws = make_laws(args.horizon)
    chosen = [name for name in args.laws.split(",") if name]
    for name in chosen:
        if name not in laws:
            parser.error(f"unknown law {name!r}; laws: {', '.join(laws)}")
    base = Controller(vehicle)
    print(f"{Path(args.spec).name}, contract {contract.id}: {contract.statistical.text()} "
          f"(needs at least {smc.fewest_samples(contract.statistical.probability, contract.statistical.confidence)} "
          "runs, all successes, to prove)")
    print("| controller | k/n | estimate | lower | upper | verdict | draws | not exercised | beyond body | runs/s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    rows = [("design", None)] + [(name, laws[name]) for name in chosen]
    for name, law in rows:
        def controller_for(mate: MatePath, law: object = law) -> object:
            return base if law is None else Reference(law, mate, body, base)  # type: ignore[arg-type]
        started = time.perf_counter()
        result = estimate_contract(vehicle, body, contract, controller_for=controller_for)
        seconds = time.perf_counter() - started
        e = result.estimate
        print(f"| {name} | {e.successes}/{e.runs} | {e.share:.3f} | {e.lower:.4f} | {e.upper:.4f} | {e.verdict} | "
              f"{result.draws} | {result.not_exercised} | {result.beyond_body} | {result.draws / seconds:.0f} |",
              flush=True)


if __name__ == "__main__":
    main()
