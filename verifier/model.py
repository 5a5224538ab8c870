"""The typed, immutable model of a vehicle spec.

Every node that came from text carries a :class:`Span`; spans never take part in
equality, so two models built from differently formatted text compare equal.
References between items are ids (strings); :mod:`verifier.lang.resolve` is the one
place where they are checked and turned into lookups.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from fractions import Fraction
from types import MappingProxyType
from dataclasses import field
from verifier.records import record


@record(order=True)
class Span:
    """A location in a source file (1-based line and column)."""

    file: str
    line: int
    column: int
    end_line: int = 0
    end_column: int = 0

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"


def _span() -> Span | None:
    return field(default=None, compare=False, repr=False)  # type: ignore[return-value]


class Sign(enum.Enum):
    """Direction of a wheel-speed change."""

    PLUS = "+"
    MINUS = "-"


CONTROL_TICK_S = 1.0
"""The control tick ``check``, ``fuzz`` and (by default) ``sim`` simulate the closed loop with, in seconds."""

OUTPUTS_GROUP = "outputs"
"""The name of the circuit's output neurons in a synth ``allow`` line (``allow depth -> outputs``)."""


@record(order=True)
class WheelAction:
    """A pair of wheel-speed changes, written ``(L-,R+)``."""

    left: str  # "+" or "-"
    right: str

    def __str__(self) -> str:
        return f"(L{self.left},R{self.right})"

    @staticmethod
    def parse(text: str) -> WheelAction:
        compact = "".join(text.split())
        # "(L-,R+)" -> left "-", right "+"
        return WheelAction(left=compact[2], right=compact[5])


class Horizontal(enum.Enum):
    RIGHT_TO_LEFT = "right_to_left"
    LEFT_TO_RIGHT = "left_to_right"


class Depth(enum.Enum):
    APPROACHING = "approaching"
    STRAIGHT = "straight"
    DISTANCING = "distancing"


@record
class Note:
    """A free-text provenance note (where a number came from, what was reconstructed)."""

    id: str
    text: str
    span: Span | None = _span()


@record
class Requirement:
    id: str
    text: str
    span: Span | None = _span()


@record
class Motion:
    horizontal: Horizontal
    depth: Depth


@record
class Scenario:
    id: str
    motion: Motion
    action: WheelAction
    requirements: tuple[str, ...]
    span: Span | None = _span()
    action_span: Span | None = _span()


@record
class SituationStep:
    """One step of a situation's window: the mate out of view (``sector`` None), or in ``sector``
    at proximity ``level`` (None: at any level ``1..max_intensity``)."""

    sector: str | None
    level: int | None
    span: Span | None = _span()


@record
class Situation:
    """A set of windows (one per way of filling in the steps' levels) on which the design must
    select ``action``: a behaviour demand beyond Table 1's scenarios (spec/SEMANTICS.md)."""

    id: str
    text: str
    steps: tuple[SituationStep, ...]
    action: WheelAction
    requirements: tuple[str, ...]
    span: Span | None = _span()
    action_span: Span | None = _span()

    def pattern(self) -> str:
        """The window as written, e.g. ``C C C C`` or ``R3 C _ _``."""
        return " ".join("_" if s.sector is None else f"{s.sector}{'' if s.level is None else s.level}"
                        for s in self.steps)


class Trend(enum.Enum):
    """The proximity trend over a window's in-view steps (spec/SEMANTICS.md, *Intent and exhaustiveness*)."""

    RISING = "rising"
    FALLING = "falling"
    CONSTANT = "constant"
    MIXED = "mixed"
    ANY = "any"


class Sweep(enum.Enum):
    """How a window's in-view sectors move (spec/SEMANTICS.md, *Intent and exhaustiveness*)."""

    RIGHT_TO_LEFT = "right_to_left"
    LEFT_TO_RIGHT = "left_to_right"
    STAYS = "stays"
    REVERSES = "reverses"
    ANY = "any"


@record
class PatternStep:
    """One step of an ``intent`` window: ``*`` (anything), ``?`` (in view anywhere), ``_`` (out of
    view) or a set of sectors, each at any level (None) or one level; a set may also allow ``_``."""

    text: str
    anything: bool = False
    any_in_view: bool = False
    out_of_view: bool = False
    sectors: tuple[tuple[str, int | None], ...] = ()
    span: Span | None = _span()


@record
class Intent:
    """What the design must select on every window of a pattern (``intent`` in the behaviour block):
    the windows whose steps match ``steps``, whose proximity trend is ``trend`` and whose sweep is ``sweep``."""

    id: str
    text: str
    steps: tuple[PatternStep, ...]
    trend: Trend
    action: WheelAction
    requirements: tuple[str, ...]
    span: Span | None = _span()
    action_span: Span | None = _span()
    sweep: Sweep = Sweep.ANY
    written: bool = True
    looming: tuple[str | None, ...] | None = None
    """The tick's range-rate levels the pattern admits (None in the tuple: no reading); None: any."""
    """Whether the spec gave a ``window`` line (without one every step is ``*``)."""

    def pattern(self) -> str:
        """The pattern as written, e.g. ``* * * * trend rising`` (``any window`` when nothing is given)."""
        parts = [" ".join(s.text for s in self.steps)] if self.written else []
        parts += [f"trend {self.trend.value}"] if self.trend is not Trend.ANY else []
        parts += [f"sweep {self.sweep.value}"] if self.sweep is not Sweep.ANY else []
        return " ".join(parts) or "any window"

    def windows(self) -> str:
        """The windows the pattern matches, in words: ``the windows * * C _`` or ``the windows with trend rising``."""
        return f"the windows {self.pattern()}" if self.written else f"the windows with {self.pattern()}"


@record
class RobustClaim:
    """``robust speeds LOW .. HIGH`` in the behaviour block: every scenario's class, crossed at any mate
    speed in ``[low, high]`` (sectors per step; Table 1's sweep is speed 1), yields the scenario's action
    (obligation ``robust/S``; spec/SEMANTICS.md, *Mate speed*)."""

    low: Fraction
    high: Fraction
    span: Span | None = _span()

    def text(self) -> str:
        return f"{_fraction_text(self.low)} .. {_fraction_text(self.high)}"


def _fraction_text(value: Fraction) -> str:
    return str(value.numerator) if value.denominator == 1 else f"{value.numerator}/{value.denominator}"


@record
class ExhaustiveClaim:
    """``exhaustive "text"`` in the behaviour block: the claim that the motion classes, intents and
    situations cover every window with the mate in view (obligation ``exhaustive``)."""

    text: str
    span: Span | None = _span()


@record
class ContractClause:
    """One ``assume`` or ``guarantee`` line of a contract: a name from a fixed vocabulary
    (spec/SEMANTICS.md, *Closed-loop contracts*), with a comparison (``>= 3``) or a range
    (``0.3 .. 0.8``) where the name takes one."""

    name: str
    op: str | None = None
    value: float | None = None
    high: float | None = None
    span: Span | None = _span()

    def text(self) -> str:
        """The clause as written, e.g. ``ticks >= 3`` or ``speed 0.3 .. 0.8``."""
        if self.high is not None:
            return f"{self.name} {self.value:g} .. {self.high:g}"
        if self.op is not None:
            return f"{self.name} {self.op} {self.value:g}"
        if self.value is not None:
            return f"{self.name} {self.value:g}"
        return self.name


EXPECTATION_SCOPES = ("check", "fuzz")
"""The deciders an expectation can be judged by: ``check`` (the spec's ``simulate`` motions) and ``fuzz``
(the motions ``bvverify fuzz`` draws); an expectation without ``on`` is judged by both."""


@record
class Expectation:
    """An expected finding declared in a contract: ``expect violated [on check|fuzz] "reason"``.

    The claim is known to be violated, for ``reason``; each decider in ``scopes`` must still find it
    violated (then the verdict is *expected*, neither a pass nor a failure) or the expectation is *stale*
    (a violation of the expectation).  A decider outside ``scopes`` gives its verdict unchanged
    (spec/SEMANTICS.md, *Expected findings*)."""

    verdict: str
    """``violated``, the only verdict an expectation may name."""
    reason: str
    scopes: tuple[str, ...] = EXPECTATION_SCOPES
    span: Span | None = _span()

    def judged_by(self, decider: str) -> bool:
        """Whether ``decider`` (``check`` or ``fuzz``) judges this expectation."""
        return decider in self.scopes

    def scope_text(self) -> str:
        """``check and fuzz``, ``check`` or ``fuzz``."""
        return " and ".join(self.scopes)


@record
class Source:
    """One input file as it was read: its path as shown, its ``role`` (``spec``, ``import``, ``mate`` or
    ``body``), its text (line ends normalised) and the sha256 of its bytes."""

    path: str
    role: str
    text: str
    sha256: str


STATISTICAL_DEFAULTS: Mapping[str, float] = MappingProxyType({"confidence": 0.95, "samples": 400, "seed": 0})
"""What a ``probability >= P`` line means where it omits ``confidence``, ``samples`` or ``seed``."""


@record
class StatisticalClaim:
    """A contract's ``probability >= P [confidence C] [samples N] [seed S]`` line: its guarantees hold
    with probability at least ``probability`` over the contract's sampled motions
    (spec/SEMANTICS.md, *Statistical guarantees*), decided at ``confidence`` from ``samples`` runs
    drawn with ``random.Random(seed)``: statistical evidence, never a proof."""

    probability: float
    confidence: float
    samples: int
    seed: int
    span: Span | None = _span()

    def text(self) -> str:
        """The line as resolved, defaults filled in, e.g. ``probability >= 0.9 confidence 0.95 samples 400 seed 1``."""
        return (f"probability >= {self.probability:g} confidence {self.confidence:g} "
                f"samples {self.samples} seed {self.seed}")


@record
class Contract:
    """A closed-loop claim in assume-guarantee form, checked on simulated (and fuzzed) runs:
    on every *episode* of the run (ticks where the mate approaches, or retreats, by geometry;
    or the whole run) that meets every assumption, every guarantee holds."""

    id: str
    text: str
    episode: str
    """``approach``, ``retreat`` or ``run`` (the whole run is one episode)."""
    assumptions: tuple[ContractClause, ...]
    guarantees: tuple[ContractClause, ...]
    requirements: tuple[str, ...]
    span: Span | None = _span()
    statistical: StatisticalClaim | None = None
    """Set when the guarantees are claimed with a probability (decided by statistical model checking,
    obligation ``statistical/ID``) instead of on every motion (``behaviour/ID``)."""
    expectation: Expectation | None = None
    """An expected finding declared on the contract (``expect violated ...``), if any."""

    def clause(self, name: str) -> ContractClause | None:
        """The assumption or guarantee called ``name``, if the contract has one."""
        return next((c for c in (*self.assumptions, *self.guarantees) if c.name == name), None)


@record
class Partition:
    id: str
    parent: str | None
    requirements: tuple[str, ...]
    span: Span | None = _span()


class SensorKind(enum.Enum):
    BEARING = "bearing"
    RANGE = "range"
    RATE = "rate"
    """Range rate (looming): reads 1 at step 1 when the tick's range-rate level is the sensor's."""
    WHEEL = "wheel"
    """Proprioception: reads the vehicle's own wheel-speed level at step 1 (forward or backward part)."""


WHEEL_SIDES = ("left", "right")
WHEEL_DIRECTIONS = ("forward", "backward")


@record
class Sensor:
    id: str
    kind: SensorKind
    sector: str | None  # bearing sensors watch one sector
    span: Span | None = _span()
    rate_level: str | None = None
    """A rate sensor's level, one of :attr:`Stimulus.rates`."""
    wheel: tuple[str, str] | None = None
    """A wheel sensor's ``(side, direction)``: ``left``/``right``, ``forward``/``backward``."""

    @property
    def per_tick(self) -> bool:
        """Whether the sensor reads the tick's context (read at step 1 only), not the mate per step."""
        return self.kind in (SensorKind.RATE, SensorKind.WHEEL)


@record
class Neuron:
    id: str
    partition: str | None
    threshold: int | None
    span: Span | None = _span()
    carry: int | None = None
    """A carried neuron's ceiling: its potential at the end of one control tick, capped at this, is its
    potential at the start of the next (spec/SEMANTICS.md, *Carried state*); None: starts every tick at 0."""
    threshold_span: Span | None = _span()
    """Where the threshold's value is written: the ``neuron`` line, or a circuit file's ``set threshold``."""


class SynapseKind(enum.Enum):
    EXCITATORY = "excitatory"
    INHIBITORY = "inhibitory"


@record
class Synapse:
    source: str
    target: str
    kind: SynapseKind
    magnitude: int
    delay: int
    span: Span | None = _span()

    @property
    def weight(self) -> int:
        """Signed weight: positive excitatory, negative inhibitory."""
        return self.magnitude if self.kind is SynapseKind.EXCITATORY else -self.magnitude


@record
class Circuit:
    sensors: tuple[Sensor, ...]
    neurons: tuple[Neuron, ...]
    synapses: tuple[Synapse, ...]
    outputs: tuple[str, ...]
    readout: int = 1
    """An output neuron is *true* when its final potential is at least this."""
    span: Span | None = _span()
    readout_span: Span | None = _span()


# Guards -------------------------------------------------------------------


@record
class Ref:
    name: str
    span: Span | None = _span()


@record
class Not:
    operand: Expr
    span: Span | None = _span()


@record
class BinOp:
    op: str  # "and", "or", "xor"
    left: Expr
    right: Expr
    span: Span | None = _span()


Expr = Ref | Not | BinOp


class ActuationMode(enum.Enum):
    EXCLUSIVE = "exclusive"
    """Cases are an unordered set whose guards must be mutually exclusive."""
    ORDERED = "ordered"
    """Cases are tried in order; the first whose guard holds wins."""


@record
class Case:
    action: WheelAction
    guard: Expr | None  # None: the ``otherwise`` case
    requirements: tuple[str, ...]
    span: Span | None = _span()

    @property
    def id(self) -> str:
        return "otherwise" if self.guard is None else str(self.action)


@record
class Actuation:
    mode: ActuationMode
    cases: tuple[Case, ...]
    span: Span | None = _span()


# Tables --------------------------------------------------------------------


@record
class Aggregate:
    id: str
    meaning: str
    function: str  # "sum" | "count_nonzero"
    columns: tuple[str, ...]  # empty: every column
    span: Span | None = _span()

    def value(self, table_columns: tuple[str, ...], final: Mapping[str, int]) -> int:
        """The aggregate of one row's final potentials (``columns``, or every column of the table): their sum,
        or how many are nonzero.  The one integer reading; :mod:`verifier.obligations.solver` states it in z3."""
        values = [final[c] for c in (self.columns or table_columns)]
        return sum(values) if self.function == "sum" else sum(1 for v in values if v != 0)


@record
class Cell:
    column: str
    value: int
    blank: bool  # printed blank in the source; read as 0
    span: Span | None = _span()


@record
class Row:
    scenario: str
    cells: tuple[Cell, ...]
    aggregates: tuple[Cell, ...]
    span: Span | None = _span()


@record
class Table:
    id: str
    title: str
    columns: tuple[str, ...]
    aggregates: tuple[Aggregate, ...]
    rows: tuple[Row, ...]
    span: Span | None = _span()


# Stimulus and synthesis -----------------------------------------------------


@record
class Stimulus:
    """How a mate motion becomes sensor input over the circuit's time window.

    The mate sweeps the bearing sectors one per step, starting at step 1, in
    ``sectors`` order for right-to-left motion and reversed for left-to-right;
    at each step of the sweep its proximity level is ``proximity[depth][k]``.
    After the sweep the mate is out of view (all sensors 0).
    """

    id: str
    window: int
    sectors: tuple[str, ...]  # listed right to left
    proximity: tuple[tuple[Depth, tuple[int, ...]], ...]
    max_intensity: int
    span: Span | None = _span()
    sectors_span: Span | None = _span()
    """The ``sectors`` line (where a wrong sector order is located)."""
    proximity_spans: tuple[Span | None, ...] = field(default=(), compare=False, repr=False)
    """The ``proximity`` line of each entry of ``proximity``, in the same order."""
    rates: tuple[str, ...] = ()
    """The range-rate levels, most approaching first (empty: the model has no range-rate channel)."""
    wheels: tuple[int, int] | None = None
    """The own wheel-speed levels ``low .. high`` (None: no proprioceptive channel)."""
    looming: tuple[tuple[Depth, tuple[str, ...]], ...] = ()
    """The range-rate levels a crossing of each depth reads (``looming DEPTH LEVEL ...``); a depth not
    listed reads any level."""

    def looming_of(self, depth: Depth) -> tuple[str, ...]:
        """The rate levels a Table 1 crossing of ``depth`` may read (every level when none is declared)."""
        for key, levels in self.looming:
            if key is depth:
                return levels
        return self.rates

    def levels(self, depth: Depth) -> tuple[int, ...]:
        for key, values in self.proximity:
            if key is depth:
                return values
        raise KeyError(depth)


@record
class Allow:
    sources: tuple[str, ...]  # groups: sensor kinds, partition ids, "outputs"
    targets: tuple[str, ...]
    min_delay: int | None
    max_delay: int | None
    span: Span | None = _span()


@record
class SynthTemplate:
    thresholds: tuple[int, int]
    magnitudes: tuple[int, int]
    delays: tuple[int, int]
    allows: tuple[Allow, ...]
    output_file: str | None
    output_span: Span | None = _span()
    span: Span | None = _span()
    requires: tuple[str, ...] = ()
    """Extra obligations the synthesized circuit must meet beyond the table's cells
    (``perception``: every clearly classified window yields its scenario's intended action;
    ``situations``: every window of every situation yields the situation's action; ``intent``: every window
    every intent's pattern matches yields the intent's action)."""
    excludes: tuple[str, ...] = ()
    """Partitions whose neurons synthesis leaves out (``exclude``): designed another way, they feed no
    synthesized neuron, and the synthesized circuit meets the table and the requirements without them."""
    exclude_span: Span | None = _span()


class Quantity(enum.Enum):
    """What an activity bound limits (spec/SEMANTICS.md, *Activity bounds*), over a run of ``steps`` steps."""

    SPIKES_PER_STEP = "spikes-per-step"
    """The number of neurons spiking at one step."""
    RATE = "rate"
    """The number of spikes one neuron fires over the run."""
    POTENTIAL = "potential"
    """The total potential at one step: the sum over all neurons of ``u_i(t)``, before the spike test."""


@record
class Bound:
    """One declared activity bound: ``quantity <= limit`` over every run of the bounds' ``steps``."""

    quantity: Quantity
    limit: int
    span: Span | None = _span()


@record
class Bounds:
    """The ``bounds`` block: the limits (each an obligation ``bound/QUANTITY``) and the run length."""

    limits: tuple[Bound, ...]
    steps: int
    """Steps of the run the limits are owed on, from rest: one control window (``check --activity K`` asks
    about runs of ``K`` windows, never reset, instead)."""
    span: Span | None = _span()


@record
class Vehicle:
    """A whole, resolved spec: the four phases and the links between them."""

    name: str
    file: str
    notes: tuple[Note, ...]
    requirements: tuple[Requirement, ...]
    scenarios: tuple[Scenario, ...]
    partitions: tuple[Partition, ...]
    circuit: Circuit
    actuation: Actuation
    tables: tuple[Table, ...]
    stimulus: Stimulus | None
    synth: SynthTemplate | None
    imports: tuple[str, ...] = ()
    simulations: tuple[tuple[str, Span | None], ...] = ()
    """Mate-motion files (paths as shown, with the ``simulate`` line) the ``behaviour`` claims are simulated on."""
    sources: tuple[Source, ...] = ()
    """Every input file as loading read it, each once, spec first: imports, mate motions, the body
    (:func:`verifier.lang.loader.load_spec`); checking reads no file (empty for a Vehicle built in code)."""
    models: str | None = None
    """The ``models/`` directory the spec's ``models/...`` paths were resolved against when it was loaded
    (absolute; ``--models DIR`` or the search rule of :func:`verifier.lang.loader.models_root`), or None."""
    situations: tuple[Situation, ...] = ()
    """Windows beyond Table 1 with a demanded action (``situation`` in the behaviour block)."""
    intents: tuple[Intent, ...] = ()
    """Window patterns with a demanded action (``intent`` in the behaviour block)."""
    exhaustive: ExhaustiveClaim | None = None
    """The behaviour block's claim that every window is classified (``exhaustive``), if it makes it."""
    robust: RobustClaim | None = None
    """The behaviour block's claim about the mate's speed (``robust speeds LOW .. HIGH``), if it makes it."""
    contracts: tuple[Contract, ...] = ()
    """Closed-loop claims checked on the ``simulations`` (``contract`` in the behaviour block)."""
    bounds: Bounds | None = None
    """Declared activity bounds (the ``bounds`` block), or None."""
    span: Span | None = _span()

    def neuron(self, name: str) -> Neuron:
        for neuron in self.circuit.neurons:
            if neuron.id == name:
                return neuron
        raise KeyError(name)

    def partition_members(self, partition: str) -> set[str]:
        """Neurons in the partition or in any partition within it."""
        inside = {partition}
        changed = True
        while changed:
            changed = False
            for p in self.partitions:
                if p.parent in inside and p.id not in inside:
                    inside.add(p.id)
                    changed = True
        return {n.id for n in self.circuit.neurons if n.partition in inside}

    def group_members(self, group: str) -> tuple[str, ...]:
        """The members of a synth ``allow`` group: the sensors of a kind, the neurons of a partition (and
        its sub-partitions), or the outputs (:data:`OUTPUTS_GROUP`)."""
        kinds = {k.value: k for k in SensorKind}
        if group in kinds:
            return tuple(s.id for s in self.circuit.sensors if s.kind is kinds[group])
        if group == OUTPUTS_GROUP:
            return self.circuit.outputs
        members = self.partition_members(group)
        return tuple(n.id for n in self.circuit.neurons if n.id in members)

    def exercisers(self) -> tuple[Scenario | Situation | Intent, ...]:
        """The behaviour items that exercise requirements: scenarios, then situations, then intents."""
        return (*self.scenarios, *self.situations, *self.intents)

    def scenario(self, name: str) -> Scenario:
        for scenario in self.scenarios:
            if scenario.id == name:
                return scenario
        raise KeyError(name)
