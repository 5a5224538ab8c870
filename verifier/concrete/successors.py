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

__all__ = ["CarriedExplorer"]

SAMPLES_PER_STATE = 384
"""Windows (a track and a tick context each) run from every state the exploration reaches.  On the follower
(432 reachable states) 384 find them all and z3's proof is one query; 64 find 176 on their own and leave
158 queries."""
STICK = 0.5
"""The chance that a sampled track keeps the previous step's position: constant and slowly changing tracks
are drawn as often as scattered ones."""

CarriedState = tuple[int, ...]


class CarriedExplorer:
    """Breadth-first exploration of one circuit's carried states over sampled windows, its set-up (the neurons
    the carried cells read, the batched circuit, the contexts and their readings) made once for every call of
    :meth:`explore`, and the states reached kept across them (:attr:`seen`)."""

    def __init__(self, compiled: CompiledCircuit, stimulus: m.Stimulus, seed: int = 0, budget: int = 10**12):
        """``budget``: about how many windows every call together may run (what is left unexplored, z3 finds)."""
        circuit = compiled.circuit
        self.compiled, self.stimulus, self.budget = compiled, stimulus, budget
        carried = [n for n in circuit.neurons if n.carry is not None]
        part = neuron_cone(circuit, [n.id for n in carried])  # what the carried cells read: all the runs need
        index = {n.id: k for k, n in enumerate(part.neurons)}
        self.neurons = len(part.neurons)
        self.rows = np.array([index[n.id] for n in carried], dtype=np.int64)
        self.ceilings = np.array([int(n.carry or 0) for n in carried], dtype=np.int64)
        self.batch = compile_batch(part)
        self.rng = np.random.default_rng(seed)
        self.base = 1 + len(stimulus.sectors) * stimulus.max_intensity
        seen_contexts = tick_contexts(stimulus, circuit, True)
        self.in_view = len(seen_contexts)
        self.contexts = seen_contexts + tick_contexts(stimulus, circuit, False)
        self.readings = {s.id: np.array([tick_reading(s, c) for c in self.contexts], dtype=np.int64)
                         for s in circuit.sensors if s.per_tick}
        self.radix = np.cumprod(np.concatenate([[1], self.ceilings[:-1] + 1])).astype(np.int64)
        self.packed = float(np.prod((self.ceilings + 1).astype(float))) < 2.0**62
        self.chunk = max(1, batch_windows(self.batch, stimulus.window) // SAMPLES_PER_STATE)
        """States whose samples run together."""
        self.seen: set[CarriedState] = set()
        self.runs = 0
        """Windows run so far."""

    def explore(self, starts: Iterable[CarriedState], limit: int = 10**6) -> list[CarriedState]:
        """The states not seen before among ``starts`` (taken as reached) and those reached from them, breadth
        first over :data:`SAMPLES_PER_STATE` sampled windows per state, in the order found; it stops after
        ``limit`` of them or when the budget is spent."""
        found = [start for start in dict.fromkeys(starts) if start not in self.seen]
        self.seen.update(found)
        frontier = list(found)
        while frontier and len(found) < limit and self.runs < self.budget:
            layer: list[CarriedState] = []
            for first in range(0, len(frontier), self.chunk):
                if self.runs >= self.budget or len(found) >= limit:
                    break
                for state in self._step(frontier[first:first + self.chunk]):
                    self.seen.add(state)
                    found.append(state)
                    layer.append(state)
                    if len(found) >= limit:
                        break
            frontier = layer
        return found

    def _step(self, chunk: list[CarriedState]) -> list[CarriedState]:
        """The states not seen before that the sampled windows of ``chunk``'s states reach, each confirmed."""
        stimulus, window = self.stimulus, self.stimulus.window
        circuit = self.compiled.circuit
        codes, chosen = _sample(self.rng, len(chunk) * SAMPLES_PER_STATE, window, self.base, self.contexts,
                                self.in_view)
        owners = np.repeat(np.arange(len(chunk)), SAMPLES_PER_STATE)
        count = len(owners)
        inputs = inputs_of_codes(stimulus, circuit, codes)
        for name, values in self.readings.items():
            reading = np.zeros((count, window), dtype=np.int64)
            reading[:, 0] = values[chosen]
            inputs[name] = reading
        initial = np.zeros((self.neurons, count), dtype=np.int64)
        initial[self.rows, :] = np.array(chunk, dtype=np.int64).T[:, owners]
        final = final_potentials(self.batch, inputs, window, count, initial)
        after = np.minimum(final[self.rows, :], self.ceilings[:, None]).T
        self.runs += count
        if self.packed:  # one number per state: a 1-D unique, 20x faster than rows
            _, where = np.unique(after @ self.radix, return_index=True)
        else:
            _, where = np.unique(after, axis=0, return_index=True)
        new = []
        for k in sorted(where.tolist()):
            state = tuple(int(v) for v in after[k])
            if state in self.seen:
                continue
            pick = self.contexts[int(chosen[k])]
            context = TickContext(pick.rate, pick.left, pick.right, chunk[int(owners[k])])
            _confirm(self.compiled, stimulus, track_of_codes(stimulus, codes[k]), context, state)
            new.append(state)
        return new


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
