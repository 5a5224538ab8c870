"""The differential-drive body of a vehicle and its ``.vehicle`` file.

Kinematics.  Pose ``(x, y, heading)`` with the heading in radians, counter-clockwise
from +x.  Wheel speeds ``left``, ``right`` (m/s) are held constant over a control
tick of ``dt`` seconds, so the motion over a tick is an arc of a circle and is
integrated **exactly** (the unicycle arc, not forward Euler)::

    v = (left + right) / 2          omega = (right - left) / axle_length
    omega == 0:  x += v dt cos(h),  y += v dt sin(h)
    otherwise:   x += v/omega (sin(h + omega dt) - sin(h)),
                 y -= v/omega (cos(h + omega dt) - cos(h)),  h += omega dt

Actuation.  A wheel action ``(L+,R-)`` changes each wheel speed by ``+speed_step`` or
``-speed_step`` and clips it to ``[-max_backward, max_forward]`` (reversing is allowed).  Both
limits default to ``max_speed``; ``max_speed`` itself stays the body's *reference speed*: the unit
of a contract's ``assume speed LOW .. HIGH``, of the episode threshold (0.1 max_speed) and of the
fuzzer's mate speeds, so giving the two limits apart changes what the wheels can do and nothing
about what a contract assumes.

Control tick.  ``control_tick`` (s, default 1) is the tick ``check`` and ``fuzz`` simulate this
body with, and ``sim``'s when ``--dt`` is not given; ``speed_step`` is a change per tick.

File format (``models/vehicles/*.vehicle``): one ``key = value`` per line, ``#``
starts a comment, blank lines are ignored.  Every key of :data:`KEYS` is required, the
keys of :data:`OPTIONAL_KEYS` may be given, none may repeat, no other key is accepted; errors are located
(``file:line:col: error: ...``) and raised together as one :class:`SpecError`.
"""

from __future__ import annotations

import math
from dataclasses import field
from pathlib import Path

from verifier import limits
from verifier.errors import Diagnostic, SpecError
from verifier.text import normalise_text
from verifier.model import Span, WheelAction
from verifier.records import record

__all__ = [
    "KEYS",
    "Body",
    "Pose",
    "advance",
    "apply_action",
    "load_body",
    "parse_body",
    "rate_level",
    "read_text",
    "wheel_level",
]

Pose = tuple[float, float, float]
"""``(x, y, heading)``: metres, metres, radians counter-clockwise from +x."""

KEYS: dict[str, str] = {
    "axle_length": "m, > 0",
    "max_speed": "m/s, > 0",
    "speed_step": "m/s per tick, > 0",
    "initial_left": "m/s, within [-max_speed, max_speed]",
    "initial_right": "m/s, within [-max_speed, max_speed]",
    "start_x": "m",
    "start_y": "m",
    "start_heading": "degrees",
    "field_of_view": "degrees, in (0, 360]",
    "proximity_radii": "m, increasing positive numbers, near to far",
}
OPTIONAL_KEYS: dict[str, str] = {
    "window_steps": "substeps (default) or ticks: what the circuit's window of W steps samples",
    "rate_edges": "m/s, increasing: the range-rate levels' edges, one fewer than the stimulus model's rates",
    "max_forward": "m/s, > 0: the top forward wheel speed (default max_speed)",
    "max_backward": "m/s, > 0: the top backward wheel speed (default max_speed)",
    "control_tick": f"s, in {limits.CONTROL_TICK_RANGE_S[0]:g}..{limits.CONTROL_TICK_RANGE_S[1]:g}: the tick check and fuzz "
                    "simulate with (default 1)",
    "min_range": "m, >= 0 and at most the nearest proximity radius: the sensor's dead zone, nearer than which the mate "
                 "is out of view (default 0)",
}
WINDOW_STEPS = ("substeps", "ticks")
DEFAULT_CONTROL_TICK = 1.0
"""Seconds: the control tick of a body that gives no ``control_tick``."""


@record
class Body:
    """Kinematic and perception parameters of one vehicle (all SI, angles in radians)."""

    name: str
    axle_length: float
    max_speed: float
    """The reference speed: the unit of contract speeds (``assume speed LOW .. HIGH``) and the
    default of both wheel limits."""
    max_forward: float
    max_backward: float
    """Each wheel speed stays in ``[-max_backward, max_forward]``."""
    speed_step: float
    initial_left: float
    initial_right: float
    start: Pose
    field_of_view: float
    proximity_radii: tuple[float, ...]
    """Near to far: ``d <= radii[0]`` is the top level, ``d > radii[-1]`` is out of view."""
    file: str = ""
    radii_span: Span | None = None
    window_steps: str = "substeps"
    """``substeps``: the window is W sub-steps of the current tick, seen from the pose at its start;
    ``ticks``: the window is the readings of the last W ticks, each taken at its tick's start
    (:mod:`verifier.sim.perception`)."""
    rate_edges: tuple[float, ...] = ()
    """The range-rate levels' edges (m/s, increasing): a rate ``r`` has level ``k`` (0-based, most
    approaching first) when ``edges[k-1] <= r < edges[k]``."""
    rate_edges_span: Span | None = None
    control_tick: float = DEFAULT_CONTROL_TICK
    """Seconds; the tick of ``check`` and ``fuzz`` for this body, ``sim``'s unless ``--dt`` is given."""
    min_range: float = 0.0
    """The sensor's dead zone (m): a mate nearer than this is out of view (an ultrasonic ranger's blind distance)."""
    value_spans: tuple[tuple[str, Span], ...] = field(default=(), compare=False, repr=False)
    """Where each key's value is written in the file (for locating a fault of the body at its line)."""

    def value_span(self, key: str) -> Span | None:
        """Where ``key``'s value is written, if the file gives it."""
        return dict(self.value_spans).get(key)


def advance(pose: Pose, left: float, right: float, dt: float, axle: float) -> Pose:
    """The pose after ``dt`` seconds at constant wheel speeds (exact arc)."""
    x, y, heading = pose
    v = 0.5 * (left + right)
    omega = (right - left) / axle
    turn = omega * dt
    if abs(turn) < 1e-12:
        return (x + v * dt * math.cos(heading), y + v * dt * math.sin(heading), heading)
    radius = v / omega
    new_heading = heading + turn
    return (
        x + radius * (math.sin(new_heading) - math.sin(heading)),
        y - radius * (math.cos(new_heading) - math.cos(heading)),
        new_heading,
    )


def apply_action(left: float, right: float, action: WheelAction, body: Body) -> tuple[float, float]:
    """Wheel speeds after one action: each wheel +-speed_step, clipped to [-max_backward, max_forward]."""
    step, top, bottom = body.speed_step, body.max_forward, -body.max_backward
    left += step if action.left == "+" else -step
    right += step if action.right == "+" else -step
    return (min(top, max(bottom, left)), min(top, max(bottom, right)))


def read_text(path: Path, shown: str) -> str:
    """A small text file (a body or a mate script, at most :data:`verifier.limits.SIM_FILE_BYTES`),
    line ends normalised, or a located :class:`SpecError`."""
    from verifier.lang.files import read_source

    return read_source(path, shown, kind="a body or mate file", limit=limits.SIM_FILE_BYTES)


_BOUNDS: dict[str, tuple[float, str]] = {
    "axle_length": (limits.LENGTH_M, "m"), "max_speed": (limits.SPEED_M_S, "m/s"),
    "speed_step": (limits.SPEED_M_S, "m/s"), "initial_left": (limits.SPEED_M_S, "m/s"),
    "initial_right": (limits.SPEED_M_S, "m/s"), "start_x": (limits.LENGTH_M, "m"), "start_y": (limits.LENGTH_M, "m"),
    "start_heading": (limits.ANGLE_DEG, "degrees"), "field_of_view": (limits.ANGLE_DEG, "degrees"),
    "proximity_radii": (limits.LENGTH_M, "m"), "rate_edges": (limits.SPEED_M_S, "m/s"),
    "max_forward": (limits.SPEED_M_S, "m/s"), "min_range": (limits.LENGTH_M, "m"),
    "max_backward": (limits.SPEED_M_S, "m/s"), "control_tick": (limits.CONTROL_TICK_RANGE_S[1], "s"),
}
"""Largest absolute value of each key's numbers, with its unit (verifier.limits)."""


def _number(text: str, span: Span, diagnostics: list[Diagnostic], key: str) -> float | None:
    try:
        value = float(text)
    except ValueError:
        diagnostics.append(Diagnostic(span, f"expected a number, got {text!r}"))
        return None
    if not math.isfinite(value):
        diagnostics.append(Diagnostic(span, f"expected a finite number, got {text!r}"))
        return None
    bound, unit = _BOUNDS[key]
    if abs(value) > bound:
        diagnostics.append(Diagnostic(span, f"{key} {text} is out of range: at most {bound:g} {unit} in absolute value"))
        return None
    return value


_Entry = tuple[str, Span, Span]
"""A key's raw value, where the key is and where the value is."""


def parse_body(text: str, shown: str) -> Body:
    """Parse the text of a ``.vehicle`` file named ``shown`` (see the module docstring).

    Every problem found is collected and raised at the end as one :class:`SpecError`.
    """
    diagnostics: list[Diagnostic] = []
    text = normalise_text(text)
    values, blank = _entries(text.split("\n"), shown, diagnostics)
    end = Span(shown, max(1, len(text.rstrip("\n").split("\n"))), 1)
    for key in KEYS:
        if key not in values and key not in blank:
            diagnostics.append(Diagnostic(end, f"missing key {key!r} ({KEYS[key]})"))
    numbers = _scalars(values, diagnostics)
    _check_scalars(numbers, values, diagnostics)
    _check_limits(numbers, values, diagnostics)
    window_steps = _window_steps(values, diagnostics)
    radii, radii_span = _proximity_radii(values, shown, diagnostics)
    edges, edges_span = _rate_edges(values, shown, diagnostics)
    if "min_range" in numbers and not 0 <= numbers["min_range"] <= (radii[0] if radii else math.inf):
        diagnostics.append(Diagnostic(values["min_range"][2], f"min_range {values['min_range'][0]} must be >= 0 and "
                                      "at most the nearest proximity radius" + (f" ({radii[0]:g} m)" if radii else "")))
    if diagnostics:
        raise SpecError(diagnostics, {shown: text})
    return Body(
        name=Path(shown).stem,
        axle_length=numbers["axle_length"],
        max_speed=numbers["max_speed"],
        max_forward=numbers.get("max_forward", numbers["max_speed"]),
        max_backward=numbers.get("max_backward", numbers["max_speed"]),
        speed_step=numbers["speed_step"],
        initial_left=numbers["initial_left"],
        initial_right=numbers["initial_right"],
        start=(numbers["start_x"], numbers["start_y"], math.radians(numbers["start_heading"])),
        field_of_view=math.radians(numbers["field_of_view"]),
        proximity_radii=tuple(radii),
        file=shown,
        radii_span=radii_span,
        window_steps=window_steps,
        rate_edges=tuple(edges),
        rate_edges_span=edges_span,
        control_tick=numbers.get("control_tick", DEFAULT_CONTROL_TICK),
        min_range=numbers.get("min_range", 0.0),
        value_spans=tuple((key, entry[2]) for key, entry in values.items()),
    )


def _entries(lines: list[str], shown: str, diagnostics: list[Diagnostic]) -> tuple[dict[str, _Entry], set[str]]:
    """Each known key's ``key = value`` line (the first that gives it a value), and the keys given
    with no value (or on a line without ``=`` that begins with the key).  An unreadable line, an unknown
    key, a repeated key or a missing value is an error."""
    values: dict[str, _Entry] = {}
    blank: set[str] = set()
    for number, raw in enumerate(lines, start=1):
        body = raw.split("#", 1)[0].rstrip()
        if not body.strip():
            continue
        indent = len(body) - len(body.lstrip())
        if "=" not in body:
            diagnostics.append(Diagnostic(Span(shown, number, indent + 1, number, len(body) + 1),
                                          "expected 'key = value'"))
            named = body.split()[0]
            if named in KEYS and named not in values:  # the key is here, its line is wrong: not missing too
                blank.add(named)
            continue
        key_text, value_text = body.split("=", 1)
        key = key_text.strip()
        key_span = Span(shown, number, indent + 1, number, indent + 1 + len(key))
        value_col = len(key_text) + 1 + (len(value_text) - len(value_text.lstrip())) + 1
        value = value_text.strip()
        value_span = Span(shown, number, value_col, number, value_col + len(value))
        if not key:
            diagnostics.append(Diagnostic(key_span, "missing key before '='"))
            continue
        if key not in KEYS and key not in OPTIONAL_KEYS:
            diagnostics.append(Diagnostic(key_span, f"unknown key {key!r}",
                                          (f"known keys: {', '.join([*KEYS, *OPTIONAL_KEYS])}",)))
            continue
        if key in values:
            diagnostics.append(Diagnostic(key_span, f"duplicate key {key!r}",
                                          (f"first given at {values[key][1]}",)))
            continue
        if not value:
            diagnostics.append(Diagnostic(Span(shown, number, len(body) + 1), f"missing value for {key!r}"))
            blank.add(key)
            continue
        values[key] = (value, key_span, value_span)
    return values, blank


def _scalars(values: dict[str, _Entry], diagnostics: list[Diagnostic]) -> dict[str, float]:
    """The number of each key that holds one number (all but ``proximity_radii``, ``rate_edges`` and
    ``window_steps``)."""
    numbers: dict[str, float] = {}
    for key, (value, _key_span, span) in values.items():
        if key in ("proximity_radii", "rate_edges", "window_steps"):
            continue
        number = _number(value, span, diagnostics, key)
        if number is not None:
            numbers[key] = number
    return numbers


def _check_scalars(numbers: dict[str, float], values: dict[str, _Entry], diagnostics: list[Diagnostic]) -> None:
    """The ranges of :data:`KEYS` beyond the bounds: positive sizes, initial speeds within the maximum,
    a field of view in (0, 360]."""
    for key in ("axle_length", "max_speed", "speed_step"):
        if key in numbers and numbers[key] <= 0:
            diagnostics.append(Diagnostic(values[key][2], f"{key} must be > 0, got {values[key][0]}"))
    if "field_of_view" in numbers and not 0 < numbers["field_of_view"] <= 360:
        diagnostics.append(Diagnostic(values["field_of_view"][2], "field_of_view must be in (0, 360] degrees"))


def _check_limits(numbers: dict[str, float], values: dict[str, _Entry], diagnostics: list[Diagnostic]) -> None:
    """The optional wheel limits and control tick, and the initial speeds within the wheel limits.

    Without ``max_forward`` and ``max_backward`` the initial speeds' error names ``max_speed``, as it
    always did; a limit that is itself wrong is the error, not the initial speeds it would bound."""
    for key in ("max_forward", "max_backward", "control_tick"):
        if key in numbers and numbers[key] <= 0:
            diagnostics.append(Diagnostic(values[key][2], f"{key} must be > 0, got {values[key][0]}"))
    low = limits.CONTROL_TICK_RANGE_S[0]
    if 0 < numbers.get("control_tick", low) < low:
        diagnostics.append(Diagnostic(values["control_tick"][2], f"control_tick {values['control_tick'][0]} is out "
                                      f"of range: at least {low:g} s"))
    if any(key in values and key not in numbers for key in ("max_forward", "max_backward")):
        return  # a limit given but unreadable is the error already
    top, bottom = (numbers.get(key, numbers.get("max_speed")) for key in ("max_forward", "max_backward"))
    if top is None or bottom is None or top <= 0 or bottom <= 0:
        return
    named = ("[-max_backward, max_forward]" if "max_forward" in values or "max_backward" in values
             else "[-max_speed, max_speed]")
    for key in ("initial_left", "initial_right"):
        if key in numbers and not -bottom <= numbers[key] <= top:
            diagnostics.append(Diagnostic(values[key][2], f"{key} {values[key][0]} is outside {named}"))


def _window_steps(values: dict[str, _Entry], diagnostics: list[Diagnostic]) -> str:
    """``window_steps`` as given (``substeps`` if not); a value outside :data:`WINDOW_STEPS` is an error."""
    window_steps = values["window_steps"][0] if "window_steps" in values else "substeps"
    if window_steps not in WINDOW_STEPS:
        diagnostics.append(Diagnostic(values["window_steps"][2], f"window_steps must be one of "
                                      f"{', '.join(WINDOW_STEPS)}, got {window_steps!r}"))
    return window_steps


def _proximity_radii(values: dict[str, _Entry], shown: str,
                     diagnostics: list[Diagnostic]) -> tuple[list[float], Span | None]:
    """The radii of ``proximity_radii`` and where its value is (none and None if the key is absent).

    Each radius is located by its own column; more than :data:`verifier.limits.PROXIMITY_RADII`, a
    radius <= 0 or one not larger than the one before is an error.
    """
    radii: list[float] = []
    if "proximity_radii" not in values:
        return radii, None
    value, _key_span, radii_span = values["proximity_radii"]
    column = radii_span.column
    line = radii_span.line
    offset = 0
    for word in value.split():
        start = value.index(word, offset)
        offset = start + len(word)
        span = Span(shown, line, column + start, line, column + offset)
        if len(radii) >= limits.PROXIMITY_RADII:
            diagnostics.append(Diagnostic(span, f"more than {limits.PROXIMITY_RADII} proximity radii"))
            break
        number = _number(word, span, diagnostics, "proximity_radii")
        if number is None:
            continue
        if number <= 0:
            diagnostics.append(Diagnostic(span, f"a proximity radius must be > 0, got {word}"))
        elif radii and number <= radii[-1]:
            diagnostics.append(Diagnostic(span, f"proximity radii must increase (near to far): {word} after "
                                                f"{radii[-1]:g}"))
        radii.append(number)
    return radii, radii_span


def _rate_edges(values: dict[str, _Entry], shown: str, diagnostics: list[Diagnostic]) -> tuple[list[float], Span | None]:
    """The numbers of ``rate_edges`` and where its value is (none and None if the key is absent); each is
    located by its own column, and they must increase."""
    edges: list[float] = []
    if "rate_edges" not in values:
        return edges, None
    value, _key_span, edges_span = values["rate_edges"]
    offset = 0
    for word in value.split():
        start = value.index(word, offset)
        offset = start + len(word)
        span = Span(shown, edges_span.line, edges_span.column + start, edges_span.line, edges_span.column + offset)
        if len(edges) >= limits.RATE_LEVELS - 1:
            diagnostics.append(Diagnostic(span, f"more than {limits.RATE_LEVELS - 1} range-rate edges"))
            break
        number = _number(word, span, diagnostics, "rate_edges")
        if number is None:
            continue
        if edges and number <= edges[-1]:
            diagnostics.append(Diagnostic(span, f"range-rate edges must increase: {word} after {edges[-1]:g}"))
        edges.append(number)
    return edges, edges_span


def rate_level(body: Body, rate: float) -> int:
    """The 0-based range-rate level of ``rate`` (m/s; positive: the distance grows) under the body's edges:
    ``k`` when ``edges[k-1] <= rate < edges[k]`` (an edge belongs to the level above it)."""
    return sum(1 for edge in body.rate_edges if edge <= rate)


def wheel_level(body: Body, speed: float) -> int:
    """A wheel's speed as a level: ``round(speed / speed_step)``."""
    return round(speed / body.speed_step)


def load_body(path: str | Path) -> Body:
    """Read and parse a ``.vehicle`` file."""
    from verifier.lang.files import display_path

    file = Path(path)
    shown = display_path(file)
    return parse_body(read_text(file, shown), shown)
