"""Lark's contextual lexer, started faster: its per-state scanners compiled terminal by terminal.

Lark's LALR parser lexes with one scanner per set of terminals a parser state accepts: a regular expression
that is the alternation ``(?P<A>a)|(?P<B>b)|...`` of those terminals, in lark's order, compiled when the state is
first reached.  Python's ``re`` compiles in Python, and a spec and its two imports reach 75 such sets: 25 ms of
every ``check`` (a tenth of the run beyond the import floor, issue 30), spent compiling the same few dozen
terminals again and again.

:func:`terminalwise` gives a lark parser's lexers a stand-in for the ``re`` module whose ``compile`` of such an
alternation compiles each terminal once (shared by every state) and matches them one after the other, in the
alternation's order, the first that matches winning.  That is what the alternation itself does: Python tries
the alternatives of ``A|B`` left to right and takes the first that matches, and as nothing follows an
alternative, the match it finds is the one its pattern alone finds; ``lastgroup`` is the terminal's name either
way (:func:`tests.test_parser` compares the tokens of both lexers).  Once a scanner has tried
:data:`WHOLE_AFTER` terminals it compiles the alternation itself and uses it from then on (a large file pays
one compile per state, as before, instead of matching terminal by terminal).  Anything else lark asks of the
module (a pattern of another form, another method) is the ``re`` module's own answer.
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
    stand_in = _TerminalwiseRe({t.name: t.pattern.to_regexp() for t in parser.terminals})
    for one in lexers:
        one.re = stand_in
    return True


class _TerminalwiseRe:
    """The ``re`` module for lark's scanners: :meth:`compile` of an alternation of named terminals is an
    :class:`_Alternation`; everything else is ``re``'s."""

    error = re.error

    def __init__(self, regexps: Mapping[str, str]):
        self._regexps = dict(regexps)
        self._compiled: dict[tuple[str, int], re.Pattern[str]] = {}

    def compile(self, pattern: object, flags: int = 0) -> object:
        parts = self._terminals(pattern) if isinstance(pattern, str) else None
        if parts is None or len(parts) > _GROUPS:
            return re.compile(pattern, flags)  # type: ignore[call-overload]
        return _Alternation(pattern, flags, [self._terminal(name, flags) for name in parts])  # type: ignore[arg-type]

    def _terminal(self, name: str, flags: int) -> re.Pattern[str]:
        key = (name, flags)
        if key not in self._compiled:
            self._compiled[key] = re.compile(f"(?P<{name}>{self._regexps[name]})", flags)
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
    matches wins, as in the alternation) until :data:`WHOLE_AFTER` tries, then use the alternation compiled."""

    def __init__(self, pattern: str, flags: int, terminals: list[re.Pattern[str]]):
        self.pattern, self.flags = pattern, flags
        self._terminals = terminals
        self._tries = 0
        self._whole: re.Pattern[str] | None = None

    def whole(self) -> re.Pattern[str]:
        if self._whole is None:
            self._whole = re.compile(self.pattern, self.flags)
        return self._whole

    def match(self, string: str, pos: int = 0, endpos: int = sys.maxsize) -> re.Match[str] | None:
        if self._whole is not None or self._tries >= WHOLE_AFTER:
            return self.whole().match(string, pos, endpos)
        for terminal in self._terminals:
            self._tries += 1
            found = terminal.match(string, pos, endpos)
            if found is not None:
                return found
        return None

    def fullmatch(self, string: str, pos: int = 0, endpos: int = sys.maxsize) -> re.Match[str] | None:
        if self._whole is not None or self._tries >= WHOLE_AFTER:
            return self.whole().fullmatch(string, pos, endpos)
        for terminal in self._terminals:
            self._tries += 1
            found = terminal.fullmatch(string, pos, endpos)
            if found is not None:
                return found
        return None

    def __getattr__(self, name: str) -> Any:  # search, groupindex, ...: the alternation's own
        return getattr(self.whole(), name)
