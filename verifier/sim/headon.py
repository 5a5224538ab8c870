"""``no-collision`` over every head-on mate motion of a class, by bounded model checking in z3 (issue 28, item 1).

**The class.**  The mate moves on the vehicle's heading line, ahead of it: it starts ``d0`` metres ahead
(``d0`` in ``[LO, HI]``) and, during each control tick ``n``, moves along the line at a constant velocity
``w_n`` with ``|w_n| <= V`` (positive: away from the vehicle, negative: toward it), changing only at tick
boundaries.  Every such motion up to ``H`` ticks is covered at once: ``d0`` and every ``w_n`` are free
variables, not samples.

**The closed loop, exactly** (the rules of :mod:`verifier.sim.perception`, :mod:`verifier.sim.vehicle`
and :mod:`verifier.sim.run`).  On the heading line the bearing is 0, so the mate, when in view, is in the
middle sector at the proximity level of its distance (``d <= r_1``: the top level, ..., ``d > r_M``: out of
view; behind the vehicle: out of view).  Window step ``k`` sees the mate at ``t_n + (k - 1) dt / W`` from
the pose held at ``t_n``.  A circuit whose window alone decides (no per-tick channel, no carried state)
maps each of the ``(M + 1)^W`` head-on windows to one decision, computed here by the interpreter
(:class:`verifier.sim.run.Controller`) and given to z3 as a table: ``(L+,R+)`` raises both wheels one
step, ``(L-,R-)`` lowers both, an ambiguous or empty decision keeps them (the simulator's rule), each
clipped to ``[-max_backward, max_forward]``.  While both wheels are equal the vehicle moves straight, so
positions, speeds and distances are linear in the free variables; everything else is the table and
``If`` over linear comparisons.  A turning decision takes the loop off the line: the encoding then stops
being exact, so a run that reaches such a window is reported, never judged.

**The claim.**  ``clearance > c`` (the ``no-collision`` contract's guarantee): at every sub-step of every
tick, and at the run's end, the vehicle (moving on its arc) and the mate are more than ``c`` apart.

**Decided by three queries.**  (1) Some motion of the class brings them within ``c`` at some tick ``n``
with no turning window before ``n``: *violated*, the motion written as a ``.mate`` file and replayed in
the simulator, whose verdict and closest approach must agree (a disagreement is an internal error).  (2)
Otherwise some motion reaches a turning window with no violation before it: *unknown* (the proof stops
there), with that motion.  (3) Otherwise: *proved* for every motion of the class up to ``H`` ticks
(bounded: nothing is claimed after tick ``H``).
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import z3

from verifier.model import Contract, Vehicle
from verifier.records import record
from verifier.results import Status
from verifier.sim.contracts import judge, samples
from verifier.sim.mate import MatePath, parse_mate
from verifier.sim.perception import make_perception, sample_offsets
from verifier.sim.run import Controller, simulate_closed_loop
from verifier.sim.vehicle import Body
from verifier.concrete.stimulus import reads_context

__all__ = ["HeadOnResult", "headon_no_collision"]

MARGIN = Fraction(1, 10**6)
"""A counterexample is asked to clear every threshold by this much (m), so that writing it in decimals
cannot move it across a proximity radius or the clearance."""


@record
class HeadOnResult:
    """The verdict over the class, and what it rests on."""

    status: Status
    message: str
    horizon: int
    start: tuple[float, float]
    speed: float
    clearance: float
    mate: str | None = None
    """The counterexample (violated) or the motion that reaches a turning window (unknown), as a ``.mate`` text."""
    windows: int = 0
    """How many head-on windows the table holds."""


def _clearance(contract: Contract) -> float:
    for clause in contract.guarantees:
        if clause.name == "clearance" and clause.value is not None:
            return float(clause.value)
    raise ValueError(f"contract {contract.id!r} has no clearance guarantee")


def _value(model: z3.ModelRef, term: z3.ArithRef) -> Fraction:
    found = model.eval(term, model_completion=True)
    assert isinstance(found, z3.RatNumRef)
    return Fraction(found.numerator_as_long(), found.denominator_as_long())


def _num(value: Fraction) -> str:
    return f"{float(value):.9f}".rstrip("0").rstrip(".") or "0"


def _mate_text(body: Body, start: Fraction, speeds: list[Fraction], dt: float, why: str) -> str:
    """A ``.mate`` script of the head-on motion: ``start`` metres ahead, then one segment per tick."""
    x0, y0, heading = body.start
    x = x0 + float(start) * math.cos(heading)
    y = y0 + float(start) * math.sin(heading)
    lines = [f"# bvverify headon: {why}", f"# the mate starts {_num(start)} m ahead on the heading line; per tick "
             f"of {dt:g} s its speed along the line (+ away): {' '.join(_num(w) for w in speeds)}",
             f"start {x:.9f} {y:.9f} {math.degrees(heading):.9f}"]
    facing = 1  # +1: the mate faces away from the vehicle (the heading), -1: toward it
    for w in speeds:
        if w == 0:
            lines.append(f"pause {dt:g}")
            continue
        direction = 1 if w > 0 else -1
        if direction != facing:
            lines.append("turn 180")
            facing = direction
        lines.append(f"line {_num(abs(w) * Fraction(dt))} speed {_num(abs(w))}")
    lines.append("pause 1")
    return "\n".join(lines) + "\n"


def headon_no_collision(vehicle: Vehicle, body: Body, contract: Contract, horizon: int, start: tuple[float, float],
                        speed: float, timeout_ms: int = 120_000) -> HeadOnResult:
    """The module docstring's verdict for ``contract`` (a ``clearance`` guarantee) over head-on motions."""
    clearance = _clearance(contract)

    def verdict(status: Status, message: str, mate: str | None = None, windows: int = 0) -> HeadOnResult:
        return HeadOnResult(status, message, horizon, start, speed, clearance, mate, windows)

    stimulus = vehicle.stimulus
    if stimulus is None or reads_context(vehicle.circuit) or body.window_steps == "ticks":
        return verdict(Status.UNKNOWN, "the head-on proof covers circuits whose window of sub-steps alone decides "
                            "(no range-rate, wheel or carried state, no window of ticks): not decided")
    if body.initial_left != body.initial_right:
        return verdict(Status.UNKNOWN, "the body starts turning (initial wheel speeds differ): not decided")
    perception = make_perception(body, stimulus)
    centre = perception.sectors[min(int(perception.half_fov * perception.sectors_per_radian), len(stimulus.sectors) - 1)]
    window, dt = stimulus.window, body.control_tick
    radii = [Fraction(r).limit_denominator(10**9) for r in perception.radii]
    levels = perception.levels  # levels[i] for d <= radii[i]

    # the decision table: every head-on window (each step out of view, code 0, or at a level)
    controller = Controller(vehicle)
    delta: dict[tuple[int, ...], int | None] = {}  # +1, -1, 0 (kept), None (turns)
    for codes in itertools.product([0, *levels], repeat=window):
        track: tuple[tuple[str | None, int], ...] = tuple((None, 0) if c == 0 else (centre, c) for c in codes)
        decision = controller.decide(track)
        wheel = decision.wheel
        delta[codes] = (0 if wheel is None else 1 if (wheel.left, wheel.right) == ("+", "+")
                        else -1 if (wheel.left, wheel.right) == ("-", "-") else None)
    windows = len(delta)

    ctx = z3.Context()
    real = lambda name: z3.Real(name, ctx)  # noqa: E731
    q = lambda value: z3.RealVal(str(Fraction(value).limit_denominator(10**9)), ctx)  # noqa: E731
    act = z3.Function("act", *([z3.IntSort(ctx)] * window), z3.IntSort(ctx))
    facts = [act(*[z3.IntVal(c, ctx) for c in codes]) == z3.IntVal(2 if d is None else d, ctx)
             for codes, d in delta.items()]
    step, top, bottom = q(body.speed_step), q(body.max_forward), q(-body.max_backward)
    offsets = [q(o) for o in sample_offsets(dt, window)]
    tick = q(dt)
    d0 = real("d0")
    constraints = [*facts, d0 >= q(start[0]), d0 <= q(start[1])]
    m, p, s = d0, q(0), q(body.initial_left)
    gaps: list[list[z3.ArithRef]] = []  # per tick, the sub-step gaps mate - vehicle (and the end's, last)
    percepts: list[z3.ArithRef] = []  # every perceived distance (for the margin)
    turns: list[z3.BoolRef] = []
    w_vars = []
    for n in range(horizon):
        w = real(f"w{n}")
        w_vars.append(w)
        constraints += [w >= -q(speed), w <= q(speed)]
        steps: list[z3.ArithRef] = []
        for o in offsets:
            seen = m + w * o - p  # from the pose held at the tick's start
            percepts.append(seen)
            code = z3.IntVal(0, ctx)
            for radius, level in reversed(list(zip(radii, levels))):
                code = z3.If(seen <= q(radius), z3.IntVal(level, ctx), code)
            steps.append(z3.If(seen <= 0, z3.IntVal(0, ctx), code))  # at or behind the vehicle: bearing off the view
        gaps.append([(m + w * o) - (p + s * o) for o in offsets])
        a = z3.Int(f"a{n}", ctx)
        constraints.append(a == act(*steps))
        turns.append(a == 2)
        nxt = s + step * z3.ToReal(a)
        s_next = z3.If(a == 2, s, z3.If(nxt > top, top, z3.If(nxt < bottom, bottom, nxt)))
        m, p = m + w * tick, p + s * tick
        s = real(f"s{n + 1}")
        constraints.append(s == s_next)
    gaps[-1].append(m - p)  # the run's end
    c = q(clearance)

    def close(gap: z3.ArithRef, margin: Fraction) -> z3.BoolRef:
        return z3.And(gap <= c - q(margin), gap >= -c + q(margin))

    def violation(margin: Fraction) -> z3.BoolRef:
        return z3.Or(*[z3.And(z3.Or(*[close(g, margin) for g in gaps[n]]), *[z3.Not(t) for t in turns[:n]])
                       for n in range(horizon)])

    def solver() -> z3.Solver:
        found = z3.Solver(ctx=ctx)
        found.set("timeout", timeout_ms)
        found.add(*constraints)
        return found

    def motion(model: z3.ModelRef, why: str) -> str:
        return _mate_text(body, _value(model, d0), [_value(model, w) for w in w_vars], dt, why)

    cover = (f"every head-on motion starting {start[0]:g}..{start[1]:g} m ahead at speeds up to {speed:g} m/s "
             f"(changing at tick boundaries), {horizon} ticks of {dt:g} s")
    robust = solver()
    robust.add(violation(MARGIN), *[z3.Or(x <= q(r) - q(MARGIN), x >= q(r) + q(MARGIN)) for x in percepts for r in radii])
    answer = robust.check()
    if answer == z3.sat:
        model = robust.model()
        text = motion(model, f"a counterexample to {contract.id} (clearance > {clearance:g})")
        values = [[abs(_value(model, g)) for g in row] for row in gaps]
        first = next(n for n, row in enumerate(values) if min(row) <= Fraction(clearance).limit_denominator(10**9))
        closest = float(min(min(row) for row in values[:first + 1]))
        replayed = _replay(vehicle, body, contract, text, first, closest, last=first == horizon - 1)
        return verdict(Status.VIOLATED, f"fails for some motion of the class ({cover}): within {closest:.3f} m "
                            f"in tick {first} (z3; the simulator agrees up to that tick); {replayed}", mate=text, windows=windows)
    exact = solver()
    exact.add(violation(Fraction(0)))
    answer = exact.check()
    if answer == z3.sat:
        return verdict(Status.VIOLATED, f"fails for some motion of the class ({cover}), only at exact threshold "
                            f"values (not replayable in decimals)", mate=motion(exact.model(), "boundary"),
                            windows=windows)
    if answer == z3.unknown:
        return verdict(Status.UNKNOWN, f"not decided within the time limit ({exact.reason_unknown()}): {cover}",
                            windows=windows)
    leaving = solver()
    leaving.add(z3.Or(*[z3.And(turns[n], *[z3.Not(z3.Or(*[close(g, Fraction(0)) for g in gaps[j]])) for j in range(n)],
                               *[z3.Not(t) for t in turns[:n]]) for n in range(horizon)]))
    answer = leaving.check()
    if answer == z3.sat:
        return verdict(Status.UNKNOWN, f"no motion of the class violates it before a window on which the design "
                            f"turns, and some motion reaches one ({cover}): the loop leaves the line there, and the "
                            f"proof stops", mate=motion(leaving.model(), "reaches a turning window"),
                            windows=windows)
    if answer == z3.unknown:
        return verdict(Status.UNKNOWN, f"not decided within the time limit ({leaving.reason_unknown()}): {cover}",
                            windows=windows)
    return verdict(Status.PROVED, f"holds for {cover}: proved by bounded model checking over the "
                        f"{windows} head-on windows' decisions (nothing is claimed after tick {horizon})",
                         windows=windows)


def _replay(vehicle: Vehicle, body: Body, contract: Contract, text: str, tick: int, closest: float,
            last: bool = False) -> str:
    """The counterexample run in the simulator: its verdict, and its closest approach up to ``tick``, must be the
    solver's (else an internal error: the encoding and the simulator disagree).  When ``tick`` is the horizon's
    ``last``, the solver's gaps include the run's end, which the replay (running on past it) samples as the
    first sub-step of the tick after."""
    mate: MatePath = parse_mate(text, "headon-counterexample")
    trajectory = simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick)
    verdict = judge(contract, trajectory, mate, body)
    simulated = min(s.distance for s in samples(trajectory, mate, body.axle_length)
                    if s.tick <= tick or (last and s.tick == tick + 1 and s.step == 0))
    if verdict.status is not Status.VIOLATED or abs(simulated - closest) > 1e-6:
        raise AssertionError(f"the head-on encoding and the simulator disagree: z3's closest approach {closest!r} m "
                             f"up to tick {tick}, the simulator's {simulated!r} m ({verdict.message})")
    return f"the whole replay in the simulator: {verdict.message}"
