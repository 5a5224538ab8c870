"""The spec language: the grammar (``grammar.lark``), text to declarations (``parser``), declarations to a
checked :class:`~verifier.model.Vehicle` (``resolve``), files and imports (``files``, ``loader``) and
``bvverify init`` (``scaffold``)."""
