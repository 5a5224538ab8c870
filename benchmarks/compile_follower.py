"""Compile the follower controller (benchmarks/follower_design.py) into a spiking circuit and a wheel logic.

    .venv/bin/python benchmarks/compile_follower.py          # rewrite the two generated files
    .venv/bin/python benchmarks/compile_follower.py --check  # exit 1 if either file is out of date

Writes ``models/opportunist_follower/circuit.bvm`` (the whole circuit: sensors, neurons, synapses,
outputs) and the generated ``actuation`` block of ``spec/opportunist_follower.spec`` (between the
``# BEGIN generated actuation`` and ``# END generated actuation`` lines).  The design is by hand (this
file's tables); the script only expands them, so every number in the two files is traceable here.

The circuit, under the rules of spec/SEMANTICS.md (window 4, soft reset, floor at 0, readout >= 1):

* **Features** the logic reads are *integrator* outputs (threshold 1000, never spike): their final
  potential is the sum of what they received, so they are true iff some input arrived.  Window features
  (seen, inL/inC/inR, near, mid) integrate the bearing/range sensors or a detector's spikes; the
  per-tick features (rate levels, wheel-speed comparisons) integrate rate sensors or comparator
  neurons that spike at step 1 iff a linear form of the wheel levels reaches their threshold.  A
  detector of "level >= k at some step" (``det2``, ``det3``) sums the bearing sensors at delay 0 and
  subtracts the range sensor at delay 1: before its first spike its potential is the current level.
  ``firstR``, ``firstL``, ``firstNear`` read step 1 alone through a delay-3 synapse (later steps land after the window).
* **Memory** cells are carried neurons (``carry 1``, threshold 1, self-excitation +1 delay 1): a cell
  holding 1 spikes at step 1 (its *exposure*) and keeps spiking with potential 0, so without a write
  it ends at 0; a write of +2 at step 4 ends it at 1 or 2 (capped to 1 when carried).  So a cell's next
  value is exactly "a write arrived at step 4".  Every write comes from a *step-1 gate* through a
  delay-3 synapse: gates are threshold neurons over step-1 signals (sensors at step 1, comparators,
  cell exposures); only their step-1 spikes land inside the window, so whatever they do at later steps
  is lost.  Negation is inhibition, so every gate has a positive literal; ``ACT`` (anything at step 1)
  is the positive literal of the two updates that start from nothing (L from 0, the parity bit).
* **Counters** are unary: T >= j is cell ``T<j>`` (j = 1..4), L >= j is cell ``L<j>`` (j = 1..12).  L
  is cleared when the mate is seen at *any* step of the window by the latch ``SEEN`` inhibiting every
  L cell at delay 0 (the latch spikes at step 4 whenever the mate was seen by then).

What is simplified against ``Design`` (``CircuitDesign`` below is the design with exactly these
changes, and tests/test_follower.py holds the closed loop of the spec to it tick by tick):

1. lastL, lastR, lastFar and chase are written when the mate is in view at **step 1** (the tick's start),
   from its sector and level there (``Design``: seen at any step; lastL = in L and not in C over the window).
2. The straight 'hold' wiggle alternates on a parity bit P that toggles on every tick at which the
   wheels are level (l = r) -- the only ticks at which that hold can be taken; the 'pace' hold of a turn
   takes (L+,R+) when floor((l + r) / 2) is even, else (L-,R-), so it dithers between two speed levels
   without memory (``Design``: two bits that toggle only when their hold is taken, which would need the
   selected case inside the circuit).
3. A tick at which nothing at all is active (the mate out of view at step 1, both wheels at rest, every
   memory cell 0) leaves L and P as they are: a spiking circuit cannot start from silence.
4. A clean sweep across all three sectors within one window (Table 1's crossings) gets Table 1's action
   before every other case and without the limit guard (``sweep`` cases): at 0.25 s per window such a
   window needs a mate crossing 90 deg in 0.19 s, so the closed loop never meets one.

And one change of the design itself (not a simplification; ``Design(CHASE_SIDE=1)``):

5. The lost-far chase (Design's cases 3c-3e: the mate last seen at the far level with no threat;
   straighten, then (L+,R+) up to speed level 3) applies whichever sector the mate was last seen in, not
   only the centre.  Design turns toward a far mate lost at a side and dithers its speed there (pace
   hold): after an escape the vehicle follows near the 2 m edge, the mate leaves the range at a side and
   the vehicle turns on the spot while it walks away (Fig. 6's second retreat: following 0.019 m/s, in
   view 34 %); going straight ahead brings it back into range (0.095 m/s, 72 %).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT))

from follower_design import BACK, FWD, TL, TR, Design, Reading  # noqa: E402

CIRCUIT_FILE = ROOT / "models" / "opportunist_follower" / "circuit.bvm"
SPEC_FILE = ROOT / "spec" / "opportunist_follower.spec"
BEGIN, END = "# BEGIN generated actuation", "# END generated actuation"
T_MAX, L_MAX = 4, 12
INTEGRATOR = 1000  # threshold of an output that only integrates: it never spikes


# --------------------------------------------------------------------------------------------
# The reference: Design with the simplifications 1-4 of the module docstring

def sweep_action(track: tuple) -> str | None:
    """Table 1's action on a window in which the mate is seen in all three sectors, starting at a side."""
    sectors = {s for s, _ in track if s is not None}
    first, level = track[0]
    if sectors != {"R", "C", "L"} or first not in ("R", "L"):
        return None
    near = any(lv >= 3 for s, lv in track if s is not None)
    if near and level != 3:
        return BACK  # the level rises to 3: an approaching crossing
    return TL if first == "R" else TR


class CircuitDesign(Design):
    """``Design`` as the spiking circuit realizes it (module docstring, simplifications 1-4, change 5)."""

    def __init__(self, **params):
        super().__init__(**{"CHASE_SIDE": 1, **params})  # change 5: the lost-far chase at any side

    def reset(self) -> None:
        super().reset()
        self.P = False

    def hold_action(self, f, side: str | None = None) -> str:
        if (side == "L" and f["turnL"]) or (side == "R" and f["turnR"]):
            return FWD if self.even else BACK
        if f["turnL"]:
            return TR
        if f["turnR"]:
            return TL
        if f["v<=-4"]:
            return BACK
        return TL if self.P else TR

    def decide(self, r: Reading) -> str:
        f = self.features(r)
        p = self.p
        first, level = r.track[0]
        active = (first is not None or r.left != 0 or r.right != 0 or self.T > 0 or self.L > 0 or self.lastL
                  or self.lastR or self.lastFar or self.chase or self.P)
        threat = (f["rA"] and f["v<=0"]) or (f["rAF"] and not f["v>=2"]) or (f["v<=-3"] and f["seen"] and not f["rRF"]
                                                                                and not f["rNone"])
        self.T = min(p["T_MAX"], self.T + p["T_UP"]) if threat else max(0, self.T - 1)
        if f["rRF"] and f["v<=-3"]:
            self.T = 0
        if f["seen"]:
            self.L = 0
        elif active:
            self.L = min(p["L_MAX"], self.L + 1)
        if active:
            self.P = self.P != (r.left == r.right)
        self.even = ((r.left + r.right) // 2) % 2 == 0
        swept = sweep_action(r.track)
        if swept is not None:
            action, case = swept, "0 sweep (Table 1)"
        else:
            action, case = self.cases(f)
            guarded = self.guard(action, r)
            if guarded != action:
                action, case = guarded, case + " [limit guard]"
        self.used[case] = self.used.get(case, 0) + 1
        if first is not None:
            self.lastL, self.lastR, self.lastFar = first == "L", first == "R", level == 1
            self.chase = self.T == 0
        return action


# --------------------------------------------------------------------------------------------
# Guards: a tiny Boolean AST over the output neurons

@dataclass(frozen=True)
class Expr:
    op: str  # var, not, and, or, true, false
    args: tuple = ()
    name: str = ""

    def __and__(self, other: Expr) -> Expr:
        return conj(self, other)

    def __or__(self, other: Expr) -> Expr:
        return disj(self, other)

    def __invert__(self) -> Expr:
        if self.op == "true":
            return FALSE
        if self.op == "false":
            return TRUE
        if self.op == "not":
            return self.args[0]
        return Expr("not", (self,))

    def text(self) -> str:
        if self.op == "var":
            return self.name
        if self.op == "not":
            inner = self.args[0]
            return f"not {inner.text()}" if inner.op in ("var", "not") else f"not ({inner.text()})"
        return _balanced(self.op, list(self.args))

    def value(self, env: dict[str, bool]) -> bool:
        if self.op == "var":
            return env[self.name]
        if self.op == "not":
            return not self.args[0].value(env)
        if self.op == "and":
            return all(a.value(env) for a in self.args)
        if self.op == "or":
            return any(a.value(env) for a in self.args)
        return self.op == "true"


TRUE, FALSE = Expr("true"), Expr("false")


def _balanced(op: str, items: list[Expr]) -> str:
    """``a op b op c op d`` as ``(a op b) op (c op d)``: the guard's nesting depth grows with log n."""
    if len(items) == 1:
        item = items[0]
        return item.text() if item.op in ("var", "not") or item.op == op else f"({item.text()})"
    half = len(items) // 2
    left, right = _balanced(op, items[:half]), _balanced(op, items[half:])
    wrap = (lambda s: s) if len(items) <= 2 else (lambda s: f"({s})")
    return f"{wrap(left) if half > 1 else left} {op} {wrap(right) if len(items) - half > 1 else right}"


def _flat(op: str, parts: tuple[Expr, ...]) -> list[Expr]:
    out: list[Expr] = []
    for p in parts:
        out.extend(p.args if p.op == op else (p,))
    return out


def conj(*parts: Expr) -> Expr:
    if any(p.op == "false" for p in parts):
        return FALSE
    items = [p for p in _flat("and", parts) if p.op != "true"]
    return TRUE if not items else items[0] if len(items) == 1 else Expr("and", tuple(items))


def disj(*parts: Expr) -> Expr:
    if any(p.op == "true" for p in parts):
        return TRUE
    items = [p for p in _flat("or", parts) if p.op != "false"]
    return FALSE if not items else items[0] if len(items) == 1 else Expr("or", tuple(items))


def var(name: str) -> Expr:
    return Expr("var", name=name)


# The outputs the logic reads (feature -> output neuron)
seen, inL, inC, inR, near, mid = (var(n) for n in ("seen", "inL", "inC", "inR", "near", "mid"))
rany, ra, rr = var("rany"), var("ra"), var("rr")
v1, v2, v3, v4, vm1, vm4 = (var(n) for n in ("v1", "v2", "v3", "v4", "vm1", "vm4"))
turnL, turnR, l4, r4, lm4, rm4 = (var(n) for n in ("turnL", "turnR", "l4", "r4", "lm4", "rm4"))
T1, L12, lastL, lastR, lastFar, chase, P = (var(n) for n in ("T1", "L12", "lastL", "lastR", "lastFar", "chase", "P"))
R1, L1, N1 = var("firstR"), var("firstL"), var("firstNear")
vn1, vn3, vn5, vn7 = (var(n) for n in ("vn1", "vn3", "vn5", "vn7"))
# floor(v2 / 2) even, v2 = l + r: v2 in 0..1, 4..5, 8, -4..-3, -8..-7
even = (~vn1 & ~v1) | (v2 & ~v3) | v4 | (vn3 & ~vn5) | vn7


def hold(side_l: Expr, side_r: Expr) -> list[tuple[Expr, str]]:
    """``Design.hold_action`` with the parity bit P and the speed parity (simplification 2)."""
    keep = (side_l & turnL) | (side_r & turnR)
    return [(keep & even, FWD), (keep, BACK), (turnL, TR), (turnR, TL), (vm4, BACK), (P, TL), (TRUE, TR)]


def under(condition: Expr, cases: list[tuple[Expr, str]]) -> list[tuple[Expr, str]]:
    return [(condition & c, a) for c, a in cases]


def leaves() -> list[tuple[Expr, str]]:
    """``Design.cases`` flattened to (condition, action), first match wins, before the limit guard."""
    cases: list[tuple[Expr, str]] = [(T1, BACK), (near & ~rr, BACK)]
    lost = ~seen
    cases += under(lost & vm1 & ~L12, hold(FALSE, FALSE))
    cases += [(lost & vm1, FWD)]
    cases += under(lost & lastFar & chase,  # change 5: whichever side it was last seen at
                   [(turnL, TR), (turnR, TL), (~v3, FWD)] + hold(FALSE, FALSE))
    cases += [(lost & lastL & ~turnL, TL), (lost & lastR & ~turnR, TR),
              (lost & ~lastL & ~lastR & v1 & ~v2, FWD)]
    cases += under(lost, hold(lastL, ~lastL & lastR))
    cases += [(inL & ~inC & ~turnL, TL), (inR & ~inC & ~turnR, TR), (ra & v1, BACK),
              (inC & turnL, TR), (inC & turnR, TL), (~rany & ~mid & ~v1, FWD), (~rany | ra, BACK),
              (rr & ~v3, FWD), (rr & ~mid & ~v4, FWD)]
    cases += hold(~inC & inL, ~inC & ~inL & inR)
    return cases


def region(action: str) -> Expr:
    """Where the first matching leaf has ``action``: folded from the last leaf, c or E / not c and E."""
    e = FALSE
    for condition, a in reversed(leaves()):
        e = (condition | e) if a == action else (~condition & e)
    return e


def xor(a: Expr, b: Expr) -> Expr:
    return (a & ~b) | (~a & b)


def action_guards() -> dict[str, Expr]:
    """One guard per action: the sweep cases (unguarded), else the first leaf's action after
    ``Design.guard`` -- an action that would clip exactly one wheel is replaced: a speed change by the turn
    that brings the wheels together, a turn by the speed change away from the limit."""
    sweep = inR & inC & inL & (R1 | L1)
    rising = near & ~N1
    d = {a: region(a) for a in (FWD, BACK, TL, TR)}
    one = {FWD: xor(l4, r4), BACK: xor(lm4, rm4), TL: xor(lm4, r4), TR: xor(l4, rm4)}
    speed_clipped = (d[FWD] & one[FWD]) | (d[BACK] & one[BACK])
    turn_clipped = (d[TL] & one[TL]) | (d[TR] & one[TR])
    return {
        BACK: (sweep & rising) | (~sweep & ((d[BACK] & ~one[BACK]) | (turn_clipped & (l4 | r4)))),
        TL: (sweep & ~rising & R1) | (~sweep & ((d[TL] & ~one[TL]) | (speed_clipped & ~turnL))),
        TR: (sweep & ~rising & ~R1) | (~sweep & ((d[TR] & ~one[TR]) | (speed_clipped & turnL))),
    }


def actuation_text() -> str:
    g = action_guards()
    lines = [BEGIN, "# benchmarks/compile_follower.py: Design.cases (benchmarks/follower_design.py), first match wins,",
             "# each case's action after Design.guard (the limit guard), one guard per action.",
             "actuation ordered {",
             f"  case (L-,R-) when {g[BACK].text()}\n    traces RETREAT",
             f"  case (L-,R+) when {g[TL].text()}\n    traces FOLLOW, PERCEIVE",
             f"  case (L+,R-) when {g[TR].text()}\n    traces FOLLOW, PERCEIVE",
             "  otherwise (L+,R+) traces FOLLOW",
             "}", END]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# The circuit

class Circuit:
    def __init__(self) -> None:
        self.lines: list[str] = []
        self.outputs: list[str] = []

    def sensor(self, name: str, kind: str) -> None:
        self.lines.append(f"  sensor {name} {kind}")

    def neuron(self, name: str, part: str, threshold: int, carry: int | None = None,
               inputs: list[tuple[str, int, int]] = (), output: bool = False) -> str:
        self.lines.append(f"  neuron {name} in {part} threshold {threshold}" + (f" carry {carry}" if carry else ""))
        for source, weight, delay in inputs:
            self.synapse(source, name, weight, delay)
        if output:
            self.outputs.append(name)
        return name

    def synapse(self, source: str, target: str, weight: int, delay: int) -> None:
        kind = "excitatory" if weight > 0 else "inhibitory"
        self.lines.append(f"  synapse {source} -> {target} {kind} weight {abs(weight)} delay {delay}")

    def gate(self, name: str, part: str, positive: list[str], negative: list[str] = ()) -> str:
        """Step-1 gate: spikes at step 1 iff every positive source spikes then and no negative one does."""
        k = len(positive)
        return self.neuron(name, part, k, inputs=[(p, 1, 0) for p in positive] + [(n, -k, 0) for n in negative])

    def either(self, name: str, part: str, sources: list[str]) -> str:
        return self.neuron(name, part, 1, inputs=[(s, 1, 0) for s in sources])

    def text(self) -> str:
        return "\n".join(self.lines)


def build() -> Circuit:
    c = Circuit()
    add = c.lines.append
    add("  # sensors: the window (bearing per sector, range), the tick's range-rate level, the wheel levels")
    for sector in "RCL":
        c.sensor(f"b{sector}", f"bearing {sector}")
    c.sensor("rng", "range")
    for name, level in (("rAF", "approaching_fast"), ("rA", "approaching"), ("rS", "still"), ("rR", "receding"),
                        ("rRF", "receding_fast")):
        c.sensor(name, f"rate {level}")
    for name, side, way in (("lf", "left", "forward"), ("lb", "left", "backward"), ("rf", "right", "forward"),
                            ("rb", "right", "backward")):
        c.sensor(name, f"wheel {side} {way}")

    add("\n  # window features (integrators: true iff something arrived; threshold 1000, they never spike)")
    c.neuron("seen", "horizontal", INTEGRATOR, inputs=[("rng", 1, 0)], output=True)
    for sector in "LCR":
        c.neuron(f"in{sector}", "horizontal", INTEGRATOR, inputs=[(f"b{sector}", 1, 0)], output=True)
    bearings = [("bR", 1, 0), ("bC", 1, 0), ("bL", 1, 0), ("rng", -1, 1)]
    c.neuron("det3", "depth", 3, inputs=bearings)  # spikes at a step with level 3 (its potential is the level)
    c.neuron("det2", "depth", 2, inputs=bearings)  # ... level >= 2
    c.neuron("near", "depth", INTEGRATOR, inputs=[("det3", 1, 0)], output=True)
    c.neuron("mid", "depth", INTEGRATOR, inputs=[("det2", 1, 0)], output=True)
    add("  # step 1 only (a delay-3 synapse: later steps land after the window): Table 1's sweeps")
    c.neuron("firstR", "horizontal", INTEGRATOR, inputs=[("bR", 1, 3)], output=True)
    c.neuron("firstL", "horizontal", INTEGRATOR, inputs=[("bL", 1, 3)], output=True)
    c.neuron("firstNear", "depth", INTEGRATOR, inputs=[("det3", 1, 3)], output=True)

    add("\n  # range-rate features")
    c.neuron("rany", "looming", INTEGRATOR, inputs=[(s, 1, 0) for s in ("rAF", "rA", "rS", "rR", "rRF")], output=True)
    c.neuron("ra", "looming", INTEGRATOR, inputs=[("rAF", 1, 0), ("rA", 1, 0)], output=True)
    c.neuron("rr", "looming", INTEGRATOR, inputs=[("rR", 1, 0), ("rRF", 1, 0)], output=True)

    add("\n  # wheel features: comparators spike at step 1 iff v2 = l + r (or -v2, r - l, one wheel) reaches the threshold")
    forward = [("lf", 1, 0), ("rf", 1, 0), ("lb", -1, 0), ("rb", -1, 0)]
    backward = [("lf", -1, 0), ("rf", -1, 0), ("lb", 1, 0), ("rb", 1, 0)]
    comparators = {"cv0": (1, forward), "cv1": (2, forward), "cv2": (4, forward), "cv3": (6, forward),
                   "cv4": (8, forward), "cvm1": (2, backward), "cvm3": (6, backward), "cvm4": (8, backward),
                   "cvn1": (1, backward), "cvn3": (3, backward), "cvn5": (5, backward), "cvn7": (7, backward),
                   "cl4": (4, [("lf", 1, 0)]), "cr4": (4, [("rf", 1, 0)]), "clm4": (4, [("lb", 1, 0)]),
                   "crm4": (4, [("rb", 1, 0)])}
    for name, (threshold, inputs) in comparators.items():
        c.neuron(name, "proprioception", threshold, inputs=inputs)
    for out, cmp in (("v1", "cv1"), ("v2", "cv2"), ("v3", "cv3"), ("v4", "cv4"), ("vm1", "cvm1"), ("vm4", "cvm4"),
                     ("vn1", "cvn1"), ("vn3", "cvn3"), ("vn5", "cvn5"), ("vn7", "cvn7"),
                     ("l4", "cl4"), ("r4", "cr4"), ("lm4", "clm4"), ("rm4", "crm4")):
        c.neuron(out, "proprioception", INTEGRATOR, inputs=[(cmp, 1, 0)], output=True)
    c.neuron("turnL", "proprioception", INTEGRATOR, inputs=[("rf", 1, 0), ("lb", 1, 0), ("lf", -1, 0), ("rb", -1, 0)],
             output=True)
    c.neuron("turnR", "proprioception", INTEGRATOR, inputs=[("lf", 1, 0), ("rb", 1, 0), ("rf", -1, 0), ("lb", -1, 0)],
             output=True)

    add("\n  # memory cells: carry 1, threshold 1, self-excitation +1 delay 1; next value = a +2 write at step 4")
    cells = [f"T{j}" for j in range(1, T_MAX + 1)] + [f"L{j}" for j in range(1, L_MAX + 1)] + \
        ["lastL", "lastR", "lastFar", "chase", "P"]
    parts = {"T": "threat", "L": "lost", "P": "pacing"}
    for cell in cells:
        part = "lastseen" if cell.startswith("last") or cell == "chase" else parts[cell[0]]
        c.neuron(cell, part, 1, carry=1, inputs=[(cell, 1, 1)],
                 output=cell in ("T1", f"L{L_MAX}", "lastL", "lastR", "lastFar", "chase", "P"))

    add("\n  # step-1 gates (only their step-1 spikes reach a cell: delay 3)")
    c.neuron("s1", "memory", 1, inputs=[("rng", 1, 0)])  # the mate in view at step 1
    c.neuron("sR1", "memory", 1, inputs=[("bR", 1, 0)])
    c.neuron("sL1", "memory", 1, inputs=[("bL", 1, 0)])
    c.neuron("far1", "memory", 1, inputs=[("rng", 1, 0), ("det2", -5, 0)])  # in view at level 1
    c.either("ACT", "memory", ["s1", "lf", "lb", "rf", "rb", *cells])
    c.either("raAny", "threat", ["rAF", "rA"])
    c.either("rNotRF", "threat", ["rAF", "rA", "rS", "rR"])
    c.gate("th1", "threat", ["raAny"], ["cv0"])  # approaching and v2 <= 0
    c.gate("th2", "threat", ["rAF"], ["cv2"])  # approaching fast and not v2 >= 4
    c.gate("th3", "threat", ["cvm3", "rNotRF"])  # backing at v2 <= -6 and a rate, not receding fast
    c.either("threat", "threat", ["th1", "th2", "th3"])
    c.gate("clear", "threat", ["rRF", "cvm3"])  # receding fast while backing fast: T = 0
    # T' >= j: threat ? T >= j - 2 : T >= j + 1, and not clear
    c.either("o1", "threat", ["threat", "T2"])
    c.gate("wT1", "threat", ["o1"], ["clear"])
    c.either("o2", "threat", ["threat", "T3"])
    c.gate("wT2", "threat", ["o2"], ["clear"])
    c.gate("a3", "threat", ["threat", "T1"])
    c.gate("b3", "threat", ["T4"], ["threat"])
    c.either("o3", "threat", ["a3", "b3"])
    c.gate("wT3", "threat", ["o3"], ["clear"])
    c.gate("a4", "threat", ["threat", "T2"])
    c.gate("wT4", "threat", ["a4"], ["clear"])
    # L' = 0 if seen (the latch below), else min(12, L + 1): L1 <- ACT, Lj <- L(j-1), L12 <- L11 or L12
    c.neuron("SEEN", "lost", 1, inputs=[("rng", 1, 0), ("SEEN", 1, 1)])
    writes = {f"T{j}": f"wT{j}" for j in range(1, T_MAX + 1)}
    writes["L1"] = "ACT"
    for j in range(2, L_MAX):
        writes[f"L{j}"] = f"L{j - 1}"
    writes[f"L{L_MAX}"] = c.either("wL12", "lost", [f"L{L_MAX - 1}", f"L{L_MAX}"])
    # the mate's side, distance and the threat where it was last in view at step 1
    c.gate("kL", "lastseen", ["lastL"], ["s1"])
    writes["lastL"] = c.either("wlastL", "lastseen", ["sL1", "kL"])
    c.gate("kR", "lastseen", ["lastR"], ["s1"])
    writes["lastR"] = c.either("wlastR", "lastseen", ["sR1", "kR"])
    c.gate("kF", "lastseen", ["lastFar"], ["s1"])
    writes["lastFar"] = c.either("wlastFar", "lastseen", ["far1", "kF"])
    c.gate("kC", "lastseen", ["chase"], ["s1"])
    c.gate("sC", "lastseen", ["s1"], ["wT1"])
    writes["chase"] = c.either("wchase", "lastseen", ["sC", "kC"])
    # P' = P xor (l = r): the comparators ctL, ctR spike at step 1 iff r > l, l > r
    c.neuron("ctL", "pacing", 1, inputs=[("rf", 1, 0), ("lb", 1, 0), ("lf", -1, 0), ("rb", -1, 0)])
    c.neuron("ctR", "pacing", 1, inputs=[("lf", 1, 0), ("rb", 1, 0), ("rf", -1, 0), ("lb", -1, 0)])
    c.either("turning", "pacing", ["ctL", "ctR"])
    c.gate("pLevel", "pacing", ["ACT"], ["turning", "P"])
    c.gate("pKeep", "pacing", ["P", "turning"])
    writes["P"] = c.either("wP", "pacing", ["pLevel", "pKeep"])
    add("\n  # writes: +2 at step 4; the latch SEEN clears every L cell when the mate is seen at any step")
    for cell, source in writes.items():
        c.synapse(source, cell, 2, 3)
    for j in range(1, L_MAX + 1):
        c.synapse("SEEN", f"L{j}", -100, 0)
    add("")
    for k in range(0, len(c.outputs), 10):
        add("  output " + ", ".join(c.outputs[k:k + 10]))
    return c


def circuit_text() -> str:
    head = ("# Generated by benchmarks/compile_follower.py from its tables (designed by hand); do not edit.\n"
            "# The follower design of benchmarks/follower_design.py as a spiking circuit: feature outputs,\n"
            "# unary counters T (threat) and L (ticks lost) and bits in carried cells (the script's docstring).\n")
    return head + "circuit {\n" + build().text() + "\n}\n"


def spec_with_actuation(spec: str) -> str:
    start, end = spec.index(BEGIN), spec.index(END) + len(END) + 1
    return spec[:start] + actuation_text() + spec[end:]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if a generated file is out of date")
    args = parser.parse_args()
    spec = SPEC_FILE.read_text("utf-8")
    wanted = {CIRCUIT_FILE: circuit_text(), SPEC_FILE: spec_with_actuation(spec)}
    stale = [p for p, text in wanted.items() if not p.exists() or p.read_text("utf-8") != text]
    if args.check:
        for p in stale:
            print(f"{p.relative_to(ROOT)} is out of date: run benchmarks/compile_follower.py")
        return 1 if stale else 0
    for p in stale:
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(wanted[p], "utf-8")
        print(f"wrote {p.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
