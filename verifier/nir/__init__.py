"""A circuit as a NIR graph (Neuromorphic Intermediate Representation, the ``nir`` package), and back.

:mod:`verifier.nir.graph` maps a :class:`verifier.model.Circuit` to a ``nir.NIRGraph`` node by node and
reads a graph of the supported node kinds back into a circuit; :mod:`verifier.nir.bvm` writes a circuit
as the ``.bvm`` text a spec imports.  The mapping, and what NIR cannot say about the discrete-time rules,
is spec/SEMANTICS.md, *NIR*.  ``nir`` is an optional dependency (``pip install 'bvverify[nir]'``): only
``bvverify export --nir`` and ``bvverify import-nir`` import this package, never ``check``.
"""
