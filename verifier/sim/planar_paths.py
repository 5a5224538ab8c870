"""Abstract counterexamples of the planar abstraction, made concrete or shown spurious (issue 28, item 3).

An abstract path fixes the window of each tick, hence each decision, hence the vehicle's whole run (its wheel
speeds, and its poses by the exact arcs of :func:`verifier.sim.vehicle.advance`).  What is left free is the
mate: its position ``P[n][k]`` at each sub-step of each tick.  The path is *realised* by a motion of the class
when

* ``P[0][0]`` lies in the class's start region (distance and bearing from the start pose);
* consecutive samples are at most ``V dt / W`` apart (any motion at speed ``V`` between them; the written one
  is a straight line);
* each sample is read, from the tick's start pose, as the path's window reads it (a level bin of a sector, or
  out of view);
* the path's last sample is within the clearance of the vehicle's position there.

Every such region is a union of convex pieces, and z3 decides two linear versions (linear real arithmetic).
*Inner*: each piece replaced by a subset (discs by inscribed polygons, the outside of a disc within a wedge
by the half-plane of the wedge's bisector, every comparison by a margin of 10^-6): a solution realises the
path; it is written as a ``.mate`` (a straight segment per sub-step) and replayed in the simulator.  *Outer*:
each piece by a superset (circumscribed polygons, the bisector's half-plane moved in by ``cos`` of the half
wedge): when it has no solution no motion of the class realises the path, which is *spurious* -- never
reported as a violation.  A path neither realised nor shown spurious within z3's resource limit is
*undecided*.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from fractions import Fraction

import z3

from verifier.model import Contract, Vehicle
from verifier.records import record
from verifier.results import Status
from verifier.sim.mate import parse_mate
from verifier.sim.planar import (GRIDS, Abstraction, PlanarClass, PlanarGrid, PlanarResult, State, Window,
                                  by_the_vehicle_first, path_to, reach)
from verifier.sim.run import Controller, simulate_closed_loop
from verifier.sim.search import PLANAR_MOTIONS, PLANAR_SECONDS, counterexample, planar_motions
from verifier.sim.vehicle import Body, Pose, advance
from verifier.concrete.stimulus import reads_context

__all__ = ["Realised", "Spurious", "Unresolved", "concretise", "path_mate_text", "prove_planar", "realise"]

PIECE_MARGIN = 1e-6
"""Every inner piece is shrunk, every outer piece grown, by this much (m): more than the coefficients' rounding to
10^-9 can move a point within 100 m, and than the ``.mate`` file's decimals move the written motion."""
SIDES = 32
"""The polygons' sides."""
PIECE = math.pi / 6
"""The widest wedge of a piece (rad)."""
RLIMIT = 1_000_000
"""z3's resource limit for a query with disjunctions (deterministic, unlike a time limit)."""

HalfPlane = tuple[float, float, float]
"""``(nx, ny, b)``: the points ``x`` with ``n . x >= b``."""
Piece = list[HalfPlane]
Region = list[Piece]
"""A union of convex pieces, in coordinates relative to some centre."""
Path = Sequence[tuple[State, Window | None]]


@record
class Realised:
    """A motion of the class that realises the path, replayed: violated, or unknown (beyond the body)."""

    status: Status
    message: str
    mate: str


@record
class Spurious:
    message: str


@record
class Unresolved:
    message: str


def _unit(angle: float) -> tuple[float, float]:
    return math.cos(angle), math.sin(angle)


def _wedges(low: float, high: float) -> list[tuple[float, float]]:
    pieces = max(1, math.ceil((high - low) / PIECE - 1e-12))
    return [(low + (high - low) * k / pieces, low + (high - low) * (k + 1) / pieces) for k in range(pieces)]


class _Shapes:
    """The pieces of each region, inner (subsets, margins) or outer (supersets)."""

    def __init__(self, inner: bool):
        self.inner = inner
        self.shrink = math.cos(math.pi / SIDES)

    def wedge(self, low: float, high: float) -> Piece:
        """Directions within ``[low, high]`` (at most ``pi``)."""
        m = PIECE_MARGIN if self.inner else -PIECE_MARGIN
        (ax, ay), (bx, by) = _unit(low), _unit(high)
        return [(-ay, ax, m), (by, -bx, m)]  # cross(u_low, x) >= 0 and cross(x, u_high) >= 0

    def disc(self, radius: float) -> Piece:
        """``|x| <= radius``."""
        bound = (radius - PIECE_MARGIN) * self.shrink if self.inner else radius + PIECE_MARGIN
        return [(-c, -s, -bound) for c, s in (_unit(2 * math.pi * i / SIDES) for i in range(SIDES))]

    def beyond(self, radius: float, low: float, high: float) -> Piece:
        """``|x| > radius`` within the wedge ``[low, high]``: the half-plane of its bisector."""
        c, s = _unit((low + high) / 2)
        bound = radius + PIECE_MARGIN if self.inner else radius * math.cos((high - low) / 2) - PIECE_MARGIN
        return [(c, s, bound)]

    def sector(self, near: float, far: float, low: float, high: float) -> Region:
        """``near < |x| <= far`` at directions within ``[low, high]``."""
        pieces = []
        for a, b in _wedges(low, high):
            piece = self.wedge(a, b) + self.disc(far)
            if near > 0:
                piece += self.beyond(near, a, b)
            pieces.append(piece)
        return pieces

    def unseen(self, heading: float, radius: float, half: float, clear: float = 0.0) -> Region:
        """Out of view of a vehicle heading ``heading``: farther than ``radius`` or outside ``±half`` of it (and,
        with ``clear``, farther than ``clear``)."""
        pieces = [self.wedge(a, b) + self.beyond(radius, a, b) for a, b in _wedges(heading - math.pi, heading + math.pi)]
        for a, b in _wedges(heading + half, heading + 2 * math.pi - half):
            pieces.append(self.wedge(a, b) + (self.beyond(clear, a, b) if clear > 0 else []))
        return pieces


def _poses(abstraction: Abstraction, path: Path) -> list[Pose]:
    body = abstraction.body
    poses = [body.start]
    for (_, (left, right)), _ in path:
        poses.append(advance(poses[-1], left, right, abstraction.dt, body.axle_length))
    return poses


def _substep(abstraction: Abstraction, pose: Pose, wheels: tuple[float, float], k: int) -> tuple[float, float]:
    if k == 0:
        return pose[0], pose[1]
    x, y, _ = advance(pose, wheels[0], wheels[1], k * abstraction.dt / abstraction.window, abstraction.body.axle_length)
    return x, y


@record
class _Constraint:
    """Sample ``index`` (or the difference ``index - other``) minus ``centre`` lies in ``region``."""

    index: int
    centre: tuple[float, float]
    region: Region
    other: int | None = None


def _constraints(abstraction: Abstraction, path: Path, step: int, shapes: _Shapes, blind: bool
                 ) -> tuple[int, list[_Constraint]]:
    """The realisation constraints of the module docstring over the samples; ``blind``: also every sample out of
    view of the start pose and beyond the clearance from it (then the flee witness, which starts at rest, never
    moves and never collides)."""
    klass, body, p = abstraction.klass, abstraction.body, abstraction.perception
    poses = _poses(abstraction, path)
    last = len(path) - 1
    hop = klass.speed * abstraction.dt / abstraction.window
    x0, y0, h0 = body.start
    found: list[_Constraint] = []
    count = 0
    for n, (_, window) in enumerate(path):
        pose = poses[n]
        for k in range(abstraction.window if n < last else step + 1):
            if count:
                found.append(_Constraint(count, (0.0, 0.0), [shapes.disc(hop)], count - 1))
            if window is not None:
                sector, level = window[k]
                if sector is None:
                    region = shapes.unseen(pose[2], p.radii[-1], p.half_fov)
                else:
                    j, i = p.sectors.index(sector), p.levels.index(level)
                    edges = abstraction.sector_edges
                    region = shapes.sector(p.radii[i - 1] if i else 0.0, p.radii[i], pose[2] + edges[j],
                                           pose[2] + edges[j + 1])
                found.append(_Constraint(count, (pose[0], pose[1]), region))
            if blind:
                found.append(_Constraint(count, (x0, y0), shapes.unseen(h0, p.radii[-1], p.half_fov,
                                                                        abstraction.clearance)))
            count += 1
    found.append(_Constraint(0, (x0, y0), shapes.sector(klass.start[0], klass.start[1], h0 - klass.bearing,
                                                        h0 + klass.bearing)))
    found.append(_Constraint(count - 1, _substep(abstraction, poses[last], path[last][0][1], step),
                             [shapes.disc(abstraction.clearance)]))
    return count, found


def _holds(piece: Piece, x: float, y: float) -> float:
    """How far the point is outside ``piece`` (0: inside)."""
    return max(0.0, *(b - (nx * x + ny * y) for nx, ny, b in piece))


def _solve(count: int, constraints: Sequence[_Constraint], hints: Sequence[tuple[float, float]] | None,
           convex_only: bool) -> tuple[z3.CheckSatResult, list[tuple[float, float]] | None]:
    """z3 over the samples.  ``hints``: each union becomes its piece nearest the hint (a linear program);
    ``convex_only``: a union of several pieces is dropped (a superset, for an outer version); else unions in
    full, within :data:`RLIMIT`."""
    ctx = z3.Context()
    xs = [z3.Real(f"x{i}", ctx) for i in range(count)]
    ys = [z3.Real(f"y{i}", ctx) for i in range(count)]

    def q(value: float) -> z3.ArithRef:  # to 10^-9: small rationals keep the simplex fast, and PIECE_MARGIN covers it
        return z3.RealVal(str(Fraction(round(value * 10**9), 10**9)), ctx)

    solver = z3.Solver(ctx=ctx)
    solver.set("rlimit", RLIMIT)
    for c in constraints:
        x, y = xs[c.index], ys[c.index]
        if c.other is not None:
            x, y = x - xs[c.other], y - ys[c.other]
        dx, dy = x - q(c.centre[0]), y - q(c.centre[1])
        pieces = c.region
        if len(pieces) > 1 and convex_only:
            continue
        if len(pieces) > 1 and hints is not None:
            hx, hy = hints[c.index]
            if c.other is not None:
                hx, hy = hx - hints[c.other][0], hy - hints[c.other][1]
            pieces = [min(pieces, key=lambda piece: _holds(piece, hx - c.centre[0], hy - c.centre[1]))]
        solver.add(z3.Or(*[z3.And(*[q(nx) * dx + q(ny) * dy >= q(b) for nx, ny, b in piece]) for piece in pieces]))
    answer = solver.check()
    if answer != z3.sat:
        return answer, None
    model = solver.model()
    return answer, [(_value(model, x), _value(model, y)) for x, y in zip(xs, ys)]


def _value(model: z3.ModelRef, term: z3.ArithRef) -> float:
    found = model.eval(term, model_completion=True)
    assert isinstance(found, z3.RatNumRef)
    return float(Fraction(found.numerator_as_long(), found.denominator_as_long()))


def _cell_hints(abstraction: Abstraction, path: Path, step: int) -> list[tuple[float, float]]:
    """Per sample, the middle of the path's cell at that tick, in the world frame."""
    poses = _poses(abstraction, path)
    hints = []
    for n, ((cell, _), _) in enumerate(path):
        r0, r1, a0, a1 = (float(v) for v in abstraction.cells[cell])
        rho, phi = (r0 + min(r1, r0 + 1.0)) / 2, (a0 + a1) / 2 + poses[n][2]
        count = abstraction.window if n < len(path) - 1 else step + 1
        hints += [(poses[n][0] + rho * math.cos(phi), poses[n][1] + rho * math.sin(phi))] * count
    return hints


def realise(abstraction: Abstraction, path: Path, step: int, blind: bool = False
            ) -> list[tuple[float, float]] | Spurious | Unresolved:
    """The samples of a motion realising ``path`` (``blind``: one the flee witness never sees), or why none was
    found: linear programs first (the outer version without its unions, whose solution and the path's cells
    hint the inner one's pieces), then both versions with their unions in full."""
    count, outer = _constraints(abstraction, path, step, _Shapes(False), blind)
    _, inner = _constraints(abstraction, path, step, _Shapes(True), blind)
    answer, relaxed = _solve(count, outer, None, True)
    what = f"the abstract path of {len(path)} ticks" + (" with a flee witness that never sees the mate" if blind else "")
    if answer == z3.unsat:
        return Spurious(f"no motion of the class realises {what} (z3: a linear relaxation of it has no solution)")
    for hints in (relaxed, _cell_hints(abstraction, path, step)):
        if hints is not None:
            _, found = _solve(count, inner, hints, False)
            if found is not None:
                return found
    if blind:  # a heuristic first try: linear programs only
        return Unresolved(f"{what} was not realised by a linear program")
    _, found = _solve(count, inner, None, False)
    if found is not None:
        return found
    answer, _ = _solve(count, outer, None, False)
    if answer == z3.unsat:
        return Spurious(f"no motion of the class realises {what} (z3: its outer linear version has no solution)")
    return Unresolved(f"{what} was neither realised nor shown spurious within z3's resource limit")


def _text(value: float, places: int = 12) -> str:
    text = f"{value:.{places}f}".rstrip("0").rstrip(".")
    return "0" if text in ("", "-0") else text


def _decimal(value: Fraction) -> str:
    """The exact decimal of ``value`` when it terminates within 20 places, else 15 significant places."""
    scaled = value * 10**20
    if scaled.denominator == 1:
        whole, rest = divmod(abs(scaled.numerator), 10**20)
        digits = f"{rest:020d}".rstrip("0")
        return ("-" if value < 0 else "") + str(whole) + (f".{digits}" if digits else "")
    return f"{float(value):.15g}"


def path_mate_text(abstraction: Abstraction, points: Sequence[tuple[float, float]], ticks: int, why: str) -> str:
    """A ``.mate`` script through ``points`` (one per sub-step from the start), one straight segment each (its
    speed its length over the sub-step, exactly: segments end on the sub-step times when a sub-step is a binary
    fraction of a second), then standing still to the end of tick ``ticks - 1``."""
    tau = abstraction.dt / abstraction.window
    steps = []
    for (x0, y0), (x1, y1) in zip(points, points[1:]):
        length = round(math.hypot(x1 - x0, y1 - y0), 12)
        steps.append((length, math.degrees(math.atan2(y1 - y0, x1 - x0))))
    heading = next((angle for length, angle in steps if length > 0), 0.0)
    lines = [f"# bvverify planar: {why}", f"start {_text(points[0][0])} {_text(points[0][1])} {_text(heading, 9)}"]
    for length, angle in steps:
        if length <= 0:
            lines.append(f"pause {_text(tau)}")
            continue
        turn = (angle - heading + 180.0) % 360.0 - 180.0
        if abs(turn) > 1e-9:
            lines.append(f"turn {_text(turn, 9)}")
            heading = angle
        lines.append(f"line {_text(length)} speed {_decimal(Fraction(_text(length)) / Fraction(tau))}")
    rest = ticks * abstraction.dt - (len(points) - 1) * tau
    if rest > 1e-9:
        lines.append(f"pause {_text(rest)}")
    return "\n".join(lines) + "\n"


def concretise(abstraction: Abstraction, path: Path, step: int, contract: Contract) -> Realised | Spurious | Unresolved:
    """:func:`realise` (first with a flee witness that never sees the mate, when the body starts at rest), then the
    motion replayed in the simulator with the flee witness, as ``sim`` judges it: its windows must be the path's
    and its run must break the clearance, else an internal error."""
    from verifier.sim.behaviour import contract_obligations
    from verifier.sim.contracts import samples

    body = abstraction.body
    found: list[tuple[float, float]] | Spurious | Unresolved = Unresolved("")
    if body.initial_left == body.initial_right == 0:
        found = realise(abstraction, path, step, blind=True)
    if not isinstance(found, list):
        found = realise(abstraction, path, step)
    if not isinstance(found, list):
        return found
    text = path_mate_text(abstraction, found, len(path), f"realises an abstract counterexample to {contract.id}")
    mate = parse_mate(text, "planar-counterexample")
    vehicle = abstraction.vehicle
    trajectory = simulate_closed_loop(vehicle, body, mate, mate.duration, abstraction.dt,
                                      controller=abstraction.controller)
    problems = [f"tick {n}: the simulator reads {tick.track}, the path {window}"
                for n, (tick, (_, window)) in enumerate(zip(trajectory.ticks, path[:-1])) if tick.track != window]
    obligation = contract_obligations(vehicle, body, mate, trajectory, abstraction.controller, [contract])[0]
    closest = min(s.distance for s in samples(trajectory, mate, body.axle_length))
    if not problems and obligation.status is Status.HOLDS:
        problems.append(f"the simulator's run keeps the clearance (closest {closest!r} m)")
    if problems:
        raise AssertionError("the planar path and the simulator disagree: " + "; ".join(problems))
    message = (f"a motion of {len(path)} ticks realises an abstract counterexample (z3), and the simulator says: "
               f"{obligation.message}")
    return Realised(Status.VIOLATED if obligation.status is Status.VIOLATED else Status.UNKNOWN, message, text)


@record
class _Level:
    """One grid's outcome."""

    status: Status
    text: str
    cells: int
    states: int
    spurious: int = 0
    mate: str | None = None


def prove_planar(vehicle: Vehicle, body: Body, contract: Contract, klass: PlanarClass,
                 grids: Sequence[PlanarGrid] = GRIDS, tries: int = 12, searches: int = PLANAR_MOTIONS) -> PlanarResult:
    """The module docstring's verdict for ``contract`` (a clearance of the whole run, nothing assumed), on each grid
    of ``grids`` in turn until one proves or refutes it; at most ``tries`` abstract counterexamples are
    concretised per grid.  A circuit that reads the tick context gets a seeded search of ``searches`` motions
    instead (:func:`_searched`)."""
    began = time.perf_counter()

    def verdict(status: Status, message: str, **extra: object) -> PlanarResult:
        return PlanarResult(contract.id, status, message, klass, seconds=time.perf_counter() - began,
                            **extra)  # type: ignore[arg-type]

    cover = klass.text()
    if contract.episode != "run" or contract.assumptions or [c.name for c in contract.guarantees] != ["clearance"]:
        return verdict(Status.UNKNOWN, "the planar abstraction decides a clearance of the whole run with nothing "
                                       "assumed (no-collision); this contract is another: not decided")
    if vehicle.stimulus is None or body.window_steps == "ticks":
        return verdict(Status.UNKNOWN, "the planar abstraction covers bodies that sample the window within the tick: "
                                       "not decided")
    if reads_context(vehicle.circuit) or body.min_range > 0:
        return _searched(vehicle, body, contract, klass, verdict, searches)
    clearance = float(contract.guarantees[0].value or 0.0)
    controller = Controller(vehicle)
    levels: list[_Level] = []
    for grid in grids:
        level = _decide(Abstraction(vehicle, body, klass, clearance, grid, controller), contract, tries)
        levels.append(level)
        if level.status is not Status.UNKNOWN:
            break
    last = levels[-1]
    earlier = "".join(f"; first, on a coarser grid: {lv.text}" for lv in levels[:-1])
    extra = {"cells": last.cells, "states": last.states, "spurious": sum(lv.spurious for lv in levels),
             "mate": last.mate or next((lv.mate for lv in levels if lv.mate), None)}
    if last.status is Status.PROVED:
        return verdict(Status.PROVED, f"holds for {cover}, for every horizon: {last.text}{earlier}", **extra)
    if last.status is Status.VIOLATED:
        return verdict(Status.VIOLATED, f"fails for some motion of the class ({cover}): {last.text}{earlier}", **extra)
    return verdict(Status.UNKNOWN, f"not decided for {cover}: {last.text}{earlier}", **extra)


def _searched(vehicle: Vehicle, body: Body, contract: Contract, klass: PlanarClass,
              verdict: Callable[..., PlanarResult], searches: int) -> PlanarResult:
    """A circuit that reads the tick context is not abstracted (its carried state and range-rate reading would
    multiply the states by the reachable contexts), nor a body with a dead zone (its regions have no inner edge);
    a seeded adversarial search (:mod:`verifier.sim.search`) may
    still refute the contract with a motion of the class the simulator judges, never prove it."""
    why = " and ".join(
        ([("the planar abstraction covers circuits whose window alone decides; this one reads the tick context "
           "(range rate, wheel levels or carried state)")] if reads_context(vehicle.circuit) else []) +
        ([f"the planar abstraction covers sensors without a dead zone; this body's is {body.min_range:g} m "
          "(min_range)"] if body.min_range > 0 else []))
    seed = f"planar {contract.id} {klass.start} {klass.bearing} {klass.speed}"
    found = counterexample(vehicle, body, contract, planar_motions(vehicle, body, klass, seed, searches),
                           "planar-search")
    searched = (f"a seeded search of up to {searches} adversarial motions of the class (a lure, then a strike "
                f"at the vehicle or its blind side, {PLANAR_SECONDS:g} s each)")
    beyond = (f"; {found.beyond} motion(s) broke it for the flee witness too (beyond the body)" if found.beyond
              else "")
    if found.mate is not None:
        return verdict(Status.VIOLATED, f"fails for some motion of the class ({klass.text()}): motion {found.tried} of "
                                        f"{searched}, judged by the simulator with the flee witness{beyond}: "
                                        f"{found.message} (not by the abstraction: {why})", mate=found.mate,
                       searched=found.tried)
    return verdict(Status.UNKNOWN, f"not decided for {klass.text()}: {why}; {searched} found no counterexample on "
                                   f"its {found.tried} motions{beyond}; a search is not a proof", searched=found.tried)


def _decide(abstraction: Abstraction, contract: Contract, tries: int) -> _Level:
    """Reachability on one grid, then its abstract counterexamples concretised."""
    found = reach(abstraction)
    cells, states = len(abstraction.cells), len(found.order)
    if not found.complete:
        return _Level(Status.UNKNOWN, "the abstraction's reachable states exceed the limit", cells, states)
    if not found.unsafe:
        return _Level(Status.PROVED, f"no unsafe state is reachable in the abstraction ({cells} cells, {states} "
                                     f"reachable states)", cells, states)
    spurious = beyond = undecided = 0
    beyond_mate: str | None = None
    seen: set[tuple[Window, ...]] = set()
    for state, step in by_the_vehicle_first(abstraction, found.unsafe):
        if spurious + beyond + undecided >= tries:
            break
        path = path_to(found, state)
        windows = tuple(w for _, w in path[:-1] if w is not None)
        if windows in seen:  # another cell at the end of the same run of windows: the same concrete question
            continue
        seen.add(windows)
        outcome = concretise(abstraction, path, step, contract)
        if isinstance(outcome, Spurious):
            spurious += 1
        elif isinstance(outcome, Realised):
            if outcome.status is Status.VIOLATED:
                return _Level(Status.VIOLATED, f"{outcome.message} ({cells} cells; {spurious} spurious abstract "
                                               f"counterexamples before it)", cells, states, spurious, outcome.mate)
            beyond += 1
            beyond_mate = beyond_mate or outcome.mate
        else:
            undecided += 1
    tried = spurious + beyond + undecided
    parts = [f"{len(found.unsafe)} reachable unsafe abstract states ({cells} cells)",
             f"{tried} counterexample paths tried", f"{spurious} spurious (no motion of the class realises them)"]
    if beyond:
        parts.append(f"{beyond} realised but beyond the body (the flee witness collides too)")
    if undecided:
        parts.append(f"{undecided} neither realised nor shown spurious")
    return _Level(Status.UNKNOWN, ", ".join(parts), cells, states, spurious, beyond_mate)
