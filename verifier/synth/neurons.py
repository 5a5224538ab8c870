"""Every configuration of one neuron that reproduces its published cells, by enumeration (no solver).

Within a layer of the template the neurons do not read each other, so each neuron's numbers (threshold, and
the weight and delay of each synapse into it) act on its own inputs only: the spike trains of the earlier
layers and the sensor readings, both fixed when the layer is solved.  A neuron's configurations are
therefore enumerated on their own, by number of synapses, and run on every distinct input of the stage at
once with numpy (the rules of spec/SEMANTICS.md: ``u = max(0, v + I)``, a spike when ``u >= theta``, soft
reset).  Only those that reproduce the neuron's published cells are kept.  What couples the neurons of a
layer (separations, feeding on, required actions, refused spike trains) is solved over those configurations
by :mod:`verifier.synth.circuit`.

The options of one synapse are its signed weights times the delays whose arrivals differ: a delay whose
arrivals (on every input of the stage) are those of a smaller delay behaves the same and the canonical order
ranks it below, so it is not enumerated (the same rule as ``_Problem.dominated``).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["Option", "Survivors", "arrivals", "level", "level_size", "run_neuron", "synapse_options"]


@dataclass(frozen=True, slots=True)
class Option:
    """One way a synapse can be present: its signed weight and delay, and what it adds to the neuron's input on
    each distinct input (row) at each step (column)."""

    weight: int
    delay: int
    current: np.ndarray


@dataclass(frozen=True, slots=True)
class Survivors:
    """The configurations of one level (one number of synapses) that reproduce the cells: for each, its
    threshold and, per synapse present, the candidate (index into the neuron's option lists) and the option
    (index into that candidate's list)."""

    thresholds: np.ndarray
    """(M,) thresholds."""
    candidates: np.ndarray
    """(M, k) candidate indices, increasing along each row."""
    options: np.ndarray
    """(M, k) option indices."""


def arrivals(values: Sequence[Sequence[int]], delay: int, window: int) -> np.ndarray:
    """``(inputs, window)``: the value each input's source has at step ``t - delay`` (0 before step 1; an empty
    sequence is a silent source)."""
    out = np.zeros((len(values), window), dtype=np.int32)
    for row, seq in enumerate(values):
        for t in range(delay + 1, window + 1):
            if seq:
                out[row, t - 1] = int(seq[t - delay - 1])
    return out


def synapse_options(values: Sequence[Sequence[int]], delays: range, weights: Sequence[int],
                    window: int) -> list[Option]:
    """The options of one candidate synapse, most preferred delay first within each weight: a delay whose
    arrivals equal those of a smaller delay is left out."""
    kept: list[tuple[int, np.ndarray]] = []
    for d in delays:
        arriving = arrivals(values, d, window)
        if not any(np.array_equal(arriving, seen) for _, seen in kept):
            kept.append((d, arriving))
    return [Option(w, d, w * arriving) for w in weights for d, arriving in kept]


def level_size(options: Sequence[Sequence[Option]], count: int, thresholds: int) -> int:
    """How many configurations with ``count`` synapses there are (times the thresholds)."""
    sizes = [len(o) for o in options]
    return thresholds * sum(math.prod(sizes[j] for j in subset)
                            for subset in itertools.combinations(range(len(sizes)), count))


def _simulate(current: np.ndarray, threshold: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Run ``current`` (``(..., window)``) from rest with thresholds broadcast against its leading axes: the
    spikes (``(..., window)`` bool) and the final potentials (``(...)``)."""
    residual = np.zeros(current.shape[:-1], dtype=np.int32)
    spikes = np.zeros(current.shape, dtype=bool)
    for t in range(current.shape[-1]):
        u = np.maximum(residual + current[..., t], 0)
        spike = u >= threshold
        spikes[..., t] = spike
        residual = np.where(spike, u - threshold, u)
    return spikes, residual


def level(options: Sequence[Sequence[Option]], count: int, thresholds: range,
          cells: Mapping[int, int]) -> Survivors:
    """The configurations with ``count`` synapses (one option each from ``count`` distinct candidates) and a
    threshold from ``thresholds`` whose final potential on input ``row`` is ``cells[row]`` for every cell.

    Inputs are independent, so the cells are tested one input at a time, each on the configurations that met
    the ones before (most fail the first)."""
    rows = sorted(cells)
    thetas = np.array(list(thresholds), dtype=np.int32)
    found_t: list[np.ndarray] = []
    found_c: list[np.ndarray] = []
    found_o: list[np.ndarray] = []
    for subset in itertools.combinations(range(len(options)), count):
        grids = [len(options[j]) for j in subset]
        tables = [np.stack([o.current for o in options[j]]) for j in subset]
        total = math.prod(grids) * len(thetas)
        for start in range(0, total, CHUNK):
            # a slice of every combination of options (row-major over the subset), each with every threshold
            index = np.arange(start, min(total, start + CHUNK), dtype=np.int64)
            theta_of = thetas[index % len(thetas)]
            picks = np.stack(np.unravel_index(index // len(thetas), grids), axis=1) if subset else \
                np.zeros((len(index), 0), dtype=np.int64)
            alive = np.ones(len(index), dtype=bool)
            for row in rows:
                live = np.nonzero(alive)[0]
                if not len(live):
                    break
                if not subset:
                    alive[live] = cells[row] == 0  # no synapse: the potential stays 0
                    continue
                current = tables[0][picks[live, 0], row]
                for position in range(1, len(subset)):
                    current = current + tables[position][picks[live, position], row]
                _, final = _simulate(current, theta_of[live])
                alive[live] = final == cells[row]
            keep = np.nonzero(alive)[0]
            if len(keep):
                found_t.append(theta_of[keep])
                found_c.append(np.tile(np.array(subset, dtype=np.int64), (len(keep), 1)))
                found_o.append(picks[keep])
    if not found_t:
        return Survivors(np.zeros(0, dtype=np.int32), np.zeros((0, count), dtype=np.int64),
                         np.zeros((0, count), dtype=np.int64))
    return Survivors(np.concatenate(found_t), np.concatenate(found_c), np.concatenate(found_o))


CHUNK = 1 << 18
"""Configurations enumerated at once (memory: a few tens of bytes each)."""


def run_neuron(options: Sequence[Sequence[Option]], survivors: Survivors, inputs: int,
               window: int) -> tuple[np.ndarray, np.ndarray]:
    """The spikes (``(M, inputs, window)``) and final potentials (``(M, inputs)``) of each survivor on every input."""
    current = np.zeros((len(survivors.thresholds), inputs, window), dtype=np.int32)
    for position in range(survivors.candidates.shape[1]):
        for j in np.unique(survivors.candidates[:, position]):
            table = np.stack([o.current for o in options[int(j)]])
            rows = np.nonzero(survivors.candidates[:, position] == j)[0]
            current[rows] += table[survivors.options[rows, position]]
    return _simulate(current, survivors.thresholds[:, None])


def configurations(survivors: Survivors) -> Iterator[tuple[int, tuple[tuple[int, int], ...]]]:
    """Each survivor as (threshold, ((candidate, option), ...))."""
    for m in range(len(survivors.thresholds)):
        yield (int(survivors.thresholds[m]),
               tuple((int(c), int(o)) for c, o in zip(survivors.candidates[m], survivors.options[m])))
