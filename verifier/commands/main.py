"""The ``bvverify`` command line: the parser, the dispatch to one module per subcommand, and the
last-resort handler.  Only the ``verifier.commands`` wing prints or decides exit codes.

Exit codes: 0 all obligations proved; 1 some obligation violated (or synthesis found no circuit);
2 the spec or the command line is wrong; 3 nothing violated but something unknown (a solver limit
was reached, or a simulated motion never exercised a claim); 4 an internal error (a bug in
bvverify: a short message, the traceback only under ``--debug``; ``check --confirm``: the two
engines disagree).
"""

from __future__ import annotations

import argparse
import gc
import importlib
import os
import sys
import traceback
from collections.abc import Callable, Sequence
from typing import TextIO, cast

from verifier import __version__
from verifier.commands.common import (EPILOG, EXIT_INTERNAL, EXIT_OK, EXIT_USAGE, REPORT_TO, EngineDisagreement, Parser,
                                      PrintRequest, UsageError, VersionAction)
from verifier.errors import SpecError, render_error

__all__ = ["COMMANDS", "build_parser", "entry", "main"]

COMMANDS = ("init", "check", "trace", "synth", "sim", "fuzz", "headon", "planar", "sweep", "report", "export", "import-nir")
"""Each subcommand NAME lives in ``verifier.commands.NAME`` with ``add_NAME_parser`` and ``run_NAME`` (a ``-`` in
NAME is ``_`` in the Python names)."""


def _module(name: str) -> object:
    return importlib.import_module(f"verifier.commands.{name.replace('-', '_')}")


def _handler(name: str) -> Callable[[argparse.Namespace, TextIO], int]:
    handler: Callable[[argparse.Namespace, TextIO], int] = getattr(_module(name), f"run_{name.replace('-', '_')}")
    return handler


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The whole command line: global options, then one subparser per :data:`COMMANDS` entry; with ``only`` (a
    command's name), that command's subparser alone, which parses its arguments exactly as the whole command line
    does and spares a run the import of every other command's modules (about 20 ms of ``check``'s start-up)."""
    parser = Parser(prog="bvverify", description="Formal verification of Braitenberg vehicles driven by "
                    "spiking neural networks.", epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--debug", action="store_true",
                        help="on an internal error (exit 4), print the Python traceback")
    parser.add_argument("--version", action=VersionAction)
    # not required: a bare `bvverify` prints the usage (exit 2) instead of an argparse error
    sub = parser.add_subparsers(dest="command", required=False, parser_class=Parser, metavar="COMMAND")
    for name in COMMANDS if only is None else (only,):
        getattr(_module(name), f"add_{name.replace('-', '_')}_parser")(sub)
    return parser


def main(argv: Sequence[str] | None = None, out: TextIO | None = None, err: TextIO | None = None) -> int:
    """Run one command; return its exit code (tests call this directly).

    Nothing escapes: a user's mistake is exit 2, any other exception an internal error, exit 4
    (:func:`_internal_error`), with the traceback only when ``--debug`` is given.
    """
    arguments = list(argv) if argv is not None else sys.argv[1:]
    debug = "--debug" in arguments  # a global flag, honoured anywhere, even when the rest is wrong
    arguments = [a for a in arguments if a != "--debug"]
    err = _unfailing(err or sys.stderr)
    try:
        return _run(arguments, out or sys.stdout, err)
    except Exception as error:  # the last resort: never a traceback unless asked for
        return _internal_error(error, err, debug)


def _unfailing(stream: TextIO) -> TextIO:
    return stream if isinstance(stream, _Unfailing) else cast(TextIO, _Unfailing(stream))


class _Unfailing:
    """The error stream, whose writes never raise: a full or closed standard error (ENOSPC, EPIPE) or one
    that cannot encode a character must not turn a user's mistake into an internal error; the exit
    code still says what happened."""

    def __init__(self, stream: TextIO):
        self.stream = stream

    def write(self, text: str) -> int:
        try:
            return self.stream.write(text)
        except UnicodeEncodeError:
            encoding = getattr(self.stream, "encoding", None) or "ascii"
            try:
                return self.stream.write(text.encode(encoding, "backslashreplace").decode(encoding, "replace"))
            except (OSError, ValueError):
                return len(text)
        except (OSError, ValueError):  # ValueError: a closed stream
            return len(text)

    def flush(self) -> None:
        try:
            self.stream.flush()
        except (OSError, ValueError):
            pass

    def isatty(self) -> bool:
        try:
            return self.stream.isatty()
        except (OSError, ValueError):
            return False

    def __getattr__(self, name: str) -> object:
        return getattr(self.stream, name)


def _run(arguments: list[str], out: TextIO, err: TextIO) -> int:
    try:
        # a command named first needs only its own subparser; anything else (--help, --version, a wrong
        # command) gets the whole command line, whose messages list every command
        parser = build_parser(arguments[0] if arguments and arguments[0] in COMMANDS else None)
        args = parser.parse_args(arguments)
        if args.command is None:
            err.write(parser.format_help())
            return EXIT_USAGE
        return _handler(args.command)(args, out)
    except PrintRequest as text:
        out.write(str(text))
        return EXIT_OK
    except SpecError as error:
        err.write(render_error(error) + "\n")
        return EXIT_USAGE
    except UsageError as error:
        err.write(f"{error}\n")
        return EXIT_USAGE
    except EngineDisagreement as error:
        err.write(f"bvverify: internal error: the two engines disagree on {error}\n"
                  "this is a bug in bvverify, not in the spec; please report it with the spec\n")
        return EXIT_INTERNAL
    except SystemExit as exit_:  # --help
        return int(exit_.code or 0) if isinstance(exit_.code, int) else EXIT_USAGE
    except BrokenPipeError:
        return EXIT_OK
    except KeyboardInterrupt:
        err.write("bvverify: interrupted\n")
        return 130
    except OSError as error:  # the environment, not bvverify: a file or stream that cannot be used
        if error.filename:  # a read or a write: the commands name their outputs themselves (cannot_write)
            err.write(f"bvverify: error: {error.filename}: {error.strerror or error}\n")
        else:
            err.write(f"bvverify: error: cannot write standard output: {error.strerror or error}\n")
        return EXIT_USAGE


def _internal_error(error: BaseException, err: TextIO, debug: bool) -> int:
    """Report a bug in bvverify: one short message, the traceback only under ``--debug``; exit 4."""
    message = (f"bvverify: internal error: {type(error).__name__}: {error}\n"
               f"  this is a bug in bvverify {__version__}, not in your input; please report it to {REPORT_TO}\n"
               f"  with the command line and the input files"
               + ("" if debug else " (bvverify --debug ... adds the traceback)") + "\n")
    try:
        if debug:
            err.write("".join(traceback.format_exception(error)))
        err.write(message)
    except Exception:  # noqa: S110 -- stderr itself is unusable; the exit code still says it
        pass
    return EXIT_INTERNAL


def entry() -> None:
    """The console script: run :func:`main` on the real streams and exit with its code."""
    if sys.stdout is None or sys.stderr is None:  # started with a closed stream
        _reopen_closed_streams()
    _one_blas_thread()
    _keep_freed_memory()
    _escape_unencodable()
    sys.stderr = _unfailing(sys.stderr)  # progress lines and warnings too: a full stderr is no error of the job
    code = main()
    try:
        sys.stdout.flush()
    except BrokenPipeError:  # the reader went away: say nothing more at exit
        _silence_stdout()
    except (OSError, ValueError) as error:
        _silence_stdout()
        sys.stderr.write("bvverify: error: cannot write standard output: "
                                     f"{getattr(error, 'strerror', None) or error}\n")
        code = EXIT_USAGE
    _silence_stderr_if_broken()
    _leave_the_collector_out_of_exit()
    sys.exit(code)


def _one_blas_thread() -> None:
    """Ask numpy's OpenBLAS for one thread, unless the user chose a number.  It starts one per core when numpy is
    imported, which cost about 60 ms of every run's start-up on two cores (a third of ``check --only bound``'s time
    beyond the import floor, issue 30); bvverify multiplies no floating-point matrices, the only work those threads
    do, so no result and no other time depends on it."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def _keep_freed_memory() -> None:
    """Let glibc's malloc keep freed memory for the process's next allocations instead of returning it to the
    system at once, and back the first of it with huge pages.  Each z3 context allocates about 17 MB at creation
    (two tables of 8.5 MB, zeroed page by page) and ``check`` makes two, one after the other (the intents' overlap
    check at load, then the solver session).  By default the first one's memory goes back to the system when it is
    freed, and the second pays its 4,000 page faults again: 10 ms each (issue 30).  The two thresholds are the ones
    glibc's own sliding threshold reaches once it has freed a chunk of 32 MB (its maximum on 64 bits), set from the
    start, so both contexts come from the heap, the second in the first one's memory; and the heap's next 24 MB are
    marked for transparent huge pages (``madvise``; honoured where the system enables them, as Debian does on
    request), so that the first context faults in a dozen pages of 2 MB instead of 4,000 of 4 KB.  Where memory
    comes from, never what is computed; a no-op where the C library is not glibc."""
    try:
        os.confstr("CS_GNU_LIBC_VERSION")  # raises where there is no glibc
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.mallopt(-3, 32 << 20)  # M_MMAP_THRESHOLD: blocks up to 32 MB come from the heap ...
        libc.mallopt(-1, 64 << 20)  # M_TRIM_THRESHOLD: ... which keeps up to 64 MB free before shrinking
        libc.malloc.restype, libc.malloc.argtypes = ctypes.c_void_p, [ctypes.c_size_t]
        libc.free.argtypes = [ctypes.c_void_p]
        libc.madvise.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int]
        size, huge = 24 << 20, 2 << 20
        block = libc.malloc(size)  # the heap grows by 24 MB, untouched (no page is faulted in) ...
        if block:
            start = -(-block // huge) * huge
            libc.madvise(start, (block + size) // huge * huge - start, 14)  # MADV_HUGEPAGE
            libc.free(block)  # ... and stays the heap's free top, where the next large blocks come from
    except (OSError, ValueError, AttributeError):
        pass


def _leave_the_collector_out_of_exit() -> None:
    """At exit CPython's finalisation runs the cyclic collector over every object still alive (z3's terms, the
    parsed spec, every module's contents): 25-30 ms of ``check`` on the Opportunist specs, a tenth of the run
    (issue 30).  Frozen objects (:func:`gc.freeze`) are left out of collections, so the process ends without that
    walk; unlike ``os._exit``, the atexit handlers and the flushes at exit still run, and what would have been
    collected is memory the process gives back whole as it ends."""
    gc.freeze()


def _escape_unencodable() -> None:
    """Let the standard streams write any text: a character their encoding lacks (``PYTHONIOENCODING=ascii``,
    a C locale) is written as a backslash escape instead of raising."""
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None and getattr(stream, "errors", None) == "strict":
            try:
                reconfigure(errors="backslashreplace")
            except (OSError, ValueError):
                pass


def _silence_stderr_if_broken() -> None:
    """A standard error that can no longer be written (full, or its reader gone) is pointed at the null
    device, so that the flush at exit adds no message of its own and the exit code stays the command's."""
    stream = sys.stderr.stream if isinstance(sys.stderr, _Unfailing) else sys.stderr
    try:
        stream.flush()
    except (OSError, ValueError):
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, stream.fileno())
        except (OSError, ValueError):
            pass


def _reopen_closed_streams() -> None:
    """Give a stream closed at start-up (``bvverify ... >&-``) a sink, so that writing to it fails
    cleanly (exit 2) instead of raising on ``None``."""
    if sys.stdout is None:
        sys.stdout = open(os.devnull, "w", encoding="utf-8")  # noqa: SIM115 -- lives until exit
    if sys.stderr is None:
        sys.stderr = open(os.devnull, "w", encoding="utf-8")  # noqa: SIM115


def _silence_stdout() -> None:
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
