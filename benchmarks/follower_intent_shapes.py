"""How much of the follower's action a window and its range-rate reading decide: data for issue 26's question of
what an intent should range over for a design with memory.

    .venv/bin/python benchmarks/follower_intent_shapes.py [--wheels 9] [--carried 10] [--seed 1]

An ``intent`` names a window pattern and (since the range rate) a reading, and claims one action on every
reachable tick context.  The follower's action also depends on its wheel levels and its 21 carried cells.  For
every in-view window of the domain (10^4 tracks) and every reading (none and the five levels), this runs the
circuit and the logic, with the batched engine, on sampled contexts: ``--wheels`` wheel-level pairs (the nine
equal pairs -4..4 by default, the levels a straight run holds) times ``--carried`` reachable carried states
(drawn from the exact fixpoint), and counts the distinct actions.  A pair with two actions on the sample has two
on the domain, so each share printed is a lower bound on the share of (window, reading) pairs that no
one-action intent can claim, and beside it the same with the wheels, or the carried state, held fixed.
No test depends on it.
"""

from __future__ import annotations

import argparse
import random
import sys
import time
from pathlib import Path

import numpy as np
import z3

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from verifier import api  # noqa: E402
from verifier.concrete.batched import (compile_batch, domain_size, final_potentials, inputs_of_codes,  # noqa: E402
                                       select_mask, window_codes)
from verifier.concrete.semantics import compile_circuit  # noqa: E402
from verifier.concrete.stimulus import TickContext, tick_reading  # noqa: E402
from verifier.smt.carried import reachable_carried  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wheels", type=int, default=9, help="equal wheel-level pairs -4..4 (9) or that many drawn")
    parser.add_argument("--carried", type=int, default=10, help="reachable carried states drawn")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    began = time.perf_counter()
    vehicle = api.load(ROOT / "spec" / "opportunist_follower.spec")
    stimulus, circuit = vehicle.stimulus, vehicle.circuit
    assert stimulus is not None and stimulus.wheels is not None
    compiled = compile_circuit(circuit)
    states = reachable_carried(compiled, stimulus, z3.Context()).states
    rng = random.Random(args.seed)
    low, high = stimulus.wheels
    wheels = ([(level, level) for level in range(low, high + 1)] if args.wheels == high - low + 1 else
              [(rng.randint(low, high), rng.randint(low, high)) for _ in range(args.wheels)])
    carried = rng.sample(list(states), min(args.carried, len(states)))
    batch = compile_batch(circuit)
    total = domain_size(stimulus)
    codes = window_codes(stimulus, 0, total)
    in_view = codes[:, 0] > 0
    base = inputs_of_codes(stimulus, circuit, codes)
    index = {n.id: k for k, n in enumerate(circuit.neurons)}
    carried_rows = [index[n.id] for n in circuit.neurons if n.carry is not None]
    cases = vehicle.actuation.cases
    readings: list[str | None] = [None, *stimulus.rates]
    # actions[r][w, c, t]: the selected case's index (or -1: none or ambiguous) of track t under reading r,
    # wheels w, carried state c
    actions = {r: np.full((len(wheels), len(carried), total), -2, dtype=np.int64) for r in readings}
    for r in readings:
        for w, (left, right) in enumerate(wheels):
            for c, state in enumerate(carried):
                context = TickContext(r, left, right, state)
                inputs = dict(base)
                for sensor in circuit.sensors:
                    if sensor.per_tick:
                        reading = np.zeros((total, stimulus.window), dtype=np.int64)
                        reading[:, 0] = tick_reading(sensor, context)
                        inputs[sensor.id] = reading
                initial = np.zeros((len(circuit.neurons), total), dtype=np.int64)
                initial[carried_rows, :] = np.array(state, dtype=np.int64)[:, None]
                final = final_potentials(batch, inputs, stimulus.window, total, initial)
                values = {o: final[index[o]] >= circuit.readout for o in circuit.outputs}
                chosen = np.full(total, -1, dtype=np.int64)
                for k, case in enumerate(cases):
                    chosen[select_mask(vehicle.actuation, case, values, total)] = k
                actions[r][w, c] = chosen
    print(f"follower: {len(states)} reachable carried states; sampled {len(wheels)} wheel pairs x {len(carried)} "
          f"carried states per reading; {time.perf_counter() - began:.1f} s")
    print(f"{'reading':<17} {'pairs':>6} {'>1 action':>10} {'>1, wheels fixed':>17} {'>1, carried fixed':>18}")
    overall = [0, 0, 0, 0]
    for r in readings:
        tracks = in_view if r is not None else codes.max(axis=1) > 0  # a reading needs the mate at step 1
        a = actions[r][:, :, tracks]  # (wheels, carried, tracks)
        many = (a.max(axis=(0, 1)) != a.min(axis=(0, 1)))
        many_wheels_fixed = (a.max(axis=1) != a.min(axis=1)).any(axis=0)  # varies with carried at some wheel pair
        many_carried_fixed = (a.max(axis=0) != a.min(axis=0)).any(axis=0)  # varies with wheels at some state
        n = int(tracks.sum())
        row = [n, int(many.sum()), int(many_wheels_fixed.sum()), int(many_carried_fixed.sum())]
        overall = [x + y for x, y in zip(overall, row)]
        print(f"{r or 'none':<17} {n:>6} {row[1] / n:>10.1%} {row[2] / n:>17.1%} {row[3] / n:>18.1%}")
    n = overall[0]
    print(f"{'all':<17} {n:>6} {overall[1] / n:>10.1%} {overall[2] / n:>17.1%} {overall[3] / n:>18.1%}")
    sizes: dict[int, int] = {}
    sets: dict[tuple[str, ...], int] = {}
    names = [str(c.action) for c in cases]
    for r in readings:
        tracks = np.nonzero(in_view if r is not None else codes.max(axis=1) > 0)[0]
        flat = actions[r].reshape(-1, total)[:, tracks]
        for column in flat.T:
            found = tuple(sorted({names[k] if k >= 0 else "none" for k in column.tolist()}))
            sizes[len(found)] = sizes.get(len(found), 0) + 1
            if len(found) > 1:
                sets[found] = sets.get(found, 0) + 1
    print("actions per (window, reading) on the sample: " + ", ".join(f"{k}: {v}" for k, v in sorted(sizes.items())))
    for found, count in sorted(sets.items(), key=lambda item: -item[1])[:8]:
        print(f"  {count:>6}  {' | '.join(found)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
