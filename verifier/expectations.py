"""Expected findings: a verdict judged against the expectation the spec declares on its claim.

A contract may say ``expect violated [on check|fuzz] "reason"`` (spec/SEMANTICS.md, *Expected findings*):
the claim is known to be violated, for that reason.  Each decider in the expectation's scope judges it:

* the decider finds the claim **violated**: the expectation still holds, the verdict becomes ``expected``
  (neither a pass nor a failure; the evidence, the counterexample, is kept);
* the decider finds it **proved or unknown**: the expectation is *stale* -- a violation of the expectation,
  with a :class:`~verifier.counterexamples.StaleExpectation` saying what was expected and what was found;
* a decider **outside** the scope gives its verdict unchanged; the obligation still carries the
  expectation, so every renderer can say that another decider judges it.

``check`` judges with :func:`judge` on each ``behaviour`` obligation; ``fuzz`` applies the same rule to a
property's outcome (:func:`fuzz_status`).
"""

from __future__ import annotations

from dataclasses import replace

from verifier.counterexamples import StaleExpectation
from verifier.model import Expectation
from verifier.results import Obligation, Status

__all__ = ["FUZZ_EXPECTED", "FUZZ_STALE", "fuzz_status", "judge", "stale_message"]

FUZZ_EXPECTED = "expected"
"""``fuzz --json``'s status of a property whose expected finding was found again."""
FUZZ_STALE = "stale"
"""``fuzz --json``'s status of a property whose expected finding was not found by this run."""


def stale_message(expectation: Expectation, decider: str, found: str, message: str) -> str:
    """What a stale expectation says: what was declared, and what the decider found instead."""
    where = "check's simulated motions" if decider == "check" else "fuzzing"
    return (f"stale expectation: the spec expects this contract violated ({expectation.reason}), but {where} "
            f"now find {'that it holds' if found == 'holds' else f'it {found}'}: {message}; if the design changed, "
            f"remove or update the expect line")


def judge(obligation: Obligation, expectation: Expectation | None, decider: str = "check") -> Obligation:
    """``obligation`` judged against ``expectation`` by ``decider`` (module docstring)."""
    if expectation is None:
        return obligation
    if not expectation.judged_by(decider):
        return replace(obligation, expectation=expectation)
    if obligation.status is Status.VIOLATED:
        return replace(obligation, status=Status.EXPECTED, expectation=expectation)
    found = obligation.status.value
    stale = StaleExpectation(expectation.verdict, found, expectation.reason, decider, obligation.message)
    return replace(obligation, status=Status.VIOLATED, expectation=expectation, counterexample=stale,
                   message=stale_message(expectation, decider, found, obligation.message))


def fuzz_status(expectation: Expectation | None, failed: bool) -> str:
    """A fuzzed property's status: ``failed``/``passed`` without an expectation fuzz judges;
    ``expected`` (found again) or ``stale`` (not found by this run) with one."""
    if expectation is None or not expectation.judged_by("fuzz"):
        return "failed" if failed else "passed"
    return FUZZ_EXPECTED if failed else FUZZ_STALE
