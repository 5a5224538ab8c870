"""``bvverify export --smt2 DIR SPEC``: every solver query of a spec as a self-contained SMT-LIB2 file."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from verifier.commands.common import EXIT_OK, UsageError, add_models_option, positive_seconds
from verifier.results import KIND_ORDER, SOLVER_KINDS

if TYPE_CHECKING:
    from verifier.commands.common import Subparsers

__all__ = ["add_export_parser", "run_export"]

DESCRIPTION = """\
Ask z3 every query `bvverify check` asks for the solver obligations (table, action, perception,
situation, determinism, realizability, coverage) and write each as DIR/<obligation>.qNNN.smt2:
one self-contained SMT-LIB2 script (QF_LIA, z3's answer as :status, (check-sat)), the obligation
id with '/' as '.'.  DIR/index.json maps every file to its obligation, query number and z3's
answer (sat, unsat, or unknown at the time limit), and lists every obligation with its verdict.
DIR is replaced whole; files in it other than *.smt2 and index.json are kept.  Any SMT-LIB2
solver can re-check the answers (check --confirm does so with yices above the enumeration limit).
"""
EXPORT_EPILOG = """\
exit codes:
  0  the files are written (whatever z3 answered: an export is not a verdict)
  2  the spec or the command line is wrong, or DIR cannot be written
  4  internal error: a bug in bvverify (bvverify --debug ... shows the traceback)
"""


def add_export_parser(subparsers: Subparsers) -> argparse.ArgumentParser:
    """Add the ``export`` command to ``subparsers``."""
    export: argparse.ArgumentParser = subparsers.add_parser(
        "export", help="write every solver query of a spec as an SMT-LIB2 file", description=DESCRIPTION,
        epilog=EXPORT_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    export.add_argument("--smt2", metavar="DIR", required=True,
                        help="the directory to write the .smt2 files and index.json to (replaced whole)")
    export.add_argument("spec")
    export.add_argument("--timeout", type=positive_seconds, default=10.0, metavar="SECONDS",
                        help="z3's time limit per query (default 10), as for check; a limit reached is recorded as unknown")
    export.add_argument("--only", action="append", metavar="KIND", choices=[k for k in KIND_ORDER if k in SOLVER_KINDS],
                        help="export only the queries of obligations of this kind (repeatable)")
    add_models_option(export)
    return export


def _ours(name: str) -> bool:
    return name.endswith(".smt2") or name == "index.json"


def run_export(args: argparse.Namespace, out: TextIO) -> int:
    """Write the queries; say how many and z3's answers.  Exit 0 (an export is not a verdict)."""
    from verifier.obligations.confirm import capture_queries, smt2_files
    from verifier.lang.files import check_output_directory, display_path, replaced_directory, write_atomically
    from verifier.lang.loader import load_spec

    vehicle = load_spec(args.spec, models=args.models)
    directory = Path(args.smt2)
    try:  # refused now, not after solving (README, "Where outputs go")
        check_output_directory(directory, keep=lambda name: not _ours(name))
    except OSError as error:
        raise UsageError(f"bvverify export: error: cannot write {args.smt2}: {error.strerror or error}") from None
    captured = capture_queries(vehicle, args.timeout, frozenset(args.only) if args.only else None)
    files = smt2_files(vehicle, captured, args.timeout)
    try:
        with replaced_directory(directory, keep=lambda name: not _ours(name)) as staging:
            for name, text in files.items():
                write_atomically(staging / name, text)
    except OSError as error:
        raise UsageError(f"bvverify export: error: cannot write {args.smt2}: {error.strerror or error}") from None
    answers = [q.z3 for c in captured for q in c.queries]
    counts = ", ".join(f"{answers.count(word)} {word}" for word in ("sat", "unsat", "unknown") if word in answers)
    out.write(f"wrote {len(answers)} SMT-LIB2 queries of {len(captured)} obligations to "
              f"{display_path(directory)}{'/' if not str(args.smt2).endswith('/') else ''} "
              f"(z3: {counts or 'no queries'}; index.json maps each file to its obligation)\n")
    return EXIT_OK
