"""Lark's contextual lexer, started faster: its per-state scanners compiled terminal by terminal.

Lark's LALR parser lexes with one scanner per set of terminals a parser state accepts: a regular expression
that is the alternation ``(?P<A>a)|(?P<B>b)|...`` of those terminals, in lark's order, compiled when the state is
first reached (and, per state, a smaller one of the keywords a name-like terminal also matches).  Python's ``re``
compiles in Python, and a spec and its two imports reach 75 such sets: 15-25 ms of every ``check`` (issue 30),
spent compiling the same few dozen terminals again and again.

:func:`terminalwise` gives a lark parser's lexers a stand-in for the ``re`` module whose ``compile`` of such an
alternation compiles each terminal once (shared by every state) and matches them one after the other, in the
alternation's order, the first that matches winning; a terminal that is a plain string (a keyword, a mark) is not
compiled at all: it matches where the text starts with it.  That is what the alternation itself does: Python
tries the alternatives of ``A|B`` left to right and takes the first that matches, and as nothing follows an
alternative, the match it finds is the one its pattern alone finds.  ``lastgroup`` is the terminal's name either
way, and it is what lark reads of the match (a group's number, ``lastindex``, is not the alternation's).
``tests/test_lexing.py`` compares the tokens and errors with lark's own scanners.  Once a scanner has tried
:data:`WHOLE_AFTER` terminals it compiles the alternation itself and uses it from then on (a large file pays one
compile per state, as before, instead of matching terminal by terminal).  Anything else lark asks of the module
(a pattern of another form, another function) is the ``re`` module's own answer; ``match``'s answers are kept.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Mapping
from typing import Any

import lark

__all__ = ["WHOLE_AFTER", "terminalwise"]

WHOLE_AFTER = 2000
"""Terminal matches a scanner tries one by one before it compiles its whole alternation (about as long as that
compile takes, 0.1-0.5 ms)."""

_GROUPS = 100
"""Above this many groups lark expects ``compile`` to fail and splits the alternation (Python's former limit):
such a pattern is left to ``re``."""


def terminalwise(parser: lark.Lark) -> bool:
    """Give ``parser``'s lexers (lark's contextual lexer: one per parser state, and the root one) the terminal-by-
    terminal ``re`` of this module; whether the lexers were found (if not, the parser is left as it was)."""
    lexer = getattr(getattr(parser, "parser", None), "lexer", None)
    states = getattr(lexer, "lexers", None)
    if not isinstance(states, dict):
        return False
    lexers = [*states.values(), getattr(lexer, "root_lexer", None)]
    if any(getattr(one, "re", None) is not re for one in lexers):  # a lexer of another kind, or lark's regex option
        return False
    stand_in = _TerminalwiseRe({t.name: t.pattern.to_regexp() for t in parser.terminals},
                               {t.name: t.pattern.value for t in parser.terminals
                                if isinstance(t.pattern, lark.lexer.PatternStr) and not t.pattern.flags})
    for one in lexers:
        one.re = stand_in
    return True


class _TerminalwiseRe:
    """The ``re`` module for lark's scanners: :meth:`compile` of an alternation of named terminals is an
    :class:`_Alternation`; everything else is ``re``'s."""

    error = re.error

    def __init__(self, regexps: Mapping[str, str], literals: Mapping[str, str] | None = None):
        self._regexps = dict(regexps)
        self._literals = {name: text for name, text in (literals or {}).items()
                          if text and regexps.get(name) == re.escape(text)}
        self._compiled: dict[tuple[str, int], _Terminal] = {}
        self._matched: dict[tuple[str, str, int], re.Match[str] | None] = {}

    def match(self, pattern: str, string: str, flags: int = 0) -> re.Match[str] | None:
        """``re.match``, each answer kept: lark asks, for every state, whether each name-like terminal matches each
        keyword (``_create_unless``), the same few hundred questions 800 times in a spec and its imports."""
        key = (pattern, string, flags)
        if key not in self._matched:
            self._matched[key] = re.match(pattern, string, flags)
        return self._matched[key]

    def compile(self, pattern: object, flags: int = 0) -> object:
        parts = self._terminals(pattern) if isinstance(pattern, str) else None
        if parts is None or len(parts) > _GROUPS:
            return re.compile(pattern, flags)  # type: ignore[call-overload]
        return _Alternation(pattern, flags, [self._terminal(name, flags) for name in parts])  # type: ignore[arg-type]

    def _terminal(self, name: str, flags: int) -> _Terminal:
        key = (name, flags)
        if key not in self._compiled:
            pattern = f"(?P<{name}>{self._regexps[name]})"
            literal = self._literals.get(name) if flags == 0 else None
            self._compiled[key] = _Literal(name, literal, pattern) if literal is not None else re.compile(pattern, flags)
        return self._compiled[key]

    def _terminals(self, pattern: str) -> list[str] | None:
        """The terminals' names when ``pattern`` is exactly ``(?P<NAME>regexp)|...`` of the parser's terminals (each
        with its own regexp), else None."""
        names: list[str] = []
        at = 0
        while True:
            if not pattern.startswith("(?P<", at):
                return None
            close = pattern.find(">", at + 4)
            name = pattern[at + 4:close] if close > 0 else ""
            regexp = self._regexps.get(name)
            if regexp is None or name in names or not pattern.startswith(regexp + ")", close + 1):
                return None
            names.append(name)
            at = close + 1 + len(regexp) + 1
            if at == len(pattern):
                return names
            if pattern[at] != "|":
                return None
            at += 1

    def __getattr__(self, name: str) -> Any:
        return getattr(re, name)


class _Alternation:
    """A compiled ``(?P<A>a)|(?P<B>b)|...``: ``match`` and ``fullmatch`` try the terminals in order (the first that
    matches wins, as in the alternation) until :data:`WHOLE_AFTER` tries, then are the alternation's own, compiled
    (bound on the instance, so that lark calls them with no step of ours between: a large file lexes as fast as
    with lark's scanners)."""

    def __init__(self, pattern: str, flags: int, terminals: list[_Terminal]):
        self.pattern, self.flags = pattern, flags
        self._terminals = terminals
        self._tries = 0
        self._whole: re.Pattern[str] | None = None

    def whole(self) -> re.Pattern[str]:
        if self._whole is None:
            self._whole = re.compile(self.pattern, self.flags)
            self.match = self._whole.match  # type: ignore[method-assign]
            self.fullmatch = self._whole.fullmatch  # type: ignore[method-assign]
        return self._whole

    def match(self, string: str, pos: int = 0, endpos: int = sys.maxsize) -> _Found | None:
        if self._tries >= WHOLE_AFTER:
            return self.whole().match(string, pos, endpos)
        for terminal in self._terminals:
            self._tries += 1
            found = terminal.match(string, pos, endpos)
            if found is not None:
                return found
        return None

    def fullmatch(self, string: str, pos: int = 0, endpos: int = sys.maxsize) -> _Found | None:
        if self._tries >= WHOLE_AFTER:
            return self.whole().fullmatch(string, pos, endpos)
        for terminal in self._terminals:
            self._tries += 1
            found = terminal.fullmatch(string, pos, endpos)
            if found is not None:
                return found
        return None

    def __getattr__(self, name: str) -> Any:  # search, groupindex, ...: the alternation's own
        return getattr(self.whole(), name)


class _Literal:
    """A terminal that is a plain string (a keyword, a mark), its pattern ``(?P<NAME>escaped text)`` unflagged,
    matched without compiling it: ``string[pos:endpos]`` starts with the text (``match``) or is the text
    (``fullmatch``), exactly when the compiled pattern matches."""

    def __init__(self, name: str, text: str, pattern: str):
        self.name, self.text, self.pattern = name, text, pattern

    def match(self, string: str, pos: int = 0, endpos: int = sys.maxsize) -> _LiteralMatch | None:
        pos, endpos = _clamped(string, pos, endpos)
        return _LiteralMatch(self, string, pos, endpos) if string.startswith(self.text, pos, endpos) else None

    def fullmatch(self, string: str, pos: int = 0, endpos: int = sys.maxsize) -> _LiteralMatch | None:
        pos, endpos = _clamped(string, pos, endpos)
        return _LiteralMatch(self, string, pos, endpos) if string[pos:endpos] == self.text else None


def _clamped(string: str, pos: int, endpos: int) -> tuple[int, int]:
    """``pos`` and ``endpos`` as ``re`` reads them: each within ``0 .. len(string)``."""
    return max(0, min(pos, len(string))), max(0, min(endpos, len(string)))


class _LiteralMatch:
    """What a compiled literal's match would be: ``group(0)`` the text, ``lastgroup`` the terminal's name (all that
    lark reads), its span; anything else is the real match's, made when asked for."""

    __slots__ = ("_args", "_terminal", "lastgroup")

    def __init__(self, terminal: _Literal, string: str, pos: int, endpos: int):
        self._terminal, self._args = terminal, (string, pos, endpos)
        self.lastgroup = terminal.name

    def group(self, *indices: int | str) -> str | tuple[str, ...]:
        if indices in ((), (0,)):
            return self._terminal.text
        return self._real().group(*indices)

    def span(self, group: int | str = 0) -> tuple[int, int]:
        start = self._args[1]
        return (start, start + len(self._terminal.text)) if group in (0, 1, self.lastgroup) else self._real().span(group)

    def _real(self) -> re.Match[str]:
        string, pos, endpos = self._args
        found = re.compile(self._terminal.pattern).match(string, pos, endpos)
        assert found is not None, "a literal match that re does not find"
        return found

    def __getattr__(self, name: str) -> Any:
        return getattr(self._real(), name)


_Terminal = re.Pattern[str] | _Literal
_Found = re.Match[str] | _LiteralMatch
