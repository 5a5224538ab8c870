"""Statistical model checking of a contract's ``probability >= P`` guarantee (obligation ``statistical/ID``).

spec/SEMANTICS.md, *Statistical guarantees*.  For a contract with a
:class:`verifier.model.StatisticalClaim`:

1. Motions are drawn one after another from the contract's distribution
   (:func:`verifier.fuzz.sampling.sampled_motions`, ``random.Random(seed)``).
2. Each is one closed-loop run (``dt`` = the body's ``control_tick``, the motion's own
   duration), judged by :func:`verifier.sim.contracts.judge` -- the evaluation ``check``, ``sim`` and
   ``fuzz`` share.  *Success*: some episode exercises the contract and none breaks a guarantee;
   *failure*: an exercised episode breaks one.  A run that exercises no episode (*not exercised*), or
   whose only broken guarantees the flee witness breaks too (*beyond the body*), is no sample: the
   motion is **redrawn**, and both are counted.
3. Drawing stops when ``samples`` runs have been counted, or after
   ``STATISTICAL_DRAWS_PER_SAMPLE x samples`` draws (the runs counted by then are decided on).
4. :func:`verifier.fuzz.smc.decide`: one-sided Clopper--Pearson bounds at ``confidence``; proved
   (statistically) when the lower bound is at least ``P``, violated when the upper bound is below
   ``P``, unknown otherwise.  Statistical evidence over the declared distribution, never a proof:
   the message, ``details["evidence"] == "statistical"`` and the report say so.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from verifier import limits
from verifier.fuzz import smc
from verifier.counterexamples import ContractFailure
from verifier.fuzz.families import Limits, limits_for
from verifier.fuzz.sampling import distribution_text, sampled_motions
from verifier.model import Contract, StatisticalClaim, Vehicle
from verifier.records import record
from verifier.results import Kind, Obligation, Status, obligation_id
from verifier.sim.behaviour import loaded_body
from verifier.sim.contracts import ATTRIBUTABLE, beyond_the_body, judge
from verifier.sim.mate import MatePath, parse_mate
from verifier.sim.run import Controller, FleeWitness, simulate_closed_loop
from verifier.sim.vehicle import Body

__all__ = ["SampledFailure", "StatisticalResult", "check_statistical", "estimate_contract", "statistical_contracts",
           "statistical_obligation"]

ControllerFor = Callable[[MatePath], Any]
"""The controller closing the loop on one motion (the spec's design by default; a benchmark's reference law)."""


@record
class SampledFailure:
    """The first counted run that broke a guarantee: which draw, its motion text, what broke."""

    draw: int
    motion: str
    message: str
    counterexample: ContractFailure | None


@record
class StatisticalResult:
    """One contract's statistical estimate and what it rests on."""

    contract: Contract
    claim: StatisticalClaim
    estimate: smc.Estimate
    draws: int
    """Motions drawn in all (counted runs plus redraws)."""
    not_exercised: int
    """Draws whose run exercised no episode of the contract (redrawn)."""
    beyond_body: int
    """Draws failed only on guarantees the flee witness fails too (redrawn)."""
    draw_limit: int
    first_failure: SampledFailure | None

    @property
    def short(self) -> bool:
        """The draw limit was reached before ``samples`` runs were counted."""
        return self.estimate.runs < self.claim.samples


def statistical_contracts(vehicle: Vehicle) -> tuple[Contract, ...]:
    """The contracts of ``vehicle`` with a statistical guarantee, in spec order."""
    return tuple(c for c in vehicle.contracts if c.statistical is not None)


def estimate_contract(vehicle: Vehicle, body: Body, contract: Contract, motion_limits: Limits | None = None,
                      controller_for: ControllerFor | None = None, dt: float | None = None) -> StatisticalResult:
    """Draw, run and count ``contract``'s samples (module docstring); ``controller_for`` closes the loop
    (default: the spec's design, one memoised :class:`verifier.sim.run.Controller` for every run); ticks of
    ``dt`` seconds (default: the body's ``control_tick``)."""
    dt = body.control_tick if dt is None else dt
    claim = contract.statistical
    if claim is None:
        raise ValueError(f"contract {contract.id!r} has no statistical guarantee")
    motion_limits = motion_limits or limits_for(body)
    design = Controller(vehicle)
    witness = FleeWitness(design)
    choose = controller_for or (lambda _mate: design)
    draw_limit = limits.STATISTICAL_DRAWS_PER_SAMPLE * claim.samples
    stream = sampled_motions(body, contract, motion_limits, claim.seed)
    successes = failures = draws = idle = beyond = 0
    first: SampledFailure | None = None
    while successes + failures < claim.samples and draws < draw_limit:
        text = next(stream)
        draws += 1
        mate = parse_mate(text, f"{contract.id}#draw{draws}")
        seconds = max(mate.duration, dt)
        trajectory = simulate_closed_loop(vehicle, body, mate, seconds, dt, controller=choose(mate))
        verdict = judge(contract, trajectory, mate, body)
        if verdict.status is Status.UNKNOWN:
            idle += 1
            continue
        if verdict.status is Status.VIOLATED and set(verdict.broken) <= ATTRIBUTABLE:
            reference = simulate_closed_loop(vehicle, body, mate, seconds, dt, controller=witness)
            if beyond_the_body(verdict, judge(contract, reference, mate, body)):
                beyond += 1
                continue
        if verdict.status is Status.PROVED:
            successes += 1
            continue
        failures += 1
        if first is None:
            first = SampledFailure(draws, text, verdict.message, verdict.counterexample(mate.name))
    estimate = smc.decide(successes, successes + failures, claim.probability, claim.confidence)
    return StatisticalResult(contract, claim, estimate, draws, idle, beyond, draw_limit, first)


def _basis(result: StatisticalResult) -> str:
    claim, estimate = result.claim, result.estimate
    redrawn = result.not_exercised + result.beyond_body
    short = (f"; the draw limit ({result.draw_limit}) was reached after {estimate.runs} of the {claim.samples} "
             "declared runs" if result.short else "")
    return (f"{estimate.text()}; {estimate.runs} closed-loop run(s) of {result.draws} motion(s) drawn with seed "
            f"{claim.seed}, {redrawn} redrawn (not exercised {result.not_exercised}, beyond the body "
            f"{result.beyond_body}){short}")


def statistical_obligation(result: StatisticalResult) -> Obligation:
    """The ``statistical/ID`` obligation of one estimate: proved (statistically), violated or unknown."""
    contract, claim, estimate = result.contract, result.claim, result.estimate
    verdict = estimate.verdict
    basis = _basis(result)
    if verdict == "proved":
        status = Status.HOLDS
        message = (f"holds with probability >= {claim.probability:g} at confidence {claim.confidence:g}, "
                   f"statistically: {basis}; statistical evidence over the sampled motions, not a proof")
    elif verdict == "violated":
        status = Status.VIOLATED
        message = (f"fails its statistical guarantee: the probability is below {claim.probability:g} at "
                   f"confidence {claim.confidence:g}, statistically: {basis}")
    else:
        status = Status.UNKNOWN
        need = smc.fewest_samples(claim.probability, claim.confidence)
        message = (f"undecided, never a pass: the bounds contain {claim.probability:g}: {basis} (at least {need} "
                   f"runs, all successes, are needed to prove it at this confidence); statistical evidence, not a proof")
    failure = result.first_failure
    if failure is not None:
        message += f"; first failing run, draw {failure.draw}: {failure.message}"
    counterexample = failure.counterexample if status is Status.VIOLATED and failure is not None else None
    details: dict[str, object] = {
        "evidence": "statistical", "statistical": True, "decision": "one-sided Clopper-Pearson",
        "distribution": distribution_text(contract), "probability": claim.probability,
        "confidence": claim.confidence, "seed": claim.seed, "samples": claim.samples, "runs": estimate.runs,
        "successes": estimate.successes, "failures": estimate.runs - estimate.successes,
        "estimate": estimate.share, "lower": estimate.lower, "upper": estimate.upper, "draws": result.draws,
        "draw_limit": result.draw_limit, "redrawn": {"not_exercised": result.not_exercised,
                                                     "beyond_body": result.beyond_body},
        "first_failure": None if failure is None else {"draw": failure.draw, "message": failure.message,
                                                       "motion": failure.motion}}
    return Obligation(id=obligation_id(Kind.STATISTICAL, contract.id), kind=Kind.STATISTICAL, subject=contract.id,
                      status=status, message=message, counterexample=counterexample,
                      span=claim.span or contract.span, requirements=contract.requirements, details=details)


def check_statistical(vehicle: Vehicle, body: Body | None = None,
                      contracts: Sequence[Contract] | None = None) -> tuple[Obligation, ...]:
    """One ``statistical/ID`` obligation per contract with a statistical guarantee."""
    chosen = statistical_contracts(vehicle) if contracts is None else contracts
    if not chosen:
        return ()
    body = body or loaded_body(vehicle)
    return tuple(statistical_obligation(estimate_contract(vehicle, body, c)) for c in chosen)
