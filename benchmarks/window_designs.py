"""How far a memoryless design gets with one reading per tick (issue 11): local search over window maps.

A design of the paper's family decides from its window alone.  ``tests/test_closed_loop_limits.py``
proves that, with the window read within one tick (``window_steps = substeps``, the committed body),
no window -> action map meets escape-faster on Fig. 5 and on a slow head-on approach together with
follow-slower on a slow retreat, and that reading one position per tick (``window_steps = ticks``:
the window is the last W ticks) removes that clash.  This benchmark asks the next question: with
``window_steps = ticks``, is there a map that meets the spec's contracts on *fuzzed* motions?

It searches maps from window *features* to the four actions by hill climbing (random single changes,
kept when the weighted count of violated contracts does not grow; follow-slower weighs 3, no-collision
2, escape-faster 1) on a training set -- N motions per contract drawn inside its assumptions the
fuzzer's way (``verifier.fuzz.strategies.contract_motions``, seed S), plus the written motions below
-- and then judges the best map on fresh motions of other seeds.  Two feature families:

* ``dwell``: the current reading (sector and level) or, out of view, the last one seen; the trend of the
  levels in the window (rising, falling, constant, mixed); how many trailing readings repeat the current
  one.  About 290 keys: a rich, hardly realizable family (an upper estimate for this perception).
* ``table1``: the current reading and whether the level fell since the window's maximum; out of view, the
  last reading seen and whether the levels rose.  Keys that Table 1's six scenarios and the approach
  intent fix (a mate that came nearer, or is near, gives (L-,R-); one lost at the left or right after a
  sweep that way gives that turn) are held; 13 keys are free.

The contracts are the committed ones (spec/opportunist_repaired.spec), judged by
``verifier.sim.contracts`` exactly as ``check`` and ``fuzz`` judge them.  The search is a heuristic: a
map it does not find may exist; the held-out figures are what a design of each family achieved.

    python benchmarks/window_designs.py [--family dwell|table1 ...] [--motions 100] [--iterations 1500]
                                        [--seed 7] [--holdout 1 2] [--holdout-motions 200]
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import random
import sys
import time
from collections.abc import Callable, Hashable
from pathlib import Path

from hypothesis import HealthCheck, given, seed, settings
from hypothesis.strategies import SearchStrategy

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from verifier.lang.loader import load_spec  # noqa: E402
from verifier.model import WheelAction  # noqa: E402
from verifier.results import Status  # noqa: E402
from verifier.sim.contracts import judge  # noqa: E402
from verifier.sim.mate import MatePath, load_mate, parse_mate  # noqa: E402
from verifier.sim.run import Decision, Trajectory, simulate_closed_loop  # noqa: E402
from verifier.sim.vehicle import load_body  # noqa: E402
from verifier.fuzz.strategies import contract_motions, limits_for, mate_motions  # noqa: E402
from verifier.concrete.stimulus import Position  # noqa: E402

VEHICLE = load_spec(ROOT / "spec" / "opportunist_repaired.spec")
CONTRACTS = {c.id: c for c in VEHICLE.contracts}
BODY = dataclasses.replace(load_body(ROOT / "models" / "vehicles" / "opportunist.vehicle"), window_steps="ticks")
BACK, FWD, LEFT, RIGHT = "(L-,R-)", "(L+,R+)", "(L-,R+)", "(L+,R-)"
ACTIONS = (BACK, FWD, LEFT, RIGHT)
TOWARD = {"C": FWD, "R": RIGHT, "L": LEFT}
WEIGHT = {"escape-faster": 1, "follow-slower": 3, "no-collision": 2}
Track = tuple[Position, ...]

WRITTEN = {  # the motions of issue 11's acceptance, and the figures
    "fig5": load_mate(ROOT / "models" / "mates" / "suspicious.mate"),
    "fig6": load_mate(ROOT / "models" / "mates" / "following.mate"),
    "fig7": load_mate(ROOT / "models" / "mates" / "wandering.mate"),
    "slow-retreat": parse_mate("start 0 0.8 90\nline 1.92 speed 0.12\npause 2\n", "slow-retreat"),
    "arc-retreat": parse_mate("start 0.1 0.7 80\narc 2.0 60 speed 0.15\npause 2\n", "arc-retreat"),
    "side-approach": parse_mate("start 0.6 1.2 200\nline 1.2 speed 0.15\npause 3\n", "side-approach"),
    "in-turn": parse_mate("start 0 0.9 90\nline 1.0 speed 0.15\nturn 180\nline 0.8 speed 0.2\nturn 180\n"
                          "line 1.5 speed 0.15\npause 2\n", "in-turn"),
}


def _levels(track: Track) -> list[int]:
    return [0 if sector is None else level for sector, level in track]


def _trend(track: Track) -> str:
    seen = [level for sector, level in track if sector is not None]
    up = any(b > a for a, b in zip(seen, seen[1:]))
    down = any(b < a for a, b in zip(seen, seen[1:]))
    return "mixed" if up and down else "rising" if up else "falling" if down else "constant" if seen else "none"


def dwell_key(track: Track) -> Hashable:
    seen = [p for p in track if p[0] is not None]
    if not seen:
        return ("blind",)
    dwell = next((k for k, p in enumerate(reversed(track)) if p != track[-1]), len(track))
    where = "in" if track[-1][0] is not None else "lost"
    return (where, seen[-1], _trend(track), dwell)


def table1_key(track: Track) -> Hashable:
    levels = _levels(track)
    seen = [p for p in track if p[0] is not None]
    if not seen:
        return ("blind",)
    if track[-1][0] is not None:
        return ("in", track[-1][0], levels[-1], max(levels[:-1]) > levels[-1])
    return ("lost", seen[-1][0], seen[-1][1], _trend(track) in ("rising", "mixed"))


def table1_fixed(key: Hashable) -> str | None:
    assert isinstance(key, tuple)
    if key[0] == "in":
        _, _, level, fell = key
        return BACK if level == 3 or (level == 2 and not fell) else None
    if key[0] == "lost":
        _, sector, level, rose = key
        if rose or level == 3:
            return BACK
        return {"L": LEFT, "R": RIGHT}.get(sector)
    return None


def _keys(family: str) -> list[Hashable]:
    keys: list[Hashable] = [("blind",)]
    for sector in "RCL":
        for level in (1, 2, 3):
            if family == "dwell":
                for trend in ("rising", "falling", "constant", "mixed"):
                    for dwell in range(1, 5):
                        keys += [("in", (sector, level), trend, dwell), ("lost", (sector, level), trend, dwell)]
            else:
                for flag in (False, True):
                    keys += [("in", sector, level, flag), ("lost", sector, level, flag)]
    return keys


def _start(key: Hashable) -> str:
    """The obvious design to start from: back off from a near or approaching mate, else go toward it."""
    assert isinstance(key, tuple)
    if key[0] == "blind":
        return BACK
    sector = key[1][0] if isinstance(key[1], tuple) else key[1]
    level = key[1][1] if isinstance(key[1], tuple) else key[2]
    rising = key[2] in ("rising", "mixed") if isinstance(key[2], str) else (key[0] == "lost" and key[3])
    return BACK if level == 3 or rising else TOWARD[str(sector)]


class MapController:
    """A design as a map ``feature(window) -> action`` (keys it never saw: (L-,R-)); records the keys used."""

    def __init__(self, feature: Callable[[Track], Hashable], table: dict[Hashable, str]):
        self.feature, self.table, self.used = feature, table, set[Hashable]()
        self.stimulus = VEHICLE.stimulus
        self.compiled = __import__("verifier.concrete.semantics", fromlist=["compile_circuit"]).compile_circuit(VEHICLE.circuit)

    def decide(self, track: Track) -> Decision:
        key = self.feature(track)
        self.used.add(key)
        action = self.table.get(key, BACK)
        return Decision((), action, (action,), WheelAction.parse(action))


@dataclasses.dataclass
class Item:
    name: str
    mate: MatePath
    contracts: tuple[str, ...]


def _texts(strategy: SearchStrategy[str], count: int, at: int) -> list[str]:
    drawn: list[str] = []

    @settings(max_examples=count, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @seed(at)
    @given(strategy)
    def collect(text: str) -> None:
        drawn.append(text)

    collect()
    return drawn


def motions(count: int, at: int, written: bool) -> list[Item]:
    limits = limits_for(BODY)
    items = []
    for cid, contract in CONTRACTS.items():
        strategy = (contract_motions(BODY, contract, limits) if contract.episode in ("approach", "retreat")
                    else mate_motions(BODY, limits))
        items += [Item(cid, parse_mate(text, "fuzzed"), (cid,)) for text in _texts(strategy, count, at)]
    if written:
        items += [Item(name, mate, tuple(CONTRACTS)) for name, mate in WRITTEN.items()]
    return items


def _run(controller: MapController, mate: MatePath) -> Trajectory:
    return simulate_closed_loop(VEHICLE, BODY, mate, max(mate.duration, 1.0), 1.0, controller=controller)  # type: ignore[arg-type]


def score(feature: Callable[[Track], Hashable], table: dict[Hashable, str],
          item: Item) -> tuple[int, set[Hashable], dict[str, Status]]:
    controller = MapController(feature, table)
    trajectory = _run(controller, item.mate)
    verdicts = {cid: judge(CONTRACTS[cid], trajectory, item.mate, BODY).status for cid in item.contracts}
    bad = sum(WEIGHT[cid] for cid, status in verdicts.items() if status is Status.VIOLATED)
    if item.name in ("fig6", "slow-retreat", "arc-retreat") and verdicts.get("follow-slower") is Status.UNKNOWN:
        bad += WEIGHT["follow-slower"]  # these must exercise following
    return bad, controller.used, verdicts


Scorer = Callable[[dict[Hashable, str], Item], tuple[int, set[Hashable], dict[str, Status]]]
"""A map and a motion -> (weighted violations, keys used, verdict per contract)."""


def hill_climb(scorer: Scorer, table: dict[Hashable, str], free: list[Hashable], items: list[Item],
               iterations: int, at: int) -> dict[Hashable, str]:
    """Random single changes of ``free`` keys that the runs use, each kept when the weighted violations over
    the motions it touches do not grow."""
    results = [scorer(table, item) for item in items]
    rnd = random.Random(at)
    for _ in range(iterations):
        used = set().union(*(r[1] for r in results))
        pool = [key for key in free if key in used] or free
        key = rnd.choice(pool)
        old = table[key]
        table[key] = rnd.choice([a for a in ACTIONS if a != old])
        touched = [k for k, r in enumerate(results) if key in r[1]]
        new = {k: scorer(table, items[k]) for k in touched}
        if sum(new[k][0] - results[k][0] for k in touched) <= 0:
            for k in touched:
                results[k] = new[k]
        else:
            table[key] = old
    return table


def tally(scorer: Scorer, table: dict[Hashable, str], items: list[Item]) -> str:
    """Per contract, violated / exercised of drawn motions; the written motions' violations."""
    failed: collections.Counter[str] = collections.Counter()
    exercised: collections.Counter[str] = collections.Counter()
    drawn: collections.Counter[str] = collections.Counter()
    written_failures = []
    for item in items:
        _, _, verdicts = scorer(table, item)
        if item.name in CONTRACTS:
            drawn[item.name] += 1
            status = verdicts[item.name]
            exercised[item.name] += status is not Status.UNKNOWN
            failed[item.name] += status is Status.VIOLATED
        else:
            written_failures += [f"{item.name}:{cid}" for cid, s in verdicts.items() if s is Status.VIOLATED]
    cells = [f"{cid} {failed[cid]}/{exercised[cid]} of {drawn[cid]}" for cid in CONTRACTS]
    return "; ".join(cells) + (f"; written motions violated: {', '.join(written_failures) or 'none'}")


def _scorer(family: str) -> Scorer:
    feature = dwell_key if family == "dwell" else table1_key
    return lambda table, item: score(feature, table, item)


def climb(family: str, items: list[Item], iterations: int, at: int) -> dict[Hashable, str]:
    keys = _keys(family)
    fixed = (lambda key: None) if family == "dwell" else table1_fixed
    table = {key: fixed(key) or _start(key) for key in keys}
    return hill_climb(_scorer(family), table, [key for key in keys if fixed(key) is None], items, iterations, at)


def figures(family: str, table: dict[Hashable, str], items: list[Item]) -> str:
    return tally(_scorer(family), table, items)


def arguments(description: str, argv: list[str] | None) -> argparse.Namespace:
    """The options of this benchmark and of radial_designs.py (training and held-out motions, the search)."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--family", action="append", choices=["dwell", "table1"])
    parser.add_argument("--motions", type=int, default=100, help="training motions per contract")
    parser.add_argument("--iterations", type=int, default=1500)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--holdout", type=int, nargs="*", default=[1, 2])
    parser.add_argument("--holdout-motions", type=int, default=200)
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = arguments(__doc__.split("\n\n")[0], argv)
    print(f"body: {BODY.file or BODY.name} with window_steps = ticks; contracts of spec/opportunist_repaired.spec; "
          f"cell = violated/exercised of drawn")
    training = motions(args.motions, args.seed, written=True)
    held = {at: motions(args.holdout_motions, at, written=False) for at in args.holdout}
    for family in args.family or ["table1", "dwell"]:
        started = time.perf_counter()
        table = climb(family, training, args.iterations, args.seed)
        print(f"{family}: {len(set(table))} keys, {args.iterations} steps on seed {args.seed} "
              f"({time.perf_counter() - started:.0f} s)")
        print(f"  training (seed {args.seed}): {figures(family, table, training)}")
        for at, items in held.items():
            print(f"  held out (seed {at}): {figures(family, table, items)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
