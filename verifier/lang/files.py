"""Reading and writing user files.

Reading: :func:`read_source` and :func:`read_input` (bounded, UTF-8, located errors) and :func:`display_path` (a path as
the user would type it), shared by every input format.  Writing: atomically -- a failure never
leaves half a file behind (:func:`write_atomically`), nor a directory of output files half old and
half new (:func:`replaced_directory`).

The output policy (README, "Where outputs go"): a regular file is replaced atomically; a symbolic
link is followed (its target is written, the link stays); a FIFO or character device, or a path
naming an open descriptor (``/dev/stdout``), is written through, never replaced; a block device is
refused; a directory is replaced whole only when it is empty or carries :data:`OUTPUT_MARKER`
(bvverify made it); the working directory and its ancestors are refused
(:func:`check_output_directory`, :func:`check_output_file`)."""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import errno
import os
import re
import shutil
import stat
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path

from verifier import limits
from verifier.errors import Diagnostic, SpecError
from verifier.model import Source, Span
from verifier.text import NotRegularFile, normalise_text, read_regular


def display_path(path: Path) -> str:
    """The path as a user would type it: relative to the working directory when below it."""
    try:
        return os.path.relpath(path)
    except ValueError:
        return str(path)


def read_source(path: Path, shown: str, kind: str = "a spec", limit: int = limits.SOURCE_BYTES) -> str:
    """The UTF-8 text of a small input file (``kind`` names it in errors), or a located
    :class:`SpecError` saying why it cannot be read."""
    return read_input(path, shown, kind, limit).text


def read_input(path: Path, shown: str, kind: str = "a spec", limit: int = limits.SOURCE_BYTES,
               role: str = "spec") -> Source:
    """:func:`read_source`, with the sha256 of the bytes read (provenance hashes the file, not its
    normalised text) and ``role``, as a :class:`~verifier.model.Source`."""
    try:  # never more than the limit, and never a FIFO or device, which could block or never end
        data = read_regular(path, limit)
    except FileNotFoundError:
        raise SpecError([Diagnostic(None, f"{shown}: no such file")]) from None
    except IsADirectoryError:
        raise SpecError([Diagnostic(None, f"{shown}: is a directory, not {kind}")]) from None
    except NotRegularFile as error:
        raise SpecError([Diagnostic(None, f"{shown}: cannot read: {error.strerror} (give {kind} as a regular file)")]
                        ) from None
    except OSError as error:
        raise SpecError([Diagnostic(None, f"{shown}: cannot read: {error.strerror or error}")]) from None
    except ValueError:  # a NUL byte in the path
        raise SpecError([Diagnostic(None, f"{shown!r}: cannot read: the path contains a NUL byte")]) from None
    if len(data) > limit:
        raise SpecError([Diagnostic(Span(shown, 1, 1), f"file is larger than the limit of {limit} bytes")])
    try:
        return Source(shown, role, normalise_text(data.decode("utf-8")), hashlib.sha256(data).hexdigest())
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


OUTPUT_MARKER = ".bvverify-output"
"""The file that marks a directory bvverify made (a report, sim, fuzz --save or --trace-dir directory)."""
MARKER_TEXT = ("This directory is an output of bvverify: the next run replaces it whole.\n"
               "Remove this file and bvverify will refuse to write here.\n")


class OutputRefused(OSError):
    """An output path the output policy refuses; ``strerror`` says why and what to do instead."""


def _refused(path: Path, why: str) -> OutputRefused:
    return OutputRefused(errno.EPERM, why, str(path))


def check_output_file(path: Path) -> None:
    """Raise :class:`OutputRefused` if :func:`write_atomically` would refuse ``path`` (a directory or a
    block device), so that a command can say so before its job instead of after it."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return  # missing (made by the write), or a failure the write itself reports
    if stat.S_ISDIR(mode):
        raise _refused(path, "is a directory; give a file name")
    if stat.S_ISBLK(mode):
        raise _refused(path, "is a block device; bvverify never writes to one")


_DESCRIPTOR = re.compile(r"/dev/(stdout|stderr|fd/[0-9]+)|/proc/(self|thread-self|[0-9]+)/fd/[0-9]+")


def names_a_descriptor(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` names an open file descriptor (``/dev/stdout``, the ``/dev/fd/N`` of a process
    substitution, ``/proc/PID/fd/N``): written through even when the descriptor is a regular file
    (appended, so that what the process already wrote there stays)."""
    return _DESCRIPTOR.fullmatch(os.path.abspath(path)) is not None


def check_not_an_input(path: Path, inputs: Iterable[tuple[str, str]]) -> None:
    """Raise :class:`OutputRefused` if the output file ``path`` is one of the run's ``inputs``
    (``(path, role)`` pairs, :func:`verifier.obligations.provenance.input_files`): the same file, also through a
    link, would be replaced by the output (``check spec.spec --sarif spec.spec``)."""
    try:
        out = os.stat(path)
    except (OSError, ValueError):
        return
    if not stat.S_ISREG(out.st_mode):
        return  # written through, never replaced; and no input is read from what is not a regular file
    for name, role in inputs:
        try:
            st = os.stat(name)
        except (OSError, ValueError):
            continue
        if (st.st_dev, st.st_ino) == (out.st_dev, out.st_ino):
            raise _refused(path, f"is the {role} {name} this run reads; give another file")


def writes_through(path: Path) -> bool:
    """Whether ``path`` is written in place: a FIFO, a character device, or a path naming a file
    descriptor (:func:`names_a_descriptor`).  A regular file elsewhere under ``/dev`` or ``/proc`` (a file in
    ``/dev/shm``) is a regular file like any other: replaced atomically, never appended to."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    if stat.S_ISDIR(mode) or stat.S_ISBLK(mode):
        return False
    return not stat.S_ISREG(mode) or names_a_descriptor(path)


def _chunks(data: str | bytes | Iterable[str]) -> Iterator[bytes]:
    if isinstance(data, bytes):
        yield data
    elif isinstance(data, str):
        yield data.encode("utf-8")
    else:
        batch: list[str] = []
        size = 0
        for piece in data:  # pieces gathered into writes of about 1 MB
            batch.append(piece)
            size += len(piece)
            if size >= 1 << 20:
                yield "".join(batch).encode("utf-8")
                batch, size = [], 0
        if batch:
            yield "".join(batch).encode("utf-8")


def _write_through(path: Path, payload: Iterable[bytes]) -> None:
    # O_NONBLOCK only for the open: a FIFO nobody reads is an error (ENXIO), not a hang
    try:
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_NOCTTY | os.O_NONBLOCK)
    except OSError as error:
        if error.errno == errno.ENXIO:
            raise OSError(errno.ENXIO, "no process is reading it (a FIFO or socket)", str(path)) from None
        raise
    os.set_blocking(fd, True)
    with os.fdopen(fd, "wb") as handle:
        for chunk in payload:
            handle.write(chunk)


def write_atomically(path: Path, data: str | bytes | Iterable[str]) -> None:
    """Write ``data`` (text as UTF-8 with ``\\n`` line ends; an iterable of text pieces is written as it
    comes, so a large file is never whole in memory) to ``path``.

    The bytes go to a temporary file in the same directory, which then replaces
    ``path`` in one step: a failure at any point leaves the old file intact.  The
    new file gets the usual permissions (0666 less the umask), not mkstemp's 0600.
    A symbolic link is followed (its target is replaced; the link stays); a FIFO or
    character device is written through, never replaced; a directory or a block
    device is refused (:func:`check_output_file`).  Temporary files of killed runs
    for the same file are removed first (:func:`clean_stale_temporaries`).
    """
    payload = _chunks(data)
    check_output_file(path)
    if writes_through(path):
        _write_through(path, payload)
        return
    real = Path(os.path.realpath(path))
    if real.is_symlink():  # a loop of links: replacing it would replace a link
        raise OSError(errno.ELOOP, "is a loop of symbolic links", str(path))
    _make_parent(real)
    clean_stale_temporaries(real)
    fd, tmp = tempfile.mkstemp(prefix=f".{_stem(real.name)}.bvverify-{os.getpid()}-", suffix=".tmp", dir=real.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            for chunk in payload:
                handle.write(chunk)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, real)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


_STEM_BYTES = 160
"""The longest output name (bytes, as the file system counts them) that begins the names of its temporary
files whole: ``.NAME.bvverify-PID-XXXXXXXX.tmp`` of a name of 255 bytes would not fit (ENAMETOOLONG)."""


def _stem(name: str) -> str:
    """How ``name`` begins the names of its temporary files: itself, or, when longer than :data:`_STEM_BYTES`,
    its first 150 bytes and a hash of it all (so that two long names never share their temporary files)."""
    data = os.fsencode(name)
    if len(data) <= _STEM_BYTES:
        return name
    return f"{os.fsdecode(data[:150])}~{hashlib.sha256(data).hexdigest()[:8]}"


def _make_parent(path: Path) -> None:
    """Make the directories above ``path``; one of them being a file is ENOTDIR, not mkdir's EEXIST."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), str(path.parent)) from None


def clean_stale_temporaries(path: Path) -> None:
    """Remove ``.NAME.bvverify-PID-XXXX.tmp`` beside ``path`` (:func:`write_atomically`'s temporaries)
    whose process is gone: a run killed while writing ``path``.  The older naming without a PID
    (``.NAME.XXXXXXXX.tmp``) is removed once it is an hour old: no write takes that long."""
    prefix = f".{_stem(path.name)}.bvverify-"
    unnamed = re.compile(re.escape(f".{path.name}.") + r"[a-z0-9_]{8}\.tmp")
    try:
        entries = [e for e in os.scandir(path.parent) if e.name.startswith((prefix, f".{path.name}.")) and e.name.endswith(".tmp")]
    except OSError:
        return
    for entry in entries:
        with contextlib.suppress(OSError):
            if not entry.is_file(follow_symlinks=False):
                continue
            if entry.name.startswith(prefix):
                pid = entry.name[len(prefix):].split("-", 1)[0]
                if pid.isdigit() and not _alive(int(pid)):
                    os.unlink(entry.path)
            elif unnamed.fullmatch(entry.name) and time.time() - entry.stat(follow_symlinks=False).st_mtime > 3600:
                os.unlink(entry.path)


# Whole directories -------------------------------------------------------------------------------

_SIBLING = ".{name}.bvverify-"
"""Temporary siblings of an output directory DIR are ``.DIR.bvverify-{new,old,scratch}-PID-XXXX``."""
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


_INSIDE = ".bvverify-{kind}-{pid}-"
"""Temporary directories made *inside* an output directory whose parent cannot be written (or that
is a mount point): ``DIR/.bvverify-{new,scratch}-PID-XXXX``."""


def is_leftover(name: str) -> bool:
    """Whether ``name`` (an entry of an output directory) is a temporary file of an earlier bvverify
    run that was killed: a :func:`write_atomically` temporary, a report staging directory, or a
    staging or scratch directory made inside the directory."""
    return name.startswith(".") and (name.endswith(".tmp") or name.startswith((".report-", ".bvverify-new-",
                                                                               ".bvverify-scratch-")))


def check_output_directory(target: Path, keep: Callable[[str], bool] = lambda name: True) -> Path:
    """The directory ``target`` resolves to (a symbolic link is followed), or :class:`OutputRefused`
    when the output policy forbids replacing it: it is the working directory or one of its
    ancestors, it exists and is not a directory, it is a non-empty directory without
    :data:`OUTPUT_MARKER`, or it holds a directory that the run would drop (``keep`` false)."""
    real = _real_target(target)
    try:
        here = Path.cwd().resolve()
    except OSError:
        here = None
    resolved = real.resolve()
    if here is not None and (resolved == here or resolved in here.parents):
        raise _refused(target, "is the working directory or contains it; give a directory below it, such as out/")
    if not real.exists():
        return real
    if not real.is_dir():
        raise _refused(target, "exists and is not a directory")
    entries = [e for e in os.scandir(real) if not is_leftover(e.name)]
    if entries and not any(e.name == OUTPUT_MARKER for e in entries):
        raise _refused(target, f"is a directory bvverify did not make (it is not empty and has no {OUTPUT_MARKER} "
                               "file); bvverify replaces only its own output directories: give a new or empty one (if an older "
                               f"bvverify made it, add an empty {OUTPUT_MARKER} file to it)")
    for entry in entries:
        if not keep(entry.name) and entry.is_dir(follow_symlinks=False):
            raise _refused(target, f"holds a directory {entry.name}/ where bvverify writes a file; move it away")
    return real


@contextlib.contextmanager
def replaced_directory(target: Path, keep: Callable[[str], bool] = lambda name: True) -> Iterator[Path]:
    """Yield a staging directory that replaces ``target`` whole when the block ends normally.

    ``target`` must pass :func:`check_output_directory` (else :class:`OutputRefused`, nothing
    touched).  The staging directory is a hidden sibling of ``target`` and starts with the entries of the
    current ``target`` for which ``keep(name)`` holds (hard links, so nothing is copied and the
    old files cannot change), leftovers of killed runs (:func:`is_leftover`) excepted.  At the
    end :data:`OUTPUT_MARKER` is added and the two directories are exchanged in one step
    (``renameat2(RENAME_EXCHANGE)`` where the system has it, else two renames) and the old one is
    deleted; an exception in the block deletes the staging directory and leaves ``target`` as it
    was.  A process killed at any moment leaves ``target`` wholly old or wholly new; its temporary
    siblings are removed by the next call for the same ``target``.

    When the sibling cannot be made (the parent is not writable) or ``target`` is a mount point,
    but ``target`` itself is a writable directory, the staging directory is made inside ``target``
    and its files are moved in one by one: each file whole, the set not in one step.
    """
    clean_stale_siblings(_real_target(target))  # first: it may put back the old directory of a killed swap
    target = check_output_directory(target, keep)
    staging = _sibling_or_inside(target, "new")
    prefix = _SIBLING.format(name=_stem(target.name))
    try:
        if staging.parent == target:
            yield staging
            write_atomically(staging / OUTPUT_MARKER, MARKER_TEXT)
            _move_in(staging, target, keep)
            return
        _fill_from(staging, target, keep)
        yield staging
        write_atomically(staging / OUTPUT_MARKER, MARKER_TEXT)
        _swap_in(staging, target, prefix)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def _sibling_or_inside(target: Path, kind: str) -> Path:
    """A new directory ``.DIR.bvverify-KIND-PID-XXXX`` beside ``target`` (its parent made, stale siblings
    of dead runs removed first), or inside ``target`` where that cannot be: a mount point, or a parent
    that cannot be written while ``target`` itself can."""
    if os.path.ismount(target):
        return _inside(target, kind)
    _make_parent(target)
    clean_stale_siblings(target)
    prefix = _SIBLING.format(name=_stem(target.name))
    try:
        return Path(tempfile.mkdtemp(prefix=f"{prefix}{kind}-{os.getpid()}-", dir=target.parent))
    except OSError as error:
        if not _may_work_inside(target, error):
            raise
        return _inside(target, kind)


@contextlib.contextmanager
def scratch_beside(target: Path) -> Iterator[Path]:
    """Yield an empty scratch directory for files a run makes on its way to the output directory
    ``target`` (figures rendered before they are read into the report), removed when the block ends.

    It is a temporary sibling of ``target`` like :func:`replaced_directory`'s staging directory
    (``.DIR.bvverify-scratch-PID-XXXX``), not a directory in the system's temporary directory: a
    process killed while it exists leaves it beside ``target``, where the next run for the same
    ``target`` removes it (:func:`clean_stale_siblings`), never in ``/tmp`` for good.  Where the
    parent cannot be written it is made inside ``target``, as :func:`replaced_directory` does."""
    target = _real_target(target)
    scratch = _sibling_or_inside(target, "scratch")
    try:
        yield scratch
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def _may_work_inside(target: Path, error: OSError) -> bool:
    """Whether a sibling of ``target`` failed only for want of a writable parent, and ``target`` is a
    directory this process can write in."""
    return (error.errno in (errno.EACCES, errno.EPERM, errno.EROFS) and target.is_dir()
            and os.access(target, os.W_OK | os.X_OK))


def _inside(target: Path, kind: str) -> Path:
    """A temporary directory inside ``target`` (after removing those of killed runs)."""
    for entry in os.scandir(target):
        if entry.name.startswith((".bvverify-new-", ".bvverify-scratch-")) and entry.is_dir(follow_symlinks=False):
            pid = entry.name.split("-")[2]
            if pid.isdigit() and not _alive(int(pid)):
                shutil.rmtree(entry.path, ignore_errors=True)
    return Path(tempfile.mkdtemp(prefix=_INSIDE.format(kind=kind, pid=os.getpid()), dir=target))


def _move_in(staging: Path, target: Path, keep: Callable[[str], bool]) -> None:
    """Move the files of ``staging`` (inside ``target``) into ``target`` one by one, then drop the
    entries of ``target`` that are neither new nor to keep."""
    new = sorted(os.listdir(staging))
    for name in new:
        os.replace(staging / name, target / name)
    os.rmdir(staging)
    for entry in os.scandir(target):
        if entry.name in new or keep(entry.name) or is_leftover(entry.name):
            continue
        if not entry.is_dir(follow_symlinks=False):
            os.unlink(entry.path)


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
        if is_leftover(entry.name) or not keep(entry.name) or entry.name == OUTPUT_MARKER:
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
    prefix = _SIBLING.format(name=_stem(target.name))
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
