"""The closed-loop contracts over every head-on mate motion of a class, in z3 (issue 28, item 1).

**The class** ``(LO, HI, V, H)``.  The mate moves on the vehicle's heading line: it starts ``d0`` metres
ahead (``LO <= d0 <= HI``) and, during each control tick ``n``, moves along the line at a constant velocity
``w_n``, ``|w_n| <= V`` (positive: away from the vehicle's start), changing only at tick boundaries.  A run
of the class lasts any number ``L <= H`` of ticks.  ``d0`` and every ``w_n`` are free variables, not samples.

**The closed loop, exactly** (the rules of :mod:`verifier.sim.perception`, :mod:`verifier.sim.vehicle`,
:mod:`verifier.sim.run` and :mod:`verifier.sim.contracts`).  On the heading line the bearing is 0, so the
mate, when in view, is in the middle sector at the proximity level of its distance.  A circuit whose window
alone decides maps each of the ``(M + 1)^W`` head-on windows to one decision, computed here by the
interpreter (:class:`verifier.sim.run.Controller`) and given to z3 as a table: ``(L+,R+)`` raises both
wheels one step, ``(L-,R-)`` lowers both, an ambiguous or empty decision keeps them, each clipped.  While
both wheels are equal the vehicle moves straight, so positions, speeds, distances, radial speeds and every
sum a contract takes are linear in the free variables; the rest is the table and ``If`` over linear
comparisons.  A turning decision takes the loop off the line, where the encoding is no longer exact: a
motion that reaches one is reported, never judged.

**A contract** (``episode``, assumptions, guarantees) is encoded over the episodes ``[i, j]`` of the run:
the maximal runs of approaching (retreating) ticks, read on the mate's motion against the start pose, or the
whole run for ``episode run``; a run of the class may end at any tick, so an episode may end at any tick.
Its assumptions (``ticks``, ``start-in-view``, ``speed``, ``settle``) and guarantees (``escape-faster``,
``follow-toward``, ``follow-slower``, ``in-view``, ``clearance``) are the sums of :mod:`verifier.sim.contracts`
over prefix sums of the per-tick figures.  The flee witness (:class:`verifier.sim.run.FleeWitness`) runs on
the same motion in the same query where a failure may be the body's.

**The verdicts** (:func:`prove_headon`).  *Violated*: a motion of the class breaks the contract on an
exercised episode ending before any turning decision takes effect, clearing every threshold by
:data:`REPLAY_MARGIN` so that its decimal ``.mate`` replays it, and (for ``escape-faster`` and ``clearance``) the
flee witness keeps every guarantee it could have broken on that motion; it is replayed in the simulator,
whose verdict and figures must be z3's (a disagreement is an internal error).  *Unknown*: a violation only
at exact thresholds, or only where the flee witness fails too (beyond the body), or a turning decision
reachable, or no motion of the class exercises the contract within ``H`` (vacuous), or a time limit.
*Proved*: otherwise, for every motion of the class up to ``H`` ticks (bounded), and for every horizon
when the guarantee is a clearance of the whole run and k-induction closes (unbounded).

**A design the encoding does not cover** (a circuit that reads the tick context: range rate, wheel levels,
carried state; or a body whose sensor has a dead zone) is never proved by it.  A clearance of the whole run is
decided by :mod:`verifier.sim.headon_reach` (the vehicle's states explored with the mate symbolic: *violated* by a
traced motion the simulator judges, *proved* bounded only when no state was dropped).  Otherwise, and for every
other contract, a seeded search simulates :data:`FALSIFY_MOTIONS` motions of the class (a start near either end of
the range or anywhere, one to three stretches of constant speed): the first on which the design breaks the contract
and the flee witness does not is a counterexample (*violated*, the simulator's verdict, its ``.mate`` exact in
decimals); else *unknown*, saying how many sampled motions exercised the contract.
"""

from __future__ import annotations

import itertools
import math
import random
from collections.abc import Callable, Sequence
from fractions import Fraction

import z3

from verifier.model import Contract, ContractClause, Vehicle
from verifier.records import record
from verifier.results import Status
from verifier.sim.contracts import ATTRIBUTABLE, EPISODE_THRESHOLD, episodes_of, samples
from verifier.sim.mate import line_mate_text, parse_mate
from verifier.sim.perception import make_perception, sample_offsets
from verifier.sim.run import Controller, simulate_closed_loop, tick_figures
from verifier.sim.search import Found, find_counterexample, not_encoded
from verifier.sim.vehicle import Body

__all__ = ["REPLAY_MARGIN", "HeadOnClass", "HeadOnResult", "decision_table", "headon_no_collision", "prove_headon"]

REPLAY_MARGIN = Fraction(1, 10**6)
"""A counterexample is asked to clear every threshold by this much (m, m/s), so that writing it in decimals
cannot move it across a proximity radius, an episode threshold, a band or a guarantee."""
TURN = 2
"""The table's code of a decision that turns (or is not a whole-vehicle speed change)."""
GUARANTEES = ("escape-faster", "follow-toward", "follow-slower", "in-view", "clearance")


@record
class HeadOnClass:
    """Every head-on mate motion starting ``start[0]..start[1]`` m ahead, at most ``speed`` m/s along the line,
    up to ``horizon`` control ticks."""

    start: tuple[float, float]
    speed: float
    horizon: int

    def text(self, dt: float) -> str:
        return (f"every head-on motion starting {self.start[0]:g}..{self.start[1]:g} m ahead at speeds up to "
                f"{self.speed:g} m/s (changing at tick boundaries), up to {self.horizon} ticks of {dt:g} s")


@record
class HeadOnResult:
    """The verdict of one contract over the class, and what it rests on."""

    contract: str
    status: Status
    message: str
    klass: HeadOnClass
    extent: str
    """``bounded`` (proved up to the horizon), ``unbounded`` (k-induction closed), or ``none`` (not proved)."""
    induction: int | None = None
    """The ``k`` at which k-induction closed (``extent == "unbounded"``)."""
    mate: str | None = None
    """The counterexample (violated) or the motion the verdict rests on (unknown), as a ``.mate`` text."""
    windows: int = 0
    """How many head-on windows the table holds."""
    seconds: float = 0.0
    method: str = "encoding"
    """What decided it: ``encoding`` (the exact z3 encoding), ``exploration`` (the vehicle's states with the mate
    symbolic, :mod:`verifier.sim.headon_reach`), ``search`` (seeded sampled motions: it refutes, never proves), or
    ``none`` (nothing ran: the class cannot exercise the contract)."""

    @property
    def horizon(self) -> int:
        return self.klass.horizon


# ------------------------------------------------------------------------------------------------------
# the decision table


@record
class DecisionTable:
    """The design's decision on every head-on window: ``+1`` both wheels up, ``-1`` both down, ``0`` kept,
    :data:`TURN` otherwise; windows are tuples of codes (0 out of view, else the proximity level)."""

    levels: tuple[int, ...]
    radii: tuple[Fraction, ...]
    delta: dict[tuple[int, ...], int]


def decision_table(vehicle: Vehicle, body: Body) -> DecisionTable:
    """Every head-on window, decided by the interpreter (the mate in the middle sector, or out of view)."""
    stimulus = vehicle.stimulus
    assert stimulus is not None
    perception = make_perception(body, stimulus)
    centre = perception.sectors[min(int(perception.half_fov * perception.sectors_per_radian), len(stimulus.sectors) - 1)]
    controller = Controller(vehicle)
    delta: dict[tuple[int, ...], int] = {}
    for codes in itertools.product([0, *perception.levels], repeat=stimulus.window):
        wheel = controller.decide(tuple((None, 0) if c == 0 else (centre, c) for c in codes)).wheel
        delta[codes] = (0 if wheel is None else 1 if (wheel.left, wheel.right) == ("+", "+")
                        else -1 if (wheel.left, wheel.right) == ("-", "-") else TURN)
    radii = tuple(Fraction(r).limit_denominator(10**9) for r in perception.radii)
    return DecisionTable(perception.levels, radii, delta)


# ------------------------------------------------------------------------------------------------------
# the encoding


def _fraction(value: float | Fraction) -> Fraction:
    return value if isinstance(value, Fraction) else Fraction(value).limit_denominator(10**9)


class _Line:
    """The closed loop on the heading line, unrolled in one z3 context; a policy is the design's table or the
    flee witness."""

    def __init__(self, body: Body, table: DecisionTable, window: int, speed: float, ctx: z3.Context):
        self.ctx = ctx
        self.table = table
        self.dt = self.q(body.control_tick)
        self.offsets = [self.q(o) for o in sample_offsets(body.control_tick, window)]
        self.step, self.top, self.bottom = self.q(body.speed_step), self.q(body.max_forward), self.q(-body.max_backward)
        self.v = self.q(speed)
        self.threshold = _fraction(EPISODE_THRESHOLD * body.max_speed)
        self.facts: list[z3.BoolRef] = []
        self.atoms: list[tuple[int, z3.ArithRef, Fraction]] = []
        """Every comparison a verdict turns on: its tick, its term and its threshold (for the robust queries)."""
        self.count = itertools.count()

    def decide(self, codes: Sequence[z3.ArithRef]) -> z3.ArithRef:
        """The table's decision on the window ``codes``, as a decision diagram over the codes step by step
        (a sub-table whose windows all decide alike is one constant: an always-backing design is ``-1``)."""
        values = [0, *self.table.levels]
        memo: dict[tuple[int, ...], z3.ArithRef] = {}

        def node(prefix: tuple[int, ...]) -> z3.ArithRef:
            depth = len(prefix)
            leaves = tuple(d for key, d in self.table.delta.items() if key[:depth] == prefix)
            if len(set(leaves)) == 1:
                return z3.IntVal(leaves[0], self.ctx)
            if leaves in memo:
                return memo[leaves]
            branches = [node((*prefix, v)) for v in values]
            term = branches[-1]
            for v, branch in zip(reversed(values[:-1]), reversed(branches[:-1])):
                term = z3.If(codes[depth] == v, branch, term)
            memo[leaves] = term
            return term

        return node(())

    def q(self, value: float | Fraction) -> z3.ArithRef:
        return z3.RealVal(str(_fraction(value)), self.ctx)

    def real(self, name: str) -> z3.ArithRef:
        return z3.Real(f"{name}_{next(self.count)}", self.ctx)

    def level_code(self, tick: int, seen: z3.ArithRef) -> z3.ArithRef:
        code: z3.ArithRef = z3.IntVal(0, self.ctx)
        for radius, level in reversed(list(zip(self.table.radii, self.table.levels))):
            code = z3.If(seen <= self.q(radius), z3.IntVal(level, self.ctx), code)
            self.atoms.append((tick, seen, radius))
        self.atoms.append((tick, seen, Fraction(0)))
        return z3.If(seen <= 0, z3.IntVal(0, self.ctx), code)

    def sign(self, tick: int, value: z3.ArithRef, positive: z3.ArithRef) -> z3.ArithRef:
        """``positive`` if ``value > 0``, its negation if ``value < 0``, 0 at 0 (a unit vector of a zero distance)."""
        self.atoms.append((tick, value, Fraction(0)))
        return z3.If(value > 0, positive, z3.If(value < 0, -positive, self.q(0)))

    def speeds(self, body: Body) -> list[Fraction]:
        """The wheel speeds a straight run can reach from the initial one (both wheels alike)."""
        step, top, bottom = _fraction(body.speed_step), _fraction(body.max_forward), _fraction(-body.max_backward)
        found, frontier = {_fraction(body.initial_left)}, [_fraction(body.initial_left)]
        while frontier:
            s = frontier.pop()
            for nxt in (min(top, s + step), max(bottom, s - step)):
                if nxt not in found:
                    found.add(nxt)
                    frontier.append(nxt)
        return sorted(found)


@record
class _Tick:
    gap: z3.ArithRef
    """Mate minus vehicle along the heading at the tick's start."""
    speed: z3.ArithRef
    decision: z3.ArithRef
    samples: tuple[z3.ArithRef, ...]
    """The gap at each sub-step (the vehicle on its way, the mate at its sub-step position)."""
    seen: z3.BoolRef
    radial: z3.ArithRef
    """The mate's radial speed along the actual line (positive: away from the vehicle)."""
    escape: z3.ArithRef
    """The vehicle's radial speed (positive: away from the mate)."""


@record
class _Motion:
    """The mate's motion: start and per-tick velocities, and its figures read against the start pose."""

    start: z3.ArithRef
    w: tuple[z3.ArithRef, ...]
    position: tuple[z3.ArithRef, ...]
    """Along the heading from the start position, at each tick's start."""
    approach: tuple[z3.BoolRef, ...]
    retreat: tuple[z3.BoolRef, ...]
    reference_seen: tuple[z3.BoolRef, ...]
    speed: tuple[z3.ArithRef, ...]
    """``|w_n|``."""


def _motion(line: _Line, ticks: int, start: z3.ArithRef, constraints: list[z3.BoolRef]) -> _Motion:
    w = tuple(line.real(f"w{n}") for n in range(ticks))
    constraints += [c for x in w for c in (x >= -line.v, x <= line.v)]
    position, approach, retreat, seen, speed = [], [], [], [], []
    m = start
    top = line.table.radii[-1]
    for n in range(ticks):
        position.append(m)
        radial = line.sign(n, m, w[n])
        approach.append(radial < -line.q(line.threshold))
        retreat.append(radial > line.q(line.threshold))
        line.atoms += [(n, radial, -line.threshold), (n, radial, line.threshold)]
        points = [m + w[n] * o for o in line.offsets]
        seen.append(z3.Or(*[z3.And(x > 0, x <= line.q(top)) for x in points]))
        line.atoms += [a for x in points for a in ((n, x, Fraction(0)), (n, x, top))]
        speed.append(z3.If(w[n] >= 0, w[n], -w[n]))
        m = m + w[n] * line.dt
    position.append(m)
    return _Motion(start, w, tuple(position), tuple(approach), tuple(retreat), tuple(seen), tuple(speed))


def _unroll(line: _Line, motion: _Motion, gap0: z3.ArithRef, speed0: z3.ArithRef, witness: bool,
            constraints: list[z3.BoolRef]) -> tuple[list[_Tick], z3.ArithRef]:
    """The vehicle's run against ``motion``: per tick, and the gap at the end."""
    ctx = line.ctx
    ticks: list[_Tick] = []
    g, s = gap0, speed0
    for n, w in enumerate(motion.w):
        if witness:  # the flee witness reads only whether the mate is in view
            points = [g + w * o for o in line.offsets]
            top = line.table.radii[-1]
            line.atoms += [a for x in points for a in ((n, x, Fraction(0)), (n, x, top))]
            seen = z3.Or(*[z3.And(x > 0, x <= line.q(top)) for x in points])
            codes = []
        else:
            codes = [line.level_code(n, g + w * o) for o in line.offsets]
            seen = z3.Or(*[c != 0 for c in codes])
        a = z3.Int(f"{'f' if witness else 'a'}{n}_{next(line.count)}", ctx)
        constraints.append(a == (z3.If(seen, z3.IntVal(-1, ctx), z3.IntVal(0, ctx)) if witness else line.decide(codes)))
        ticks.append(_Tick(g, s, a, tuple(g + (w - s) * o for o in line.offsets), seen, line.sign(n, g, w),
                           line.sign(n, g, -s)))
        raised = s + line.step * z3.ToReal(a)
        nxt = z3.If(a == TURN, s, z3.If(raised > line.top, line.top, z3.If(raised < line.bottom, line.bottom, raised)))
        g = g + (w - s) * line.dt
        s = line.real(f"{'t' if witness else 's'}{n + 1}")
        constraints.append(s == nxt)
    return ticks, g


class _Episodes:
    """The contract's episodes over one motion, as an automaton along the ticks (linear in the horizon): at each
    tick, whether it belongs to an episode, the episode's length so far, its mate's speed sum so far and whether
    the mate was in view of the start pose at its first tick."""

    def __init__(self, line: _Line, contract: Contract, motion: _Motion, body: Body, constraints: list[z3.BoolRef]):
        self.line, self.contract, self.motion = line, contract, motion
        ctx = line.ctx
        self.ticks = len(motion.w)
        kind = contract.episode
        true = z3.BoolVal(True, ctx)
        self.flags: list[z3.BoolRef] = list(motion.approach if kind == "approach" else motion.retreat
                                            if kind == "retreat" else [true] * self.ticks)
        clause = contract.clause("settle")
        self.settle = int(clause.value or 0) if clause is not None else 0
        self.unit = _fraction(body.max_speed)
        self.starts: list[z3.BoolRef] = []
        self.lengths: list[z3.ArithRef] = []
        self.speed_sums: list[z3.ArithRef] = []
        self.start_seen: list[z3.BoolRef] = []
        for n, flag in enumerate(self.flags):
            begins = z3.And(flag, z3.Not(self.flags[n - 1])) if n > 0 else flag
            length, total, seen = z3.Int(f"len{n}", ctx), line.real(f"spd{n}"), z3.Bool(f"sv{n}", ctx)
            previous = (self.lengths[-1], self.speed_sums[-1], self.start_seen[-1]) if n > 0 else None
            if previous is None:
                constraints += [length == z3.If(flag, 1, 0), total == z3.If(flag, motion.speed[n], line.q(0)),
                                seen == motion.reference_seen[n]]
            else:
                constraints += [length == z3.If(flag, z3.If(begins, 1, previous[0] + 1), 0),
                                total == z3.If(flag, z3.If(begins, line.q(0), previous[1]) + motion.speed[n], line.q(0)),
                                seen == z3.If(begins, motion.reference_seen[n], previous[2])]
            self.starts.append(begins)
            self.lengths.append(length)
            self.speed_sums.append(total)
            self.start_seen.append(seen)

    def judged(self, n: int) -> z3.BoolRef:
        """Tick ``n`` is judged: in an episode, after its ``settle`` ticks."""
        return z3.And(self.flags[n], self.lengths[n] > self.settle)

    def ends(self, n: int, run_end: z3.ArithRef | None) -> z3.BoolRef:
        """An episode ends with tick ``n`` in a run whose last tick is ``run_end`` (None: any run, so one that
        ends with ``n``)."""
        if run_end is None:
            return self.flags[n]
        if n + 1 < self.ticks:
            return z3.And(self.flags[n], run_end >= n, z3.Or(run_end == n, z3.Not(self.flags[n + 1])))
        return z3.And(self.flags[n], run_end == n)

    def exercised(self, n: int, margin: Fraction) -> z3.BoolRef:
        """The episode that ends with tick ``n`` meets every assumption (and is longer than its settle ticks)."""
        line = self.line
        length = self.lengths[n]
        parts: list[z3.BoolRef] = [length > self.settle]
        for clause in self.contract.assumptions:
            if clause.name == "ticks":
                parts.append(length >= math.ceil(clause.value or 0))
            elif clause.name == "settle":
                parts.append(length > (clause.value or 0))
            elif clause.name == "start-in-view":
                parts.append(self.start_seen[n])
            elif clause.name == "speed":
                count = z3.ToReal(length)
                low = line.q(_fraction(clause.value or 0.0) * self.unit)
                high = line.q(_fraction(clause.high or 0.0) * self.unit)
                parts += [self.speed_sums[n] >= low * count + line.q(margin),
                          self.speed_sums[n] <= high * count - line.q(margin)]
            else:
                raise ValueError(f"unknown assumption {clause.name!r}")
        return z3.And(*parts)

    def first(self, model: z3.ModelRef, n: int) -> int:
        """The first tick of the episode that ends with tick ``n``, in ``model``."""
        return n - _value_int(model, self.lengths[n]) + 1


class _Judge:
    """One vehicle's guarantees over the episodes: per tick, the sums over the episode's judged ticks so far."""

    def __init__(self, episodes: _Episodes, ticks: list[_Tick], end_gap: z3.ArithRef, contract: Contract,
                 constraints: list[z3.BoolRef]):
        line = episodes.line
        self.episodes, self.ticks, self.end_gap = episodes, ticks, end_gap
        clearance = next((c for c in contract.guarantees if c.name == "clearance"), None)
        c = line.q(_fraction(clearance.value or 0.0)) if clearance is not None else None
        self.clearance = c
        self.sums: list[z3.ArithRef] = []
        """Sum of the vehicle's and the mate's radial speeds over the judged ticks (> 0: escapes faster, follows
        more slowly)."""
        self.escapes: list[z3.ArithRef] = []
        self.seen: list[z3.ArithRef] = []
        self.close: dict[Fraction, list[z3.BoolRef]] = {Fraction(0): [], REPLAY_MARGIN: []}
        """Per margin: some judged sub-step sample of the episode so far within the clearance less the margin
        (the episode's end sample apart)."""
        zero = line.q(0)
        for n, t in enumerate(ticks):
            judged = episodes.judged(n)
            begins = episodes.starts[n]
            total, escape, seen = line.real(f"qr{n}"), line.real(f"q{n}"), line.real(f"vc{n}")
            before = (self.sums[-1], self.escapes[-1], self.seen[-1]) if n > 0 else (zero, zero, zero)
            carried = [z3.If(begins, zero, x) for x in before]  # a new episode starts its sums afresh
            constraints += [
                total == carried[0] + z3.If(judged, t.escape + t.radial, zero),
                escape == carried[1] + z3.If(judged, t.escape, zero),
                seen == carried[2] + z3.If(z3.And(judged, t.seen), line.q(1), zero)]
            self.sums.append(total)
            self.escapes.append(escape)
            self.seen.append(seen)
            for margin, flags in self.close.items():
                close = z3.Bool(f"close{n}_{next(line.count)}", line.ctx)
                limit = c - line.q(margin) if c is not None else None
                near = (z3.Or(*[z3.And(g <= limit, g >= -limit) for g in t.samples]) if limit is not None
                        else z3.BoolVal(False, line.ctx))
                earlier = flags[-1] if flags else z3.BoolVal(False, line.ctx)
                constraints.append(close == z3.Or(z3.And(z3.Not(begins), earlier), z3.And(judged, near)))
                flags.append(close)

    def next_gap(self, n: int) -> z3.ArithRef:
        """The gap at the end of tick ``n`` (the run's last sample when the run ends there)."""
        return self.ticks[n + 1].gap if n + 1 < len(self.ticks) else self.end_gap

    def fails(self, n: int, margin: Fraction, run_end: z3.ArithRef | None,
              names: Sequence[str] | None = None) -> z3.BoolRef:
        """Some guarantee (of ``names``) fails on the episode that ends with tick ``n``, in a run whose last tick is
        ``run_end`` (None: any run, so one that ends with ``n``).  With ``margin``, a failure that clears the
        guarantee by that much (a clearance failure at a sample inside ``clearance - margin``)."""
        line = self.episodes.line
        m = line.q(margin)
        ctx = line.ctx
        last = z3.BoolVal(True, ctx) if run_end is None else run_end == n
        judged = z3.ToReal(self.episodes.lengths[n] - self.episodes.settle)
        parts: list[z3.BoolRef] = []
        for clause in self.episodes.contract.guarantees:
            if names is not None and clause.name not in names:
                continue
            if clause.name in ("escape-faster", "follow-slower"):
                parts.append(self.sums[n] <= -m)
            elif clause.name == "follow-toward":
                parts.append(self.escapes[n] >= m)
            elif clause.name == "in-view":
                parts.append(self.seen[n] < line.q(_fraction(clause.value or 0.0)) * judged)
            elif clause.name == "clearance":
                assert self.clearance is not None and margin in self.close
                c = self.clearance - m
                end = self.next_gap(n)
                parts.append(z3.Or(self.close[margin][n], z3.And(last, end <= c, end >= -c)))
            else:
                raise ValueError(f"unknown guarantee {clause.name!r}")
        return z3.Or(*parts) if parts else z3.BoolVal(False, ctx)


def _straight(ticks: list[_Tick], upto: int) -> z3.BoolRef:
    """No turning decision takes effect before tick ``upto`` (decisions of ticks ``0..upto-1``)."""
    return z3.And(*[t.decision != TURN for t in ticks[:upto]]) if upto > 0 else z3.BoolVal(True, ticks[0].gap.ctx)


def _robust(line: _Line, margin: Fraction, run_end: z3.ArithRef) -> list[z3.BoolRef]:
    """Every comparison of the run's ticks (up to ``run_end``) clears its threshold by ``margin``."""
    return [z3.Implies(run_end >= n, z3.Or(x <= line.q(t - margin), x >= line.q(t + margin)))
            for n, x, t in line.atoms]


# ------------------------------------------------------------------------------------------------------
# the verdicts


def _value(model: z3.ModelRef, term: z3.ArithRef) -> Fraction:
    found = model.eval(term, model_completion=True)
    assert isinstance(found, z3.RatNumRef)
    return Fraction(found.numerator_as_long(), found.denominator_as_long())


def _decimal(value: Fraction, places: int = 9) -> Fraction:
    return Fraction(round(value * 10**places), 10**places)


@record
class _Found:
    start: Fraction
    speeds: tuple[Fraction, ...]
    episode: tuple[int, int] | None
    figures: dict[str, float]
    text: str


def prove_headon(vehicle: Vehicle, body: Body, contract: Contract, klass: HeadOnClass, induction: int = 8,
                 timeout_ms: int = 120_000) -> HeadOnResult:
    """The module docstring's verdict for ``contract`` over ``klass``; ``induction``: the largest ``k`` tried
    (0: bounded only)."""
    import time

    began = time.perf_counter()
    result = _prove(vehicle, body, contract, klass, induction, timeout_ms)
    return HeadOnResult(**{**{f: getattr(result, f) for f in ("contract", "status", "message", "klass", "extent",
                                                               "induction", "mate", "windows", "method")},
                           "seconds": time.perf_counter() - began})


def _prove(vehicle: Vehicle, body: Body, contract: Contract, klass: HeadOnClass, induction: int,
           timeout_ms: int) -> HeadOnResult:
    dt = body.control_tick
    cover = klass.text(dt)

    def verdict(status: Status, message: str, extent: str = "none", k: int | None = None, mate: str | None = None,
                windows: int = 0) -> HeadOnResult:
        return HeadOnResult(contract.id, status, message, klass, extent, k, mate, windows)

    unsupported = [c.name for c in contract.guarantees if c.name not in GUARANTEES]
    if unsupported:
        return verdict(Status.UNKNOWN, f"the head-on encoding has no guarantee {unsupported[0]!r}: not decided")
    stimulus = vehicle.stimulus
    if stimulus is None or body.window_steps == "ticks":
        return verdict(Status.UNKNOWN, "the head-on encoding covers bodies that sample the window within the tick "
                                       "(no window of ticks): not decided")
    if not_encoded(vehicle, body, "the head-on encoding"):
        return _contextual(vehicle, body, contract, klass)
    if body.initial_left != body.initial_right:
        return verdict(Status.UNKNOWN, "the body starts turning (initial wheel speeds differ): not decided")
    table = decision_table(vehicle, body)
    windows = len(table.delta)
    horizon = klass.horizon

    def build(witness: bool) -> tuple[_Line, list[z3.BoolRef], _Motion, _Episodes, _Judge, _Judge | None]:
        ctx = z3.Context()
        line = _Line(body, table, stimulus.window, klass.speed, ctx)
        constraints: list[z3.BoolRef] = list(line.facts)
        d0 = z3.Real("d0", ctx)
        constraints += [d0 >= line.q(klass.start[0]), d0 <= line.q(klass.start[1])]
        motion = _motion(line, horizon, d0, constraints)
        episodes = _Episodes(line, contract, motion, body, constraints)
        ticks, end = _unroll(line, motion, d0, line.q(body.initial_left), False, constraints)
        design = _Judge(episodes, ticks, end, contract, constraints)
        flee = None
        if witness:
            wticks, wend = _unroll(line, motion, d0, line.q(body.initial_left), True, constraints)
            flee = _Judge(episodes, wticks, wend, contract, constraints)
        return line, constraints, motion, episodes, design, flee

    def solver(line: _Line, constraints: list[z3.BoolRef]) -> z3.Solver:
        found = _solver(line.ctx, timeout_ms)
        found.add(*constraints)
        return found

    def violation(episodes: _Episodes, design: _Judge, margin: Fraction, run_end: z3.ArithRef | None = None) -> z3.BoolRef:
        return z3.Or(*[z3.And(episodes.ends(n, run_end), episodes.exercised(n, margin),
                              design.fails(n, margin, run_end), _straight(design.ticks, n))
                       for n in range(horizon)])

    # (1) does any motion break it?
    line, constraints, motion, episodes, design, _ = build(False)
    exact = solver(line, constraints)
    exact.add(violation(episodes, design, Fraction(0)))
    answer = exact.check()
    if answer == z3.unknown:
        return verdict(Status.UNKNOWN, f"not decided within the time limit ({exact.reason_unknown()}): {cover}",
                       windows=windows)
    if answer == z3.sat:
        return _refute(vehicle, body, contract, klass, table, build, solver, violation, windows)
    # (2) does any motion take the loop off the line within the horizon?
    leaving = solver(line, constraints)
    leaving.add(z3.Or(z3.BoolVal(False, line.ctx),  # a decision of the last tick takes effect after the horizon
                      *[z3.And(t.decision == TURN, _straight(design.ticks, n)) for n, t in
                        enumerate(design.ticks[:horizon - 1])]))
    answer = leaving.check()
    if answer != z3.unsat:
        if answer == z3.unknown:
            return verdict(Status.UNKNOWN, f"not decided within the time limit ({leaving.reason_unknown()}): {cover}",
                           windows=windows)
        model = leaving.model()
        turn = next(n for n, t in enumerate(design.ticks) if _value_int(model, t.decision) == TURN)
        text = _motion_text(body, model, motion, turn + 2, "reaches a turning window")
        return verdict(Status.UNKNOWN, f"no motion of the class breaks it while the loop stays on the line, but some "
                       f"motion reaches a window on which the design turns (tick {turn}): the loop leaves the line "
                       f"there and the proof stops ({cover})", mate=text, windows=windows)
    # (3) is it exercised at all (not vacuous)?
    exercised = solver(line, constraints)
    exercised.add(z3.Or(*[z3.And(episodes.ends(n, None), episodes.exercised(n, Fraction(0)),
                                 _straight(design.ticks, n)) for n in range(horizon)]))
    answer = exercised.check()
    if answer != z3.sat:
        why = (f"not decided within the time limit ({exercised.reason_unknown()})" if answer == z3.unknown else
               f"vacuous: no motion of the class exercises it within {horizon} ticks (no {contract.episode} episode "
               f"meets its assumptions), so nothing is proved")
        return verdict(Status.UNKNOWN, f"{why}: {cover}", windows=windows)
    proved = (f"holds for {cover}: proved by bounded model checking over the {windows} head-on windows' decisions")
    if induction > 0 and _state_invariant(contract):
        k, why = _k_induction(body, table, stimulus.window, klass, contract, min(induction, horizon - 1), timeout_ms)
        if k is not None:
            return verdict(Status.PROVED, f"{proved}, and for every horizon: {k}-induction closes", "unbounded", k,
                           windows=windows)
        return verdict(Status.PROVED, f"{proved} (bounded: nothing is claimed after tick {horizon}; {why})",
                       "bounded", windows=windows)
    why = ("bounded: nothing is claimed after tick " + str(horizon) +
           ("" if induction <= 0 else "; its guarantees are means over episodes of any length, not a property of "
            "one state, so no k-induction is sought"))
    return verdict(Status.PROVED, f"{proved} ({why})", "bounded", windows=windows)


def _solver(ctx: z3.Context, timeout_ms: int) -> z3.Solver:
    """A solver for these queries: linear real arithmetic under case splits, where z3's older simplex-based
    arithmetic solver (``smt.arith.solver = 2``) is two to three times faster than its default on the hardest
    (unsat) queries (benchmarks/bench_headon.py)."""
    solver = z3.Solver(ctx=ctx)
    solver.set("timeout", timeout_ms)
    solver.set("smt.arith.solver", 2)
    return solver


def _state_invariant(contract: Contract) -> bool:
    """A contract whose claim is a property of each tick: a clearance of the whole run, nothing assumed."""
    return (contract.episode == "run" and not contract.assumptions
            and all(c.name == "clearance" for c in contract.guarantees))


def _value_int(model: z3.ModelRef, term: z3.ArithRef) -> int:
    found = model.eval(term, model_completion=True)
    assert isinstance(found, z3.IntNumRef)
    return found.as_long()


def _motion_text(body: Body, model: z3.ModelRef, motion: _Motion, ticks: int, why: str) -> str:
    start = _decimal(_value(model, motion.start))
    return line_mate_text(body, start, [_decimal(_value(model, w)) for w in motion.w[:ticks]], why)


def _k_induction(body: Body, table: DecisionTable, window: int, klass: HeadOnClass, contract: Contract,
                 largest: int, timeout_ms: int) -> tuple[int | None, str]:
    """The least ``k <= largest`` for which the claim "the mate is ahead of the vehicle by more than the clearance
    at every sample, and no decision turns" is ``k``-inductive: every run of ``k`` such ticks from any state (any
    gap, any wheel speed a straight run reaches) is followed by one more.  It is stronger than the clearance (the
    mate never gets behind the vehicle); its base case, the first ``k`` ticks from the class's starts, is checked
    here, so the pair proves the clearance for every horizon."""
    clearance = _fraction(next(c.value or 0.0 for c in contract.guarantees if c.name == "clearance"))

    def good(line: _Line, t: _Tick) -> z3.BoolRef:
        return z3.And(t.decision != TURN, *[g > line.q(clearance) for g in t.samples])

    def query(line: _Line, constraints: list[z3.BoolRef], *claims: z3.BoolRef) -> z3.CheckSatResult:
        solver = _solver(line.ctx, timeout_ms)
        solver.add(*constraints, *claims)
        return solver.check()

    for k in range(1, largest + 1):
        ctx = z3.Context()
        line = _Line(body, table, window, klass.speed, ctx)
        constraints: list[z3.BoolRef] = list(line.facts)
        g0, s0 = z3.Real("g0", ctx), z3.Real("s0", ctx)
        constraints.append(z3.Or(*[s0 == line.q(s) for s in line.speeds(body)]))
        motion = _motion(line, k + 1, line.q(0), constraints)
        ticks, _ = _unroll(line, motion, g0, s0, False, constraints)
        answer = query(line, constraints, *[good(line, t) for t in ticks[:k]], z3.Not(good(line, ticks[k])))
        if answer == z3.unknown:
            return None, f"k-induction reached the time limit at k = {k}"
        if answer == z3.sat:
            continue
        base = _Line(body, table, window, klass.speed, z3.Context())
        facts: list[z3.BoolRef] = list(base.facts)
        d0 = z3.Real("d0", base.ctx)
        facts += [d0 >= base.q(klass.start[0]), d0 <= base.q(klass.start[1])]
        first, _ = _unroll(base, _motion(base, k, d0, facts), d0, base.q(body.initial_left), False, facts)
        answer = query(base, facts, z3.Not(z3.And(*[good(base, t) for t in first])))
        if answer == z3.unsat:
            return k, ""
        return None, (f"k-induction: the step closes at k = {k}, but its base (the mate ahead by more than the "
                      f"clearance, no turn, over the first {k} ticks) " +
                      ("fails" if answer == z3.sat else "reached the time limit"))
    return None, f"k-induction did not close for k <= {largest} (no inductive invariant of that depth)"


def _refute(vehicle: Vehicle, body: Body, contract: Contract, klass: HeadOnClass, table: DecisionTable,
            build: Callable[..., tuple[_Line, list[z3.BoolRef], _Motion, _Episodes, _Judge, _Judge | None]],
            solver: Callable[[_Line, list[z3.BoolRef]], z3.Solver], violation: Callable[..., z3.BoolRef],
            windows: int) -> HeadOnResult:
    """A violation exists: find one that replays (margins), with the flee witness clean where it matters."""
    dt = body.control_tick
    cover = klass.text(dt)
    attributable = [c.name for c in contract.guarantees if c.name in ATTRIBUTABLE]

    def verdict(status: Status, message: str, mate: str | None = None) -> HeadOnResult:
        return HeadOnResult(contract.id, status, message, klass, "none", None, mate, windows)

    line, constraints, motion, episodes, design, flee = build(bool(attributable))
    run_end = z3.Int("end", line.ctx)  # the counterexample run's last tick
    base = [*constraints, run_end >= 0, run_end < klass.horizon]
    robust = [*_robust(line, REPLAY_MARGIN, run_end), violation(episodes, design, REPLAY_MARGIN, run_end)]
    clean = [z3.Implies(z3.And(episodes.ends(n, run_end), episodes.exercised(n, Fraction(0))),
                        z3.Not(flee.fails(n, Fraction(0), run_end, attributable)))
             for n in range(klass.horizon)] if flee is not None else []

    def check(*claims: z3.BoolRef) -> tuple[z3.CheckSatResult, z3.ModelRef | None, str]:
        query = solver(line, base)
        query.add(*claims)
        answer = query.check()
        return answer, (query.model() if answer == z3.sat else None), query.reason_unknown()

    if flee is not None:  # some episode the design breaks and the witness keeps (on that episode)?
        answer, _, reason = check(z3.Or(*[
            z3.And(episodes.ends(n, None), episodes.exercised(n, Fraction(0)), design.fails(n, Fraction(0), None),
                   z3.Not(flee.fails(n, Fraction(0), None, attributable)), _straight(design.ticks, n))
            for n in range(klass.horizon)]))
        if answer == z3.unknown:
            return verdict(Status.UNKNOWN, f"a violation exists; whether the flee witness keeps the contract on "
                                           f"some violating motion was not decided within the time limit ({reason}): "
                                           f"{cover}")
        if answer == z3.unsat:
            answer, model, reason = check(*robust)
            text = None
            if model is not None:
                end = _value_int(model, run_end)
                text = _motion_text(body, model, motion, end + 1, f"breaks {contract.id} for the flee witness too")
            return verdict(Status.UNKNOWN, f"beyond the body: every motion of the class that breaks it breaks it for "
                                           f"the flee witness too (same body, backing off whenever it sees the mate), "
                                           f"so no design on this body could keep it ({cover})", mate=text)
    answer, model, reason = check(*robust, *clean)
    if answer == z3.unknown:
        return verdict(Status.UNKNOWN, f"a violation exists but none that replays was found within the time "
                                       f"limit ({reason}): {cover}")
    if model is None:
        return verdict(Status.UNKNOWN, f"some motion of the class breaks it only at exact threshold values (not "
                                       f"replayable in decimals): not decided ({cover})")
    low, high = 0, _value_int(model, run_end)
    while low < high:  # the shortest counterexample run
        middle = (low + high) // 2
        answer, shorter, _ = check(*robust, *clean, run_end <= middle)
        if shorter is not None:
            model, high = shorter, _value_int(shorter, run_end)
        elif answer == z3.unsat:
            low = middle + 1
        else:
            break
    end = _value_int(model, run_end)
    text = _motion_text(body, model, motion, end + 1, f"a counterexample to {contract.id}")
    found = _figures(model, episodes, design, run_end, end, contract)
    replayed = _replay(vehicle, body, contract, text, found)
    return verdict(Status.VIOLATED, f"fails for some motion of the class ({cover}), at the least after {end + 1} "
                                    f"ticks: {found.text} (z3); {replayed}", mate=text)


def _figures(model: z3.ModelRef, episodes: _Episodes, design: _Judge, run_end: z3.ArithRef, end: int,
             contract: Contract) -> _Found:
    """The first failing exercised episode of the counterexample run (as the simulator reads it), with z3's figures."""
    w = tuple(_value(model, x) for x in episodes.motion.w[:end + 1])
    start = _value(model, episodes.motion.start)
    for j in range(end + 1):
        if not z3.is_true(model.eval(z3.And(episodes.ends(j, run_end), episodes.exercised(j, Fraction(0)),
                                            design.fails(j, Fraction(0), run_end)), model_completion=True)):
            continue
        i = episodes.first(model, j)
        first = i + episodes.settle
        length = j - first + 1
        radial = float(sum(_value(model, t.radial) for t in design.ticks[first:j + 1]) / length)
        escape = float(sum(_value(model, t.escape) for t in design.ticks[first:j + 1]) / length)
        gaps = [abs(_value(model, g)) for t in design.ticks[first:j + 1] for g in t.samples]
        if j == end:
            gaps.append(abs(_value(model, design.next_gap(j))))
        closest = float(min(gaps))
        words = (f"the whole run of {end + 1} ticks, closest approach {closest:.3f} m" if contract.episode == "run"
                 else f"{contract.episode} episode at ticks {i}-{j}, judged from tick {first}: the mate's mean radial "
                      f"speed {radial:+.3f} m/s, the vehicle's {escape:+.3f} m/s (+: away), closest {closest:.3f} m")
        return _Found(start, w, (i, j), {"radial": radial, "escape": escape, "closest": closest}, words)
    raise AssertionError("the model breaks no episode it was asked to break")


def _replay(vehicle: Vehicle, body: Body, contract: Contract, text: str, found: _Found) -> str:
    """The counterexample run in the simulator, the flee witness beside it (as ``sim`` judges it): violated,
    with z3's figures on the episode, else an internal error (the encoding and the simulator disagree)."""
    from verifier.sim.behaviour import contract_obligations

    mate = parse_mate(text, "headon-counterexample")
    controller = Controller(vehicle)
    trajectory = simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick, controller=controller)
    obligation = contract_obligations(vehicle, body, mate, trajectory, controller, [contract])[0]
    assert found.episode is not None
    i, j = found.episode
    rows = tick_figures(trajectory, mate)
    run_samples = samples(trajectory, mate, body.axle_length)
    episode = next((e for e in episodes_of(contract.episode, trajectory, rows, body, run_samples)
                    if e.first == i and e.last == j), None)
    problems = []
    if obligation.status is not Status.VIOLATED:
        problems.append(f"the simulator's verdict is {obligation.status.value} ({obligation.message})")
    if episode is None:
        problems.append(f"the simulator has no {contract.episode} episode at ticks {i}-{j}")
    else:
        settle = int((contract.clause("settle") or ContractClause("settle", value=0.0)).value or 0)
        first = i + settle
        judged = rows[first:j + 1]
        radial = math.fsum(r["mate_radial_speed"] for r in judged) / len(judged)
        escape = math.fsum(r["vehicle_radial_speed"] for r in judged) / len(judged)
        end = (j + 1) * trajectory.window + (1 if j == len(trajectory.ticks) - 1 else 0)
        closest = min(s.distance for s in run_samples[first * trajectory.window:end])
        for name, value in (("radial", radial), ("escape", escape), ("closest", closest)):
            if abs(value - found.figures[name]) > 1e-6:
                problems.append(f"{name}: z3 {found.figures[name]!r}, the simulator {value!r}")
    if problems:
        raise AssertionError("the head-on encoding and the simulator disagree: " + "; ".join(problems))
    return f"the simulator agrees to 10^-6 on that episode and says: {obligation.message}"


FALSIFY_MOTIONS = 400
"""Motions of the class a seeded search simulates for a design the exact encoding does not cover."""


def _contextual(vehicle: Vehicle, body: Body, contract: Contract, klass: HeadOnClass) -> HeadOnResult:
    """A circuit that reads the tick context, or a body with a dead zone: not encoded.  When the design turns on
    the class's simplest motion (the mate standing still at the nearest start), that motion is given: the loop
    leaves the line on it.  A clearance of the whole run is decided by exploring the vehicle's states with the mate
    symbolic (:mod:`verifier.sim.headon_reach`): refuted by a traced motion the simulator judges, proved when every
    state up to the horizon was expanded; otherwise, and for every other contract, a seeded search over
    :data:`FALSIFY_MOTIONS` motions of the class (:func:`_falsify`) may still refute it, never prove it."""
    from verifier.sim.headon_reach import reach_clearance

    ticks, settle = contract.clause("ticks"), contract.clause("settle")
    need = max(int((ticks.value or 0) if ticks else 0), int((settle.value or 0) + 1 if settle else 0))
    if need > klass.horizon:
        return HeadOnResult(contract.id, Status.UNKNOWN, f"vacuous: an episode it judges lasts at least {need} ticks "
                            f"(its ticks and settle), and the class's runs last at most {klass.horizon}: nothing is "
                            f"proved ({klass.text(body.control_tick)})", klass, "none", method="none")
    text = line_mate_text(body, _fraction(klass.start[0]), [Fraction(0)] * klass.horizon, "the mate stands still")
    mate = parse_mate(text, "headon-still")
    trajectory = simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick)
    turn = next((n for n, t in enumerate(trajectory.ticks) if t.left != t.right), None)
    why = not_encoded(vehicle, body, "the head-on encoding")
    if turn is not None:
        why += (f", and it turns on motions of the class (the mate standing still {klass.start[0]:g} m ahead: the "
                f"wheels differ from tick {turn}), where no one-dimensional encoding is exact")
    explored = ""
    if _state_invariant(contract):
        reach = reach_clearance(vehicle, body, contract, klass.start, klass.speed, klass.horizon)
        over = (f"an exploration of the vehicle's states with the mate symbolic ({reach.windows} windows over "
                f"{reach.ticks} ticks, at most {max(reach.states, default=1)} states a tick)")
        if reach.status == "violated":
            return HeadOnResult(contract.id, Status.VIOLATED, f"refuted by a motion of the class traced from {over} and "
                                f"judged by the simulator: {reach.message} (not by the exact encoding: {why})", klass,
                                "none", mate=reach.mate, method="exploration")
        if reach.status == "proved":
            return HeadOnResult(contract.id, Status.PROVED, f"holds for {klass.text(body.control_tick)}: proved by "
                                f"{over}, every state expanded, no window within the clearance (bounded: nothing is "
                                f"claimed after tick {klass.horizon}; not by the exact encoding: {why})", klass,
                                "bounded", method="exploration")
        explored = f"{over} is not a proof: {reach.message}; "
    found = _falsify(vehicle, body, contract, klass)
    searched = f"a seeded search of {FALSIFY_MOTIONS} motions of the class"
    if found.mate is not None:
        return HeadOnResult(contract.id, Status.VIOLATED, f"refuted by a motion of the class, found by {searched} and "
                            f"judged by the simulator: {found.message} (not by the exact encoding: {why})", klass,
                            "none", mate=found.mate, method="search")
    tried = (f"{found.exercised} of them exercised it; a search is not a proof" if found.exercised else
             f"vacuous: none of them exercised it within {klass.horizon} ticks")
    return HeadOnResult(contract.id, Status.UNKNOWN, f"{why}: not decided ({explored}{searched} found no "
                        f"counterexample; {tried})", klass, "none", mate=text if turn is not None else None,
                        method="search")


def _falsify(vehicle: Vehicle, body: Body, contract: Contract, klass: HeadOnClass,
             motions: int = FALSIFY_MOTIONS) -> Found:
    """The first sampled motion of the class on which the design breaks ``contract`` and the flee witness does
    not, and how many motions exercised the contract (:func:`verifier.sim.search.find_counterexample`)."""
    rng = random.Random(f"headon {contract.id} {klass.start} {klass.speed} {klass.horizon}")
    texts = (line_mate_text(body, *_sampled_line_motion(rng, klass), "a sampled motion of the class")
             for _ in range(motions))
    return find_counterexample(vehicle, body, contract, texts, "headon-sampled")


def _sampled_line_motion(rng: random.Random, klass: HeadOnClass) -> tuple[Fraction, list[Fraction]]:
    """A start within the class (near either end a third of the time) and per-tick speeds within its bound, in
    one to three constant stretches, each an approach, a retreat or a stand, to four decimals (the ``.mate`` is
    exact)."""
    low, high = klass.start
    pick = rng.random()
    start = (high - 0.1 * (high - low) * rng.random() if pick < 0.25 else
             low + 0.1 * (high - low) * rng.random() if pick < 0.33 else rng.uniform(low, high))
    cuts = sorted(rng.sample(range(1, klass.horizon), min(klass.horizon - 1, rng.randint(0, 2))))
    speeds: list[Fraction] = []
    for first, last in zip([0, *cuts], [*cuts, klass.horizon]):
        kind = rng.random()
        magnitude = klass.speed * rng.uniform(0.1, 1.0)
        w = -magnitude if kind < 0.45 else magnitude if kind < 0.9 else 0.0
        speeds += [Fraction(round(w, 4)).limit_denominator(10**4)] * (last - first)
    return Fraction(round(start, 4)).limit_denominator(10**4), speeds


def headon_no_collision(vehicle: Vehicle, body: Body, contract: Contract, horizon: int, start: tuple[float, float],
                        speed: float, timeout_ms: int = 120_000) -> HeadOnResult:
    """:func:`prove_headon` of a clearance contract, bounded (no k-induction)."""
    return prove_headon(vehicle, body, contract, HeadOnClass(start, speed, horizon), 0, timeout_ms)
