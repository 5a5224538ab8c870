"""Which engine decides the SMT obligations: ``check --engine smt|enumerate|auto``.

* ``smt`` (the default): z3, :func:`verifier.checks.check_circuit`.  Its verdicts and
  counterexamples are the ones the committed reports show.
* ``enumerate``: :func:`verifier.enumerate_checks.enumerate_circuit`; an obligation beyond the
  enumeration limits is *unknown*, with the reason.
* ``auto``: per obligation kind, enumeration where :func:`prefers_enumeration` says it is cheaper,
  z3 for the rest (and for anything enumeration leaves undecided).

Both engines decide the same claims (``tests/test_engines.py`` runs both on every spec of the
tests and compares); they may show different counterexamples for claims over many windows.
"""

from __future__ import annotations

from verifier import model as m
from verifier.results import KIND_ORDER, SOLVER_KINDS, Obligation

__all__ = ["AUTO_DOMAIN_WINDOWS", "AUTO_DOMAIN_WORK", "ENGINES", "TRACK_KINDS", "check_circuit", "prefers_enumeration"]

ENGINES = ("smt", "enumerate", "auto")
TRACK_KINDS = frozenset({"table", "action", "perception", "coverage", "robust"})
"""Kinds whose claims are about a few explicit tracks: a handful of runs for enumeration."""
AUTO_DOMAIN_WINDOWS = 10**4
AUTO_DOMAIN_WORK = 10**9
"""``auto`` enumerates a claim over many windows when it has at most :data:`AUTO_DOMAIN_WINDOWS`
windows and its :func:`verifier.enumerate.work` (windows x steps x (neurons + synapses)) is at most
this.  Measured in-process on synthetic specs (3 sectors, 3 levels; determinism alone): 10^4 windows,
N=11: enumeration 16 ms, z3 41 ms; N=1000 (work 1.6e8): 1.38 s vs 1.23 s, even, but as whole processes
(benchmarks/bench_engines.py, all seven kinds) auto with z3 for the domain claims took 7.2 s CPU
and enumeration throughout 2.3 s, hence the work cap of 10^9; 10^5 windows, N=11:
0.23 s vs 0.03 s and 10^6: 2.9 s vs 0.04 s -- enumeration grows with the windows, z3 barely.  Claims
about explicit tracks were 20-60x faster by enumeration at every size (N=1000: 0.13 s vs 7.9 s)."""


def prefers_enumeration(vehicle: m.Vehicle, kind: str) -> bool:
    """The ``auto`` rule: enumeration for the kinds about explicit tracks (always cheaper than building
    z3 terms for them), and for the claims over the input domain or a situation's windows when there
    are at most :data:`AUTO_DOMAIN_WINDOWS` windows and the work is at most :data:`AUTO_DOMAIN_WORK`;
    z3 for the rest."""
    from verifier.enumerate import domain_size, work

    if kind in TRACK_KINDS:
        return True
    assert vehicle.stimulus is not None
    if kind == "situation":
        from verifier.stimulus import situation_size

        windows = max((situation_size(vehicle.stimulus, s) for s in vehicle.situations), default=0)
    else:  # determinism, and the reachability half of realizability
        windows = domain_size(vehicle.stimulus)
    return windows <= AUTO_DOMAIN_WINDOWS and work(vehicle.circuit, vehicle.stimulus.window, windows) <= AUTO_DOMAIN_WORK


def check_circuit(vehicle: m.Vehicle, timeout_s: float, engine: str, kinds: frozenset[str] | None = None) -> list[Obligation]:
    """Every SMT obligation, in catalogue order, decided by ``engine`` (one of :data:`ENGINES`);
    ``kinds`` (None: all) restricts the kinds."""
    from verifier.enumerate_checks import Beyond, enumerate_circuit

    if vehicle.stimulus is None:
        return []
    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r}")
    all_kinds = SOLVER_KINDS
    wanted = all_kinds if kinds is None else all_kinds & kinds
    if engine == "enumerate":
        return [v.as_unknown() if isinstance(v, Beyond) else v for v in enumerate_circuit(vehicle, wanted)]
    by_enumeration = frozenset(k for k in wanted if engine == "auto" and prefers_enumeration(vehicle, k))
    verdicts = enumerate_circuit(vehicle, by_enumeration) if by_enumeration else []
    undecided = {v.kind for v in verdicts if isinstance(v, Beyond)}  # such a kind goes to the solver whole
    solver_kinds = (wanted - by_enumeration) | undecided
    results = [v for v in verdicts if isinstance(v, Obligation) and v.kind not in undecided]
    if solver_kinds:
        from verifier import checks

        results += checks.check_circuit(vehicle, checks.SolverOptions(timeout_s=timeout_s), solver_kinds)
    rank = {kind: k for k, kind in enumerate(KIND_ORDER)}
    return sorted(results, key=lambda o: rank[o.kind])  # stable: each kind keeps its engine's order
