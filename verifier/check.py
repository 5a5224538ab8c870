"""Running every obligation the spec gives rise to."""

from __future__ import annotations

import time

from verifier import model as m
from verifier.errors import Diagnostic
from verifier.results import SOLVER_KINDS, CheckReport, Kind, Obligation, Status
from verifier.stimulus import reads_context

CONTEXT_NOT_DECIDED = ("not decided: the circuit reads the tick's context (a rate or wheel sensor, or a carried "
                       "neuron), and check does not yet quantify its window claims over every context and reachable "
                       "carried state (spec/SEMANTICS.md, Per-tick channels); never counted as a pass")


def _undecided_over_contexts(vehicle: m.Vehicle, kinds: frozenset[str] | None) -> list[Obligation]:
    """One *unknown* obligation per solver kind the spec gives rise to, for a circuit that reads the tick
    context: the interpreter, the z3 encoding and the carried-state fixpoint cover it
    (tests/test_tick_channels.py), the obligations over the window domain do not yet, and a verdict that
    ignored the context would be wrong."""
    wanted = [k for k in (Kind.TABLE, Kind.ACTION, Kind.PERCEPTION, Kind.SITUATION, Kind.DETERMINISM, Kind.REALIZABILITY,
                          Kind.COVERAGE, Kind.INTENT, Kind.EXHAUSTIVE, Kind.ROBUST, Kind.BOUND)
              if kinds is None or k in kinds]
    present = {Kind.TABLE: bool(vehicle.tables), Kind.ACTION: bool(vehicle.scenarios),
               Kind.PERCEPTION: bool(vehicle.scenarios), Kind.SITUATION: bool(vehicle.situations), Kind.INTENT: bool(vehicle.intents),
               Kind.EXHAUSTIVE: vehicle.exhaustive is not None, Kind.ROBUST: vehicle.robust is not None,
               Kind.BOUND: vehicle.bounds is not None}
    return [Obligation(id=str(kind), kind=kind, subject="", status=Status.UNKNOWN, message=CONTEXT_NOT_DECIDED,
                       span=vehicle.circuit.span)
            for kind in wanted if present.get(kind, True)]


def run_checks(vehicle: m.Vehicle, timeout_s: float = 10.0, kinds: frozenset[str] | None = None,
               engine: str = "smt") -> CheckReport:
    """Trace obligations, then (when the spec has a stimulus model) the SMT obligations, decided by
    ``engine`` (:mod:`verifier.engines`: ``smt``, ``enumerate`` or ``auto``)."""
    started = time.perf_counter()
    from verifier.trace import check_trace

    obligations: list[Obligation] = []
    if kinds is None or "trace" in kinds:
        obligations.extend(check_trace(vehicle))
    smt_kinds = SOLVER_KINDS
    if vehicle.stimulus is not None and reads_context(vehicle.circuit):
        obligations.extend(_undecided_over_contexts(vehicle, kinds))
    elif vehicle.stimulus is not None and (kinds is None or kinds & smt_kinds) and engine != "smt":
        from verifier.engines import check_circuit

        obligations.extend(check_circuit(vehicle, timeout_s, engine, kinds))
    elif vehicle.stimulus is not None and (kinds is None or kinds & smt_kinds):
        from verifier import checks

        options = checks.SolverOptions(timeout_s=timeout_s)
        obligations.extend(checks.check_circuit(vehicle, options, kinds))  # only the kinds asked for run
    if vehicle.bounds is not None and vehicle.stimulus is not None and (kinds is None or "bound" in kinds) \
            and not reads_context(vehicle.circuit):
        from verifier.bounds import check_bounds

        obligations.extend(check_bounds(vehicle, timeout_s))
    warnings: list[Diagnostic] = []
    if vehicle.simulations and (kinds is None or "behaviour" in kinds):
        from pathlib import Path

        from verifier.sim.behaviour import check_behaviour

        result = check_behaviour(vehicle, [Path(mate_file) for mate_file, _ in vehicle.simulations])
        obligations.extend(result.obligations)
        warnings.extend(result.warnings)
    from verifier.diagnose import diagnose, relocate
    from verifier.provenance import provenance_of

    skipped: list[str] = []
    causes = diagnose(vehicle, obligations, skipped)
    warnings.extend(Diagnostic(None, "the violations were not searched for a cause on one line (too large a search)",
                               (reason, "they stay where their claims are written; verdicts are unaffected"),
                               severity="warning") for reason in skipped)
    return CheckReport(vehicle.file, vehicle.name, relocate(obligations, causes), time.perf_counter() - started,
                       provenance_of(vehicle), warnings=tuple(warnings), causes=causes)
