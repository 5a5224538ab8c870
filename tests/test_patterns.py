"""Window patterns have one meaning: the concrete one (verifier.concrete.patterns) and the solver's
(verifier.smt.patterns) agree on every window of a stimulus model, for every class in its general meaning,
every trend, every sweep, every unclassified kind and a set of intent patterns; and the obligations built on
them (intent, exhaustive) catch what they claim to catch, each checked on the unmutated spec too."""

from __future__ import annotations

import itertools
import shutil
from pathlib import Path

import pytest
import z3

from verifier import model as m
from verifier.concrete import patterns as concrete
from verifier.obligations.runner import run_checks
from verifier.counterexamples import IntentFailure, Unclassified
from verifier.errors import SpecError
from verifier.lang.loader import load_spec
from verifier.results import Status
from verifier.smt import patterns as symbolic

REPO = Path(__file__).resolve().parent.parent


def _stimulus(levels: int, window: int) -> m.Stimulus:
    published = load_spec(str(REPO / "spec" / "opportunist.spec")).stimulus
    assert published is not None
    return m.Stimulus(published.id, window, published.sectors, published.proximity, levels)


def _intent(stimulus: m.Stimulus, steps: str, trend: m.Trend = m.Trend.ANY, sweep: m.Sweep = m.Sweep.ANY) -> m.Intent:
    parsed = []
    for text in steps.split():
        if text == "*":
            parsed.append(m.PatternStep(text, anything=True))
        elif text == "?":
            parsed.append(m.PatternStep(text, any_in_view=True))
        else:
            parts = text.split("|")
            parsed.append(m.PatternStep(text, out_of_view="_" in parts, sectors=tuple(
                (p[0], int(p[1:]) if p[1:] else None) for p in parts if p != "_")))
    return m.Intent("i", "", tuple(parsed), trend, m.WheelAction.parse("(L-,R-)"), (), sweep=sweep)


@pytest.mark.parametrize(("levels", "window"), [(2, 4), (3, 3)])
def test_the_concrete_and_the_solver_meanings_agree_on_every_window(levels: int, window: int) -> None:
    stimulus = _stimulus(levels, window)
    ctx = z3.Context()
    mate, _ = symbolic.free_window(stimulus, ctx)
    shape = symbolic.Shape(stimulus, mate, ctx)
    motions = [m.Motion(h, d) for h in m.Horizontal for d in m.Depth]
    intents = [_intent(stimulus, " ".join(["*"] * window), trend) for trend in m.Trend]
    intents += [_intent(stimulus, " ".join(["*"] * window), sweep=sweep) for sweep in m.Sweep]
    intents += [_intent(stimulus, " ".join(["R|_"] + ["?"] + ["C2|L"] * (window - 2)), m.Trend.FALLING),
                _intent(stimulus, " ".join(["_"] + ["*"] * (window - 1)), m.Trend.CONSTANT, m.Sweep.STAYS)]
    formulas = {("class", mo): symbolic.class_formula(shape, mo) for mo in motions}
    formulas.update({("intent", k): symbolic.pattern_formula(shape, i) for k, i in enumerate(intents)})
    unclassified = z3.And(symbolic.in_view_term(shape), z3.Not(z3.Or(*[formulas[("class", mo)] for mo in motions])))
    formulas.update({("kind", name): z3.And(unclassified, f) for name, f in symbolic.kind_formulas(shape).items()})
    codes = {s: k for k, s in enumerate(stimulus.sectors, start=1)}
    positions = [(None, 0)] + [(s, lv) for s in stimulus.sectors for lv in range(1, levels + 1)]
    seen_kinds: set[str] = set()
    for track in itertools.product(positions, repeat=window):
        pairs = []
        for t, (sector, level) in enumerate(track, start=1):
            pairs += [(mate[t].sector, z3.IntVal(codes[sector] if sector else 0, ctx)),
                      (mate[t].proximity, z3.IntVal(level if sector else 1, ctx))]
        kind = concrete.unclassified_kind(stimulus, track)
        seen_kinds.add(str(kind))
        for (what, key), formula in formulas.items():
            solver_says = z3.is_true(z3.simplify(z3.substitute(formula, *pairs)))
            if what == "class":
                expected = concrete.general_class(stimulus, track) == key
            elif what == "intent":
                expected = concrete.matches(stimulus, intents[key], track)  # type: ignore[index]
            else:
                expected = kind == key
            assert solver_says == expected, (what, key, track)
    assert {"stays in C", "reverses direction", "mixed trend", "None"} <= seen_kinds


def test_every_clearly_classified_window_is_of_its_class_in_the_general_meaning() -> None:
    from verifier.concrete.stimulus import class_tracks

    stimulus = load_spec(str(REPO / "spec" / "opportunist.spec")).stimulus
    assert stimulus is not None
    for motion in (m.Motion(h, d) for h in m.Horizontal for d in m.Depth):
        for track in class_tracks(stimulus, motion):
            assert concrete.general_class(stimulus, track) == motion


def _copy(tmp_path: Path, spec: str) -> Path:
    shutil.copytree(REPO / "models", tmp_path / "models")
    (tmp_path / "spec").mkdir()
    target = tmp_path / "spec" / Path(spec).name
    shutil.copy(REPO / spec, target)
    return target


def _approach_only(vehicle: m.Vehicle) -> m.Vehicle:
    """The vehicle with only its first intent (approach): the repaired spec's other three intents classify
    every window it leaves open, so without them it is not exhaustive either."""
    import dataclasses

    return dataclasses.replace(vehicle, intents=vehicle.intents[:1])


@pytest.mark.parametrize("spec", ["spec/opportunist.spec", "spec/opportunist_repaired.spec"])
def test_exhaustive_counts_and_examples_are_those_of_the_concrete_meaning(spec: str) -> None:
    """The counts and least examples (the numpy enumeration) re-derived window by window with the pure
    Python meaning, intents and situations included; neither committed spec is exhaustive with only its
    approach intent (the repaired spec is with all four: the next test)."""
    from verifier.notation import track_text
    from verifier.concrete.stimulus import situation_tracks

    vehicle = _approach_only(load_spec(str(REPO / spec)))
    (o,) = run_checks(vehicle, kinds=frozenset({"exhaustive"})).obligations
    assert o.status is Status.VIOLATED and isinstance(o.counterexample, Unclassified)
    stimulus = vehicle.stimulus
    assert stimulus is not None
    situated = {t for q in vehicle.situations for t in situation_tracks(stimulus, q)}
    positions = [(None, 0)] + [(s, lv) for s in stimulus.sectors for lv in range(1, stimulus.max_intensity + 1)]
    counts: dict[str, int] = {}
    first: dict[str, str] = {}
    for track in itertools.product(positions, repeat=stimulus.window):  # lexicographic: the least comes first
        kind = concrete.unclassified_kind(stimulus, track)
        if kind is None or track in situated or any(concrete.matches(stimulus, i, track) for i in vehicle.intents):
            continue
        counts[kind] = counts.get(kind, 0) + 1
        first.setdefault(kind, track_text(track))
    assert {k.kind: k.count for k in o.counterexample.kinds} == counts and sum(counts.values()) > 0
    assert {k.kind: k.example for k in o.counterexample.kinds} == first
    for k in o.counterexample.kinds:
        assert f"{k.kind}: {k.count} (e.g. {k.example})" in o.message


def test_the_repaired_spec_is_exhaustive_window_by_window() -> None:
    """Its four intents and the frontal situation leave no in-view window of no class: proved by z3, and
    no window of the 10,000 is unclassified under the pure-Python meaning either."""
    from verifier.concrete.stimulus import situation_tracks

    vehicle = load_spec(str(REPO / "spec" / "opportunist_repaired.spec"))
    (o,) = run_checks(vehicle, kinds=frozenset({"exhaustive"})).obligations
    assert o.status is Status.PROVED
    stimulus = vehicle.stimulus
    assert stimulus is not None
    situated = {t for q in vehicle.situations for t in situation_tracks(stimulus, q)}
    positions = [(None, 0)] + [(s, lv) for s in stimulus.sectors for lv in range(1, stimulus.max_intensity + 1)]
    open_windows = [t for t in itertools.product(positions, repeat=stimulus.window)
                    if concrete.unclassified_kind(stimulus, t) is not None and t not in situated
                    and not any(concrete.matches(stimulus, i, t) for i in vehicle.intents)]
    assert open_windows == []
    # and the claim is not vacuous: without the three added intents, 6904 windows are open
    counted = concrete.unclassified_counts(stimulus, vehicle.intents[:1], vehicle.situations)
    assert counted is not None and sum(count for count, _ in counted.values()) == 6904


def test_an_intent_the_design_breaks_is_violated_with_a_replayed_window(tmp_path: Path) -> None:
    spec = _copy(tmp_path, "spec/opportunist_repaired.spec")
    text = spec.read_text("utf-8")
    start = text.index("  intent staying")  # its (L-,R-) on a mate staying in R would overlap turn-right
    text = text[:start] + text[text.index("  intent reversing"):]
    text = text.replace('  simulate "models/mates/suspicious.mate"', '  intent turn-right "FOLLOW: a mate receding in '
                        'the right sector is followed by turning right" { window R|_ R|_ R|_ R|_  trend falling  sweep '
                        'stays  action (L+,R-)  exercises FOLLOW }\n  simulate "models/mates/suspicious.mate"', 1)
    spec.write_text(text, "utf-8")
    vehicle = load_spec(str(spec))
    (o,) = [x for x in run_checks(vehicle, kinds=frozenset({"intent"})).obligations if x.id == "intent/turn-right"]
    assert o.status is Status.VIOLATED and isinstance(o.counterexample, IntentFailure)
    track = tuple(s.mate for s in o.counterexample.run.steps)
    assert all(t is not None for t in track)
    assert concrete.trend_of(track) is m.Trend.FALLING  # type: ignore[arg-type]
    assert {sector for sector, _ in track if sector is not None} == {"R"}  # type: ignore[misc]
    assert "(L+,R-)" not in o.counterexample.run.selected and o.counterexample.to_json()["intent"] == "turn-right"


def test_an_intent_that_matches_no_window_is_not_a_pass(tmp_path: Path) -> None:
    spec = _copy(tmp_path, "spec/opportunist.spec")
    text = spec.read_text("utf-8").replace('  simulate "models/mates/suspicious.mate"',
                                           '  intent nothing { window _ _ _ _  trend rising  action (L-,R-) }\n'
                                           '  simulate "models/mates/suspicious.mate"', 1)
    spec.write_text(text, "utf-8")
    (o,) = [x for x in run_checks(load_spec(str(spec)), kinds=frozenset({"intent"})).obligations
            if x.id == "intent/nothing"]
    assert o.status is Status.VIOLATED and "no window of the input domain is one of them" in o.message


def test_overlapping_intents_with_different_actions_are_a_located_error(tmp_path: Path) -> None:
    spec = _copy(tmp_path, "spec/opportunist.spec")
    text = spec.read_text("utf-8")
    text = text.replace('  simulate "models/mates/suspicious.mate"',
                        '  intent a { window * * * *  sweep stays  action (L-,R-) }\n'
                        '  intent b { window C|_ C|_ C|_ C|_  action (L+,R+) }\n'
                        '  simulate "models/mates/suspicious.mate"', 1)
    spec.write_text(text, "utf-8")
    line = next(i for i, row in enumerate(text.split("\n"), start=1) if row.strip().startswith("intent b"))
    with pytest.raises(SpecError) as caught:
        load_spec(str(spec))
    (d,) = [x for x in caught.value.diagnostics if "intent 'a'" in x.message]
    assert d.span is not None and d.span.line == line and "intent 'b'" in d.message and "the window _ _ _ _," in d.message


@pytest.mark.parametrize("spec", ["spec/opportunist.spec", "spec/opportunist_repaired.spec"])
def test_the_count_by_steps_equals_the_enumeration_of_every_window(spec: str) -> None:
    """Three implementations of one count: dynamic programming over the steps (what check reports), a
    numpy pass over every window (the enumeration engine), and -- in the test above -- the pure-Python
    meaning window by window.  Extra intents and a situation are added so every kind of state is met."""
    import dataclasses

    from verifier.concrete import batched as en

    vehicle = _approach_only(load_spec(str(REPO / spec)))
    stimulus = vehicle.stimulus
    assert stimulus is not None
    extra = (_intent(stimulus, "R|_ * C2|L ?", m.Trend.FALLING), _intent(stimulus, "* * * *", sweep=m.Sweep.REVERSES),
             _intent(stimulus, "_ ? ? _", m.Trend.CONSTANT, m.Sweep.STAYS))
    side = m.Situation("side", "", (m.SituationStep("L", None), m.SituationStep("L", 2), m.SituationStep(None, None),
                                    m.SituationStep("R", None)), m.WheelAction.parse("(L-,R-)"), ())
    for variant in (vehicle, dataclasses.replace(vehicle, intents=vehicle.intents + extra,
                                                 situations=vehicle.situations + (side,))):
        by_steps = concrete.unclassified_counts(stimulus, variant.intents, variant.situations)
        assert by_steps == en.unclassified_windows(stimulus, variant.intents, variant.situations)
        assert by_steps


def test_exhaustive_without_a_count_still_names_each_kind_with_its_least_example(monkeypatch: pytest.MonkeyPatch) -> None:
    """When the counting states would be too many, exhaustive still gives each kind's least example (one
    query each) and says it did not count -- never a pass, never an invented number."""
    vehicle = load_spec(str(REPO / "spec" / "opportunist.spec"))
    (counted,) = run_checks(vehicle, kinds=frozenset({"exhaustive"})).obligations
    monkeypatch.setattr(concrete, "COUNT_STATES", 1)
    (o,) = run_checks(vehicle, kinds=frozenset({"exhaustive"})).obligations
    assert o.status is Status.VIOLATED and isinstance(o.counterexample, Unclassified)
    assert isinstance(counted.counterexample, Unclassified)
    assert [(k.kind, k.example) for k in o.counterexample.kinds] == \
        [(k.kind, k.example) for k in counted.counterexample.kinds]
    assert all(k.count is None for k in o.counterexample.kinds) and o.counterexample.windows is None
    assert o.message.startswith("some windows with the mate in view are of no class")


def test_at_most_the_intent_limit(tmp_path: Path) -> None:
    from verifier import limits

    spec = _copy(tmp_path, "spec/opportunist.spec")
    base = spec.read_text("utf-8")
    many = "".join(f'  intent i{k} {{ window * * * *  trend rising  action (L-,R-) }}\n' for k in range(limits.INTENTS))
    spec.write_text(base.replace('  simulate "models/mates/suspicious.mate"', many + '  simulate "models/mates/suspicious.mate"', 1))
    with pytest.raises(SpecError) as caught:  # the spec's own approach intent makes it one too many
        load_spec(str(spec))
    (d,) = caught.value.diagnostics
    assert f"more than {limits.INTENTS} intents" in d.message and d.span is not None
    assert spec.read_text("utf-8").split("\n")[d.span.line - 1].strip().startswith(f"intent i{limits.INTENTS - 1} ")
    spec.write_text(spec.read_text("utf-8").replace(f"  intent i{limits.INTENTS - 1} ", "  # ", 1), "utf-8")
    assert len(load_spec(str(spec)).intents) == limits.INTENTS  # at the limit: accepted


@pytest.mark.parametrize("spec", ["spec/opportunist.spec", "spec/opportunist_repaired.spec"])
def test_the_scan_and_the_solver_search_give_the_same_least_window(spec: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """An intent's counterexample is found by running the windows in order (when it comes early) or by
    z3's least-model search: both give the lexicographically least failing window, and so does enumeration."""
    from verifier.obligations import solver
    from verifier.obligations.engines import check_circuit

    vehicle = load_spec(str(REPO / spec))
    if spec.endswith("repaired.spec"):  # its circuit meets its intents: an intent it breaks (the caution module
        vehicle = _with_turn_right(vehicle)  # backs off from a mate receding in the right sector)
    scanned = solver.check_circuit_smt(vehicle, kinds=frozenset({"intent"}))
    monkeypatch.setattr(solver, "SCAN_WINDOWS", 0)
    searched = solver.check_circuit_smt(vehicle, kinds=frozenset({"intent"}))
    enumerated = check_circuit(vehicle, 10.0, "enumerate", frozenset({"intent"}))
    assert [o.status for o in scanned if o.status is Status.VIOLATED] == [Status.VIOLATED]
    assert scanned == searched == enumerated


def _with_turn_right(vehicle: m.Vehicle) -> m.Vehicle:
    """The vehicle with its staying intent replaced by one it breaks: turn right after a mate that stays in
    R|_ with falling proximity."""
    import dataclasses

    assert vehicle.stimulus is not None
    turn = dataclasses.replace(_intent(vehicle.stimulus, "R|_ R|_ R|_ R|_", m.Trend.FALLING, m.Sweep.STAYS),
                               id="turn-right", action=m.WheelAction.parse("(L+,R-)"))
    return dataclasses.replace(vehicle, intents=tuple(turn if i.id == "staying" else i for i in vehicle.intents))


def test_determinism_points_at_the_overlapping_guard() -> None:
    """Issue 12's locations at the cause: the published overlap is reported at the second case whose
    guard holds on 1001 -- the guard the repaired spec changes -- not at the actuation block."""
    vehicle = load_spec(str(REPO / "spec" / "opportunist.spec"))
    (o,) = run_checks(vehicle, kinds=frozenset({"determinism"})).obligations
    assert o.status is Status.VIOLATED and o.span is not None
    line = (REPO / "spec" / "opportunist.spec").read_text("utf-8").split("\n")[o.span.line - 1]
    assert line.strip().startswith("case (L+,R-) when A and not B and (C xor D)")


def test_the_speed_intervals_cover_every_speed_exactly() -> None:
    """Every rational speed of the range (denominators up to 24) gives the track of the interval it lies
    in: checking one speed per interval is checking them all."""
    from fractions import Fraction

    from verifier.concrete.stimulus import mate_track, speed_samples, speed_track

    vehicle = load_spec(str(REPO / "spec" / "opportunist.spec"))
    stimulus = vehicle.stimulus
    assert stimulus is not None
    low, high = Fraction(1, 3), Fraction(2)
    intervals = speed_samples(stimulus, low, high)
    assert intervals[0][0] == low and intervals[-1] == (high, high)
    motion = vehicle.scenarios[0].motion
    for q in range(1, 25):
        for p in range(1, 2 * q + 1):
            speed = Fraction(p, q)
            if not low <= speed <= high:
                continue
            first = next(a for a, b in intervals if a <= speed < b or a == b == speed)
            assert speed_track(stimulus, motion, speed) == speed_track(stimulus, motion, first), speed
    assert speed_track(stimulus, motion, Fraction(1)) == mate_track(stimulus, motion)  # speed 1 is Table 1's sweep


def test_robust_is_violated_on_the_published_spec_and_proved_on_the_range_the_repaired_one_claims() -> None:
    from verifier.counterexamples import RobustFailure
    from verifier.obligations.engines import check_circuit

    published = load_spec(str(REPO / "spec" / "opportunist.spec"))
    found = run_checks(published, kinds=frozenset({"robust"})).obligations
    assert [o.id for o in found] == [f"robust/{s.id}" for s in published.scenarios]
    assert all(o.status is Status.VIOLATED and isinstance(o.counterexample, RobustFailure) for o in found)
    rla = next(o for o in found if o.id == "robust/RLA")
    assert isinstance(rla.counterexample, RobustFailure)
    assert rla.counterexample.failing[0].speeds == "1/3 up to 1/2" and "(L+,R+)" in rla.counterexample.run.selected
    repaired = load_spec(str(REPO / "spec" / "opportunist_repaired.spec"))
    assert all(o.status is Status.PROVED for o in run_checks(repaired, kinds=frozenset({"robust"})).obligations)
    for vehicle in (published, repaired):  # both engines, the same verdicts and counterexamples
        assert check_circuit(vehicle, 10.0, "smt", frozenset({"robust"})) == \
            check_circuit(vehicle, 10.0, "enumerate", frozenset({"robust"}))


def test_a_range_the_repaired_design_does_not_meet_is_violated(tmp_path: Path) -> None:
    """The seeded mistake: the repaired spec claiming the published range; the unmutated claim is proved
    (the test above)."""
    spec = _copy(tmp_path, "spec/opportunist_repaired.spec")
    text = spec.read_text("utf-8")
    assert text.count("robust speeds 1 .. 4/3") == 1
    spec.write_text(text.replace("robust speeds 1 .. 4/3", "robust speeds 1/3 .. 2"), "utf-8")
    found = {o.id: o for o in run_checks(load_spec(str(spec)), kinds=frozenset({"robust"})).obligations}
    assert found["robust/LRA"].status is Status.PROVED
    assert found["robust/RLA"].status is Status.PROVED  # the caution module backs off at every speed
    assert {k for k, o in found.items() if o.status is Status.VIOLATED} == {f"robust/{s}" for s in
                                                                             ("RLD", "RLS", "LRD", "LRS")}
    line = text.split("\n").index("  robust speeds 1 .. 4/3") + 1
    assert all(o.span is not None and o.span.line == line for o in found.values())


@pytest.mark.parametrize(("low", "high", "problem"), [("0", "1", "out of range"), ("2", "1", "is empty"),
                                                       ("1", "65", "out of range"), ("1/0", "1", "not a number")])
def test_a_bad_speed_range_is_a_located_error(tmp_path: Path, low: str, high: str, problem: str) -> None:
    spec = _copy(tmp_path, "spec/opportunist.spec")
    text = spec.read_text("utf-8")
    spec.write_text(text.replace("robust speeds 1/3 .. 2", f"robust speeds {low} .. {high}"), "utf-8")
    with pytest.raises(SpecError) as caught:
        load_spec(str(spec))
    (d,) = caught.value.diagnostics
    assert problem in d.message and d.span is not None


def test_the_robustness_table_is_printed_and_refused_with_json(monkeypatch: pytest.MonkeyPatch) -> None:
    import io

    from verifier.cli import main

    monkeypatch.chdir(REPO)
    out, err = io.StringIO(), io.StringIO()
    assert main(["check", "spec/opportunist_repaired.spec", "--only", "robust", "--robustness"], out=out, err=err) == 0
    text = out.getvalue()
    assert "robustness: the action each class's crossing selects" in text and "speed 1: 1 up to 4/3" in text
    assert "!" not in text.split("robustness:", 1)[1].split("\n", 1)[1]  # every cell the intended action
    assert main(["check", "spec/opportunist.spec", "--robustness", "--json"], out=io.StringIO(), err=err) == 2
    assert "cannot go with --json" in err.getvalue()


def test_a_window_out_of_range_is_an_error_not_a_hang(tmp_path: Path) -> None:
    """Found by the hostile-input run: with `window 2147483648` the approach intent (no window line: one
    `*` per step) was built step by step before the window's own error stopped the load."""
    spec = _copy(tmp_path, "spec/opportunist.spec")
    stimulus = tmp_path / "models" / "stimulus" / "crossing.bvm"
    stimulus.write_text(stimulus.read_text("utf-8").replace("window 4", "window 2147483648"), "utf-8")
    with pytest.raises(SpecError) as caught:
        load_spec(str(spec))
    assert any("window" in d.message for d in caught.value.diagnostics)


def test_a_vehicle_name_too_long_for_a_file_name_is_no_body_file(tmp_path: Path) -> None:
    """Found by the hostile-input run: `vehicle` with a 300-character name made the search for
    models/vehicles/<name>.vehicle raise ENAMETOOLONG, reported as an unlocated 'cannot write'."""
    from verifier.sim.behaviour import default_body_path

    spec = _copy(tmp_path, "spec/opportunist.spec")
    spec.write_text(spec.read_text("utf-8").replace("vehicle Opportunist", "vehicle O" + "x" * 300, 1), "utf-8")
    vehicle = load_spec(str(spec))
    assert default_body_path(vehicle).name == "opportunist.vehicle"
