"""Statistical model checking: the decision rule for a contract's ``probability >= P`` line.

A statistical guarantee (spec/SEMANTICS.md, *Statistical guarantees*) claims that the contract's
guarantees hold with probability at least ``P`` over a declared distribution of motions.  ``n``
independent closed-loop runs give ``k`` successes; this module turns ``(k, n)`` into a verdict with
exact one-sided **Clopper--Pearson** bounds at confidence ``C`` (``alpha = 1 - C``):

* the lower bound ``L`` is the ``p`` with ``P(X >= k | n, p) = alpha`` (``L = 0`` when ``k = 0``);
* the upper bound ``U`` is the ``p`` with ``P(X <= k | n, p) = alpha`` (``U = 1`` when ``k = n``);

``X ~ Binomial(n, p)``.  Each bound is found by bisection on the binomial tail, summed exactly in
floating point from log-binomial terms (pure Python, no scipy).  The verdict: *proved (statistically)*
when ``L >= P``; *violated* when ``U < P``; *unknown* otherwise.  Each of the two wrong conclusions has
probability at most ``alpha`` whatever the true probability is (one test each way; the bounds are
exact, hence conservative).  It is statistical evidence about the sampled distribution, never a proof.
"""

from __future__ import annotations

import math

from verifier.records import record

__all__ = ["Estimate", "decide", "fewest_samples", "lower_bound", "upper_bound"]

_BISECTIONS = 100


def _log_choose(n: int, k: int) -> float:
    return math.lgamma(n + 1) - math.lgamma(k + 1) - math.lgamma(n - k + 1)


def _tail_at_least(k: int, n: int, p: float) -> float:
    """``P(X >= k)`` for ``X ~ Binomial(n, p)``."""
    if k <= 0:
        return 1.0
    if k > n:
        return 0.0
    if p <= 0.0:
        return 0.0
    if p >= 1.0:
        return 1.0
    log_p, log_q = math.log(p), math.log1p(-p)
    return min(1.0, math.fsum(math.exp(_log_choose(n, j) + j * log_p + (n - j) * log_q) for j in range(k, n + 1)))


def _tail_at_most(k: int, n: int, p: float) -> float:
    """``P(X <= k)`` for ``X ~ Binomial(n, p)``."""
    return 1.0 - _tail_at_least(k + 1, n, p) if k < n else 1.0


def _check(k: int, n: int, confidence: float) -> None:
    if not (n >= 1 and 0 <= k <= n):
        raise ValueError(f"need 0 <= k <= n and n >= 1, got k={k}, n={n}")
    if not (0.0 < confidence < 1.0):
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")


def lower_bound(k: int, n: int, confidence: float) -> float:
    """The one-sided Clopper--Pearson lower confidence bound on ``p`` from ``k`` successes of ``n``
    (``alpha ** (1 / n)`` when ``k = n``; 0 when ``k = 0``)."""
    _check(k, n, confidence)
    if k == 0:
        return 0.0
    alpha = 1.0 - confidence
    low, high = 0.0, 1.0  # P(X >= k | p) rises with p: find where it crosses alpha
    for _ in range(_BISECTIONS):
        middle = (low + high) / 2
        if _tail_at_least(k, n, middle) < alpha:
            low = middle
        else:
            high = middle
    return low


def upper_bound(k: int, n: int, confidence: float) -> float:
    """The one-sided Clopper--Pearson upper confidence bound on ``p`` (1 when ``k = n``)."""
    _check(k, n, confidence)
    if k == n:
        return 1.0
    alpha = 1.0 - confidence
    low, high = 0.0, 1.0  # P(X <= k | p) falls with p: find where it crosses alpha
    for _ in range(_BISECTIONS):
        middle = (low + high) / 2
        if _tail_at_most(k, n, middle) > alpha:
            low = middle
        else:
            high = middle
    return high


def fewest_samples(probability: float, confidence: float) -> int:
    """The fewest runs that can ever prove ``probability`` at ``confidence``: all of them successes,
    ``alpha ** (1 / n) >= probability``."""
    return math.ceil(math.log(1.0 - confidence) / math.log(probability) - 1e-12)


@record
class Estimate:
    """``successes`` of ``runs`` and what they say about ``probability`` at ``confidence``."""

    successes: int
    runs: int
    probability: float
    confidence: float
    lower: float
    upper: float

    @property
    def verdict(self) -> str:
        """``proved`` (statistically: ``lower >= probability``), ``violated`` (``upper < probability``) or ``unknown``."""
        if self.lower >= self.probability:
            return "proved"
        if self.upper < self.probability:
            return "violated"
        return "unknown"

    @property
    def share(self) -> float:
        return self.successes / self.runs if self.runs else 0.0

    def text(self) -> str:
        """E.g. ``estimate 371/400 = 0.928, 95% one-sided bounds [0.905, 0.946] against P >= 0.9``."""
        return (f"estimate {self.successes}/{self.runs} = {self.share:.3f}, {self.confidence * 100:g}% one-sided "
                f"Clopper-Pearson bounds [{self.lower:.4f}, {self.upper:.4f}] against P >= {self.probability:g}")


def decide(successes: int, runs: int, probability: float, confidence: float) -> Estimate:
    """The estimate and both bounds (no runs: bounds 0 and 1, hence ``unknown``)."""
    if runs == 0:
        return Estimate(0, 0, probability, confidence, 0.0, 1.0)
    return Estimate(successes, runs, probability, confidence, lower_bound(successes, runs, confidence),
                    upper_bound(successes, runs, confidence))
