"""The closed-loop proofs as obligations (``check --closed-loop``; issue 28, item 4).

``headon/ID``: each universal contract over every head-on mate motion of the default class
(:mod:`verifier.sim.headon`: starts 1 m .. the farthest proximity radius ahead, the fuzzer's mate speed limit,
30 ticks, k-induction up to 10); ``planar/ID``: each clearance of the whole run with nothing assumed over every
planar mate motion of the default class (:mod:`verifier.sim.planar`: starts from the fuzzer's least start distance
to the farthest radius, anywhere around).  Their evidence is their own (``headon``, ``abstraction``): proofs over a
class of motions, kept apart from the solver's window proofs and from the simulated motions' evidence.  A
statistical contract claims a probability over its distribution, which neither decides: it gets neither.

A violated obligation's counterexample is the simulator's on the replayed motion
(:class:`verifier.counterexamples.ContractFailure`), and its ``.mate`` text is in ``details["mate"]``
(``check --trace-dir`` writes it as ``<id>.mate``)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

from verifier.fuzz.families import limits_for
from verifier.model import Contract, Vehicle
from verifier.results import Kind, Obligation, Status, judge_expectation, obligation_id
from verifier.sim.behaviour import contract_obligations, loaded_body
from verifier.sim.headon import HeadOnClass, HeadOnResult, prove_headon
from verifier.sim.mate import parse_mate
from verifier.sim.planar import PlanarClass, PlanarResult
from verifier.sim.planar_paths import prove_planar
from verifier.sim.run import Controller, simulate_closed_loop
from verifier.sim.vehicle import Body

__all__ = ["HORIZON", "INDUCTION", "closed_loop_obligations"]

HORIZON = 30
INDUCTION = 10


def _planar_applies(contract: Contract) -> bool:
    return contract.episode == "run" and not contract.assumptions and \
        [c.name for c in contract.guarantees] == ["clearance"]


def closed_loop_obligations(vehicle: Vehicle, kinds: frozenset[str] | None = None, body: Body | None = None,
                            horizon: int = HORIZON, induction: int = INDUCTION) -> list[Obligation]:
    """The module docstring's obligations (those of ``kinds`` only, when given)."""
    if vehicle.stimulus is None:
        return []
    body = body or loaded_body(vehicle)
    limits = limits_for(body)
    universal = [c for c in vehicle.contracts if c.statistical is None]
    found: list[Obligation] = []
    if kinds is None or Kind.HEADON in kinds:
        klass = HeadOnClass((min(1.0, body.proximity_radii[-1]), body.proximity_radii[-1]), limits.max_speed, horizon)
        for contract in universal:
            result = prove_headon(vehicle, body, contract, klass, min(induction, horizon - 1))
            found.append(_expected(_headon(vehicle, body, contract, result), contract))
    if kinds is None or Kind.PLANAR in kinds:
        klass_p = PlanarClass((limits.min_start_distance, body.proximity_radii[-1]), math.pi, limits.max_speed)
        for contract in universal:
            if _planar_applies(contract):
                result_p = prove_planar(vehicle, body, contract, klass_p)
                found.append(_expected(_planar(vehicle, body, contract, result_p), contract))
    return found


def _expected(obligation: Obligation, contract: Contract) -> Obligation:
    """A proof's verdict judged against the contract's expected finding as ``check`` judges it: a violation is
    ``expected``, a proof makes the expectation stale; an unknown verdict decides nothing and stays unknown."""
    if obligation.status is Status.UNKNOWN:
        return obligation if contract.expectation is None else replace(obligation, expectation=contract.expectation)
    return judge_expectation(obligation, contract.expectation, "check")


def _counterexample(vehicle: Vehicle, body: Body, contract: Contract, text: str, name: str) -> Obligation:
    """The simulator's obligation on the replayed motion (its ``ContractFailure``)."""
    mate = parse_mate(text, name)
    controller = Controller(vehicle)
    trajectory = simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick, controller=controller)
    return contract_obligations(vehicle, body, mate, trajectory, controller, [contract])[0]


def _details(evidence: str, extra: dict[str, object], mate: str | None) -> dict[str, object]:
    return {"evidence": evidence, **extra, **({"mate": mate} if mate is not None else {})}


def _headon(vehicle: Vehicle, body: Body, contract: Contract, result: HeadOnResult) -> Obligation:
    name = f"headon-{contract.id}"
    cex = None
    if result.status is Status.VIOLATED and result.mate is not None:
        cex = _counterexample(vehicle, body, contract, result.mate, name).counterexample
    klass = result.klass
    details = _details("headon", {"method": result.method, "extent": result.extent, "horizon": klass.horizon,
                                  "induction": result.induction,
                                  "start": list(klass.start), "speed": klass.speed, "windows": result.windows},
                       result.mate)
    return Obligation(id=obligation_id(Kind.HEADON, contract.id), kind=Kind.HEADON, subject=contract.id,
                      status=result.status, message=result.message, counterexample=cex, span=contract.span,
                      requirements=contract.requirements, details=details)


def _planar(vehicle: Vehicle, body: Body, contract: Contract, result: PlanarResult) -> Obligation:
    name = f"planar-{contract.id}"
    cex = None
    if result.status is Status.VIOLATED and result.mate is not None:
        cex = _counterexample(vehicle, body, contract, result.mate, name).counterexample
    klass = result.klass
    details = _details("abstraction", {"extent": "unbounded" if result.status is Status.PROVED else "none",
                                       "start": list(klass.start), "bearing_deg": math.degrees(klass.bearing),
                                       "speed": klass.speed, "cells": result.cells, "states": result.states,
                                       "spurious": result.spurious,
                                       **({"searched": result.searched} if result.searched else {})}, result.mate)
    return Obligation(id=obligation_id(Kind.PLANAR, contract.id), kind=Kind.PLANAR, subject=contract.id,
                      status=result.status, message=result.message, counterexample=cex, span=contract.span,
                      requirements=contract.requirements, details=details)


def motions(obligations: Sequence[Obligation]) -> dict[str, str]:
    """The ``.mate`` text of each closed-loop proof's motion, by file name (``<id with / as __>.mate``)."""
    return {f"{o.id.replace('/', '__')}.mate": str(o.details["mate"]) for o in obligations
            if o.kind in (Kind.HEADON, Kind.PLANAR) and o.details and isinstance(o.details.get("mate"), str)}
