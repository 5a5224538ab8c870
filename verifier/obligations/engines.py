"""Which engine decides the SMT obligations: ``check --engine smt|enumerate|auto``.

* ``smt`` (the default): z3, :func:`verifier.obligations.solver.check_circuit_smt`.  Its verdicts and
  counterexamples are the ones the committed reports show.
* ``enumerate``: :func:`verifier.obligations.enumerated.enumerate_circuit`; an obligation beyond the
  enumeration limits is *unknown*, with the reason.
* ``auto``: z3 first; every kind z3 leaves with an *unknown* obligation (a query reached its time
  limit) is decided again by enumeration, whose verdicts replace that kind's when its domain is within
  the enumeration limits.

Why ``auto`` is a fallback and not a choice by size: since the solver decides claims about explicit
tracks with the interpreter and confirms domain claims on ground queries, z3 is the faster engine on
every measured size (benchmarks/bench_engines.py, 3 interleaved runs, CPU seconds of the whole
``check`` over the seven kinds: N=11 W=4 0.30 vs 0.42 by enumeration; N=100 W=4 0.38 vs 0.55; N=1000
W=4 1.28 vs 2.20; N=100 W=8 11.8 vs 0.47, where enumeration leaves 2 of 21 obligations unknown
(10^8 windows) and z3 decides them).  The earlier rule (enumeration for explicit tracks and for
domains up to 10^4 windows) made ``auto`` 10-90 % slower than ``smt`` at each of those sizes.

Both engines decide the same claims (``tests/test_engines.py`` runs both on every spec of the
tests and compares); they may show different counterexamples for claims over many windows.
"""

from __future__ import annotations

from verifier import model as m
from verifier.results import KIND_ORDER, SOLVER_KINDS, Obligation, Status

__all__ = ["ENGINES", "check_circuit"]

ENGINES = ("smt", "enumerate", "auto")


def check_circuit(vehicle: m.Vehicle, timeout_s: float, engine: str, kinds: frozenset[str] | None = None) -> list[Obligation]:
    """Every SMT obligation, in catalogue order, decided by ``engine`` (one of :data:`ENGINES`);
    ``kinds`` (None: all) restricts the kinds."""
    if vehicle.stimulus is None:
        return []
    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r}")
    all_kinds = SOLVER_KINDS
    wanted = all_kinds if kinds is None else all_kinds & kinds
    if engine == "enumerate":
        from verifier.obligations.enumerated import Beyond, enumerate_circuit

        return [v.as_unknown() if isinstance(v, Beyond) else v for v in enumerate_circuit(vehicle, wanted)]
    from verifier.obligations import solver

    results = solver.check_circuit_smt(vehicle, solver.SolverOptions(timeout_s=timeout_s), wanted)
    undecided = frozenset(o.kind for o in results if o.status is Status.UNKNOWN)
    if engine == "auto" and undecided:  # numpy is imported only then
        from verifier.obligations.enumerated import Beyond, enumerate_circuit

        verdicts = enumerate_circuit(vehicle, undecided)
        beyond = {v.kind for v in verdicts if isinstance(v, Beyond)}  # that kind stays z3's
        decided = undecided - beyond
        results = [o for o in results if o.kind not in decided] + \
            [v for v in verdicts if isinstance(v, Obligation) and v.kind in decided]
    rank = {kind: k for k, kind in enumerate(KIND_ORDER)}
    return sorted(results, key=lambda o: rank[o.kind])  # stable: each kind keeps its engine's order
