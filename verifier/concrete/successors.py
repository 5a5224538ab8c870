"""Carried states reached on sampled windows, by the batched engine: the guesses of the carried fixpoint.

:func:`verifier.smt.carried.reachable_carried` computes the reachable carried states (spec/SEMANTICS.md,
*Carried state*) as *guess, then prove*: this module explores breadth first from the start state over a
seeded sample of the input domain's windows and tick contexts, run many at once by
:mod:`verifier.concrete.batched`; z3 then proves that no window of the whole domain leads out of the states
found (or finds one that does, and the exploration goes on from it).  Every state found here is reached by
a window from a state found before, and each is confirmed by the interpreter
(:mod:`verifier.concrete.semantics`) on the window that reached it, so the guess never holds a state the
fixpoint lacks: the sample decides only how fast the proof closes, never what it proves.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import numpy.typing as npt

from verifier import model as m
from verifier.concrete.batched import batch_windows, compile_batch, final_potentials, inputs_of_codes, track_of_codes
from verifier.concrete.cone import neuron_cone
from verifier.concrete.semantics import CompiledCircuit, carried_state, run_circuit
from verifier.concrete.stimulus import TickContext, initial_potentials, sensor_inputs, tick_contexts, tick_reading
from verifier.records import record

__all__ = ["Explored", "explore_carried"]

SAMPLES_PER_STATE = 384
"""Windows (a track and a tick context each) run from every state the exploration reaches.  On the follower
(432 reachable states) 384 find them all and z3's proof is one query; 64 find 176 on their own and leave
158 queries."""
STICK = 0.5
"""The chance that a sampled track keeps the previous step's position: constant and slowly changing tracks
are drawn as often as scattered ones."""

CarriedState = tuple[int, ...]


@record
class Explored:
    """The states reached, each (but the start) with the state, track and context that reached it."""

    states: dict[CarriedState, tuple[CarriedState, tuple[tuple[str | None, int], ...], TickContext] | None]
    runs: int
    """Windows run."""


def explore_carried(compiled: CompiledCircuit, stimulus: m.Stimulus, starts: Iterable[CarriedState],
                    known: Iterable[CarriedState] = (), seed: int = 0, limit: int = 10**6, runs: int = 10**12) -> Explored:
    """Breadth first from ``starts`` (taken as reached) over :data:`SAMPLES_PER_STATE` sampled windows per
    state, skipping ``known`` states (reached before); stops after ``limit`` new states or once about ``runs``
    windows have been run (a budget: what is left unexplored, z3 finds)."""
    circuit = compiled.circuit
    carried = [n for n in circuit.neurons if n.carry is not None]
    part = neuron_cone(circuit, [n.id for n in carried])  # what the carried cells read: all the runs need
    index = {n.id: k for k, n in enumerate(part.neurons)}
    rows = np.array([index[n.id] for n in carried], dtype=np.int64)
    ceilings = np.array([int(n.carry or 0) for n in carried], dtype=np.int64)
    batch = compile_batch(part)
    rng = np.random.default_rng(seed)
    window = stimulus.window
    base = 1 + len(stimulus.sectors) * stimulus.max_intensity
    seen_contexts = tick_contexts(stimulus, circuit, True)
    contexts = seen_contexts + tick_contexts(stimulus, circuit, False)
    per_tick = [s for s in circuit.sensors if s.per_tick]
    readings = {s.id: np.array([tick_reading(s, c) for c in contexts], dtype=np.int64) for s in per_tick}
    seen_states: set[CarriedState] = set(known)
    found: dict[CarriedState, tuple[CarriedState, tuple[tuple[str | None, int], ...], TickContext] | None] = {}
    frontier: list[CarriedState] = []
    for start in starts:
        if start not in seen_states:
            seen_states.add(start)
            found[start] = None
            frontier.append(start)
    radix = np.cumprod(np.concatenate([[1], ceilings[:-1] + 1])).astype(np.int64)
    packed = float(np.prod((ceilings + 1).astype(float))) < 2.0**62
    chunk_states = max(1, batch_windows(batch, window) // SAMPLES_PER_STATE)  # states whose samples run together
    budget, runs = runs, 0
    while frontier and len(found) < limit and runs < budget:
        layer: list[CarriedState] = []
        for first in range(0, len(frontier), chunk_states):
            if runs >= budget:
                break
            chunk = frontier[first:first + chunk_states]
            codes, chosen = _sample(rng, len(chunk) * SAMPLES_PER_STATE, window, base, contexts,
                                    len(seen_contexts))
            owners = np.repeat(np.arange(len(chunk)), SAMPLES_PER_STATE)
            count = len(owners)
            inputs = inputs_of_codes(stimulus, circuit, codes)
            for name, values in readings.items():
                reading = np.zeros((count, window), dtype=np.int64)
                reading[:, 0] = values[chosen]
                inputs[name] = reading
            initial = np.zeros((len(part.neurons), count), dtype=np.int64)
            initial[rows, :] = np.array(chunk, dtype=np.int64).T[:, owners]
            final = final_potentials(batch, inputs, window, count, initial)
            after = np.minimum(final[rows, :], ceilings[:, None]).T
            runs += count
            if packed:  # one number per state: a 1-D unique, 20x faster than rows
                _, where = np.unique(after @ radix, return_index=True)
            else:
                _, where = np.unique(after, axis=0, return_index=True)
            for k in sorted(where.tolist()):
                state = tuple(int(v) for v in after[k])
                if state in seen_states:
                    continue
                source = chunk[int(owners[k])]
                track = track_of_codes(stimulus, codes[k])
                pick = contexts[int(chosen[k])]
                context = TickContext(pick.rate, pick.left, pick.right, source)
                _confirm(compiled, stimulus, track, context, state)
                seen_states.add(state)
                found[state] = (source, track, context)
                layer.append(state)
                if len(found) >= limit:
                    break
        frontier = layer
    return Explored(found, runs)


def _sample(rng: np.random.Generator, count: int, window: int, base: int, contexts: tuple[TickContext, ...],
            in_view: int) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """``count`` tracks (position codes, sticky) and, for each, the index of a context the domain allows with
    it: among ``contexts[:in_view]`` when the mate is in view at step 1, else among the rest."""
    codes = np.empty((count, window), dtype=np.int64)
    codes[:, 0] = rng.integers(0, base, count)
    for t in range(1, window):
        fresh = rng.integers(0, base, count)
        codes[:, t] = np.where(rng.random(count) < STICK, codes[:, t - 1], fresh)
    pick_in = rng.integers(0, in_view, count)
    pick_out = rng.integers(in_view, len(contexts), count)
    return codes, np.where(codes[:, 0] > 0, pick_in, pick_out)


def _confirm(compiled: CompiledCircuit, stimulus: m.Stimulus, track: Sequence[tuple[str | None, int]],
             context: TickContext, state: CarriedState) -> None:
    """The interpreter reaches ``state`` on the window too (the batched engine is a second implementation)."""
    circuit = compiled.circuit
    run = run_circuit(compiled, sensor_inputs(stimulus, circuit, track, context), stimulus.window,
                      initial_potentials(circuit, context))
    again = carried_state(compiled, run)
    if again != state:
        raise AssertionError(f"the batched engine carries {state} from {context} on {track}, the interpreter {again}")
