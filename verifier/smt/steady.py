"""Keeping z3's answers independent of what the Python process did before.

z3 itself is deterministic for a fixed seed, but some of its simplifications look at reference
counts, and through the Python API those drop when Python frees the wrapper objects.  CPython's
reference counting frees at fixed points; its *cyclic* garbage collector runs whenever enough
allocations have accumulated, so when it runs during a z3 session depends on everything the
process allocated before (z3 maintainers: Z3Prover/z3#2359).  Observed here: ``bvverify synth``
in a fresh process always gave the committed circuit, while the same synthesis run late inside
the test suite once gave another -- the likely cause.  Sessions therefore run with the cyclic collector paused (after
one collection, so the pause starts from the same state); reference counting still frees
everything that is not in a cycle, and the collector is restored afterwards.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator, Mapping
from contextlib import contextmanager

import z3

__all__ = ["CHECK_PARAMS", "global_params", "steady"]

CHECK_PARAMS: Mapping[str, object] = {"smt.arith.solver": 2}
"""z3's global parameters while ``check`` decides the SMT obligations.  Arithmetic solver 2 (z3's earlier
one; the default is 6) decided the unrolled circuits' hardest queries faster: a reachability query of a
synthetic circuit of 100 neurons at window 16 that is unsat in 15.4 s took 3.9 s, and whole checks went
from 29.0 to 19.8 s (that circuit) and 10.4 to 3.5 s (window 8), with the same verdicts and counterexamples
(every committed report byte-identical).  Global in z3, so set only around the checks and restored:
synthesis, whose optimum ties z3 breaks, keeps the default."""


@contextmanager
def steady(collect: bool = True) -> Iterator[None]:
    """Run the body with Python's cyclic garbage collector paused (re-entrant).

    ``collect=False`` skips the collection before the pause (10-15 ms in a ``check`` process, ~3 % of
    it): for a body that makes its z3 context itself, no object of that context exists before the
    pause, so garbage left from before cannot hold one, and what the body's z3 answers depend on is
    the same either way."""
    was_enabled = gc.isenabled()
    if was_enabled:
        if collect:
            gc.collect()
        gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


@contextmanager
def global_params(params: Mapping[str, object]) -> Iterator[None]:
    """Run the body with z3's global ``params`` set; restore each one's previous value afterwards."""
    before = {name: z3.get_param(name) for name in params}
    for name, value in params.items():
        z3.set_param(name, value)
    try:
        yield
    finally:
        for name, value in before.items():
            z3.set_param(name, value)
