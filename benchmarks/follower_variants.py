"""The follower's escape-faster finds at 500 fuzz examples, and the design variants tried against them.

    .venv/bin/python benchmarks/follower_variants.py [--examples N] [--seeds 1,2,3]

``bvverify fuzz spec/opportunist_follower.spec --examples 500`` fails escape-faster once on each of seeds
1-3 (0.003-0.004 m/s): a mate starting near the 2 m range edge approaches slowly, the vehicle backs it out
of range and, lost, stops after 3 s; the mate comes on unseen and makes up the gap.  Each variant below
was compiled into the spec and fuzzed (the finds are in benchmarks/results/follower_escape/); this script
replays them in the Python reference (``compile_follower.CircuitDesign`` with the variant's parameters,
tick for tick the committed spec's closed loop when no parameter is given: tests/test_follower.py) on
the contracts' own distributions, the three figure motions, the six written motions and every saved
find, and prints per variant the failures of each contract.  Results: benchmarks/results/follower_spec.md.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

import compile_follower as cf  # noqa: E402
from follower_design import Reading  # noqa: E402
from test_follower import WRITTEN  # noqa: E402

from verifier import api  # noqa: E402
from verifier.fuzz.families import limits_for  # noqa: E402
from verifier.fuzz.sampling import sampled_motions  # noqa: E402
from verifier.model import WheelAction  # noqa: E402
from verifier.results import Status  # noqa: E402
from verifier.sim.contracts import ATTRIBUTABLE, beyond_the_body, judge  # noqa: E402
from verifier.sim.mate import MatePath, load_mate, parse_mate  # noqa: E402
from verifier.sim.run import Controller, Decision, FleeWitness, Trajectory, simulate_closed_loop  # noqa: E402
from verifier.sim.vehicle import load_body  # noqa: E402

VARIANTS = {
    "committed": {},
    "creep-unbounded": {"L_HOLD": 12, "L_MAX": 10**6, "CREEP": 1},  # lost while backing: creep back forever
    "creep-7s": {"L_HOLD": 12, "L_MAX": 28, "CREEP": 1},  # 3 s at speed, then creep up to 7 s, then rest
}
"""Parameters of ``follower_design.Design``: L_HOLD ticks at the backing speed, creeping at level -1 up to
L_MAX ticks; CREEP=1 also keeps case 10a (far, no rate: (L+,R+)) from slowing a creeping escape."""
FINDS = ROOT / "benchmarks" / "results" / "follower_escape"


class Reference(Controller):
    """The Python reference as the closed loop's controller (its memory is its own, not the circuit's)."""

    def __init__(self, vehicle, design: cf.CircuitDesign):
        super().__init__(vehicle)
        self.design = design
        self.contextual = True
        self.cache = {}

    def decide(self, track, context=None) -> Decision:
        assert context is not None and self.stimulus.rates
        rate = None if context.rate is None else self.stimulus.rates.index(context.rate)
        action = self.design.decide(Reading(track, rate, context.left, context.right))
        return Decision((), action, (action,), WheelAction(action[2], action[5]), context.carried)


def failures(vehicle, body, params: dict, mates: list[MatePath]) -> dict[str, list[str]]:
    """Per contract, the motions on which it fails (beyond the body excepted), and how."""
    flee = FleeWitness(Controller(vehicle))
    out: dict[str, list[str]] = {c.id: [] for c in vehicle.contracts}
    exercised = dict.fromkeys(out, 0)

    def run(controller, mate) -> Trajectory:
        return simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick, controller=controller)

    for mate in mates:
        trajectory = run(Reference(vehicle, cf.CircuitDesign(**params)), mate)
        for contract in vehicle.contracts:
            verdict = judge(contract, trajectory, mate, body)
            if verdict.status is Status.UNKNOWN:
                continue
            exercised[contract.id] += 1
            if verdict.status is Status.PROVED:
                continue
            if set(verdict.broken) <= ATTRIBUTABLE and beyond_the_body(verdict, judge(contract, run(flee, mate),
                                                                                       mate, body)):
                continue
            out[contract.id].append(f"{mate.name}: {verdict.message.split(': ', 2)[-1]}")
    return {cid: [f"exercised {exercised[cid]}"] + found for cid, found in out.items()}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--examples", type=int, default=200, help="motions per contract and seed")
    parser.add_argument("--seeds", default="1,2,3")
    args = parser.parse_args()
    vehicle = api.load(ROOT / "spec" / "opportunist_follower.spec")
    body = load_body(ROOT / "models" / "vehicles" / "follower.vehicle")
    limits = limits_for(body)
    sampled: list[MatePath] = []
    for seed in (int(s) for s in args.seeds.split(",") if s):
        for contract in vehicle.contracts:
            stream = sampled_motions(body, contract, limits, seed=seed)
            sampled += [parse_mate(next(stream), f"{contract.id}#s{seed}.{k}") for k in range(args.examples)]
    figures = [load_mate(ROOT / "models" / "mates" / f"{n}.mate") for n in ("suspicious", "following", "wandering")]
    written = [parse_mate(text, name) for name, text in WRITTEN.items()]
    finds = [load_mate(path) for path in sorted(FINDS.glob("*.mate"))]
    for name, params in VARIANTS.items():
        started = time.perf_counter()
        print(f"== {name} {params or '(the committed spec)'}")
        for label, mates in (("sampled", sampled), ("figures", figures), ("written", written), ("finds", finds)):
            for cid, found in failures(vehicle, body, params, mates).items():
                print(f"  {label:<8} {cid:<14} {found[0]:<14} failed {len(found) - 1}")
                for line in found[1:4] if label != "sampled" else ():
                    print(f"      {line[:140]}")
        print(f"  ({time.perf_counter() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
