"""Seeded searches for a counterexample motion, for the designs no proof here covers (:func:`not_encoded`: a circuit
that reads the tick context -- its range rate, wheel levels or carried state -- or a body whose sensor has a dead
zone).

A search refutes; it never proves.  Each candidate motion is a ``.mate`` text, simulated and judged as ``sim`` judges
it (:func:`find_counterexample`): the first motion on which the design breaks the contract and the flee witness does not
(the fuzzer's rule, :func:`verifier.sim.contracts.beyond_the_body`) is the counterexample, and its text is what
``sim`` replays, so the replay gives the same verdict and the same figures by construction.

:func:`planar_motions` are the planar class's adversaries (:class:`verifier.sim.planar.PlanarClass`: a start within
the class's distances and bearings, speeds up to its bound, turning as the mate likes).  Each is a *lure* -- the mate
retreats, stands, drifts sideways or approaches slowly for a while -- then a *strike*: it heads for the vehicle, or
for a point beside or behind it (its blind side) and then for the vehicle, at up to the class's speed.  The mate
aims at the vehicle's pose at the start of the latest tick simulated, so each motion is built by simulating its own
prefix (every :data:`REPLAN` ticks, each re-aim resuming where the last one stopped); the motion itself is open
loop, one straight segment per control tick, its heading and speed to four decimals (the file is exact)."""

from __future__ import annotations

import json
import math
import random
from collections.abc import Iterable, Iterator, Sequence
from fractions import Fraction
from typing import Protocol, TypeVar

from verifier.model import Contract, Vehicle
from verifier.results import Status
from verifier.concrete.stimulus import reads_context
from verifier.records import record
from verifier.sim.contracts import ATTRIBUTABLE, Verdict, beyond_the_body, judge, samples
from verifier.sim.mate import MatePath, exact_decimal, parse_mate
from verifier.sim.planar import PlanarClass
from verifier.sim.run import Controller, FleeWitness, LoopState, Trajectory, simulate_closed_loop
from verifier.sim.vehicle import Body, Pose

__all__ = ["ADVERSARY", "PLANAR_MOTIONS", "PLANAR_SECONDS", "REPLAN", "SEEN_BEFORE", "Found", "adversary_motion",
           "aimed_at", "find_counterexample", "not_encoded", "planar_mate_text", "planar_motions", "witness_motions"]

_T = TypeVar("_T")

PLANAR_MOTIONS = 400
"""Adversarial planar motions one search simulates."""
PLANAR_SECONDS = 24.0
"""How long each lasts (s): a lure of up to half of it, then the strike."""
REPLAN = 2
"""Control ticks between two re-aimings of the mate (each simulates the motion's prefix)."""


def not_encoded(vehicle: Vehicle, body: Body, encoding: str) -> str:
    """Why ``encoding`` (``the head-on encoding``, ``the planar abstraction``) does not cover this design and body,
    or ``""`` when it does."""
    reasons = []
    if reads_context(vehicle.circuit):
        reasons.append(f"{encoding} covers circuits whose window alone decides; this one reads the tick context "
                       "(range rate, wheel levels or carried state)")
    if body.min_range > 0:
        reasons.append(f"{encoding} covers sensors without a dead zone; this body's is {body.min_range:g} m "
                       "(min_range)")
    return " and ".join(reasons)


@record
class Found:
    """What a search found: the counterexample (its ``.mate`` text and the simulator's message, or None), how many
    motions it simulated, how many exercised the contract, and how many broke it for the flee witness too (beyond
    the body)."""

    mate: str | None
    message: str
    tried: int
    exercised: int
    beyond: int


def find_counterexample(vehicle: Vehicle, body: Body, contract: Contract, texts: Iterable[str], name: str) -> Found:
    """The first of ``texts`` (``.mate`` scripts) on which the design breaks ``contract`` and the flee witness does
    not, judged on the simulator's run of that text.  For an adversary (:func:`adversary_motion`, aimed at the design)
    the witness must also keep the contract against the same adversary aimed at *it* (:func:`aimed_at`): a motion
    built to press one vehicle is an easy one for another, and a pursuer faster than the body can reverse would
    otherwise be blamed on the design."""
    controller = Controller(vehicle)
    witness = FleeWitness(controller)
    tried = exercised = beyond = 0
    for text in texts:
        tried += 1
        mate = parse_mate(text, name)
        run = simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick, controller=controller)
        verdict = judge(contract, run, mate, body)
        if verdict.status is Status.UNKNOWN:
            continue
        exercised += 1
        if verdict.status is not Status.VIOLATED:
            continue
        if set(verdict.broken) <= ATTRIBUTABLE and _witness_fails_too(verdict, contract, vehicle, body, text, witness):
            beyond += 1
            continue
        return Found(text, verdict.message + _seen_before(run, mate, body, verdict.broken), tried, exercised, beyond)
    return Found(None, "", tried, exercised, beyond)


def _witness_fails_too(verdict: Verdict, contract: Contract, vehicle: Vehicle, body: Body, text: str,
                       witness: FleeWitness) -> bool:
    """Whether the flee witness breaks what the design broke, on the same motion or, for an adversary, on the same
    adversary aimed at the witness."""
    for motion in witness_motions(text, vehicle, body, witness):
        mate = parse_mate(motion, "flee-witness")
        flee = simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick, controller=witness)
        if beyond_the_body(verdict, judge(contract, flee, mate, body)):
            return True
    return False


def witness_motions(text: str, vehicle: Vehicle, body: Body, witness: FleeWitness) -> Iterator[str]:
    """The motions the flee witness is judged on before a failure counts against the design: ``text`` itself, then,
    for an adversary, the same adversary aimed at the witness (built only when asked for: it simulates)."""
    yield text
    aimed = aimed_at(text, vehicle, body, witness)
    if aimed is not None:
        yield aimed


SEEN_BEFORE = 8
"""Control ticks before a broken clearance's closest approach over which a counterexample says how often the mate
was in view (a mate that comes from the blind side is one that only a vehicle backing blind forever escapes)."""


def _seen_before(run: Trajectory, mate: MatePath, body: Body, broken: Sequence[str]) -> str:
    """For a broken clearance: on how many of the :data:`SEEN_BEFORE` ticks up to its closest approach the mate was in
    view at some step of the window."""
    if "clearance" not in broken:
        return ""
    closest = min(samples(run, mate, body.axle_length), key=lambda sample: sample.distance)
    last = min(closest.tick, len(run.ticks) - 1)
    ticks = run.ticks[max(0, last - SEEN_BEFORE + 1):last + 1]
    seen = sum(1 for tick in ticks if any(sector is not None for sector, _ in tick.track))
    return f" (the mate was in view on {seen} of the {len(ticks)} ticks up to its closest approach)"


def _decimal(value: float, places: int = 4) -> Fraction:
    return Fraction(round(value, places)).limit_denominator(10**places)


def _down(value: float, places: int = 4) -> Fraction:
    """``value`` rounded down to ``places`` decimals: a speed that, read back as the ``.mate`` parser reads it (a
    float), is never above its bound, whatever the float rounding of ``value * 10**places``."""
    down = Fraction(math.floor(value * 10**places + 1e-9), 10**places)
    while float(down) > value:
        down -= Fraction(1, 10**places)
    return down


def planar_mate_text(body: Body, start: tuple[Fraction, Fraction], steps: list[tuple[Fraction, Fraction]],
                     why: str, dt: float | None = None) -> str:
    """A ``.mate`` script: the mate at ``start`` (m), then per control tick one ``(heading in degrees, speed in m/s)``
    step -- a ``turn`` to the heading and a ``line`` of the speed times the tick, or a ``pause`` at speed 0 -- and a
    final pause of one tick (``dt``: the body's control tick unless given)."""
    lines = _MateLines(body, start, dt)
    lines.extend(steps)
    return lines.text(why)


class _MateLines:
    """:func:`planar_mate_text`'s lines, kept as steps are added: the text of a growing motion's prefix costs the
    new steps' lines only (an adversary writes its prefix at every re-aim)."""

    def __init__(self, body: Body, start: tuple[Fraction, Fraction], dt: float | None):
        self.tick = Fraction(body.control_tick if dt is None else dt).limit_denominator(10**6)
        self.start = start
        self.first: Fraction | None = None  # the heading of the first step that moves: the start line's
        self.heading = Fraction(0)
        self.lines: list[str] = []

    def extend(self, steps: Sequence[tuple[Fraction, Fraction]]) -> None:
        for angle, speed in steps:
            if speed == 0:
                self.lines.append(f"pause {exact_decimal(self.tick)}")
                continue
            if self.first is None:
                self.first = self.heading = angle
            turn = (angle - self.heading + 180) % 360 - 180
            if turn:
                self.lines.append(f"turn {exact_decimal(turn)}")
                self.heading = angle
            self.lines.append(f"line {exact_decimal(speed * self.tick)} speed {exact_decimal(speed)}")

    def text(self, why: str) -> str:
        heading = Fraction(0) if self.first is None else self.first
        head = [f"# bvverify: {why}", f"start {exact_decimal(self.start[0])} {exact_decimal(self.start[1])} "
                                      f"{exact_decimal(heading)}"]
        return "\n".join([*head, *self.lines, f"pause {exact_decimal(self.tick)}"]) + "\n"


class _Draws(Protocol):
    """The primitive draws an adversary makes (those of :class:`verifier.fuzz.families.Draws` it uses)."""

    def floats(self, low: float, high: float) -> float: ...

    def choice(self, options: Sequence[_T]) -> _T: ...


class _Recorded:
    """:class:`_Draws` that keeps every value ``draws`` gave, in order (what :func:`aimed_at` replays)."""

    def __init__(self, draws: _Draws):
        self._draws = draws
        self.values: list[object] = []

    def floats(self, low: float, high: float) -> float:
        value = self._draws.floats(low, high)
        self.values.append(value)
        return value

    def choice(self, options: Sequence[_T]) -> _T:
        value = self._draws.choice(options)
        self.values.append(value)
        return value


class _Replayed:
    """:class:`_Draws` that gives back recorded values, in order."""

    def __init__(self, values: Sequence[object]):
        self._values = iter(values)

    def floats(self, low: float, high: float) -> float:
        return float(next(self._values))  # type: ignore[arg-type]

    def choice(self, options: Sequence[_T]) -> _T:
        value = next(self._values)
        return next(option for option in options if option == value)


ADVERSARY = "# adversary: "
"""The comment line an adversary's ``.mate`` text starts its body with: its class, its tick and its draws (JSON),
so that the same adversary can be aimed at another controller (:func:`aimed_at`)."""


class _Random:
    """:class:`_Draws` from one ``random.Random``: ``floats(low, high)`` is ``uniform(low, high)``."""

    def __init__(self, seed: str):
        self._rng = random.Random(seed)

    def floats(self, low: float, high: float) -> float:
        return self._rng.uniform(low, high)

    def choice(self, options: Sequence[_T]) -> _T:
        return self._rng.choice(options)


def _start(draw: _Draws, body: Body, klass: PlanarClass, in_view: bool) -> tuple[Fraction, Fraction]:
    """A start of the class: a distance (near either end a third of the time) and a bearing (``in_view``: within
    the field of view, when the class allows it)."""
    low, high = klass.start
    pick = draw.floats(0.0, 1.0)
    distance = (high - 0.1 * (high - low) * draw.floats(0.0, 1.0) if pick < 0.25 else
                low + 0.1 * (high - low) * draw.floats(0.0, 1.0) if pick < 0.33 else draw.floats(low, high))
    seen = min(klass.bearing, math.radians(body.field_of_view) / 2) if in_view else klass.bearing
    bearing = draw.floats(-seen, seen)
    x0, y0, heading = body.start
    distance = min(high, max(low, float(_decimal(distance, 3))))
    x, y = x0 + distance * math.cos(heading + bearing), y0 + distance * math.sin(heading + bearing)
    # rounding to four decimals moves the start by at most 7e-5 m: kept only if still within the class
    point = (_decimal(x), _decimal(y))
    back = math.hypot(float(point[0]) - x0, float(point[1]) - y0)
    off = math.atan2(float(point[1]) - y0, float(point[0]) - x0) - heading
    off = (off + math.pi) % (2 * math.pi) - math.pi
    if not (low <= back <= high and abs(off) <= klass.bearing):
        point = (_decimal(x0 + (low + high) / 2 * math.cos(heading)), _decimal(y0 + (low + high) / 2 * math.sin(heading)))
    return point


def adversary_motion(draw: _Draws, vehicle: Vehicle, body: Body, klass: PlanarClass, frontal: bool,
                     seconds: float = PLANAR_SECONDS, controller: Controller | FleeWitness | None = None,
                     dt: float | None = None) -> str:
    """One of the module docstring's adversaries, its parameters drawn by ``draw`` (``frontal``: a start in view
    and a strike straight at the vehicle), as ``.mate`` text, for a closed loop of control tick ``dt`` (the body's
    unless given)."""
    controller = controller or Controller(vehicle)
    dt = body.control_tick if dt is None else dt
    recorded = draw = _Recorded(draw)
    ticks = max(2, math.ceil(seconds / dt - 1e-9))
    reach = klass.speed * dt
    start = _start(draw, body, klass, frontal)
    lure = round(draw.floats(0.0, 3.0 if draw.floats(0.0, 1.0) < 0.5 else seconds / 2) / dt)
    lure_kind = draw.choice(("retreat", "retreat", "stand", "left", "right", "approach"))
    lure_speed = klass.speed * draw.floats(0.1, 1.0)
    strike_speed = klass.speed * (1.0 if draw.floats(0.0, 1.0) < 0.6 else draw.floats(0.5, 1.0))
    behind = 0.0 if frontal or draw.floats(0.0, 1.0) < 0.5 else draw.floats(0.2, 0.8)
    side = draw.floats(-0.5, 0.5) if behind else 0.0
    steps: list[tuple[Fraction, Fraction]] = []
    mx, my = float(start[0]), float(start[1])
    aimed = False  # the strike has reached its offset point and heads for the vehicle itself
    pose: Pose = body.start
    state: LoopState | None = None  # the loop at the start of the prefix's last tick, resumed from one re-aim to the next
    prefix, written = _MateLines(body, start, dt), 0
    while len(steps) < ticks:
        if len(steps) > 1:  # the pose at the start of the prefix's last tick (ticks before it: simulated once each)
            prefix.extend(steps[written:])
            written = len(steps)
            mate = parse_mate(prefix.text("prefix"), "planar-search")
            run = simulate_closed_loop(vehicle, body, mate, (len(steps) - 1) * dt, dt, controller=controller,
                                       resume=state)
            state = run.state
            assert state is not None
            pose = state.pose
        vx, vy, vh = pose
        for _ in range(REPLAN):
            if len(steps) >= ticks:
                break
            away = math.atan2(my - vy, mx - vx)
            if len(steps) < lure:
                angle = {"retreat": away, "approach": away + math.pi, "left": away + math.pi / 2,
                         "right": away - math.pi / 2, "stand": away}[lure_kind]
                speed = 0.0 if lure_kind == "stand" else lure_speed
            else:
                tx, ty = vx, vy
                if behind and not aimed:
                    tx = vx - behind * math.cos(vh) + side * math.sin(vh)
                    ty = vy - behind * math.sin(vh) - side * math.cos(vh)
                    if math.hypot(tx - mx, ty - my) <= reach:
                        aimed = True
                angle = math.atan2(ty - my, tx - mx)
                speed = min(strike_speed, math.hypot(tx - mx, ty - my) / dt)
            heading = _decimal(math.degrees(angle) % 360)
            velocity = _down(min(speed, klass.speed))
            steps.append((heading, velocity))
            mx += float(velocity) * dt * math.cos(math.radians(float(heading)))
            my += float(velocity) * dt * math.sin(math.radians(float(heading)))
    text = planar_mate_text(body, start, steps, "an adversarial motion (a lure, then a strike)", dt)
    header = json.dumps({"start": list(klass.start), "bearing": klass.bearing, "speed": klass.speed,
                         "frontal": frontal, "seconds": seconds, "dt": dt, "draws": recorded.values},
                        separators=(",", ":"))
    first, rest = text.split("\n", 1)
    return f"{first}\n{ADVERSARY}{header}\n{rest}"


def aimed_at(text: str, vehicle: Vehicle, body: Body, controller: Controller | FleeWitness) -> str | None:
    """The adversary whose ``.mate`` text is ``text``, with the same draws, aimed at ``controller`` instead of the
    controller it was aimed at (None: ``text`` is no adversary's)."""
    line = next((x for x in text.split("\n", 3)[:3] if x.startswith(ADVERSARY)), None)
    if line is None:
        return None
    header = json.loads(line[len(ADVERSARY):])
    klass = PlanarClass(tuple(header["start"]), header["bearing"], header["speed"])  # type: ignore[arg-type]
    return adversary_motion(_Replayed(header["draws"]), vehicle, body, klass, header["frontal"], header["seconds"],
                            controller, header["dt"])


def planar_motions(vehicle: Vehicle, body: Body, klass: PlanarClass, seed: str,
                   motions: int = PLANAR_MOTIONS, seconds: float = PLANAR_SECONDS) -> Iterator[str]:
    """The module docstring's adversaries, ``motions`` of them, seeded by ``seed``: the first half frontal."""
    draw = _Random(seed)
    controller = Controller(vehicle)
    for number in range(motions):
        yield adversary_motion(draw, vehicle, body, klass, 2 * number < motions, seconds, controller)

