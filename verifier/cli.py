"""The console script's entry point (``bvverify = verifier.cli:entry``) and the names tests and
scripts import; the command line itself is the :mod:`verifier.commands` wing."""

from __future__ import annotations

from verifier.commands.common import (EPILOG, EXIT_INTERNAL, EXIT_OK, EXIT_UNKNOWN, EXIT_USAGE, EXIT_VIOLATED,
                                      EngineDisagreement, Parser, UsageError, positive_seconds)
from verifier.commands.main import build_parser, entry, main

_Parser = Parser  # the name earlier versions exported

__all__ = ["EPILOG", "EXIT_INTERNAL", "EXIT_OK", "EXIT_UNKNOWN", "EXIT_USAGE", "EXIT_VIOLATED", "EngineDisagreement",
           "Parser", "UsageError", "build_parser", "entry", "main", "positive_seconds"]
