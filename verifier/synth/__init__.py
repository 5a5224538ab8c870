"""Circuits reconstructed from a spec's table: the canonical layered minimisation (``circuit``) and every
circuit it could have returned, with the verdicts that depend on the choice (``alternatives``)."""
