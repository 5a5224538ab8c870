"""The declared distribution of a statistical guarantee: the fuzzer's motion families, drawn plainly.

``bvverify fuzz`` draws a contract's motions with Hypothesis, which searches for edges; a statistical
guarantee needs a *distribution* instead.  :func:`sampled_motions` draws the same families
(:mod:`verifier.fuzz.families`: :func:`~verifier.fuzz.families.contract_motion` for an ``approach`` or
``retreat`` contract, :func:`~verifier.fuzz.families.mate_motion` for ``episode run``), with every
primitive draw uniform over the same range -- a float with ``random.Random.uniform``, an integer with
``randint``, an option with ``choice``, a boolean with ``random() < 0.5`` -- from one
``random.Random(seed)``.  The k-th motion depends only on the seed, the contract, the body and the
limits (the generator is used for nothing else), so every controller judged on a seed sees the same
stream of motions.
"""

from __future__ import annotations

import random
from collections.abc import Iterator, Sequence
from typing import TypeVar

from verifier.fuzz.families import Limits, contract_motion, mate_motion
from verifier.model import Contract
from verifier.sim.vehicle import Body

__all__ = ["SeededDraws", "distribution_text", "sampled_motions"]

_T = TypeVar("_T")


class SeededDraws:
    """:class:`verifier.fuzz.families.Draws` from a ``random.Random``: uniform over each range."""

    def __init__(self, generator: random.Random):
        self.generator = generator

    def floats(self, low: float, high: float) -> float:
        return self.generator.uniform(low, high)

    def integers(self, low: int, high: int) -> int:
        return self.generator.randint(low, high)

    def choice(self, options: Sequence[_T]) -> _T:
        return self.generator.choice(options)

    def boolean(self) -> bool:
        return self.generator.random() < 0.5


def sampled_motions(body: Body, contract: Contract, limits: Limits, seed: int) -> Iterator[str]:
    """The endless, deterministic stream of ``.mate`` texts of ``contract``'s distribution for ``seed``
    (episodes at least ``ticks`` of the body's control tick long)."""
    draws = SeededDraws(random.Random(seed))
    while True:
        if contract.episode in ("approach", "retreat"):
            yield contract_motion(draws, body, contract, limits, body.control_tick)
        else:
            yield mate_motion(draws, body, limits)


def distribution_text(contract: Contract) -> str:
    """The distribution in words, for messages and JSON."""
    family = ("contract motions (inside the assumptions by construction)"
              if contract.episode in ("approach", "retreat") else "plausible mate motions")
    return f"{family}, every parameter uniform over the fuzzer's range, random.Random(seed)"
