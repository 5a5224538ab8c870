"""How every input file's text is read: one line-splitting rule for the parsers and the error renderer."""

from __future__ import annotations

__all__ = ["normalise_text"]


def normalise_text(text: str) -> str:
    """``text`` as every parser and the error renderer read it: a leading byte-order mark dropped,
    and each line end (``\\r\\n``, a lone ``\\r`` or ``\\n``) a ``\\n``, so that the line of an
    error is the line an editor shows."""
    if text.startswith("\ufeff"):
        text = text[1:]
    if "\r" in text:
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    return text
