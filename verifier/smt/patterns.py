"""Window patterns over the symbolic input domain (:mod:`verifier.smt.domain`), as z3 formulas.

The meaning is :mod:`verifier.concrete.patterns`' (spec/SEMANTICS.md, *Intent and exhaustiveness*); the tests
compare the two on every window of the committed stimulus model.  Over the mate variables
``sector_t`` (0 out of view, ``k`` for ``stimulus.sectors[k-1]``) and ``p_t``:

* a step ``_`` is ``sector_t = 0``, ``?`` is ``sector_t != 0``, ``*`` is true, a set of sectors is the
  disjunction of ``sector_t = k`` (and ``p_t = l`` where a level is given);
* *consecutive in-view steps* ``i < j``: both in view and no step between them in view; the trend
  *rises* when ``p_i < p_j`` for some such pair and *falls* when ``p_i > p_j``;
* the sweep goes right to left when ``sector_i <= sector_j`` for every such pair and ``<`` for some,
  left to right when ``>=`` for every pair and ``>`` for some; it stays when ``sector_i = sector_j`` for
  every pair, and reverses when both ``<`` and ``>`` occur.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import z3

from verifier.model import Depth, Horizontal, Intent, Motion, PatternStep, Scenario, Situation, Stimulus, Sweep, Trend
from verifier.notation import track_text
from verifier.smt.domain import MateVars, context_vars, rate_bounds, sector_codes
from verifier.concrete.stimulus import Track

__all__ = ["Shape", "class_formula", "intent_overlaps", "free_window", "in_view_term", "kind_formulas", "least_window",
           "pattern_formula", "situation_formula"]


def _and(ctx: z3.Context, asts: Sequence[z3.Ast]) -> z3.BoolRef:
    """``z3.And`` of Boolean terms given as ASTs (two or more), by the constructor it calls.  Each AST
    must be held by a Python reference (a ``z3.ExprRef``) meanwhile: z3 frees an unreferenced term at
    its next call."""
    array = (z3.Ast * len(asts))(*asts)
    return z3.BoolRef(z3.Z3_mk_and(ctx.ref(), len(asts), array), ctx)


def _pair_facts(ctx: z3.Context, pairs: Sequence[tuple[z3.BoolRef, MateVars, MateVars]], field: str,
                compare: Callable[[z3.ContextObj, z3.Ast, z3.Ast], z3.Ast]) -> list[z3.BoolRef]:
    """``And(c, compare(a.field, b.field))`` for each consecutive pair ``(c, a, b)``: what
    ``z3.And(c, a.field < b.field)`` (or ``>``) makes, by the C API's constructors."""
    ref = ctx.ref()
    facts = []
    for c, a, b in pairs:
        fact = z3.BoolRef(compare(ref, getattr(a, field).as_ast(), getattr(b, field).as_ast()), ctx)  # referenced
        facts.append(_and(ctx, [c.as_ast(), fact.as_ast()]))
    return facts


class Shape:
    """The pairwise facts about one window's mate variables that the formulas are built from."""

    def __init__(self, stimulus: Stimulus, mate: Mapping[int, MateVars], ctx: z3.Context) -> None:
        self.stimulus, self.ctx = stimulus, ctx
        self.steps = [mate[t] for t in sorted(mate)]
        zero = z3.IntVal(0, ctx)
        seen = [v.sector != zero for v in self.steps]
        self.seen = seen
        # O(W^2) pairs of O(W) gaps: at window 64 the z3.And/Not/< calls of the Python API took ~1.3 s per
        # shape, so the terms are made by the C API's constructors the Python ones call -- the same terms
        # (z3 shares equal terms), each Not(seen[k]) made once
        ref = ctx.ref()
        unseen_terms = [z3.BoolRef(z3.Z3_mk_not(ref, a.as_ast()), ctx) for a in seen]  # each held by a reference
        unseen = [a.as_ast() for a in unseen_terms]
        seen_ast = [a.as_ast() for a in seen]
        pairs: list[tuple[z3.BoolRef, MateVars, MateVars]] = []
        for i in range(len(self.steps)):
            for j in range(i + 1, len(self.steps)):
                pairs.append((_and(ctx, [seen_ast[i], seen_ast[j], *unseen[i + 1:j]]), self.steps[i], self.steps[j]))
        self.pairs = pairs
        # built once: every trend, sweep and class formula is made of these
        self._rises = self._some(_pair_facts(ctx, pairs, "proximity", z3.Z3_mk_lt))
        self._falls = self._some(_pair_facts(ctx, pairs, "proximity", z3.Z3_mk_gt))
        self._moves_left = self._some(_pair_facts(ctx, pairs, "sector", z3.Z3_mk_lt))
        self._moves_right = self._some(_pair_facts(ctx, pairs, "sector", z3.Z3_mk_gt))
        self._any_seen = self._some(seen)

    def _some(self, items: Sequence[z3.BoolRef]) -> z3.BoolRef:
        if not items:
            return z3.BoolVal(False, self.ctx)
        if len(items) == 1:
            return z3.Or(*items)
        array = (z3.Ast * len(items))(*[a.as_ast() for a in items])  # what z3.Or makes, by its constructor
        return z3.BoolRef(z3.Z3_mk_or(self.ctx.ref(), len(items), array), self.ctx)

    def rises(self) -> z3.BoolRef:
        return self._rises

    def falls(self) -> z3.BoolRef:
        return self._falls

    def any_seen(self) -> z3.BoolRef:
        return self._any_seen

    def trend(self, trend: Trend) -> z3.BoolRef:
        if trend is Trend.ANY:
            return z3.BoolVal(True, self.ctx)
        if trend is Trend.RISING:
            return z3.And(self.rises(), z3.Not(self.falls()))
        if trend is Trend.FALLING:
            return z3.And(self.falls(), z3.Not(self.rises()))
        if trend is Trend.MIXED:
            return z3.And(self.rises(), self.falls())
        return z3.And(self.any_seen(), z3.Not(self.rises()), z3.Not(self.falls()))

    def moves_left(self) -> z3.BoolRef:
        """Some consecutive in-view pair goes to a sector later in the (right-to-left) list."""
        return self._moves_left

    def moves_right(self) -> z3.BoolRef:
        return self._moves_right

    def sweep(self, horizontal: Horizontal) -> z3.BoolRef:
        if horizontal is Horizontal.RIGHT_TO_LEFT:
            return z3.And(self.moves_left(), z3.Not(self.moves_right()))
        return z3.And(self.moves_right(), z3.Not(self.moves_left()))

    def sweep_is(self, sweep: Sweep) -> z3.BoolRef:
        if sweep is Sweep.ANY:
            return z3.BoolVal(True, self.ctx)
        if sweep is Sweep.RIGHT_TO_LEFT:
            return self.sweep(Horizontal.RIGHT_TO_LEFT)
        if sweep is Sweep.LEFT_TO_RIGHT:
            return self.sweep(Horizontal.LEFT_TO_RIGHT)
        if sweep is Sweep.REVERSES:
            return z3.And(self.moves_left(), self.moves_right())
        return z3.And(z3.Not(self.moves_left()), z3.Not(self.moves_right()))


_TREND_OF_DEPTH = {Depth.APPROACHING: Trend.RISING, Depth.STRAIGHT: Trend.CONSTANT, Depth.DISTANCING: Trend.FALLING}


def in_view_term(shape: Shape) -> z3.BoolRef:
    """The mate is in view at some step."""
    return shape.any_seen()


def class_formula(shape: Shape, motion: Motion) -> z3.BoolRef:
    """The window is of class ``motion`` in the general meaning (reading one of the depth's ``looming``
    levels, when the stimulus model declares them for it)."""
    formula = z3.And(shape.sweep(motion.horizontal), shape.trend(_TREND_OF_DEPTH[motion.depth]))
    if any(depth is motion.depth for depth, _ in shape.stimulus.looming):
        formula = z3.And(formula, rate_formula(shape, shape.stimulus.looming_of(motion.depth)))
    return formula


def rate_formula(shape: Shape, levels: Sequence[str | None]) -> z3.BoolRef:
    """The tick's range-rate reading is one of ``levels`` (None: no reading): the variable
    :func:`verifier.smt.domain.context_vars` names, 0 for none, ``k`` for ``stimulus.rates[k-1]``."""
    rate = context_vars(shape.ctx).rate
    codes = [0 if level is None else shape.stimulus.rates.index(level) + 1 for level in levels]
    return z3.Or(*[rate == z3.IntVal(code, shape.ctx) for code in codes])


def _step_formula(step: PatternStep, var: MateVars, codes: Mapping[str, int], ctx: z3.Context) -> z3.BoolRef:
    zero = z3.IntVal(0, ctx)
    if step.anything:
        return z3.BoolVal(True, ctx)
    options: list[z3.BoolRef] = []
    if step.out_of_view:
        options.append(var.sector == zero)
    if step.any_in_view:
        options.append(var.sector != zero)
    for sector, level in step.sectors:
        here = var.sector == z3.IntVal(codes[sector], ctx)
        options.append(here if level is None else z3.And(here, var.proximity == z3.IntVal(level, ctx)))
    return z3.Or(*options) if options else z3.BoolVal(False, ctx)


def pattern_formula(shape: Shape, intent: Intent) -> z3.BoolRef:
    """The window matches the intent's pattern: its steps, its trend and its sweep."""
    codes = sector_codes(shape.stimulus)
    parts = [_step_formula(step, var, codes, shape.ctx) for step, var in zip(intent.steps, shape.steps)]
    if intent.looming is not None:
        parts.append(rate_formula(shape, intent.looming))
    return z3.And(*parts, shape.trend(intent.trend), shape.sweep_is(intent.sweep))


def kind_formulas(shape: Shape) -> dict[str, z3.BoolRef]:
    """Each unclassified kind (:func:`verifier.concrete.patterns.unclassified_kind`) of an in-view window of no
    class, as a formula (to be conjoined with "in view and of no class")."""
    codes = sector_codes(shape.stimulus)
    zero = z3.IntVal(0, shape.ctx)
    kinds: dict[str, z3.BoolRef] = {}
    for sector in shape.stimulus.sectors:
        code = z3.IntVal(codes[sector], shape.ctx)
        kinds[f"stays in {sector}"] = z3.And(shape.any_seen(),
                                             *[z3.Or(v.sector == zero, v.sector == code) for v in shape.steps])
    kinds["reverses direction"] = z3.And(shape.moves_left(), shape.moves_right())
    kinds["mixed trend"] = z3.And(z3.Or(shape.moves_left(), shape.moves_right()),
                                  z3.Not(z3.And(shape.moves_left(), shape.moves_right())),
                                  shape.rises(), shape.falls())
    return kinds


def free_window(stimulus: Stimulus, ctx: z3.Context, prefix: str = "w") -> tuple[dict[int, MateVars], list[z3.BoolRef]]:
    """Mate variables for one window with no circuit attached, and the bounds of the input domain."""
    mate: dict[int, MateVars] = {}
    bounds: list[z3.BoolRef] = []
    for t in range(1, stimulus.window + 1):
        var = MateVars(z3.Int(f"{prefix}!sector!{t}", ctx), z3.Int(f"{prefix}!proximity!{t}", ctx))
        mate[t] = var
        bounds += [var.sector >= 0, var.sector <= len(stimulus.sectors), var.proximity >= 1,
                   var.proximity <= stimulus.max_intensity]
    if mate:  # the tick's range-rate reading
        bounds += rate_bounds(stimulus, mate[1].sector, ctx)
    return mate, bounds


def situation_formula(shape: Shape, situation: Situation) -> z3.BoolRef:
    """The window is one of the situation's windows (:func:`verifier.concrete.stimulus.situation_tracks`)."""
    codes = sector_codes(shape.stimulus)
    parts = []
    for step, var in zip(situation.steps, shape.steps):
        if step.sector is None:
            parts.append(var.sector == 0)
        else:
            here = var.sector == codes[step.sector]
            parts.append(here if step.level is None else z3.And(here, var.proximity == step.level))
    return z3.And(*parts)


def least_window(solver: z3.Solver, stimulus: Stimulus, mate: Mapping[int, MateVars]) -> Track:
    """The lexicographically least window (per step: out of view first, then sectors in listing order
    and levels ascending) satisfying the (sat) ``solver``; the solver is left as it was."""
    track: list[tuple[str | None, int]] = []
    solver.push()
    for t in sorted(mate):
        var = mate[t]
        choices = [(0, 1)] + [(k, level) for k in range(1, len(stimulus.sectors) + 1)
                              for level in range(1, stimulus.max_intensity + 1)]
        for code, level in choices:
            fix = var.sector == 0 if code == 0 else z3.And(var.sector == code, var.proximity == level)
            solver.push()
            solver.add(fix)
            if solver.check() == z3.sat:
                solver.pop()
                solver.add(fix)
                track.append((None, 0) if code == 0 else (stimulus.sectors[code - 1], level))
                break
            solver.pop()
    solver.pop()
    return tuple(track)


def intent_overlaps(stimulus: Stimulus, intents: Sequence[Intent], situations: Sequence[Situation],
                    scenarios: Sequence[Scenario]) -> list[tuple[Intent, str, str]]:
    """For each intent, each pattern before it (earlier intents, situations, scenario classes in the general
    meaning) that intends another action and matches a window the intent matches: ``(intent, what,
    window)`` with the least such window.  One context; one query when nothing overlaps (every spec that
    loads), then one per pair."""
    ctx = z3.Context()
    mate, bounds = free_window(stimulus, ctx)
    shape = Shape(stimulus, mate, ctx)
    pairs: list[tuple[Intent, str, z3.BoolRef, z3.BoolRef]] = []
    for k, intent in enumerate(intents):
        mine = pattern_formula(shape, intent)
        pairs += [(intent, f"intent {o.id!r} ({o.action})", mine, pattern_formula(shape, o))
                  for o in intents[:k] if o.action != intent.action]
        pairs += [(intent, f"situation {q.id!r} ({q.action})", mine, situation_formula(shape, q))
                  for q in situations if q.action != intent.action and len(q.steps) == stimulus.window]
        pairs += [(intent, f"scenario {s.id!r}'s class {s.motion.horizontal.value} {s.motion.depth.value} ({s.action})",
                   mine, class_formula(shape, s.motion)) for s in scenarios if s.action != intent.action]
    if len(pairs) > 1:
        solver = z3.Solver(ctx=ctx)
        solver.add(*bounds, z3.Or(*[z3.And(mine, formula) for _, _, mine, formula in pairs]))
        if solver.check() == z3.unsat:
            return []
    found = []
    for intent, what, mine, formula in pairs:
        solver = z3.Solver(ctx=ctx)
        solver.add(*bounds, mine, formula)
        if solver.check() == z3.sat:
            found.append((intent, what, track_text(least_window(solver, stimulus, mate))))
    return found
