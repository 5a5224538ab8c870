"""The diagnoser's judgement of an edit over the whole input domain (:mod:`verifier.obligations.diagnose`,
rules 2 and 2b): which windows of each intent and situation an edited circuit fails, by the batched
engine (:mod:`verifier.concrete.batched`), and the potentials each neuron reaches (candidate thresholds).

Kept apart from the diagnoser so that numpy is imported only when a violation is searched for a cause
over the domain (a plain check imports neither: tests/test_enumerate.py)."""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from verifier import model as m
from verifier.concrete.stimulus import needs_tick_context, reads_context
from verifier.results import Kind, Obligation, Status, obligation_id

if TYPE_CHECKING:
    import numpy as np
    import numpy.typing as npt

__all__ = ["DOMAIN_WINDOWS", "Domain", "reached"]

DOMAIN_WINDOWS = 100_000
"""Above this many windows the edits are not judged over the domain (rule 2 then judges them on the
scenarios' tracks alone, rule 2b does not run, and thresholds move only by steps)."""

Selects = Callable[[m.Vehicle, tuple[bool, ...], m.WheelAction], bool]
"""Whether, on ``vehicle``, an output state selects exactly an action (the diagnoser's own rule)."""


def usable(vehicle: m.Vehicle) -> bool:
    """Whether a vehicle's intents and situations can be judged here: windows alone decide them, and the
    domain has at most :data:`DOMAIN_WINDOWS` windows (a circuit without sensors gives every window alike:
    nothing to judge)."""
    from verifier.concrete import batched

    stimulus = vehicle.stimulus
    return stimulus is not None and bool(vehicle.intents or vehicle.situations) and bool(vehicle.circuit.sensors) \
        and not needs_tick_context(vehicle) and batched.domain_size(stimulus) <= DOMAIN_WINDOWS


class Domain:
    """The spec's intents and situations over every window of the input domain, for the vehicle and for
    edits of its circuit: which windows of each claim fail to select exactly its action."""

    def __init__(self, vehicle: m.Vehicle, selects: Selects):
        import numpy as np

        from verifier.concrete import batched

        stimulus = vehicle.stimulus
        assert stimulus is not None
        self.stimulus = stimulus
        self.selects = selects
        self.codes = batched.window_codes(stimulus, 0, batched.domain_size(stimulus))
        features = batched.window_features(stimulus, self.codes)
        self.claims: list[tuple[str, npt.NDArray[np.bool_], m.WheelAction]] = [
            *((obligation_id(Kind.INTENT, i.id), features.matching(stimulus, i), i.action) for i in vehicle.intents),
            *((obligation_id(Kind.SITUATION, q.id), features.situated(stimulus, q), q.action)
              for q in vehicle.situations if len(q.steps) <= stimulus.window)]
        self.base = self.failing(vehicle)
        self.violated = frozenset(oid for oid, wrong in self.base.items() if bool(np.any(wrong)))

    @classmethod
    def of(cls, vehicle: m.Vehicle, obligations: Sequence[Obligation], selects: Selects) -> Domain | None:
        """The domain of ``vehicle`` when :func:`usable` and its verdicts are those ``obligations`` give
        (no guessing otherwise), else None."""
        if not usable(vehicle):
            return None
        domain = cls(vehicle, selects)
        if any(o.id in domain.base and o.status is not Status.UNKNOWN
               and (o.status is Status.VIOLATED) != (o.id in domain.violated) for o in obligations):
            return None
        return domain

    def failing(self, vehicle: m.Vehicle, rows: npt.NDArray[np.int64] | None = None) -> dict[str, npt.NDArray[np.bool_]]:
        """Per claim, a Boolean array: whether each window (of the index array ``rows``, default all) fails
        to select exactly its action on ``vehicle`` (the same stimulus, another circuit).  Raises ValueError
        for a circuit that is none (a zero-delay cycle)."""
        import numpy as np

        from verifier.concrete import batched

        codes = self.codes if rows is None else self.codes[rows]
        states = batched.output_states(batched.compile_batch(vehicle.circuit), self.stimulus, codes)
        unique, inverse = np.unique(states, axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        result: dict[str, npt.NDArray[np.bool_]] = {}
        for oid, mask, action in self.claims:
            right = np.array([self.selects(vehicle, tuple(bool(b) for b in row), action) for row in unique], dtype=bool)
            result[oid] = (mask if rows is None else mask[rows]) & ~right[inverse]
        return result

    def rows(self, claims: Sequence[str]) -> npt.NDArray[np.int64]:
        """The indices of the windows on which any of ``claims`` fails on the vehicle itself."""
        import numpy as np

        return np.flatnonzero(np.logical_or.reduce([self.base[oid] for oid in claims]))

    def repairs(self, vehicle: m.Vehicle, rows: npt.NDArray[np.int64] | None = None) -> frozenset[str]:
        """Of the claims that fail on the vehicle itself, those that hold on ``vehicle`` (on ``rows`` only,
        when given)."""
        return self._held(self.violated, self.failing(vehicle, rows))

    def breaks(self, vehicle: m.Vehicle) -> frozenset[str] | None:
        """The claims that failed and hold on ``vehicle`` (an edit of the circuit), or None when it breaks one
        that held (or is no circuit)."""
        try:
            now = self.failing(vehicle)
        except ValueError:
            return None
        held = [oid for oid in self.base if oid not in self.violated]
        if len(self._held(held, now)) != len(held):
            return None
        return self._held(self.violated, now)

    @staticmethod
    def _held(claims: Sequence[str] | frozenset[str], failing: dict[str, npt.NDArray[np.bool_]]) -> frozenset[str]:
        """Those of ``claims`` with no failing window in ``failing``."""
        import numpy as np

        return frozenset(oid for oid in claims if not bool(np.any(failing[oid])))


@functools.lru_cache(maxsize=8)
def reached(circuit: m.Circuit, stimulus: m.Stimulus) -> dict[str, tuple[int, ...]]:
    """Per neuron, the potentials it reaches before its spike test over the input domain, ascending (empty
    when the domain is too large or windows alone do not decide the circuit)."""
    from verifier.concrete import batched

    if reads_context(circuit) or not circuit.sensors or batched.domain_size(stimulus) > DOMAIN_WINDOWS:
        return {}
    try:
        levels = batched.potential_levels(batched.compile_batch(circuit), stimulus)
    except ValueError:
        return {}
    return {name: tuple(int(v) for v in values) for name, values in levels.items()}
