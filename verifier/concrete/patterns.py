"""Window patterns: what a spec intends on a set of windows, and the six classes in their general meaning.

A *window* is a track ``(p_1..p_W)`` of the stimulus model (:mod:`verifier.concrete.stimulus`): per step the
mate's ``(sector, level)`` in view or ``(None, 0)`` out of view.  This module is the concrete
meaning of the spec's window patterns (spec/SEMANTICS.md, *Intent and exhaustiveness*); the solver's
encoding (:mod:`verifier.smt.patterns`) is checked against it window by window in the tests.

**Steps.**  A pattern step is ``_`` (out of view), ``*`` (anything), ``?`` (in view, any sector and
level) or a set of sectors, each with an optional level (``C``, ``C2``, ``R|L``): the mate is in one of
them (at that level where one is given).

**Trend** of a window: the levels of its in-view steps in step order, ``l_1..l_k``; it *rises* when
some ``l_i < l_{i+1}``, *falls* when some ``l_i > l_{i+1}``.  ``rising``: rises and never falls;
``falling``: falls and never rises; ``constant``: at least one step in view and neither rises nor
falls; ``mixed``: rises and falls; ``any``: no condition (a window never in view has only ``any``).

**Sweep** of a window: the sectors of its in-view steps in step order, with repeats of the same
sector at consecutive in-view steps merged.  It is *right to left* when it has at least two sectors
and each comes after the previous one in the stimulus model's sector list (listed right to left), *left
to right* when each comes before; it *stays* when it has at most one sector (the mate stays in one
sector, or is never in view), and *reverses* otherwise.  An intent's ``sweep`` is one of these, or
``any``.

**The classes in their general meaning.**  A window is of class ``(horizontal, depth)`` when its sweep
goes in direction ``horizontal`` and its trend is ``rising`` (approaching), ``constant`` (straight) or
``falling`` (distancing).  Every clearly classified window (:func:`verifier.concrete.stimulus.classify_track`)
is of its class in this sense; the general meaning also admits a mate that dwells in a sector for
several steps, enters late or leaves early, and levels that change at some steps only.

**Unclassified kinds.**  A window with the mate in view at some step that is of no class falls in
exactly one kind: ``stays in S`` (every in-view step in the one sector ``S``), ``reverses direction``
(the sweep has at least two sectors and is neither right to left nor left to right), or ``mixed
trend`` (a sweep in one direction whose levels both rise and fall).
"""

from __future__ import annotations

from collections.abc import Sequence

from verifier.model import Depth, Horizontal, Intent, Motion, PatternStep, Situation, SituationStep, Stimulus, Sweep, Trend
from verifier.concrete.stimulus import Position, positions

__all__ = ["COUNT_STATES", "KIND_MIXED", "KIND_REVERSES", "general_class", "matches", "step_matches", "sweep_direction", "sweep_of",
           "trend_of", "unclassified_counts", "unclassified_kind"]

KIND_REVERSES = "reverses direction"
KIND_MIXED = "mixed trend"
_DEPTH_OF_TREND = {Trend.RISING: Depth.APPROACHING, Trend.CONSTANT: Depth.STRAIGHT, Trend.FALLING: Depth.DISTANCING}


def step_matches(step: PatternStep, position: Position) -> bool:
    """Whether the mate at ``position`` is allowed by the pattern step."""
    sector, level = position
    if step.anything:
        return True
    if sector is None:
        return step.out_of_view
    if step.any_in_view:
        return True
    return any(s == sector and (lvl is None or lvl == level) for s, lvl in step.sectors)


def trend_of(track: Sequence[Position]) -> Trend | None:
    """``rising``, ``falling``, ``constant`` or ``mixed`` (module docstring), None when the mate is never
    in view."""
    levels = [level for sector, level in track if sector is not None]
    if not levels:
        return None
    rises = any(a < b for a, b in zip(levels, levels[1:]))
    falls = any(a > b for a, b in zip(levels, levels[1:]))
    if rises and falls:
        return Trend.MIXED
    return Trend.RISING if rises else Trend.FALLING if falls else Trend.CONSTANT


def _sweep(track: Sequence[Position]) -> list[str]:
    sweep: list[str] = []
    for sector, _ in track:
        if sector is not None and (not sweep or sweep[-1] != sector):
            sweep.append(sector)
    return sweep


def sweep_of(stimulus: Stimulus, track: Sequence[Position]) -> Sweep:
    """``stays`` (at most one sector), ``reverses``, or the direction of the window's sweep."""
    horizontal = sweep_direction(stimulus, track)
    if horizontal is not None:
        return Sweep.RIGHT_TO_LEFT if horizontal is Horizontal.RIGHT_TO_LEFT else Sweep.LEFT_TO_RIGHT
    return Sweep.STAYS if len(set(_sweep(track))) <= 1 else Sweep.REVERSES


def sweep_direction(stimulus: Stimulus, track: Sequence[Position]) -> Horizontal | None:
    """The direction of the window's sweep (module docstring), None if it has fewer than two sectors or
    changes direction."""
    order = {s: k for k, s in enumerate(stimulus.sectors)}
    codes = [order[s] for s in _sweep(track)]
    if len(codes) < 2:
        return None
    if all(a < b for a, b in zip(codes, codes[1:])):
        return Horizontal.RIGHT_TO_LEFT
    if all(a > b for a, b in zip(codes, codes[1:])):
        return Horizontal.LEFT_TO_RIGHT
    return None


def general_class(stimulus: Stimulus, track: Sequence[Position]) -> Motion | None:
    """The window's class in the general meaning (module docstring), or None."""
    horizontal = sweep_direction(stimulus, track)
    trend = trend_of(track)
    if horizontal is None or trend not in _DEPTH_OF_TREND:
        return None
    return Motion(horizontal, _DEPTH_OF_TREND[trend])


def matches(stimulus: Stimulus, intent: Intent, track: Sequence[Position]) -> bool:
    """Whether ``track`` matches the intent's pattern: its steps, its trend and its sweep."""
    if len(intent.steps) != len(track) or not all(step_matches(s, p) for s, p in zip(intent.steps, track)):
        return False
    if intent.trend is not Trend.ANY and trend_of(track) is not intent.trend:
        return False
    return intent.sweep is Sweep.ANY or sweep_of(stimulus, track) is intent.sweep


def unclassified_kind(stimulus: Stimulus, track: Sequence[Position]) -> str | None:
    """The kind of an in-view window of no class (module docstring); None if the mate is never in view
    or the window has a class."""
    sweep = _sweep(track)
    if not sweep or general_class(stimulus, track) is not None:
        return None
    if len(set(sweep)) == 1:
        return f"stays in {sweep[0]}"
    if sweep_direction(stimulus, track) is None:
        return KIND_REVERSES
    return KIND_MIXED


COUNT_STATES = 200_000
""":func:`unclassified_counts` gives up (None) when a step has more states than this."""


def unclassified_counts(stimulus: Stimulus, intents: Sequence[Intent],
                        situations: Sequence[Situation]) -> dict[str, tuple[int, tuple[Position, ...]]] | None:
    """Per unclassified kind, how many windows of the whole domain are of it (in view, of no class, intent
    or situation) and the lexicographically least one -- counted without enumerating the windows.

    Dynamic programming over the steps: a window's kind and matches depend only on its last in-view
    sector and level, whether the sweep has moved left or right, whether the levels have risen or fallen,
    and whether each intent's and situation's steps still match.  Windows are grouped by that state step
    by step (positions in the enumeration order: out of view, then sectors in listing order, levels
    ascending), each group keeping its count and its least prefix; the cost grows with the window
    length times the states, not with the number of windows.  None when the states of a step exceed
    :data:`COUNT_STATES` (many intents and situations over a long window)."""
    steps_positions = positions(stimulus)
    order = {s: k for k, s in enumerate(stimulus.sectors)}
    patterns: list[Sequence[PatternStep | SituationStep]] = [i.steps for i in intents] + [q.steps for q in situations]
    allowed = [[[_allows(steps[t], p) for p in steps_positions] for steps in patterns] for t in range(stimulus.window)]
    State = tuple[int, int, bool, bool, bool, bool, tuple[bool, ...]]
    start: State = (-1, 0, False, False, False, False, (True,) * len(patterns))
    table: dict[State, tuple[int, tuple[int, ...]]] = {start: (1, ())}
    for t in range(stimulus.window):
        grown: dict[State, tuple[int, tuple[int, ...]]] = {}
        for (last, level, left, right, rise, fall, alive), (count, least) in table.items():
            for code, (sector, lv) in enumerate(steps_positions):
                still = tuple(a and allowed[t][n][code] for n, a in enumerate(alive)) if any(alive) else alive
                if sector is None:
                    state: State = (last, level, left, right, rise, fall, still)
                else:
                    k, seen = order[sector], last >= 0
                    state = (k, lv, left or (seen and last < k), right or (seen and last > k),
                             rise or (seen and level < lv), fall or (seen and level > lv), still)
                prefix = least + (code,)
                before = grown.get(state)
                grown[state] = (count, prefix) if before is None else (before[0] + count, min(before[1], prefix))
        if len(grown) > COUNT_STATES:
            return None
        table = grown
    result: dict[str, tuple[int, tuple[int, ...]]] = {}
    for (last, _, left, right, rise, fall, alive), (count, least) in table.items():
        kind = _open_kind(stimulus, intents, last, left, right, rise, fall, alive)
        if kind is None:
            continue
        before = result.get(kind)
        result[kind] = (count, least) if before is None else (before[0] + count, min(before[1], least))
    kinds = [f"stays in {s}" for s in stimulus.sectors] + [KIND_REVERSES, KIND_MIXED]
    return {kind: (result[kind][0], tuple(steps_positions[c] for c in result[kind][1])) for kind in kinds if kind in result}


def _allows(step: PatternStep | SituationStep, position: Position) -> bool:
    if isinstance(step, SituationStep):
        sector, level = position
        return sector == step.sector and (step.sector is None or step.level is None or step.level == level)
    return step_matches(step, position)


def _open_kind(stimulus: Stimulus, intents: Sequence[Intent], last: int, left: bool, right: bool, rise: bool,
               fall: bool, alive: tuple[bool, ...]) -> str | None:
    """The unclassified kind of a window in the final state described, or None (never in view, of a class,
    or matched by an intent or a situation)."""
    if last < 0:
        return None
    trend = Trend.MIXED if rise and fall else Trend.RISING if rise else Trend.FALLING if fall else Trend.CONSTANT
    sweep = (Sweep.REVERSES if left and right else Sweep.RIGHT_TO_LEFT if left else Sweep.LEFT_TO_RIGHT if right
             else Sweep.STAYS)
    if sweep in (Sweep.RIGHT_TO_LEFT, Sweep.LEFT_TO_RIGHT) and trend is not Trend.MIXED:
        return None
    for n, intent in enumerate(intents):
        if alive[n] and intent.trend in (Trend.ANY, trend) and intent.sweep in (Sweep.ANY, sweep):
            return None
    if any(alive[len(intents):]):
        return None
    if sweep is Sweep.STAYS:
        return f"stays in {stimulus.sectors[last]}"
    return KIND_REVERSES if sweep is Sweep.REVERSES else KIND_MIXED
