"""The parser's terminal-by-terminal scanners (verifier/lang/lexing.py) lex exactly as lark's own: the same tokens
(type, text, place) and the same errors, on every committed file, on mutated and on generated specs."""

from __future__ import annotations

import importlib.resources
import re
from pathlib import Path

import lark
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import REPO
from test_parser import _GRAMMAR_STRATEGY, OPPORTUNIST_TEXT, mutate, mutation
from verifier.lang import lexing
from verifier.lang import parser as p

COMMITTED = sorted(path for pattern in ("*.spec", "*.bvm") for path in REPO.glob(f"**/{pattern}")
                   if ".venv" not in path.parts and "fuzz-failures" not in path.parts)


def _plain() -> lark.Lark:
    """The parser exactly as :func:`verifier.lang.parser._parser` builds it, with lark's own scanners."""
    grammar = importlib.resources.files("verifier.lang").joinpath("grammar.lark").read_text("utf-8")
    return lark.Lark(grammar, parser="lalr", propagate_positions=True, maybe_placeholders=False)


PLAIN = _plain()
SWITCHING = _plain()  # terminal by terminal for 3 tries (in _same), then each state's whole alternation
assert lexing.terminalwise(SWITCHING)


def _outcome(parser: lark.Lark, text: str) -> object:
    """Every token of the parse (type, text, start, end) in the tree's shape, or the error and where it is."""
    try:
        tree = parser.parse(text)
    except lark.exceptions.UnexpectedInput as error:
        token = getattr(error, "token", None)
        return (type(error).__name__, error.line, error.column, getattr(error, "pos_in_stream", None),
                sorted(getattr(error, "expected", None) or getattr(error, "allowed", None) or ()),
                None if token is None else (token.type, str(token), token.line, token.column))

    def shape(node: object) -> object:
        if isinstance(node, lark.Token):
            return (node.type, str(node), node.line, node.column, node.end_line, node.end_column, node.start_pos,
                    node.end_pos)
        assert isinstance(node, lark.Tree)
        return (str(node.data), [shape(child) for child in node.children])

    return shape(tree)


def _same(text: str) -> None:
    """The parser's outcome is lark's, and so is that of a parser whose scanners switch to their whole alternation
    after 3 tries."""
    expected = _outcome(PLAIN, text)
    assert _outcome(p._parser(), text) == expected
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(lexing, "WHOLE_AFTER", 3)
        assert _outcome(SWITCHING, text) == expected


def test_the_parsers_keywords_are_matched_as_literals() -> None:
    """The grammar's plain-string terminals (its keywords and marks) are the literal path's, the others compiled."""
    stand_in = p._parser().parser.lexer.root_lexer.re
    literal = {t.name for t in p._parser().terminals if isinstance(t.pattern, lark.lexer.PatternStr)}
    assert literal and set(stand_in._literals) == literal


def test_the_parser_lexes_terminal_by_terminal() -> None:
    """The speed-up is in place: every state's scanner of the parser is the stand-in's (if lark changes the
    structure :func:`lexing.terminalwise` looks for, this fails rather than the speed-up silently going away)."""
    lexer = p._parser().parser.lexer
    assert all(isinstance(one.re, lexing._TerminalwiseRe) for one in [*lexer.lexers.values(), lexer.root_lexer])


@pytest.mark.parametrize("path", COMMITTED, ids=lambda path: str(path.relative_to(REPO)))
def test_every_committed_file_lexes_as_with_larks_scanners(path: Path) -> None:
    _same(path.read_text("utf-8"))


FUZZ = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@FUZZ
@given(ops=st.lists(mutation, min_size=1, max_size=6))
def test_mutated_specs_lex_and_fail_as_with_larks_scanners(ops: list[tuple]) -> None:  # type: ignore[type-arg]
    _same(mutate(OPPORTUNIST_TEXT, ops))


@FUZZ
@given(text=_GRAMMAR_STRATEGY)
def test_generated_specs_lex_as_with_larks_scanners(text: str) -> None:
    _same(text)


LITERALS = {"KW": "ab", "ARROW": "->", "DASH": "-", "DOTS": ".."}
ALTERNATION = [("NAME", "[a-z]+"), ("NUM", "-?[0-9]+(\\.[0-9]+)?"), ("WS", "(?:[ \t\n])+"),
               *((name, re.escape(text)) for name, text in LITERALS.items())]


@settings(max_examples=300, deadline=None)
@given(text=st.text(alphabet="ab-0.9> \nz", max_size=12), order=st.permutations(ALTERNATION),
       literal=st.booleans())
def test_an_alternation_matches_as_re_does(text: str, order: list[tuple[str, str]], literal: bool) -> None:
    """At every position (also before the text and past its end), ``match`` and ``fullmatch`` find what ``re``'s
    compiled alternation finds (the same text, terminal and span), in whatever order the terminals come, with the
    plain strings matched as literals or compiled."""
    stand_in = lexing._TerminalwiseRe(dict(ALTERNATION), LITERALS if literal else None)
    pattern = "|".join(f"(?P<{name}>{regexp})" for name, regexp in order)
    ours, theirs = stand_in.compile(pattern), re.compile(pattern)
    assert isinstance(ours, lexing._Alternation)

    def seen(found: object) -> object:
        if found is None:
            return None
        assert isinstance(found, (re.Match, lexing._LiteralMatch))
        return (found.group(0), found.group(), found.lastgroup, found.span(), found.span(found.lastgroup or 0),
                found.start(), found.end())  # not lastindex: a group's number is its place in the alternation

    for pos in range(-1, len(text) + 2):
        for endpos in (len(text) - 1, len(text) + 5, -1):
            assert seen(ours.match(text, pos, endpos)) == seen(theirs.match(text, pos, endpos)), (pos, endpos)
        assert seen(ours.match(text, pos)) == seen(theirs.match(text, pos))
        assert seen(ours.fullmatch(text, pos)) == seen(theirs.fullmatch(text, pos))
    assert seen(ours.fullmatch(text)) == seen(theirs.fullmatch(text))
    keyword = next(iter(LITERALS.values()))
    assert seen(stand_in.match("[a-z]+", keyword)) == seen(re.match("[a-z]+", keyword))  # lark's _get_match


def test_other_patterns_are_left_to_re() -> None:
    many = lexing._TerminalwiseRe({f"X{i}": "x" for i in range(101)})
    assert isinstance(many.compile("|".join(f"(?P<X{i}>x)" for i in range(100))), lexing._Alternation)
    assert isinstance(many.compile("|".join(f"(?P<X{i}>x)" for i in range(101))), re.Pattern)
    stand_in = lexing._TerminalwiseRe(dict(ALTERNATION))
    for pattern in ["ab", "(?P<KW>ab)|(?P<NAME>[a-z])", "(?P<KW>ab)|", "(?P<KW>ab)(?P<NAME>[a-z]+)",
                    "(?P<OTHER>x)"]:
        assert isinstance(stand_in.compile(pattern), re.Pattern), pattern
    with pytest.raises(re.error):  # re's own error, as lark would get it
        stand_in.compile("(?P<KW>ab)|(?P<KW>ab)")
    assert stand_in.match("a+", "aa").group(0) == "aa" and stand_in.error is re.error


def test_a_long_file_lexes_as_with_larks_scanners_once_the_scanners_are_whole() -> None:
    """Past :data:`lexing.WHOLE_AFTER` tries a scanner is its compiled alternation (a large file pays one compile per
    state, as with lark's own): the tokens stay lark's."""
    text = "\n".join([OPPORTUNIST_TEXT] * 8)
    parser = _plain()
    assert lexing.terminalwise(parser)
    assert _outcome(parser, text) == _outcome(PLAIN, text)
    scanners = [one._scanner for one in parser.parser.lexer.lexers.values() if one._scanner is not None]
    assert any(mre._whole is not None for scanner in scanners for mre in scanner._mres)
