"""Scripted mate paths: the ``.mate`` file format and its geometry.

A ``.mate`` file is a start pose followed by segments, one statement per line;
``#`` starts a comment.  Units: metres, seconds, degrees; angles are
counter-clockwise (positive = to the mate's left)::

    start X Y HEADING                      # exactly once, before any segment
    line DIST speed V       [phase NAME]   # straight ahead, DIST > 0 m at V > 0 m/s
    arc RADIUS ANGLE speed V [phase NAME]  # circular arc of RADIUS > 0 m through ANGLE != 0
                                           # degrees (positive turns left) at V m/s
    turn ANGLE              [phase NAME]   # turn on the spot; takes no time
    pause SECONDS           [phase NAME]   # stand still for SECONDS > 0

A segment tagged ``phase NAME`` belongs to that phase (names may repeat; the
metrics and the behaviour claims group ticks by phase); an untagged segment
belongs to no phase.  ``approach`` and ``retreat`` are the phase names that
:mod:`verifier.sim.behaviour` checks.  After its last segment the mate stands
still at its final pose.  Errors are located (``file:line:col: error: ...``) and
raised together as one :class:`SpecError`.
"""

from __future__ import annotations

import bisect
import math
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import NamedTuple

from verifier import limits
from verifier.errors import Diagnostic, SpecError
from verifier.text import normalise_text
from verifier.model import Span
from verifier.sim.vehicle import Body, Pose, read_text
from verifier.records import record

__all__ = ["MatePath", "Segment", "exact_decimal", "line_mate_text", "load_mate", "parse_mate"]

def exact_decimal(value: Fraction) -> str:
    """The decimal of ``value`` without trailing zeros, for the tools that write ``.mate`` files: exact when it
    terminates within 30 places (every speed and tick they write: decimals times binary fractions), else cut there
    (a run is always judged on the text as written, so the cut changes no verdict, only where a segment ends)."""
    sign = "-" if value < 0 else ""
    whole, rest = divmod(abs(value.numerator), value.denominator)
    digits = ""
    while rest and len(digits) < 30:
        digit, rest = divmod(rest * 10, value.denominator)
        digits += str(digit)
    return sign + str(whole) + (f".{digits}" if digits else "")


_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*\Z")

# statement -> its number arguments (name, constraint); "speed" is a keyword before V
_FORMS: dict[str, tuple[tuple[str, str], ...]] = {
    "line": (("DIST", "positive"), ("speed", "keyword"), ("V", "positive")),
    "arc": (("RADIUS", "positive"), ("ANGLE", "nonzero"), ("speed", "keyword"), ("V", "positive")),
    "turn": (("ANGLE", "any"),),
    "pause": (("SECONDS", "positive"),),
    "start": (("X", "any"), ("Y", "any"), ("HEADING", "any")),
}
# argument -> (largest absolute value, unit) (verifier.limits)
_BOUNDS: dict[str, tuple[float, str]] = {
    "DIST": (limits.LENGTH_M, "m"), "RADIUS": (limits.LENGTH_M, "m"), "X": (limits.LENGTH_M, "m"),
    "Y": (limits.LENGTH_M, "m"), "V": (limits.SPEED_M_S, "m/s"), "ANGLE": (limits.ANGLE_DEG, "degrees"),
    "HEADING": (limits.ANGLE_DEG, "degrees"), "SECONDS": (limits.MATE_DURATION_S, "s"),
}
_USAGE = {
    "line": "line DIST speed V [phase NAME]",
    "arc": "arc RADIUS ANGLE speed V [phase NAME]",
    "turn": "turn ANGLE [phase NAME]",
    "pause": "pause SECONDS [phase NAME]",
    "start": "start X Y HEADING",
}


@record
class Segment:
    """One piece of the path, from ``t0`` to ``t1`` seconds, starting at ``pose0``."""

    kind: str  # "line" | "arc" | "turn" | "pause"
    t0: float
    t1: float
    pose0: Pose
    speed: float  # m/s (0 for turn and pause)
    radius: float  # arc only
    sign: int  # arc: +1 left (counter-clockwise), -1 right; 0 otherwise
    turn: float  # turn: radians
    phase: str | None
    span: Span | None = None

    def pose(self, t: float) -> Pose:
        x, y, h = self.pose0
        if self.kind == "line":
            s = self.speed * (t - self.t0)
            return (x + s * math.cos(h), y + s * math.sin(h), h)
        if self.kind == "arc":
            sr = self.sign * self.radius
            cx, cy = x - sr * math.sin(h), y + sr * math.cos(h)
            nh = h + self.sign * self.speed * (t - self.t0) / self.radius
            return (cx + sr * math.sin(nh), cy - sr * math.cos(nh), nh)
        if self.kind == "turn":
            return (x, y, h + self.turn)
        return self.pose0

    def velocity(self, t: float) -> tuple[float, float]:
        if self.kind in ("line", "arc"):
            h = self.pose(t)[2]
            return (self.speed * math.cos(h), self.speed * math.sin(h))
        return (0.0, 0.0)


@record
class MatePath:
    """A parsed mate script: poses, velocities and phases as functions of time."""

    name: str
    file: str
    start: Pose
    segments: tuple[Segment, ...]
    """The segments that take time (turns are folded into the next segment's start pose)."""
    starts: tuple[float, ...]
    """``segments[k].t0``, for bisection."""
    end: Pose
    """The pose after the last statement (where the mate stands still)."""

    @property
    def duration(self) -> float:
        """When the script ends (the mate stands still afterwards)."""
        return self.segments[-1].t1 if self.segments else 0.0

    @property
    def phases(self) -> tuple[str, ...]:
        """Phase names in order of first appearance."""
        seen: dict[str, None] = {}
        for segment in self.segments:
            if segment.phase is not None:
                seen.setdefault(segment.phase)
        return tuple(seen)

    def segment_at(self, t: float) -> Segment | None:
        """The segment running at time ``t`` (``t0 <= t < t1``); None before 0 or after the end."""
        if not self.segments or t < 0 or t >= self.duration:
            return None
        index = bisect.bisect_right(self.starts, t) - 1
        return self.segments[max(index, 0)]

    def pose_at(self, t: float) -> Pose:
        """The mate's pose at time ``t`` (the start pose before 0, the end pose after the end)."""
        segment = self.segment_at(t)
        if segment is not None:
            return segment.pose(t)
        return self.start if t < 0 else self.end

    def velocity_at(self, t: float) -> tuple[float, float]:
        segment = self.segment_at(t)
        return segment.velocity(t) if segment is not None else (0.0, 0.0)

    def phase_at(self, t: float) -> str | None:
        segment = self.segment_at(t)
        return segment.phase if segment is not None else None

    def positions(self, times: Sequence[float]) -> list[tuple[float, float]]:
        """``(x, y)`` at each of ``times`` (non-decreasing), in one walk over the segments."""
        return [(x, y) for x, y, _ in self.samples(times)[0]]

    def samples(self, times: Sequence[float]) -> tuple[list[Pose], list[str | None]]:
        """Pose and phase at each of ``times`` (non-decreasing), in one walk over the segments.

        The same values as :meth:`pose_at` and :meth:`phase_at` for ``t >= 0``.
        """
        poses: list[Pose] = []
        phases: list[str | None] = []
        segments = self.segments
        end = self.end
        index = 0
        count = len(segments)
        for t in times:
            while index < count and t >= segments[index].t1:
                index += 1
            if index >= count:
                poses.append(end)
                phases.append(None)
            else:
                segment = segments[index]
                poses.append(segment.pose(t if t > segment.t0 else segment.t0))
                phases.append(segment.phase)
        return poses, phases


_Word = tuple[str, int]
"""A word of a line and its 1-based column."""


def _words(line: str) -> list[_Word]:
    """The words of ``line`` with their 1-based columns."""
    return [(match.group(), match.start() + 1) for match in re.finditer(r"\S+", line)]


def _word_span(shown: str, line: int, word: _Word) -> Span:
    """Where ``word`` stands on line ``line`` of ``shown``."""
    return Span(shown, line, word[1], line, word[1] + len(word[0]))


class _Statement(NamedTuple):
    """One well-formed statement: its keyword, where the keyword is, its numbers and its phase."""

    keyword: str
    here: Span
    values: list[float]
    phase: str | None


def parse_mate(text: str, shown: str) -> MatePath:
    """Parse the text of a ``.mate`` file named ``shown`` (see the module docstring).

    Every problem found is collected and raised at the end as one :class:`SpecError`.
    """
    path = _PathBuilder(shown)
    for number, code, words in _statements(text, shown, path.diagnostics):
        statement = _read_statement(number, code, words, shown, path.diagnostics)
        if statement is not None:
            path.take(statement)
        else:
            path.rejected = True
    return path.finish(text)


def _statements(text: str, shown: str, diagnostics: list[Diagnostic]) -> Iterator[tuple[int, str, list[_Word]]]:
    """Each line that holds a statement: its number, its text before any ``#`` and its words.

    Stops, with an error, at the first statement past :data:`verifier.limits.MATE_SEGMENTS`.
    """
    statements = 0
    for number, raw in enumerate(normalise_text(text).split("\n"), start=1):
        code = raw.split("#", 1)[0]
        words = _words(code)
        if not words:
            continue
        statements += 1
        if statements > limits.MATE_SEGMENTS:
            diagnostics.append(Diagnostic(Span(shown, number, words[0][1]), f"more than {limits.MATE_SEGMENTS} statements",
                                          ("a mate script may have at most that many statements",)))
            return
        yield number, code, words


def _read_statement(number: int, code: str, words: list[_Word], shown: str,
                    diagnostics: list[Diagnostic]) -> _Statement | None:
    """The statement on line ``number`` if it is well formed (a known keyword, the right number of
    arguments, each a number in range); None, with its errors added to ``diagnostics``, if not."""
    keyword = words[0][0]
    if keyword not in _FORMS:
        diagnostics.append(Diagnostic(_word_span(shown, number, words[0]), f"unknown statement {keyword!r}",
                                      ("expected one of: " + ", ".join(_USAGE.values()),)))
        return None
    tagged = _split_phase(keyword, words[1:], number, shown, diagnostics)
    if tagged is None:
        return None
    args, phase = tagged
    form = _FORMS[keyword]
    if len(args) != len(form):
        where = args[len(form)] if len(args) > len(form) else None
        span = _word_span(shown, number, where) if where else Span(shown, number, len(code.rstrip()) + 1)
        problem = "too many words" if where else "missing arguments"
        diagnostics.append(Diagnostic(span, f"{problem} for {keyword!r}", (f"usage: {_USAGE[keyword]}",)))
        return None
    values = _arguments(keyword, args, number, shown, diagnostics)
    if values is None:
        return None
    return _Statement(keyword, _word_span(shown, number, words[0]), values, phase)


def _split_phase(keyword: str, args: list[_Word], number: int, shown: str,
                 diagnostics: list[Diagnostic]) -> tuple[list[_Word], str | None] | None:
    """A segment's arguments without its trailing ``phase NAME``, and that name (None if untagged).

    A bad name is an error but still tags the segment; a ``phase`` without a name is an error
    that drops the statement (then None).
    """
    if keyword != "start" and len(args) >= 2 and args[-2][0] == "phase":
        name_word = args[-1]
        if not _NAME.match(name_word[0]):
            diagnostics.append(Diagnostic(_word_span(shown, number, name_word), f"bad phase name {name_word[0]!r}",
                                          ("a phase name is a letter or '_' followed by letters, digits, "
                                           "'_' or '-'",)))
        return args[:-2], name_word[0]
    if keyword != "start" and args and args[-1][0] == "phase":
        diagnostics.append(Diagnostic(_word_span(shown, number, args[-1]), "'phase' needs a name"))
        return None
    return args, None


def _arguments(keyword: str, args: list[_Word], number: int, shown: str,
               diagnostics: list[Diagnostic]) -> list[float] | None:
    """The numbers of ``keyword``'s arguments ``args`` (as many as its form has), each checked
    against its form and :data:`_BOUNDS`; None if any is wrong (each wrong one is an error)."""
    values: list[float] = []
    ok = True
    for (arg_name, constraint), word in zip(_FORMS[keyword], args):
        span = _word_span(shown, number, word)
        if constraint == "keyword":
            if word[0] != arg_name:
                diagnostics.append(Diagnostic(span, f"expected {arg_name!r}, got {word[0]!r}",
                                              (f"usage: {_USAGE[keyword]}",)))
                ok = False
            continue
        try:
            value = float(word[0])
        except ValueError:
            value = math.nan
        if not math.isfinite(value):
            diagnostics.append(Diagnostic(span, f"{arg_name} must be a number, got {word[0]!r}",
                                          (f"usage: {_USAGE[keyword]}",)))
            ok = False
            continue
        bound, unit = _BOUNDS[arg_name]
        if abs(value) > bound:
            diagnostics.append(Diagnostic(span, f"{arg_name} {word[0]} is out of range: at most "
                                          f"{bound:g} {unit} in absolute value"))
            ok = False
        elif constraint == "positive" and value <= 0:
            diagnostics.append(Diagnostic(span, f"{arg_name} must be > 0, got {word[0]}"))
            ok = False
        elif constraint == "nonzero" and value == 0:
            diagnostics.append(Diagnostic(span, f"{arg_name} must not be 0"))
            ok = False
        values.append(value)
    return values if ok else None


@dataclass(slots=True)
class _PathBuilder:
    """The path as read so far: the start pose, the segments, and the pose and time where the next begins."""

    shown: str
    diagnostics: list[Diagnostic] = field(default_factory=list)
    start: Pose | None = None
    start_span: Span | None = None
    pose: Pose = (0.0, 0.0, 0.0)
    t: float = 0.0
    segments: list[Segment] = field(default_factory=list)
    too_long: bool = False
    rejected: bool = False
    """Whether a statement so far was not well formed (it may have been meant as the ``start``)."""

    def take(self, statement: _Statement) -> None:
        """Apply one well-formed statement: ``start`` once and first; a ``turn`` turns the pose in place;
        every other statement adds a segment."""
        keyword, here, values, phase = statement
        if keyword == "start":
            self._start(here, values)
            return
        if self.start is None:
            if not self.rejected:  # after a malformed statement (a broken start?) its error is the one to fix
                self.diagnostics.append(Diagnostic(here, f"{keyword!r} before 'start'",
                                                   ("the file must begin with: start X Y HEADING",)))
            self.start = self.pose  # report once
            self.start_span = here
        if keyword == "turn":
            self.pose = (self.pose[0], self.pose[1], self.pose[2] + math.radians(values[0]))
            return
        self._segment(keyword, here, values, phase)

    def _start(self, here: Span, values: list[float]) -> None:
        if self.start is not None:
            self.diagnostics.append(Diagnostic(here, "duplicate 'start'", (f"first given at {self.start_span}",)))
            return
        if self.segments:
            self.diagnostics.append(Diagnostic(here, "'start' must come before every segment"))
            return
        self.start = (values[0], values[1], math.radians(values[2]))
        self.start_span = here
        self.pose = self.start

    def _segment(self, keyword: str, here: Span, values: list[float], phase: str | None) -> None:
        """A ``line``, ``arc`` or ``pause`` from the current pose, unless it would end past
        :data:`verifier.limits.MATE_DURATION_S` (an error, reported once)."""
        speed, radius, sign = 0.0, 0.0, 0
        if keyword == "line":
            duration, speed = values[0] / values[1], values[1]
        elif keyword == "arc":
            radius, angle, speed = values
            duration = radius * math.radians(abs(angle)) / speed
            sign = 1 if angle > 0 else -1
        else:
            duration = values[0]
        if self.t + duration > limits.MATE_DURATION_S:
            if not self.too_long:
                self.diagnostics.append(Diagnostic(here, f"the script lasts more than {limits.MATE_DURATION_S:g} s "
                                                   f"from here on", ("a mate script may last at most that long",)))
            self.too_long = True
            return
        piece = Segment(kind=keyword, t0=self.t, t1=self.t + duration, pose0=self.pose, speed=speed, radius=radius,
                        sign=sign, turn=0.0, phase=phase, span=here)
        self.segments.append(piece)
        self.t = piece.t1
        self.pose = piece.pose(piece.t1)

    def finish(self, text: str) -> MatePath:
        """The path, or every error found as one :class:`SpecError` (a path needs a start and a segment)."""
        if self.start is None and not self.diagnostics:
            self.diagnostics.append(Diagnostic(Span(self.shown, 1, 1), "missing 'start X Y HEADING'"))
        if self.start is not None and not self.segments and not self.diagnostics:
            self.diagnostics.append(Diagnostic(self.start_span, "the path has no segment (line, arc or pause)"))
        if self.diagnostics:
            raise SpecError(self.diagnostics, {self.shown: normalise_text(text)})
        assert self.start is not None
        return MatePath(name=Path(self.shown).stem, file=self.shown, start=self.start, segments=tuple(self.segments),
                        starts=tuple(segment.t0 for segment in self.segments), end=self.pose)


def load_mate(path: str | Path) -> MatePath:
    """Read and parse a ``.mate`` file."""
    from verifier.lang.files import display_path

    file = Path(path)
    shown = display_path(file)
    return parse_mate(read_text(file, shown), shown)


def line_mate_text(body: Body, start: Fraction, speeds: Sequence[Fraction], why: str) -> str:
    """A ``.mate`` script of the head-on motion: ``start`` metres ahead, then one segment per control tick
    (its distance the speed times the tick exactly, so the segments end on the tick times)."""
    x0, y0, heading = body.start
    dt = Fraction(body.control_tick)
    lines = [f"# bvverify headon: {why}",
             f"# the mate starts {exact_decimal(start)} m ahead on the heading line; per tick of {body.control_tick:g} s "
             f"its speed along the line (+ away): {' '.join(exact_decimal(w) for w in speeds)}",
             f"start {x0 + float(start) * math.cos(heading):.12f} {y0 + float(start) * math.sin(heading):.12f} "
             f"{math.degrees(heading):.12f}"]
    facing = 1  # +1: the mate faces away from the vehicle (the heading), -1: toward it
    for w in speeds:
        if w == 0:
            lines.append(f"pause {exact_decimal(dt)}")
            continue
        direction = 1 if w > 0 else -1
        if direction != facing:
            lines.append("turn 180")
            facing = direction
        lines.append(f"line {exact_decimal(abs(w) * dt)} speed {exact_decimal(abs(w))}")
    return "\n".join(lines) + "\n"
