"""How every input file's text is read: one line-splitting rule for the parsers and the error renderer."""

from __future__ import annotations

import os

__all__ = ["NotRegularFile", "file_kind", "normalise_text", "read_regular"]


def normalise_text(text: str) -> str:
    """``text`` as every parser and the error renderer read it: a leading byte-order mark dropped,
    and each line end (``\\r\\n``, a lone ``\\r`` or ``\\n``) a ``\\n``, so that the line of an
    error is the line an editor shows."""
    if text.startswith("\ufeff"):
        text = text[1:]
    if "\r" in text:
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    return text


def file_kind(mode: int) -> str:
    """What a file of ``mode`` (``os.stat().st_mode``) is, as an error names it."""
    import stat

    for test, name in ((stat.S_ISREG, "a regular file"), (stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "a special file"


class NotRegularFile(OSError):
    """An input that is not a regular file (a FIFO, a device, a socket): refused without reading it."""


def read_regular(path: str | os.PathLike[str], limit: int) -> bytes:
    """At most ``limit + 1`` bytes of the regular file ``path``; never blocks on what is not one.

    The file is stat'ed first and opened with ``O_NONBLOCK`` (which does not wait for a FIFO's writer),
    and what was opened is checked again: a FIFO, a device or a socket raises :class:`NotRegularFile`,
    a directory :class:`IsADirectoryError`, without a byte read from it.  So does a file that resolves
    into ``/proc`` or ``/sys``: they stat as regular files, but some block on a read (``/proc/kmsg``, a
    tracing pipe) or change the system when read.  (``/dev/stdin`` or ``/proc/self/fd/N`` of a regular
    file resolves to that file, and is read.)"""
    import errno
    import stat

    def refuse(mode: int) -> None:
        if stat.S_ISDIR(mode):
            raise IsADirectoryError(errno.EISDIR, "is a directory", os.fspath(path))
        if not stat.S_ISREG(mode):
            raise NotRegularFile(errno.EINVAL, f"is {file_kind(mode)}, not a regular file", os.fspath(path))

    refuse(os.stat(path).st_mode)
    if os.path.realpath(path).startswith(("/proc/", "/sys/")):  # "regular" files of the kernel: a read can block
        raise NotRegularFile(errno.EINVAL, "is a file of the kernel (/proc, /sys), not a regular file",  # (/proc/kmsg)
                             os.fspath(path))
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | os.O_CLOEXEC)
    try:
        refuse(os.fstat(fd).st_mode)  # the file may have been swapped since the stat
        os.set_blocking(fd, True)
        chunks: list[bytes] = []
        left = limit + 1
        while left > 0:
            chunk = os.read(fd, min(left, 1 << 20))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
        return b"".join(chunks)
    finally:
        os.close(fd)
