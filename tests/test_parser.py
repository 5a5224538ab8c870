"""Parser and resolver: the published spec, guard precedence, tables, notes, spans, and fuzzing."""

from __future__ import annotations

import functools
import importlib.resources
import itertools
import re
import shutil
from pathlib import Path

import lark
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.lark import from_lark

from conftest import MINI_SPEC, REPO
from verifier import model as m
from verifier.lang import parser as p
from verifier.errors import SpecError, render_error
from verifier.lang.loader import load_files, load_spec
from verifier.concrete.logic import evaluate, render
from verifier.lang.resolve import resolve

OPPORTUNIST = REPO / "spec" / "opportunist.spec"
OPPORTUNIST_TEXT = OPPORTUNIST.read_text("utf-8")


@functools.cache
def opportunist_files() -> tuple[p.ParsedFile, ...]:
    return tuple(load_files(OPPORTUNIST))


def guard(expr: str) -> m.Expr:
    parsed = p.parse_text(f"actuation exclusive {{ case (L-,R+) when {expr} }}", "guard.spec")
    (actuation,) = parsed.declarations
    assert isinstance(actuation, p.ActuationDecl)
    result = actuation.cases[0].guard
    assert result is not None
    return result


# The published spec ---------------------------------------------------------------


def test_opportunist_resolves() -> None:
    v = load_spec(OPPORTUNIST)
    assert v.name == "Opportunist"
    assert [r.id for r in v.requirements] == ["PERCEIVE", "FOLLOW", "CAUTIOUS", "RETREAT"]
    assert [s.id for s in v.scenarios] == ["RLD", "RLS", "RLA", "LRD", "LRS", "LRA"]
    assert [q.id for q in v.partitions] == ["perception", "horizontal", "depth"]
    assert {q.id: q.parent for q in v.partitions} == {"perception": None, "horizontal": "perception", "depth": "perception"}
    assert [n.id for n in v.circuit.neurons] == [*"1234567", *"ABCD"]
    assert v.circuit.outputs == ("A", "B", "C", "D")
    assert [s.id for s in v.circuit.sensors] == ["bR", "bC", "bL", "rng"]
    assert v.circuit.sensors[0].sector == "R" and v.circuit.sensors[3].sector is None
    circuit_file = Path(__file__).resolve().parent.parent / "models" / "opportunist" / "circuit.bvm"
    lines = circuit_file.read_text("utf-8").splitlines()
    assert len(v.circuit.synapses) == sum(1 for line in lines if line.lstrip().startswith("synapse "))
    assert all(n.threshold is not None and n.threshold >= 1 for n in v.circuit.neurons)
    assert v.actuation.mode is m.ActuationMode.EXCLUSIVE
    assert [c.id for c in v.actuation.cases] == ["(L-,R-)", "(L-,R+)", "(L+,R-)", "otherwise"]
    assert v.stimulus is not None and v.stimulus.sectors == ("R", "C", "L") and v.stimulus.window == 4
    assert v.synth is not None and v.synth.output_file == "models/opportunist/circuit.bvm"
    assert v.scenario("RLD").action == m.WheelAction("-", "+")
    assert v.scenario("RLD").motion == m.Motion(m.Horizontal.RIGHT_TO_LEFT, m.Depth.DISTANCING)
    assert [Path(f).name for f in v.imports] == ["crossing.bvm", "circuit.bvm"]


def test_opportunist_equation_1_as_printed() -> None:
    v = load_spec(OPPORTUNIST)
    guards = {c.id: render(c.guard) for c in v.actuation.cases if c.guard is not None}
    assert guards == {"(L-,R-)": "A and B and C", "(L-,R+)": "not C and D and (A xor B)", "(L+,R-)": "A and not B and (C xor D)"}


# Guard precedence: not > and > xor > or, binary operators left-associative ----------------


PRECEDENCE = [
    ("a or b and c", lambda a, b, c, d: a or (b and c)),
    ("a and b or c", lambda a, b, c, d: (a and b) or c),
    ("a xor b and c", lambda a, b, c, d: a != (b and c)),
    ("a and b xor c", lambda a, b, c, d: (a and b) != c),
    ("a or b xor c", lambda a, b, c, d: a or (b != c)),
    ("a xor b or c", lambda a, b, c, d: (a != b) or c),
    ("not a and b", lambda a, b, c, d: (not a) and b),
    ("not a xor b", lambda a, b, c, d: (not a) != b),
    ("not a or b", lambda a, b, c, d: (not a) or b),
    ("not not a", lambda a, b, c, d: a),
    ("not (a or b)", lambda a, b, c, d: not (a or b)),
    ("(a or b) and c", lambda a, b, c, d: (a or b) and c),
    ("a or b xor c and not d", lambda a, b, c, d: a or (b != (c and not d))),
    ("a and b xor c or d", lambda a, b, c, d: ((a and b) != c) or d),
    ("a xor b xor c", lambda a, b, c, d: (a != b) != c),
    ("not c and d and (a xor b)", lambda a, b, c, d: (not c) and d and (a != b)),
]


@pytest.mark.parametrize(("text", "meaning"), PRECEDENCE, ids=[t for t, _ in PRECEDENCE])
def test_guard_precedence(text: str, meaning) -> None:  # type: ignore[no-untyped-def]
    expr = guard(text)
    for values in itertools.product([False, True], repeat=4):
        env = dict(zip("abcd", values))
        assert evaluate(expr, env) == meaning(*values), (text, env)


def test_guard_tree_shape() -> None:
    a, b, c = m.Ref("a"), m.Ref("b"), m.Ref("c")
    assert guard("a or b and c") == m.BinOp("or", a, m.BinOp("and", b, c))
    assert guard("a xor b or c") == m.BinOp("or", m.BinOp("xor", a, b), c)
    assert guard("not a and b") == m.BinOp("and", m.Not(a), b)
    assert guard("a and b and c") == m.BinOp("and", m.BinOp("and", a, b), c)  # left-associative
    assert guard("a or (b or c)") == m.BinOp("or", a, m.BinOp("or", b, c))


def test_guard_render_reads_back_the_same() -> None:
    for text, _ in PRECEDENCE:
        expr = guard(text)
        assert guard(render(expr)) == expr


def test_numeric_neuron_ids_in_guards() -> None:
    assert guard("1 and not 2") == m.BinOp("and", m.Ref("1"), m.Not(m.Ref("2")))


# Tables, notes ------------------------------------------------------------------------


def test_blank_cells_read_as_zero() -> None:
    v = load_spec(OPPORTUNIST)
    (table,) = v.tables
    assert table.columns == (*"1234567", *"ABCD")
    rld = table.rows[0]
    assert rld.scenario == "RLD"
    assert [(c.column, c.value, c.blank) for c in rld.cells[:3]] == [("1", 0, True), ("2", 1, False), ("3", 0, True)]
    assert all(c.value == 0 for c in rld.cells if c.blank)
    assert [c.value for c in rld.aggregates] == [5] and not rld.aggregates[0].blank
    assert table.aggregates[0].id == "Σ" and table.aggregates[0].function == "sum"
    assert table.aggregates[0].columns == ()  # sum(all)


def test_explicit_zero_is_not_blank() -> None:
    parsed = p.parse_text("table T { columns A B\n row S: 0 . }", "t.spec")
    (t,) = parsed.declarations
    assert isinstance(t, p.TableDecl)
    assert [(c.value, c.blank) for c in t.rows[0].cells] == [(0, False), (0, True)]


def test_aggregate_over_named_columns() -> None:
    parsed = p.parse_text('table T { columns A B C\n aggregate n "spiking" = count_nonzero(A, C)\n row S: 1 . 2 | 2 }', "t.spec")
    (t,) = parsed.declarations
    assert isinstance(t, p.TableDecl)
    agg = t.aggregates[0]
    assert (agg.id, agg.meaning, agg.function, [c.name for c in agg.columns]) == ("n", "spiking", "count_nonzero", ["A", "C"])


def test_notes_join_strings_and_whitespace() -> None:
    parsed = p.parse_text('note a "one\n   two"  "three"\nbehaviour { requirement R "x"\n "y" }', "n.spec")
    note, behaviour = parsed.declarations
    assert isinstance(note, m.Note) and note.id == "a" and note.text == "one two three"
    assert isinstance(behaviour, p.BehaviourDecl) and behaviour.requirements[0].text == "x y"


def test_string_escapes() -> None:
    (note,) = p.parse_text(r'note a "say \"hi\" \\ ok"', "n.spec").declarations
    assert isinstance(note, m.Note) and note.text == 'say "hi" \\ ok'


def test_opportunist_notes() -> None:
    v = load_spec(OPPORTUNIST)
    assert [n.id for n in v.notes][:3] == ["source", "table1", "sigma"]
    assert "\n" not in v.notes[0].text and "  " not in v.notes[0].text
    assert v.notes[1].text.startswith("Table 1 is transcribed cell by cell as printed. A cell printed blank")


# Spans -----------------------------------------------------------------------------------


def test_spans_present() -> None:
    v = load_spec(OPPORTUNIST)
    file = v.file
    lines = OPPORTUNIST_TEXT.split("\n")

    def at(span: m.Span | None, text: str) -> None:
        assert span is not None and span.file == file
        assert lines[span.line - 1][span.column - 1 :].startswith(text), (span, text)

    at(v.span, "vehicle Opportunist")
    at(v.requirements[1].span, "FOLLOW")
    at(v.scenario("LRA").span, "LRA")
    at(v.scenario("LRA").action_span, "(L-,R-)")
    at(v.partitions[2].span, "depth")
    at(v.neuron("5").span, "5 in depth")
    at(v.circuit.sensors[3].span, "rng range")
    at(v.actuation.cases[1].span, "(L-,R+) when")
    at(v.tables[0].rows[2].cells[0].span, "2 1 . . 2")
    at(v.tables[0].rows[2].aggregates[0].span, "6")
    circuit_file = [f for f in v.imports if f.endswith("circuit.bvm")][0]
    syn = v.circuit.synapses[0]
    assert syn.span is not None and syn.span.file == circuit_file and syn.span.line >= 1


def _strip_comments(text: str) -> str:
    # no '#' inside the spec's strings
    return re.sub(r"#[^\n]*", "", text)


def _reformat(text: str) -> str:
    """The same tokens laid out differently: whitespace runs outside strings become other whitespace."""
    out = []
    layouts = itertools.cycle(["  ", "\n\n\t", " ", "\n  # a comment\n", "\t \n"])
    for part in re.split(r'("(?:[^"\\]|\\.)*")', _strip_comments(text)):
        if part.startswith('"'):
            out.append(part.replace(" ", "\n      ", 1))  # whitespace inside strings is normalized too
        else:
            out.append(re.sub(r"\s+", lambda _: next(layouts), part))
    return "# reformatted\n\n" + "".join(out)


def test_spans_are_not_part_of_equality() -> None:
    files = opportunist_files()
    original = resolve(list(files))
    text = _reformat(OPPORTUNIST_TEXT)
    assert text != OPPORTUNIST_TEXT
    reformatted = resolve([p.parse_text(text, files[0].file), *files[1:]])
    assert reformatted == original
    assert reformatted.requirements[0].span != original.requirements[0].span
    assert reformatted.actuation.cases[1].guard == original.actuation.cases[1].guard


def test_differences_do_show_in_equality() -> None:
    files = opportunist_files()
    original = resolve(list(files))
    text = OPPORTUNIST_TEXT.replace("row LRA: 1 . 1 1 1 2 .", "row LRA: 1 . 1 1 1 2 0")
    changed = resolve([p.parse_text(text, files[0].file), *files[1:]])
    assert changed != original  # a printed blank and a printed 0 are different transcriptions


# Fuzzing: the only outcomes are a model or a SpecError with located diagnostics -----------------

TOKENS = [
    "vehicle",
    "note",
    "import",
    "behaviour",
    "requirement",
    "scenario",
    "motion",
    "action",
    "exercises",
    "partitions",
    "partition",
    "within",
    "realizes",
    "circuit",
    "sensor",
    "bearing",
    "range",
    "neuron",
    "in",
    "threshold",
    "synapse",
    "->",
    "excitatory",
    "inhibitory",
    "weight",
    "delay",
    "output",
    "readout",
    ">=",
    "actuation",
    "exclusive",
    "ordered",
    "case",
    "otherwise",
    "when",
    "traces",
    "and",
    "or",
    "xor",
    "not",
    "table",
    "columns",
    "aggregate",
    "sum",
    "count_nonzero",
    "all",
    "row",
    ":",
    "|",
    ".",
    "..",
    "=",
    "stimulus",
    "window",
    "sectors",
    "proximity",
    "intensity",
    "max",
    "synth",
    "thresholds",
    "weights",
    "delays",
    "allow",
    "outputs",
    "{",
    "}",
    "(",
    ")",
    ",",
    '"',
    '"x"',
    "#",
    "\n",
    " ",
    "\t",
    "\r",
    "\x0c",
    "0",
    "1",
    "-1",
    "99",
    "9" * 30,
    "A",
    "5",
    "R",
    "Z",
    "FOLLOW",
    "RLD",
    "depth",
    "(L-,R+)",
    "(L+,R+)",
    "right_to_left",
    "distancing",
    "é",
    "Σ",
    "\\",
    "\x00",
    "\ufeff",
    "\u2028",
    '"models/../x"',
    '"../../x"',
]

mutation = st.one_of(
    st.tuples(st.just("delete"), st.floats(0, 1), st.integers(1, 40)),
    st.tuples(st.just("insert"), st.floats(0, 1), st.sampled_from(TOKENS) | st.text(max_size=3)),
    st.tuples(st.just("replace"), st.floats(0, 1), st.sampled_from(TOKENS)),
    st.tuples(st.just("swap"), st.floats(0, 1), st.floats(0, 1)),
)


def mutate(text: str, ops: list[tuple]) -> str:  # type: ignore[type-arg]
    for op, where, arg in ops:
        pos = int(where * len(text))
        if op == "delete":
            text = text[:pos] + text[pos + arg :]
        elif op == "insert":
            text = text[:pos] + arg + text[pos:]
        elif op == "replace":  # the word at pos becomes another token
            words = list(re.finditer(r"\S+", text))
            if words:
                w = words[min(int(where * len(words)), len(words) - 1)]
                text = text[: w.start()] + arg + text[w.end() :]
        else:  # swap two lines
            lines = text.split("\n")
            i, j = int(where * (len(lines) - 1)), int(arg * (len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
            text = "\n".join(lines)
    return text


def assert_clean_outcome(texts: dict[str, str], run) -> None:  # type: ignore[no-untyped-def]
    """``run()`` must return a Vehicle or raise SpecError whose diagnostics are located (or say why not)."""
    try:
        vehicle = run()
    except SpecError as error:
        assert error.diagnostics
        for d in error.diagnostics:
            assert d.message.strip()
            if d.span is None:
                continue  # an explicit no-span message (e.g. a file that cannot be read)
            assert d.span.file, d
            assert d.span.line >= 1 and d.span.column >= 1, d
            if d.span.file in texts:
                assert d.span.line <= texts[d.span.file].count("\n") + 1, d
        rendered = render_error(error)
        assert rendered.splitlines()[-1].endswith(("error", "errors"))
    else:
        assert isinstance(vehicle, m.Vehicle)


FUZZ = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@FUZZ
@given(which=st.sampled_from([0, 0, 0, 1, 2]), ops=st.lists(mutation, min_size=1, max_size=6))
def test_fuzz_mutated_opportunist(which: int, ops: list[tuple]) -> None:  # type: ignore[type-arg]
    files = list(opportunist_files())
    target = files[which]
    text = mutate(target.text, ops)
    texts = {f.file: f.text for f in files} | {target.file: text}

    def run() -> m.Vehicle:
        files[which] = p.parse_text(text, target.file)
        return resolve(files)

    assert_clean_outcome(texts, run)


@pytest.fixture(scope="module")
def fuzz_project(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("fuzz")
    shutil.copytree(REPO / "models", root / "models")
    (root / "spec").mkdir()
    return root


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(ops=st.lists(mutation, min_size=1, max_size=4), base=st.sampled_from([OPPORTUNIST_TEXT, MINI_SPEC]))
def test_fuzz_through_the_loader(fuzz_project: Path, ops: list[tuple], base: str) -> None:  # type: ignore[type-arg]
    spec = fuzz_project / "spec" / "fuzz.spec"
    text = mutate(base, ops)
    spec.write_bytes(text.encode("utf-8", errors="surrogatepass"))
    assert_clean_outcome({}, lambda: load_spec(spec))


def _grammar() -> lark.Lark:
    text = importlib.resources.files("verifier.lang").joinpath("grammar.lark").read_text("utf-8")
    # Built without the parser's cache: a cached Lark object has no .grammar, which from_lark needs.
    return lark.Lark(text, parser="lalr")


def _grammar_strategy() -> st.SearchStrategy[str]:
    """Sentences of the grammar, each terminal followed by whitespace so that keywords and names do not glue."""
    g = _grammar()
    names = st.sampled_from(["A", "B", "C", "D", "5", "R", "FOLLOW", "RLD", "depth", "p", "q", "x"])
    explicit: dict[str, st.SearchStrategy[str]] = {
        "ID": names.filter(lambda s: not s.isdigit()),
        "INT": st.sampled_from(["0", "1", "2", "3", "-1", "16", "17", "999999"]),
        # a decimal has at most 16 significant digits (parser.MAX_DECIMAL_CHARS; a longer one is a located
        # error, tested on its own): the regex alone draws numbers like 100000000000.00001
        "NUMBER": st.sampled_from(["0", "1", "0.3", "0.8", "2.5", "100", "0000.000"]),
        "STRING": st.sampled_from(['"x"', '"models/stimulus/crossing.bvm"', '"a \\" b"', '""']),
        "WS": st.sampled_from([" ", "\n", "\t\n"]),
        "COMMENT": st.just("# c\n"),
        "WHEEL": st.sampled_from(["(L-,R+)", "(L+,R-)", "(L-,R-)", "( L + , R + )"]),
    }
    for t in g.terminals:
        if t.name in explicit:
            continue
        if isinstance(t.pattern, lark.lexer.PatternStr):
            explicit[t.name] = st.just(t.pattern.value)
        else:  # keyword alternations such as (?:bearing|range)
            explicit[t.name] = st.from_regex(t.pattern.to_regexp(), fullmatch=True, alphabet=st.characters(codec="ascii"))
    spaced = {k: v.map(lambda s: s + " ") for k, v in explicit.items()}
    return from_lark(g, explicit=spaced)


def test_from_lark_sentences_parse() -> None:
    """Sanity: what from_lark generates is accepted by the parser (apart from resolver errors)."""
    strategy = _grammar_strategy()

    @settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(strategy)
    def inner(text: str) -> None:
        try:
            p.parse_text(text, "g.spec")
        except SpecError as error:  # only a number too long can stop a sentence of the grammar
            pytest.fail(f"{text!r}: {render_error(error)}")

    inner()


@FUZZ
@given(data=st.data())
def test_fuzz_grammar_sentences(data: st.DataObject) -> None:
    text = data.draw(_GRAMMAR_STRATEGY)
    assert_clean_outcome({"g.spec": text}, lambda: resolve([p.parse_text(text, "g.spec")]))


_GRAMMAR_STRATEGY = _grammar_strategy()


def test_readme_holds_the_grammar_verbatim() -> None:
    readme = (REPO / "spec" / "README.md").read_text("utf-8")
    grammar = importlib.resources.files("verifier.lang").joinpath("grammar.lark").read_text("utf-8")
    assert f"```lark\n{grammar}```\n" in readme


def test_regression_threshold_statement_after_a_neuron_without_threshold() -> None:
    # found by the from_lark property: `neuron A` followed by a threshold statement used to be
    # read as an inline threshold missing its number (an LALR shift/reduce choice)
    from verifier.lang.parser import NeuronDecl, ThresholdDecl, parse_text

    parsed = parse_text("circuit { neuron A\n  set threshold A 2\n  neuron B in p threshold 3 }", "t.spec")
    items = parsed.declarations[0].items  # type: ignore[union-attr]
    assert [type(i) for i in items] == [NeuronDecl, ThresholdDecl, NeuronDecl]
    assert items[0].threshold is None and items[1].value == 2 and items[2].threshold[0] == 3


def test_a_contract_number_is_limited_by_its_significant_digits() -> None:
    # found by the grammar fuzzer: 0000.000000000000 is 17 characters but the number 0
    from verifier.lang.parser import parse_text

    text = 'behaviour {{ contract c {{ episode run guarantee clearance > {} exercises R }} }}'
    parse_text(text.format("0000.000000000000"), "n.spec")
    with pytest.raises(SpecError, match="17 significant digits"):
        parse_text(text.format("1234567890.1234567"), "n.spec")


def test_the_statements_not_walked_for_guards_can_hold_none() -> None:
    """``_check_guard_depth`` skips the subtrees of :data:`verifier.lang.parser._NO_GUARD_BELOW` (issue 30: a tenth of
    a large circuit's parse): by the grammar, no rule below any of them reaches ``expr``, and each is a rule."""
    rules = p._parser().rules
    below: dict[str, set[str]] = {}
    for rule in rules:
        below.setdefault(rule.origin.name, set()).update(s.name for s in rule.expansion if not s.is_term)

    def reaches(start: str) -> set[str]:
        seen, todo = set(), [start]
        while todo:
            name = todo.pop()
            if name not in seen:
                seen.add(name)
                todo.extend(below.get(name, ()))
        return seen

    assert "expr" in reaches("case") and "expr" in reaches("start")
    for name in p._NO_GUARD_BELOW:
        assert name in below, name
        assert "expr" not in reaches(name), name


def _unquote_char_by_char(token: str) -> str:
    """The string rule of spec/README.md, read one character at a time (``\\n``, ``\\t``, ``\\`` + any other
    character: that character; then the whitespace runs made single spaces)."""
    body, out, i = token[1:-1], [], 0
    while i < len(body):
        if body[i] == "\\" and i + 1 < len(body):
            out.append({"n": "\n", "t": "\t"}.get(body[i + 1], body[i + 1]))
            i += 2
        else:
            out.append(body[i])
            i += 1
    return " ".join("".join(out).split())


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet=st.sampled_from(list('ab \t\n\\"nt\u00e9\u2028')), max_size=20))
def test_unquote_reads_a_string_as_the_rule_says(body: str) -> None:
    """With or without escapes (the parser copies a string without one whole: issue 30)."""
    assert p._unquote(f'"{body}"') == _unquote_char_by_char(f'"{body}"')
