"""Diagnostics: located, human-readable errors about a spec or a command line."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import field

from verifier.model import Span
from verifier.records import record


class BvverifyError(Exception):
    """Root of every error bvverify raises on purpose."""


@record
class Diagnostic:
    """One problem at one place, with notes that say what would fix it."""

    span: Span | None
    message: str
    notes: tuple[str, ...] = field(default=())
    severity: str = "error"

    def sort_key(self) -> tuple[str, int, int, str]:
        if self.span is None:
            return ("", 0, 0, self.message)
        return (self.span.file, self.span.line, self.span.column, self.message)


class SpecError(BvverifyError, ValueError):
    """The spec (or a file it imports) is wrong; fix the places the diagnostics name."""

    def __init__(self, diagnostics: Iterable[Diagnostic], sources: Mapping[str, str] | None = None):
        self.diagnostics = tuple(sorted(diagnostics, key=Diagnostic.sort_key))
        self.sources = dict(sources or {})
        super().__init__("\n".join(d.message for d in self.diagnostics))


_SHOWN_LINE_CHARS = 500
"""A source line is shown up to this many characters (the caret only when its column is in them)."""


def _read_quietly(path: str) -> str | None:
    """The text of a file a diagnostic names but whose source was not kept (errors found after
    loading, e.g. by synthesis), or None if it cannot be read as UTF-8 now."""
    from verifier.text import normalise_text, read_regular

    try:  # a regular file only: a FIFO or device named by an error must not block the error's printing
        return normalise_text(read_regular(path, 1_000_000)[:1_000_000].decode("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None


def _source_lines(text: str) -> list[str]:
    # Lines as the parsers count them (after verifier.text.normalise_text): broken at
    # \r\n, \r and \n only (not at \f, \v or U+2028).
    return text.replace("\r\n", "\n").replace("\r", "\n").split("\n")


def render_diagnostic(diagnostic: Diagnostic, sources: Mapping[str, str],
                      lines_cache: dict[str, list[str] | None] | None = None) -> str:
    """Render ``file:line:col: error: message``, the source line with a caret, and notes.

    ``lines_cache`` (file -> its lines) lets many diagnostics share one split of each file."""
    cache: dict[str, list[str] | None] = {} if lines_cache is None else lines_cache
    lines: list[str] = []
    span = diagnostic.span
    if span is None:
        lines.append(f"bvverify: {diagnostic.severity}: {diagnostic.message}")
    else:
        lines.append(f"{span}: {diagnostic.severity}: {diagnostic.message}")
        if span.file not in cache:
            text = sources.get(span.file)
            if text is None:
                text = _read_quietly(span.file)
            cache[span.file] = None if text is None else _source_lines(text)
        source_lines = cache[span.file]
        if source_lines is not None and 1 <= span.line <= len(source_lines):
            source_line = source_lines[span.line - 1][:_SHOWN_LINE_CHARS].expandtabs(1)
            lines.append(f"    {source_line}")
            width = 1
            if span.end_line == span.line and span.end_column > span.column:
                width = min(span.end_column - span.column, _SHOWN_LINE_CHARS)
            if span.column <= _SHOWN_LINE_CHARS:
                lines.append("    " + " " * (span.column - 1) + "^" + "~" * (width - 1))
    lines.extend(f"note: {note}" for note in diagnostic.notes)
    return "\n".join(lines)


def render_error(error: SpecError) -> str:
    """Render the first :data:`verifier.limits.ERRORS_SHOWN` diagnostics of ``error``, then a count."""
    from verifier.limits import ERRORS_SHOWN

    cache: dict[str, list[str] | None] = {}
    parts = [render_diagnostic(d, error.sources, cache) for d in error.diagnostics[:ERRORS_SHOWN]]
    count = sum(1 for d in error.diagnostics if d.severity == "error")
    if len(error.diagnostics) > ERRORS_SHOWN:
        parts.append(f"... and {len(error.diagnostics) - ERRORS_SHOWN} more not shown")
    parts.append(f"{count} error{'s' if count != 1 else ''}")
    return "\n".join(parts)
