"""Reading and writing user files.

Reading: :func:`read_source` (bounded, UTF-8, located errors) and :func:`display_path` (a path as
the user would type it), shared by every input format.  Writing: atomically -- a failure never
leaves half a file behind (:func:`write_atomically`), nor a directory of output files half old and
half new (:func:`replaced_directory`)."""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

from verifier import limits
from verifier.errors import Diagnostic, SpecError
from verifier.model import Span
from verifier.text import normalise_text


def display_path(path: Path) -> str:
    """The path as a user would type it: relative to the working directory when below it."""
    try:
        return os.path.relpath(path)
    except ValueError:
        return str(path)


def read_source(path: Path, shown: str, kind: str = "a spec", limit: int = limits.SOURCE_BYTES) -> str:
    """The UTF-8 text of a small input file (``kind`` names it in errors), or a located
    :class:`SpecError` saying why it cannot be read."""
    try:
        with path.open("rb") as handle:  # never more than the limit, whatever the file is
            data = handle.read(limit + 1)
    except FileNotFoundError:
        raise SpecError([Diagnostic(None, f"{shown}: no such file")]) from None
    except IsADirectoryError:
        raise SpecError([Diagnostic(None, f"{shown}: is a directory, not {kind}")]) from None
    except OSError as error:
        raise SpecError([Diagnostic(None, f"{shown}: cannot read: {error.strerror or error}")]) from None
    except ValueError:  # a NUL byte in the path
        raise SpecError([Diagnostic(None, f"{shown!r}: cannot read: the path contains a NUL byte")]) from None
    if len(data) > limit:
        raise SpecError([Diagnostic(Span(shown, 1, 1), f"file is larger than the limit of {limit} bytes")])
    try:
        return normalise_text(data.decode("utf-8"))
    except UnicodeDecodeError as error:
        text = normalise_text(data.decode("utf-8", errors="replace"))
        before = normalise_text(data[: error.start].decode("utf-8", errors="replace"))
        line = before.count("\n") + 1
        column = len(before) - (before.rfind("\n") + 1) + 1  # in characters
        raise SpecError([Diagnostic(Span(shown, line, column), "the file is not valid UTF-8")], {shown: text}) from None


def _umask() -> int:
    current = os.umask(0)
    os.umask(current)
    return current


def write_atomically(path: Path, data: str | bytes) -> None:
    """Write ``data`` (text as UTF-8 with ``\\n`` line ends) to ``path``.

    The bytes go to a temporary file in the same directory, which then replaces
    ``path`` in one step: a failure at any point leaves the old file intact.  The
    new file gets the usual permissions (0666 less the umask), not mkstemp's 0600.
    """
    payload = data.encode("utf-8") if isinstance(data, str) else data
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(payload)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


# Whole directories -------------------------------------------------------------------------------

_SIBLING = ".{name}.bvverify-"
"""Temporary siblings of an output directory DIR are ``.DIR.bvverify-{new,old,scratch}-PID-XXXX``."""
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def is_leftover(name: str) -> bool:
    """Whether ``name`` (an entry of an output directory) is a temporary file of an earlier bvverify
    run that was killed: a :func:`write_atomically` temporary or a report staging directory."""
    return name.startswith(".") and (name.endswith(".tmp") or name.startswith(".report-"))


@contextlib.contextmanager
def replaced_directory(target: Path, keep: Callable[[str], bool] = lambda name: True) -> Iterator[Path]:
    """Yield a staging directory that replaces ``target`` whole when the block ends normally.

    The staging directory is a hidden sibling of ``target`` and starts with the entries of the
    current ``target`` for which ``keep(name)`` holds (hard links, so nothing is copied and the
    old files cannot change), leftovers of killed runs (:func:`is_leftover`) excepted.  At the
    end the two directories are exchanged in one step (``renameat2(RENAME_EXCHANGE)`` where the
    system has it, else two renames) and the old one is deleted; an exception in the block
    deletes the staging directory and leaves ``target`` as it was.  A process killed at any
    moment leaves ``target`` wholly old or wholly new; its temporary siblings are removed by the
    next call for the same ``target``.
    """
    target = _real_target(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    clean_stale_siblings(target)
    if target.exists() and not target.is_dir():
        raise NotADirectoryError(20, "exists and is not a directory", str(target))
    prefix = _SIBLING.format(name=target.name)
    staging = Path(tempfile.mkdtemp(prefix=f"{prefix}new-{os.getpid()}-", dir=target.parent))
    try:
        _fill_from(staging, target, keep)
        yield staging
        _swap_in(staging, target, prefix)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


@contextlib.contextmanager
def scratch_beside(target: Path) -> Iterator[Path]:
    """Yield an empty scratch directory for files a run makes on its way to the output directory
    ``target`` (figures rendered before they are read into the report), removed when the block ends.

    It is a temporary sibling of ``target`` like :func:`replaced_directory`'s staging directory
    (``.DIR.bvverify-scratch-PID-XXXX``), not a directory in the system's temporary directory: a
    process killed while it exists leaves it beside ``target``, where the next run for the same
    ``target`` removes it (:func:`clean_stale_siblings`), never in ``/tmp`` for good."""
    target = _real_target(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    clean_stale_siblings(target)
    prefix = _SIBLING.format(name=target.name)
    scratch = Path(tempfile.mkdtemp(prefix=f"{prefix}scratch-{os.getpid()}-", dir=target.parent))
    try:
        yield scratch
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def _real_target(target: Path) -> Path:
    """``target`` made absolute, and the directory it links to when it is a symbolic link."""
    target = Path(os.path.abspath(target))
    return target.resolve() if target.is_symlink() else target


def _fill_from(staging: Path, target: Path, keep: Callable[[str], bool]) -> None:
    """Give ``staging`` the permissions of ``target`` (or the umask's) and the entries to keep."""
    if not target.is_dir():
        os.chmod(staging, 0o777 & ~_umask())
        return
    os.chmod(staging, stat.S_IMODE(target.stat().st_mode))
    for entry in os.scandir(target):
        if is_leftover(entry.name) or not keep(entry.name):
            continue
        destination = staging / entry.name
        if entry.is_symlink():
            os.symlink(os.readlink(entry.path), destination)
        elif entry.is_dir():
            shutil.copytree(entry.path, destination, symlinks=True, copy_function=_link_or_copy)
        else:
            _link_or_copy(entry.path, str(destination))


def _link_or_copy(source: str, destination: str) -> None:
    try:
        os.link(source, destination)
    except OSError:
        shutil.copy2(source, destination)


def _swap_in(staging: Path, target: Path, prefix: str) -> None:
    if not target.exists():
        os.rename(staging, target)
        return
    if _exchange(staging, target):
        shutil.rmtree(staging, ignore_errors=True)  # now the old directory
        return
    old = Path(tempfile.mkdtemp(prefix=f"{prefix}old-{os.getpid()}-", dir=target.parent))
    os.rmdir(old)  # only the name: killed between the renames, the next run puts it back
    os.rename(target, old)
    os.rename(staging, target)
    shutil.rmtree(old, ignore_errors=True)


def _exchange(first: Path, second: Path) -> bool:
    """Exchange two directories atomically (Linux ``renameat2``); False where unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    result = renameat2(_AT_FDCWD, os.fsencode(first), _AT_FDCWD, os.fsencode(second), _RENAME_EXCHANGE)
    if result == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EPERM):
        return False
    raise OSError(code, os.strerror(code), str(second))


def clean_stale_siblings(target: Path) -> None:
    """Remove the temporary siblings of ``target`` left by killed runs (their process is gone);
    if a run was killed between the two renames of a swap, put the old directory back first."""
    prefix = _SIBLING.format(name=target.name)
    try:
        entries = [e for e in os.scandir(target.parent) if e.name.startswith(prefix)]
    except OSError:
        return
    for entry in sorted(entries, key=lambda e: e.name):
        kind, _, rest = entry.name[len(prefix):].partition("-")
        pid = rest.split("-", 1)[0]
        if not pid.isdigit() or _alive(int(pid)):
            continue
        if kind == "old" and not target.exists():
            os.rename(entry.path, target)
            continue
        shutil.rmtree(entry.path, ignore_errors=True)


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
