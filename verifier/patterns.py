"""Window patterns: what a spec intends on a set of windows, and the six classes in their general meaning.

A *window* is a track ``(p_1..p_W)`` of the stimulus model (:mod:`verifier.stimulus`): per step the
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
``falling`` (distancing).  Every clearly classified window (:func:`verifier.stimulus.classify_track`)
is of its class in this sense; the general meaning also admits a mate that dwells in a sector for
several steps, enters late or leaves early, and levels that change at some steps only.

**Unclassified kinds.**  A window with the mate in view at some step that is of no class falls in
exactly one kind: ``stays in S`` (every in-view step in the one sector ``S``), ``reverses direction``
(the sweep has at least two sectors and is neither right to left nor left to right), or ``mixed
trend`` (a sweep in one direction whose levels both rise and fall).
"""

from __future__ import annotations

from collections.abc import Sequence

from verifier.model import Depth, Horizontal, Intent, Motion, PatternStep, Stimulus, Sweep, Trend
from verifier.stimulus import Position

__all__ = ["KIND_MIXED", "KIND_REVERSES", "general_class", "matches", "step_matches", "sweep_direction", "sweep_of",
           "trend_of", "unclassified_kind"]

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
