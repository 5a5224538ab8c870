"""The command-line wing: one module per ``bvverify`` subcommand, :mod:`.common` for what they share,
:mod:`.main` for the parser and the dispatch.  Nothing outside this package prints or decides an exit
code (``tests/test_layering.py``)."""
