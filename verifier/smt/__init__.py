"""Symbolic (z3) execution of the circuit semantics and of the stimulus input domain."""
