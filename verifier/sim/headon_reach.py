"""Head-on motions against a design the z3 encoding does not cover: the vehicle explicit, the mate symbolic.

The head-on encoding (:mod:`verifier.sim.headon`) is exact only while the design never turns and its window alone
decides.  A design that reads the tick context (range rate, wheel levels, carried state) or wiggles off the line is
decided here for a clearance over the same class (:class:`verifier.sim.headon.HeadOnClass`: the mate on the
vehicle's start heading line, ``d0`` in ``[LO, HI]`` ahead, one free velocity ``|w_n| <= V`` per tick).

**The state.**  At the start of tick ``n`` the closed loop is, up to a translation along the line, the vehicle's
discrete state -- its wheel levels, the circuit's carried potentials, its heading as a count ``k`` of turn steps (the
heading is ``k * speed_step * dt / axle``: wheels move in whole steps) -- its lateral offset ``Y`` from the line
(exact, one value per state), the range-rate level read at this tick's start (or none), and the gap ``g`` along the
line from the vehicle to the mate.  Everything the vehicle will do depends on these and on the mate's future
velocities, which are free; so a state and a set of gaps is all a tick hands to the next.  Each state holds its gaps
as a union of intervals.

**A tick.**  From the vehicle's pose, the perception of the mate at line coordinate ``u`` (relative to the vehicle)
is piecewise constant in ``u``: its breakpoints are where the distance meets a proximity radius or the dead zone and
where a sector boundary's ray meets the line.  Each perception holds on a union of intervals of ``u``, each widened
by :data:`WIDENING` so that rounding in the breakpoints can only add behaviour.  The window samples the mate at
``u = g + w * tau_k``; for each interval of the state's gaps, a depth-first walk over the sub-steps clips the
rectangle ``g x [-V, V]`` by the interval of each sub-step's perception: every non-empty convex polygon left is a
window the class can produce, with exactly the ``(g, w)`` that produce it.  The design's decision on that window and
the state's context is the interpreter's (:class:`verifier.sim.run.Controller`); the next state's gaps are the
polygon's image ``g + w * dt - dX``, split by the next range-rate level: the rate ``(D' - D) / dt`` with
``D = hypot(g, Y) = g + c(g, Y)`` is ``w - dX / dt + (c(g', Y') - c(g, Y)) / dt``, and ``c`` decreases in ``g > 0``,
so over the polygon's gaps the last term lies between bounds at their ends and each level is a band of ``w``
widened by them.  Everything is an over-approximation of the simulator's arithmetic by at most these margins.

**Clearance.**  At each sub-step ``tau_k`` the vehicle is at its arc position ``(dX_k, Y + dY_k)``; a polygon that
meets ``|g + w * tau_k - dX_k| <= sqrt(R^2 - (Y + dY_k)^2)`` may break ``clearance > R``; so may a gap at the start
of tick ``H`` (the run's end).

**The verdicts.**  *Violated*: an abstract violation is traced back through the ticks to one motion (a point of
each polygon whose exact range rate reads the recorded level, the speeds to six decimals), simulated, and judged
as ``sim`` judges it with the flee witness beside it (:func:`verifier.sim.search.find_counterexample`): only a
motion the simulator fails and the witness keeps refutes; one the witness fails too is beyond the body.
*Proved* (bounded): every state of every tick up to ``H`` was expanded (none dropped) and no polygon meets the
clearance.  *Unknown*: the states of some tick exceeded the beam (:data:`BEAM`: the most dangerous are kept, by the
gap left once the vehicle has braked from its speed against a mate charging at ``V``), or an abstract violation no
traced motion realises (spurious, or lost to rounding).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Callable, Sequence
from fractions import Fraction

from verifier.concrete.stimulus import Position, TickContext
from verifier.model import Contract, Vehicle
from verifier.records import record
from verifier.sim.mate import line_mate_text
from verifier.sim.perception import Perception, make_perception, perceive, sample_offsets
from verifier.sim.run import Controller
from verifier.sim.search import find_counterexample
from verifier.sim.vehicle import Body, advance, apply_action, wheel_level

__all__ = ["BEAM", "WIDENING", "LineReach", "reach_clearance"]

WIDENING = 1e-7
"""Widening (m, m/s) of every perception interval and clip, so that floating-point rounding only adds behaviour."""
BEAM = 500
"""States kept per tick; beyond it the most dangerous are kept and the verdict can no longer be *proved*."""
TRIES = 12
"""Abstract violations traced back to a concrete motion before the search goes on."""

_Polygon = list[tuple[float, float]]
"""A convex polygon in ``(g, w)``: the tick-start gap and the mate's velocity along the line during the tick."""
_Key = tuple[int, int, tuple[int, ...], int, float, int | None]
"""A state: left and right wheel levels, carried potentials, heading in turn steps, lateral offset, rate level."""
_States = dict[_Key, list[tuple[float, float]]]
"""States and their gaps."""
_Source = tuple[float, float, _Key, _Polygon, float]
"""Where a successor's gaps came from: ``(low, high, parent, polygon, dX)``, the image ``[low, high]`` of the
parent's ``polygon`` under ``g' = g + w * dt - dX``."""


@record
class LineReach:
    """What the exploration found."""

    status: str
    """``proved`` (bounded), ``violated``, or ``unknown``."""
    ticks: int
    """Ticks explored."""
    states: tuple[int, ...]
    """States per tick (after the beam)."""
    dropped: int
    """States the beam dropped, over all ticks."""
    windows: int
    """(state, window) pairs expanded."""
    spurious: int
    """Abstract violations no traced motion realised."""
    mate: str | None = None
    message: str = ""


def _clip(poly: _Polygon, a: float, b: float, c: float) -> _Polygon:
    """``poly`` cut to ``a g + b w <= c + WIDENING`` (Sutherland-Hodgman)."""
    c += WIDENING
    out: _Polygon = []
    count = len(poly)
    for i in range(count):
        p, q = poly[i], poly[(i + 1) % count]
        fp = a * p[0] + b * p[1] - c
        fq = a * q[0] + b * q[1] - c
        if fp <= 0:
            out.append(p)
        if (fp < 0 < fq) or (fq < 0 < fp):
            t = fp / (fp - fq)
            out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
    return out


def _band(poly: _Polygon, a: float, b: float, low: float, high: float) -> _Polygon:
    """``poly`` cut to ``low <= a g + b w <= high`` (an infinite bound cuts nothing)."""
    cut = _clip(poly, a, b, high) if math.isfinite(high) else poly
    return _clip(cut, -a, -b, -low) if cut and math.isfinite(low) else cut


def _span(poly: _Polygon, tau: float) -> tuple[float, float]:
    values = [g + w * tau for g, w in poly]
    return min(values), max(values)


def _centroid(poly: _Polygon) -> tuple[float, float]:
    return (math.fsum(p[0] for p in poly) / len(poly), math.fsum(p[1] for p in poly) / len(poly))


def _perception_map(perception: Perception, lateral: float, heading: float) -> list[tuple[float, float, Position]]:
    """Where on the line (``u``, relative to the vehicle) each perception holds, from the pose ``(0, lateral,
    heading)`` with the mate at ``(u, 0)``: ``(low, high, position)`` intervals, each widened by :data:`WIDENING`."""
    pose = (0.0, lateral, heading)
    points = {0.0}
    for radius in (*perception.radii, perception.min_range):
        if radius > abs(lateral):
            root = math.sqrt(radius * radius - lateral * lateral)
            points.update((root, -root))
    count = len(perception.sectors)
    for i in range(count + 1):
        angle = heading - perception.half_fov + i * (2.0 * perception.half_fov / count)
        sine = math.sin(angle)
        if lateral != 0.0 and abs(sine) > 1e-15 and -lateral / sine > 0:
            points.add(-lateral * math.cos(angle) / sine)
    cuts = sorted(points)
    cells = [(cuts[0] - 1000.0, cuts[0]), *zip(cuts, cuts[1:]), (cuts[-1], cuts[-1] + 1000.0)]
    seen_in = [perceive(perception, pose, 0.5 * (low + high), 0.0) for low, high in cells]
    spans: dict[Position, list[list[float]]] = {}
    for (low, high), seen in zip(cells, seen_in):
        merged = spans.setdefault(seen, [])
        if merged and merged[-1][1] >= low:
            merged[-1][1] = high
        else:
            merged.append([low, high])
    found = [(low - WIDENING, high + WIDENING, seen) for seen, pieces in spans.items() for low, high in pieces]
    # at a breakpoint the perception is one of its two neighbours' unless two breakpoints coincide (a sector's ray
    # meeting a radius there): such a point's own perception is added on its WIDENING-neighbourhood
    for i, cut in enumerate(cuts):
        seen = perceive(perception, pose, cut, 0.0)
        if seen not in (seen_in[i], seen_in[i + 1]):
            found.append((cut - WIDENING, cut + WIDENING, seen))
    return sorted(found)


def _excess(gap: float, lateral: float) -> float:
    """``hypot(gap, lateral) - gap`` for ``gap > 0``, without cancellation: decreasing in ``gap``."""
    return lateral * lateral / (math.hypot(gap, lateral) + gap)


def _merge(pieces: list[tuple[float, float]]) -> list[tuple[float, float]]:
    pieces.sort()
    merged = [list(pieces[0])]
    for low, high in pieces[1:]:
        if low <= merged[-1][1] + WIDENING:
            merged[-1][1] = max(merged[-1][1], high)
        else:
            merged.append([low, high])
    return [(low, high) for low, high in merged]


class _Explorer:
    """The tick-by-tick exploration of one design over one head-on class."""

    def __init__(self, vehicle: Vehicle, body: Body, start: tuple[float, float], speed: float, clearance: float):
        self.vehicle, self.body = vehicle, body
        self.controller = Controller(vehicle)
        assert vehicle.stimulus is not None
        self.stimulus = vehicle.stimulus
        self.perception = make_perception(body, vehicle.stimulus)
        self.dt = body.control_tick
        self.offsets = sample_offsets(self.dt, self.perception.window)
        self.speed, self.clearance, self.start = speed, clearance, start
        self.turn = body.speed_step / body.axle_length * self.dt
        self.contextual = self.controller.contextual
        self.rates = self.stimulus.rates if self.contextual else ()
        self.bounds = (-math.inf, *body.rate_edges, math.inf)
        self.maps: dict[tuple[float, int], list[tuple[float, float, Position]]] = {}
        self.windows = 0

    def first(self) -> dict[_Key, list[tuple[float, float]]]:
        body = self.body
        carried = tuple(0 for n in self.vehicle.circuit.neurons if n.carry is not None)
        key: _Key = (wheel_level(body, body.initial_left), wheel_level(body, body.initial_right), carried, 0, 0.0, None)
        return {key: [self.start]}

    def danger(self, key: _Key, gaps: list[tuple[float, float]]) -> float:
        """The gap left once the vehicle, moving at its speed along the line, has braked against a mate that charges
        at the class's speed from now (two ticks of latency, then one speed step a tick): lower is nearer a collision."""
        body = self.body
        left, right, _, k, _, _ = key
        speed = 0.5 * (left + right) * body.speed_step * math.cos(k * self.turn)
        closing, ticks = 0.0, 0
        while self.speed + speed > 0 and ticks < 200:
            closing += (self.speed + speed) * self.dt
            if ticks >= 1:
                speed = max(-body.max_backward, speed - body.speed_step)
            ticks += 1
        return gaps[0][0] - closing

    def breaks(self, key: _Key, poly: _Polygon, steps: int | None = None) -> list[tuple[int, _Polygon]]:
        """The sub-steps (the first ``steps`` of them) at which some ``(g, w)`` of ``poly`` brings the mate within the
        clearance, with those points."""
        left, right, _, k, lateral, _ = key
        body = self.body
        pose = (0.0, lateral, k * self.turn)
        found = []
        for j, tau in enumerate(self.offsets[:steps]):
            x, y, _ = advance(pose, left * body.speed_step, right * body.speed_step, tau, body.axle_length) if tau else pose
            if abs(y) >= self.clearance:
                continue
            reach = math.sqrt(self.clearance ** 2 - y * y) + WIDENING
            hit = _band(poly, 1.0, tau, x - reach, x + reach)
            if hit:
                found.append((j, hit))
        return found

    def rectangle(self, low: float, high: float) -> _Polygon:
        return [(low, -self.speed), (high, -self.speed), (high, self.speed), (low, self.speed)]

    def tick(self, key: _Key, gaps: list[tuple[float, float]],
             hits: list[tuple[_Key, _Polygon]]) -> list[tuple[_Key, _Source]]:
        """The successors of one state, one per window and next rate level; the polygons that may break the
        clearance are appended to ``hits``."""
        left, right, carried, k, lateral, rate = key
        body = self.body
        heading = k * self.turn
        spans = self.maps.get((lateral, k))
        if spans is None:
            spans = self.maps[(lateral, k)] = _perception_map(self.perception, lateral, heading)
        vl, vr = left * body.speed_step, right * body.speed_step
        dx, next_lateral, _ = advance((0.0, lateral, heading), vl, vr, self.dt, body.axle_length)
        out: list[tuple[_Key, _Source]] = []
        window = len(self.offsets)
        for low, high in gaps:
            stack: list[tuple[int, _Polygon, tuple[Position, ...]]] = [(0, self.rectangle(low, high), ())]
            while stack:
                i, poly, track = stack.pop()
                if i < window:
                    tau = self.offsets[i]
                    lo_u, hi_u = _span(poly, tau)
                    for a, b, seen in spans:
                        if b >= lo_u and a <= hi_u:
                            cut = _band(poly, 1.0, tau, a, b)
                            if cut:
                                stack.append((i + 1, cut, (*track, seen)))
                    continue
                self.windows += 1
                hits.extend((key, hit) for _, hit in self.breaks(key, poly))
                out.extend(self._successors(key, poly, track, dx, next_lateral))
        return out

    def _successors(self, key: _Key, poly: _Polygon, track: tuple[Position, ...], dx: float,
                    next_lateral: float) -> list[tuple[_Key, _Source]]:
        left, right, carried, k, lateral, rate = key
        body = self.body
        seen_first = track[0][0] is not None
        if self.contextual:
            context = TickContext(self.rates[rate] if rate is not None and seen_first else None, left, right, carried)
            decision = self.controller.decide(track, context)
        else:
            decision = self.controller.decide(track)
        nl, nr = left, right
        if decision.wheel is not None:
            speeds = apply_action(left * body.speed_step, right * body.speed_step, decision.wheel, body)
            nl, nr = wheel_level(body, speeds[0]), wheel_level(body, speeds[1])
        base = (nl, nr, decision.carried, k + right - left, next_lateral)
        dt = self.dt
        images = [g + w * dt - dx for g, w in poly]
        if not self.contextual or not seen_first:
            return [((*base, None), (min(images), max(images), key, poly, dx))]
        out: list[tuple[_Key, _Source]] = []
        starts = [g for g, _ in poly]
        if min(starts) <= 0.05 or min(images) <= 0.05:  # the mate at or behind the vehicle: any level
            shift_low, shift_high = -math.inf, math.inf
        else:  # rate = (g' - g) / dt + (c(g', Y') - c(g, Y)) / dt, c(g, Y) = hypot(g, Y) - g, decreasing in g > 0
            now = (_excess(max(starts), lateral), _excess(min(starts), lateral))
            then = (_excess(max(images), next_lateral), _excess(min(images), next_lateral))
            shift_low, shift_high = (then[0] - now[1]) / dt, (then[1] - now[0]) / dt
        for level in range(len(self.rates)):  # rate in [edge_level, edge_level+1): w - dX/dt in the band below
            cut = _band(poly, 0.0, 1.0, self.bounds[level] + dx / dt - shift_high,
                        self.bounds[level + 1] + dx / dt - shift_low)
            if cut:
                images = [g + w * dt - dx for g, w in cut]
                out.append(((*base, level), (min(images), max(images), key, cut, dx)))
        return out


def reach_clearance(vehicle: Vehicle, body: Body, contract: Contract, start: tuple[float, float], speed: float,
                    horizon: int, beam: int = BEAM,
                    observe: Callable[[int, _States, _States], None] | None = None) -> LineReach:
    """Decide ``clearance > R`` of ``contract`` (an ``episode run`` contract of clearances) over every head-on
    motion of the class, up to ``horizon`` ticks (the module docstring).  ``observe(n, kept, dropped)`` is
    shown the states at the start of each tick ``n``, those expanded and those the beam dropped (a test's window on
    the abstraction)."""
    clearance = max(c.value or 0.0 for c in contract.guarantees if c.name == "clearance")
    if body.window_steps == "ticks":
        return LineReach("unknown", 0, (), 0, 0, 0, None, "the exploration covers bodies that sample the window "
                         "within the tick (no window of ticks)")
    speeds = (body.initial_left, body.initial_right, body.max_forward, body.max_backward)
    if any(abs(v / body.speed_step - round(v / body.speed_step)) > 1e-9 for v in speeds):
        return LineReach("unknown", 0, (), 0, 0, 0, None, "the exploration counts wheel speeds in whole speed steps, and "
                     "this body's initial speeds or limits are not whole steps")
    explorer = _Explorer(vehicle, body, start, speed, clearance)
    layer = explorer.first()
    history: list[dict[_Key, list[_Source]]] = []
    counts: list[int] = []
    dropped = spurious = untraced = beyond = 0
    lost: _States = {}
    for n in range(horizon + 1):
        if observe is not None:
            observe(n, layer, lost)
        hits: list[tuple[_Key, _Polygon]] = []
        successors: dict[_Key, list[_Source]] = defaultdict(list)
        for key, gaps in layer.items():
            if n == horizon:  # the run's end: the gap at the start of tick H
                for low, high in gaps:
                    hits.extend((key, hit) for _, hit in explorer.breaks(key, explorer.rectangle(low, high), 1))
                continue
            for next_key, source in explorer.tick(key, gaps, hits):
                successors[next_key].append(source)
        for key, hit in hits:
            if spurious + beyond >= TRIES:
                untraced += 1
                continue
            text = _trace(explorer, history, n, key, hit)
            found = None if text is None else find_counterexample(vehicle, body, contract, [text], "headon-reach")
            if found is not None and found.mate is not None:
                return LineReach("violated", n + 1, tuple(counts), dropped, explorer.windows, spurious, found.mate,
                                 found.message)
            if found is not None and found.beyond:
                beyond += 1
            else:
                spurious += 1
        if n == horizon:
            break
        history.append(successors)
        ranked = []
        for key, sources in successors.items():
            gaps = _merge([(source[0], source[1]) for source in sources])
            ranked.append((explorer.danger(key, gaps), repr(key), key, gaps))
        ranked.sort()
        dropped += max(0, len(ranked) - beam)
        layer = {key: gaps for _, _, key, gaps in ranked[:beam]}
        lost = {key: gaps for _, _, key, gaps in ranked[beam:]}
        counts.append(len(layer))
    if beyond:
        status, why = "unknown", (f"beyond the body: {beyond} traced motion(s) break it for the flee witness too "
                                  "(same body, backing off whenever it sees the mate)")
    elif spurious or untraced:
        status, why = "unknown", (f"{spurious + untraced} abstract violation(s) that no traced motion realised "
                                  f"({spurious} traced and simulated: spurious, or lost to rounding)")
    elif dropped:
        status, why = "unknown", f"the beam of {beam} states a tick dropped {dropped} states"
    else:
        status, why = "proved", ""
    return LineReach(status, len(counts), tuple(counts), dropped, explorer.windows, spurious, None, why)


def _trace(explorer: _Explorer, history: Sequence[dict[_Key, list[_Source]]], n: int, key: _Key,
           hit: _Polygon) -> str | None:
    """One motion through the recorded ticks to the point of ``hit`` (at tick ``n``), as a ``.mate`` text: back
    from the hit, each tick's point on the segment of its polygon that maps to the next tick's gap, chosen so that
    the range rate the next tick reads is its recorded level by the widest margin (the level's band of ``w`` is
    widened by the lateral bound, so a point near its edge may read the neighbouring level)."""
    g, w = _centroid(hit)
    speeds = [w]
    dt = explorer.dt
    for layer in reversed(history[:n]):
        for low, high, parent, poly, dx in layer.get(key, ()):
            if not low - WIDENING <= g <= high + WIDENING:
                continue
            segment = _band(poly, 1.0, dt, g + dx, g + dx)
            if segment:
                g, w = _on_segment(explorer, segment, g, dx, parent[4], key)
                speeds.append(w)
                key = parent
                break
        else:
            return None
    speeds.reverse()
    low, high = explorer.start
    top = Fraction(explorer.speed).limit_denominator(10**6)
    start = min(Fraction(high).limit_denominator(10**6), max(Fraction(low).limit_denominator(10**6), _six(g)))
    exact = [max(-top, min(top, _six(v))) for v in speeds[:n + 1]]
    return line_mate_text(explorer.body, start, exact, "a head-on counterexample traced from the exploration")


def _on_segment(explorer: _Explorer, segment: _Polygon, target: float, dx: float, lateral: float,
                child: _Key) -> tuple[float, float]:
    """A point ``(g, w)`` of ``segment`` (where ``g + w * dt - dX`` is the child's gap ``target``) whose exact range
    rate at the child's tick start is the child's level, as far inside the level as the segment allows; the
    segment's centroid when the child reads no rate."""
    middle = _centroid(segment)
    level = child[5]
    if level is None:
        return middle
    dt = explorer.dt
    speeds = [w for _, w in segment]
    low_w, high_w = min(speeds), max(speeds)
    edges = explorer.bounds
    best, margin = middle, -math.inf
    for i in range(1, 20):
        w = low_w + (high_w - low_w) * i / 20
        g = target + dx - w * dt
        rate = (math.hypot(target, child[4]) - math.hypot(g, lateral)) / dt
        inside = min(rate - edges[level], edges[level + 1] - rate)
        if inside > margin:
            best, margin = (g, w), inside
    return best


def _six(value: float) -> Fraction:
    return Fraction(round(value * 10**6), 10**6)
