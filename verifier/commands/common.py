"""What every command shares: exit codes, the usage error, argument validators and the parser class.

The command-line wing (this package) is the only part of bvverify that prints or decides an exit
code; everything below it returns values or raises :class:`verifier.errors.SpecError` /
:class:`UsageError`.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias

if TYPE_CHECKING:
    from verifier.model import Vehicle

    Subparsers: TypeAlias = argparse._SubParsersAction[argparse.ArgumentParser]

from verifier import limits
from verifier.errors import BvverifyError
from verifier.results import ExitCode

__all__ = ["EPILOG", "EXIT_INTERNAL", "EXIT_OK", "EXIT_UNKNOWN", "EXIT_USAGE", "EXIT_VIOLATED", "EngineDisagreement",
           "Parser", "PrintRequest", "REPORT_TO", "UsageError", "VersionAction", "add_models_option", "cannot_read",
           "cannot_write", "existing_directory", "not_an_input", "positive_seconds", "writable_directory",
           "writable_file"]

EXIT_OK, EXIT_VIOLATED, EXIT_USAGE, EXIT_UNKNOWN, EXIT_INTERNAL = (ExitCode.OK, ExitCode.VIOLATED, ExitCode.USAGE,
                                                                  ExitCode.UNKNOWN, ExitCode.INTERNAL)  # the names the commands use
REPORT_TO = "the bvverify issue tracker (bvverify's repository)"

EPILOG = """\
exit codes:
  0  every obligation proved
  1  some obligation violated (synth: no circuit exists within the limits)
  2  the spec or the command line is wrong (errors as file:line:col: error: ...)
  3  nothing violated, but some obligation is unknown (a solver limit was reached, or a
     simulated motion never exercised a behaviour claim)
  4  internal error: a bug in bvverify, never a verdict (bvverify --debug ... shows the traceback;
     check --confirm: the two engines disagree on a verdict)

--json prints one document: {"spec", "vehicle", "summary": {"proved", "violated", "unknown"},
"exit_code", "obligations": [{"id", "kind", "subject", "status", "message", "counterexample",
"location", "requirements", "details"}], "provenance": {"tool", "version", "z3", "spec": {"path",
"sha256"}, "models": [{"path", "role", "sha256"}]}}.  The provenance has no date: the same inputs
give the same bytes.  With --confirm each obligation also has "confirmed" (true: re-derived by
enumeration or by yices, see "confirmed_by"; false: not confirmed, or the engines disagree; null:
not a solver verdict) and "confirmation" (why), and the document a "confirmation" summary.
"""



class UsageError(BvverifyError):
    """The command line is wrong; the message says how."""


def cannot_write(command: str, path: str | Path, error: OSError) -> UsageError:
    """The error for an output that could not be written, naming the user's ``path`` (never a
    temporary file of the write) and why."""
    from verifier.lang.files import display_path

    return UsageError(f"bvverify {command}: error: cannot write {display_path(Path(path))}: {error.strerror or error}")


def writable_file(command: str, path: str | Path) -> None:
    """Refuse now, not after the job (README, *Where outputs go*), an output file that cannot be written
    (:func:`verifier.lang.files.check_output_file`; :func:`cannot_write` names it)."""
    from verifier.lang.files import check_output_file

    try:
        check_output_file(Path(path))
    except OSError as error:
        raise cannot_write(command, path, error) from None


def writable_directory(command: str, path: str | Path) -> None:
    """:func:`writable_file` for an output directory (:func:`verifier.lang.files.check_output_directory`)."""
    from verifier.lang.files import check_output_directory

    try:
        check_output_directory(Path(path))
    except OSError as error:
        raise cannot_write(command, path, error) from None


def not_an_input(command: str, outputs: Sequence[str | Path | None], vehicle: Vehicle,
                 *more: tuple[str, str]) -> None:
    """Refuse (:func:`cannot_write`) an output file that is one of the files the run reads: the
    vehicle's (:func:`verifier.obligations.provenance.input_files`) and ``more`` ``(path, role)`` pairs."""
    from verifier.lang.files import check_not_an_input
    from verifier.obligations.provenance import input_files

    inputs = [*input_files(vehicle), *more]
    for output in outputs:
        if output:
            try:
                check_not_an_input(Path(output), inputs)
            except OSError as error:
                raise cannot_write(command, output, error) from None


def cannot_read(command: str, path: str | Path, error: OSError) -> UsageError:
    """The error for an input that could not be read."""
    from verifier.lang.files import display_path

    return UsageError(f"bvverify {command}: error: cannot read {display_path(Path(path))}: {error.strerror or error}")


class EngineDisagreement(BvverifyError):
    """``check --confirm``: z3 and the enumeration engine reached different verdicts (a bug in bvverify)."""


def positive_seconds(text: str) -> float:
    """An argparse type: a finite, positive number of seconds (rejects nan, inf, 0, negatives)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive number of seconds")
    if value > limits.TIMEOUT_S:
        raise argparse.ArgumentTypeError(f"{text!r} is more than the limit of {limits.TIMEOUT_S:g} seconds")
    return value


class PrintRequest(Exception):
    """Raised by ``--version``: text for standard output, then exit 0 (so tests capture it through ``out``)."""


class VersionAction(argparse.Action):
    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS, **kwargs: Any) -> None:
        super().__init__(option_strings, dest=dest, nargs=0, default=argparse.SUPPRESS,
                         help="print bvverify's version and the z3 version it uses, and exit")

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:
        from verifier.obligations.provenance import tool_version, z3_version

        raise PrintRequest(f"bvverify {tool_version()} (z3 {z3_version()})\n")


def existing_directory(text: str) -> str:
    """An argparse type: a directory that exists (``--models DIR``)."""
    if not Path(text).is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is not a directory")
    return text


ARGUMENT_FILE_DEPTH = 8
"""How deep ``@FILE`` arguments may name further ``@FILE`` arguments."""


class Parser(argparse.ArgumentParser):
    """An argparse parser whose errors are :class:`UsageError` (exit 2), not ``SystemExit``."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(f"{self.prog}: error: {message}")

    def _read_args_from_files(self, arg_strings: list[str], depth: int = 0) -> list[str]:
        """The ``@FILE`` arguments of a parser with ``fromfile_prefix_chars`` (sweep's sweep file) replaced by
        the arguments in FILE (``convert_arg_line_to_args`` of each line), FILE read as every input is
        (:func:`verifier.lang.files.read_source`: a regular file of UTF-8 within the size limit, never a FIFO or a
        device, errors located), and its own ``@FILE`` arguments up to :data:`ARGUMENT_FILE_DEPTH` files
        deep.  (argparse's own reading blocked on a FIFO, failed on bytes that are not UTF-8, and recursed
        without end on a file naming itself.)"""
        from verifier.errors import SpecError
        from verifier.lang.files import display_path, read_source

        expanded: list[str] = []
        for argument in arg_strings:
            if not argument or argument[0] not in (self.fromfile_prefix_chars or ""):
                expanded.append(argument)
                continue
            if depth >= ARGUMENT_FILE_DEPTH:
                self.error(f"{argument}: argument files nested more than {ARGUMENT_FILE_DEPTH} deep")
            path = Path(argument[1:])
            try:
                text = read_source(path, display_path(path), kind="an argument file")
            except SpecError as error:  # unreadable: the command's usage error; else located in the file
                if len(error.diagnostics) == 1 and error.diagnostics[0].span is None:
                    self.error(error.diagnostics[0].message)
                raise
            lines = [a for line in text.splitlines() for a in self.convert_arg_line_to_args(line)]
            expanded.extend(self._read_args_from_files(lines, depth + 1))
        return expanded


def add_models_option(command: argparse.ArgumentParser) -> None:
    """The ``--models DIR`` option every command that takes a spec has."""
    command.add_argument("--models", metavar="DIR", type=existing_directory,
                         help="resolve the spec's models/... paths against DIR (default: the nearest models/ directory "
                              "in the spec's directory or above it)")

