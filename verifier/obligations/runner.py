"""Running every obligation the spec gives rise to."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

from verifier import model as m
from verifier.concrete.stimulus import needs_tick_context
from verifier.errors import Diagnostic
from verifier.records import record
from verifier.results import SOLVER_KINDS, CheckReport, Obligation

if TYPE_CHECKING:
    from verifier.sim.behaviour import ClosedLoopRun


@record
class Checked:
    """What checking a vehicle gives: the report, and the closed-loop runs its ``behaviour`` obligations were
    decided on (``report`` draws its figures from them instead of simulating again)."""

    report: CheckReport
    runs: tuple[ClosedLoopRun, ...]


def run_checks(vehicle: m.Vehicle, timeout_s: float = 10.0, kinds: frozenset[str] | None = None,
               engine: str = "smt", activity: int | None = None, closed_loop: bool = False) -> CheckReport:
    """:func:`check_vehicle`'s report."""
    return check_vehicle(vehicle, timeout_s, kinds, engine, activity, closed_loop).report


def check_vehicle(vehicle: m.Vehicle, timeout_s: float = 10.0, kinds: frozenset[str] | None = None,
                  engine: str = "smt", activity: int | None = None, closed_loop: bool = False) -> Checked:
    """Trace obligations, then (when the spec has a stimulus model) the SMT obligations, decided by
    ``engine`` (:mod:`verifier.obligations.engines`: ``smt``, ``enumerate`` or ``auto``); the activity bounds over one
    window, or with ``activity`` over runs of that many windows (:func:`verifier.obligations.bounds.check_bounds`);
    the contracts on the simulated motions and the statistical guarantees; the closed-loop proofs over classes of
    motions (:mod:`verifier.obligations.closed_loop`) with ``closed_loop`` or when ``kinds`` names them (they take
    seconds per contract, so they are asked for)."""
    started = time.perf_counter()
    runs: tuple[ClosedLoopRun, ...] = ()
    from verifier.obligations.trace import check_trace

    obligations: list[Obligation] = []
    if kinds is None or "trace" in kinds:
        obligations.extend(check_trace(vehicle))
    smt_kinds = SOLVER_KINDS
    if vehicle.stimulus is not None and needs_tick_context(vehicle):  # range rate, wheels, carried state
        from verifier.obligations.context import check_context_circuit, undecided_bounds

        # z3 decides whatever the engine asked (the command line refuses --engine enumerate for such a circuit)
        obligations.extend(check_context_circuit(vehicle, timeout_s, kinds))
        if kinds is None or "bound" in kinds:
            obligations.extend(undecided_bounds(vehicle))
    elif vehicle.stimulus is not None and (kinds is None or kinds & smt_kinds) and engine != "smt":
        from verifier.obligations.engines import check_circuit

        obligations.extend(check_circuit(vehicle, timeout_s, engine, kinds))
    elif vehicle.stimulus is not None and (kinds is None or kinds & smt_kinds):
        from verifier.obligations import solver

        options = solver.SolverOptions(timeout_s=timeout_s)
        obligations.extend(solver.check_circuit_smt(vehicle, options, kinds))  # only the kinds asked for run
    if vehicle.bounds is not None and vehicle.stimulus is not None and (kinds is None or "bound" in kinds) \
            and not needs_tick_context(vehicle):
        from verifier.obligations.bounds import check_bounds

        obligations.extend(check_bounds(vehicle, timeout_s, windows=activity))
    warnings: list[Diagnostic] = []
    universal = tuple(c for c in vehicle.contracts if c.statistical is None)
    if vehicle.simulations and universal and (kinds is None or "behaviour" in kinds):
        from pathlib import Path

        from verifier.sim.behaviour import check_behaviour

        result = check_behaviour(vehicle, [Path(mate_file) for mate_file, _ in vehicle.simulations], contracts=universal)
        obligations.extend(result.obligations)
        warnings.extend(result.warnings)
        runs = result.runs
    proofs = frozenset({"headon", "planar"})
    if vehicle.contracts and (closed_loop or (kinds is not None and kinds & proofs)):
        from verifier.obligations.closed_loop import closed_loop_obligations

        obligations.extend(closed_loop_obligations(vehicle, None if kinds is None or not kinds & proofs
                                                   else kinds & proofs))
    if any(c.statistical is not None for c in vehicle.contracts) and vehicle.stimulus is not None \
            and (kinds is None or "statistical" in kinds):
        from verifier.fuzz.statistical import check_statistical

        obligations.extend(check_statistical(vehicle))
    from verifier.obligations.diagnose import diagnose, relocate
    from verifier.obligations.provenance import provenance_of

    skipped: list[str] = []
    causes = diagnose(vehicle, obligations, skipped)
    warnings.extend(Diagnostic(None, "the violations were not searched for a cause on one line (too large a search)",
                               (reason, "they stay where their claims are written; verdicts are unaffected"),
                               severity="warning") for reason in skipped)
    report = CheckReport(vehicle.file, vehicle.name, relocate(obligations, causes), time.perf_counter() - started,
                         provenance_of(vehicle), warnings=tuple(warnings), causes=causes)
    return Checked(report, runs)
