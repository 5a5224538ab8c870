"""Name resolution and validation: raw declarations -> a :class:`~verifier.model.Vehicle`.

This is the one place where references between items are checked.  Every
problem found is collected, so a user sees all of them at once.
"""

from __future__ import annotations

from fractions import Fraction
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol, TypeVar

from verifier import limits as input_limits
from verifier import model as m
from verifier.lang import parser as p
from verifier.errors import Diagnostic, SpecError
from verifier.model import Span
from verifier.records import record


@record
class SpecLimits:
    """Size limits a spec must respect; each error names the limit it broke."""

    neurons: int = input_limits.NEURONS
    synapses: int = input_limits.SYNAPSES
    window: int = input_limits.WINDOW
    delay: int = input_limits.DELAY
    weight: int = input_limits.WEIGHT
    threshold: int = input_limits.THRESHOLD
    cell: int = input_limits.CELL
    sectors: int = input_limits.SECTORS
    intensity: int = input_limits.INTENSITY
    class_windows: int = input_limits.CLASS_WINDOWS
    neuron_steps: int = input_limits.NEURON_STEPS
    synapse_steps: int = input_limits.SYNAPSE_STEPS
    bound_steps: int = input_limits.BOUND_STEPS
    bound_limit: int = input_limits.BOUND_LIMIT
    intents: int = input_limits.INTENTS
    rate_levels: int = input_limits.RATE_LEVELS
    wheel_level: int = input_limits.WHEEL_LEVEL
    carry: int = input_limits.CARRY


SPEC_LIMITS = SpecLimits()
SYNTH_REQUIREMENTS = ("perception", "situations", "intent")
"""What a synth block may ``require`` beyond the table's cells."""
MODEL_FILE_KINDS = (p.CircuitDecl, p.StimulusDecl, m.Note, p.ImportDecl, p.PartitionsDecl)


@dataclass(slots=True)
class _Collector:
    diagnostics: list[Diagnostic] = field(default_factory=list)

    def error(self, span: Span | None, message: str, *notes: str) -> None:
        self.diagnostics.append(Diagnostic(span, message, tuple(notes)))


def _suggest(name: str, known: Iterable[str]) -> tuple[str, ...]:
    known = sorted(set(known))
    if not known:
        return ()
    close = [k for k in known if k.lower() == name.lower() or (len(name) > 2 and (name in k or k in name))]
    if close:
        return (f"did you mean {close[0]!r}?",)
    shown = ", ".join(known[:12]) + (", ..." if len(known) > 12 else "")
    return (f"known: {shown}",)


def _unique(items: Sequence[tuple[str, Span | None]], what: str, out: _Collector) -> dict[str, Span | None]:
    seen: dict[str, Span | None] = {}
    for name, span in items:
        if name in seen:
            first = seen[name]
            out.error(span, f"duplicate {what} {name!r}", f"first declared at {first}" if first else "declared before")
        else:
            seen[name] = span
    return seen


_LinkCheck = Callable[[Iterable[p.Named], str], tuple[str, ...]]
"""``check(refs, who)``: the names of the requirements ``who`` links to; each unknown one is an error."""


class _Spanned(Protocol):
    @property
    def span(self) -> Span | None: ...


_Block = TypeVar("_Block", bound=_Spanned)
_E = TypeVar("_E")


def _first_of(blocks: Sequence[_Block], what: str, out: _Collector) -> _Block | None:
    """The first of ``blocks`` (None if there is none); each later one is an error: ``more than one WHAT``."""
    for extra in blocks[1:]:
        out.error(extra.span, f"more than one {what}", f"the first is at {blocks[0].span}")
    return blocks[0] if blocks else None


def resolve(files: Sequence[p.ParsedFile], limits: SpecLimits = SPEC_LIMITS, require_thresholds: bool = True,
            simulations: Sequence[tuple[str, Span | None]] = ()) -> m.Vehicle:
    """Check every reference in ``files`` (the spec first, then its imports) and build the model.

    ``require_thresholds=False`` is for synthesis, which is what supplies them.  ``simulations``: the
    mate files of the spec's ``simulate`` lines as the loader found them on disk (path as shown, line).
    Every problem found is collected and raised at the end as one :class:`SpecError`.
    """
    out = _Collector()
    main = files[0]
    decls: list[p.Declaration] = [d for f in files for d in f.declarations]
    behaviour = [d for d in decls if isinstance(d, p.BehaviourDecl)]
    _check_model_files(files[1:], out)
    vehicle = _the_vehicle(main, out)
    notes = tuple(d for d in decls if isinstance(d, m.Note))
    _unique([(n.id, n.span) for n in notes], "note", out)

    requirements = tuple(r for d in behaviour for r in d.requirements)
    check_requirements = _requirement_links(_unique([(r.id, r.span) for r in requirements], "requirement", out), out)
    scenarios, scenario_ids = _resolve_scenarios([s for d in behaviour for s in d.scenarios], check_requirements, out)
    partitions, partition_ids = _resolve_partitions(
        [q for d in decls if isinstance(d, p.PartitionsDecl) for q in d.partitions], check_requirements, out)

    stimulus_decl = _first_of([d for d in decls if isinstance(d, p.StimulusDecl)], "stimulus model", out)
    stimulus = _resolve_stimulus(stimulus_decl, out, limits) if stimulus_decl is not None else None
    circuit = _resolve_circuit([d for d in decls if isinstance(d, p.CircuitDecl)], partition_ids, stimulus, out, limits,
                               main.file, require_thresholds)
    if stimulus is not None:
        _check_unrolled_size(stimulus, circuit, out, limits)
    actuation = _the_actuation(decls, main.file, circuit, check_requirements, out)
    tables = _resolve_tables([d for d in decls if isinstance(d, p.TableDecl)], circuit, scenario_ids, out, limits)
    if scenarios and stimulus is None:
        out.error(scenarios[0].span, "scenarios need a stimulus model to become sensor input",
                  'import one, e.g.: import "models/stimulus/crossing.bvm"')

    situations = _resolve_situations([q for d in behaviour for q in d.situations], stimulus, check_requirements, out)
    declared = [q for d in behaviour for q in d.intents]
    if len(declared) > limits.intents:
        out.error(declared[limits.intents].span, f"more than {limits.intents} intents",
                  "an intent may list several sectors per step (R|C) and leave steps open (*)")
        declared = declared[:limits.intents]
    intents = _resolve_intents(declared, stimulus, check_requirements, out)
    robust = _resolve_robust([r for d in behaviour for r in d.robust], stimulus, out)
    claims = [c for d in behaviour for c in d.exhaustive]
    for extra in claims[1:]:
        out.error(extra.span, "the behaviour claims exhaustiveness twice", "keep one exhaustive line")
    if claims and stimulus is None:
        out.error(claims[0].span, "exhaustive needs a stimulus model (its windows are the stimulus model's)",
                  'import one, e.g.: import "models/stimulus/crossing.bvm"')
    if stimulus is not None and not out.diagnostics:
        _check_intent_overlaps(intents, situations, scenarios, stimulus, out)
    contracts = _resolve_contracts([c for d in behaviour for c in d.contracts], check_requirements, out)
    _check_simulations_have_contracts([s for d in behaviour for s in d.simulations], contracts, out)
    _check_expectations_judged([s for d in behaviour for s in d.simulations], contracts, out)
    synth = _the_synth(main, behaviour, circuit, partition_ids, out, limits)
    bounds_decl = _first_of([d for d in main.declarations if isinstance(d, p.BoundsDecl)], "bounds block", out)
    activity = _resolve_bounds(bounds_decl, stimulus, circuit, out, limits) if bounds_decl is not None else None

    if out.diagnostics:
        raise SpecError(out.diagnostics, {f.file: f.text for f in files})
    return m.Vehicle(
        name=vehicle.name if vehicle is not None else "unnamed",
        file=main.file,
        notes=notes,
        requirements=requirements,
        scenarios=tuple(scenarios),
        partitions=tuple(partitions),
        circuit=circuit,
        actuation=actuation,
        tables=tables,
        stimulus=stimulus,
        synth=synth,
        imports=tuple(f.file for f in files[1:]),
        simulations=tuple(simulations),
        situations=situations,
        intents=intents,
        exhaustive=claims[0] if claims else None,
        robust=robust,
        contracts=contracts,
        bounds=activity,
        span=vehicle.span if vehicle is not None else None,
    )


def _check_model_files(imported: Sequence[p.ParsedFile], out: _Collector) -> None:
    """An imported (model) file declares only the kinds of :data:`MODEL_FILE_KINDS`."""
    for f in imported:
        for d in f.declarations:
            if not isinstance(d, MODEL_FILE_KINDS):
                kind = type(d).__name__.removesuffix("Decl").lower()
                out.error(d.span, f"a model file may not declare a {kind}",
                          "model files hold circuit, stimulus, partitions and note blocks; move it to the spec")


def _the_vehicle(main: p.ParsedFile, out: _Collector) -> p.VehicleDecl | None:
    """The spec's one ``vehicle`` line; none (then None) or more than one is an error."""
    vehicles = [d for d in main.declarations if isinstance(d, p.VehicleDecl)]
    if not vehicles:
        out.error(Span(main.file, 1, 1), "the spec does not name its vehicle", "add a line such as: vehicle Opportunist")
        return None
    for extra in vehicles[1:]:
        out.error(extra.span, "a spec names exactly one vehicle", f"first named at {vehicles[0].span}")
    return vehicles[0]


def _requirement_links(req_ids: Mapping[str, Span | None], out: _Collector) -> _LinkCheck:
    """The check of requirement links against the declared requirements ``req_ids``."""

    def check_requirements(refs: Iterable[p.Named], where: str) -> tuple[str, ...]:
        names = []
        for ref in refs:
            if ref.name not in req_ids:
                out.error(ref.span, f"{where} links to requirement {ref.name!r}, which does not exist",
                          *_suggest(ref.name, req_ids))
            names.append(ref.name)
        return tuple(names)

    return check_requirements


def _resolve_scenarios(raw: Sequence[p.ScenarioDecl], check_requirements: _LinkCheck,
                       out: _Collector) -> tuple[list[m.Scenario], dict[str, Span | None]]:
    """Each ``scenario``: exactly one motion and one intended action.

    Returns the scenarios that have both, and every declared scenario id (first declaration's span).
    """
    scenario_ids = _unique([(s.id, s.span) for s in raw], "scenario", out)
    scenarios: list[m.Scenario] = []
    for s in raw:
        if not s.motions:
            out.error(s.span, f"scenario {s.id!r} has no motion", "add e.g.: motion right_to_left approaching")
        if not s.actions:
            out.error(s.span, f"scenario {s.id!r} has no intended action", "add e.g.: action (L-,R-)")
        for _, span in s.motions[1:]:
            out.error(span, f"scenario {s.id!r} has more than one motion")
        for _, span in s.actions[1:]:
            out.error(span, f"scenario {s.id!r} has more than one intended action")
        reqs = check_requirements(s.exercises, f"scenario {s.id!r}")
        if s.motions and s.actions:
            scenarios.append(m.Scenario(s.id, s.motions[0][0], s.actions[0][0], reqs, s.span, s.actions[0][1]))
    return scenarios, scenario_ids


def _resolve_partitions(raw: Sequence[p.PartitionDecl], check_requirements: _LinkCheck,
                        out: _Collector) -> tuple[list[m.Partition], dict[str, Span | None]]:
    """Each partition: its parent (``within``) is a partition, and the hierarchy has no cycle.

    Returns the partitions and every declared partition id (first declaration's span).
    """
    partition_ids = _unique([(q.id, q.span) for q in raw], "partition", out)
    partitions: list[m.Partition] = []
    parents: dict[str, str] = {}
    for q in raw:
        parent = None
        if q.parent is not None:
            if q.parent.name not in partition_ids:
                out.error(q.parent.span, f"partition {q.id!r} is within {q.parent.name!r}, which is not a partition",
                          *_suggest(q.parent.name, partition_ids))
            else:
                parent = q.parent.name
                parents[q.id] = parent
        reqs = check_requirements(q.realizes, f"partition {q.id!r}")
        partitions.append(m.Partition(q.id, parent, reqs, q.span))
    _report_partition_cycles(parents, partition_ids, out)
    return partitions, partition_ids


def _report_partition_cycles(parents: Mapping[str, str], partition_ids: Mapping[str, Span | None],
                             out: _Collector) -> None:
    """Each cycle of the ``within`` relation (child -> parent), reported once: at the first partition by name
    whose chain of parents runs into it."""
    reported: set[str] = set()
    for start in sorted(parents):
        chain = [start]
        node = start
        while node in parents:
            node = parents[node]
            if node in chain:
                cycle = chain[chain.index(node):] + [node]
                if not reported.intersection(cycle):
                    out.error(partition_ids[start], "the partition hierarchy has a cycle: " + " within ".join(cycle),
                              "a partition may not be within itself, directly or through others")
                    reported.update(cycle)
                break
            chain.append(node)


def _the_actuation(decls: Sequence[p.Declaration], main_file: str, circuit: m.Circuit, check_requirements: _LinkCheck,
                   out: _Collector) -> m.Actuation:
    """The one ``actuation`` block, resolved; none (then an empty exclusive logic) or more than one is an error."""
    first = _first_of([d for d in decls if isinstance(d, p.ActuationDecl)], "actuation block", out)
    if first is None:
        out.error(Span(main_file, 1, 1), "the spec has no actuation block",
                  "add: actuation exclusive { case (L-,R-) when ... otherwise (L+,R+) }")
        return m.Actuation(m.ActuationMode.EXCLUSIVE, ())
    return _resolve_actuation(first, circuit, check_requirements, out)


def _resolve_tables(raw: Sequence[p.TableDecl], circuit: m.Circuit, scenario_ids: dict[str, Span | None],
                    out: _Collector, limits: SpecLimits) -> tuple[m.Table, ...]:
    """Every table, with distinct ids; columns name the circuit's neurons, rows its scenarios."""
    _unique([(t.id, t.span) for t in raw], "table", out)
    neuron_ids = {n.id for n in circuit.neurons}
    return tuple(_resolve_table(t, neuron_ids, scenario_ids, out, limits) for t in raw)


def _check_simulations_have_contracts(simulate_lines: Sequence[p.ImportDecl], contracts: Sequence[m.Contract],
                                      out: _Collector) -> None:
    """A ``simulate`` line needs a contract to check on the motion it names."""
    if simulate_lines and not contracts:
        out.error(simulate_lines[0].span, "a simulated motion needs a contract to check on it",
                  "declare one in the behaviour block, e.g.: contract no-collision { episode run  "
                  "guarantee clearance > 0.2  exercises RETREAT }")


def _the_synth(main: p.ParsedFile, behaviour: Sequence[p.BehaviourDecl], circuit: m.Circuit,
               partition_ids: dict[str, Span | None], out: _Collector, limits: SpecLimits) -> m.SynthTemplate | None:
    """The spec's one ``synth`` block (None if it has none), resolved; ``require situations`` needs a situation,
    ``require intent`` an intent."""
    first = _first_of([d for d in main.declarations if isinstance(d, p.SynthDecl)], "synth block", out)
    if first is None:
        return None
    synth = _resolve_synth(first, circuit, partition_ids, out, limits)
    declared = any(d.situations for d in behaviour)
    intents = any(d.intents for d in behaviour)
    for req in first.requires:
        if req.name == "situations" and not declared:
            out.error(req.span, "require situations, but the behaviour block declares no situation",
                      "add e.g.: situation frontal { window C C C C  action (L-,R-)  exercises RETREAT }")
        if req.name == "intent" and not intents:
            out.error(req.span, "require intent, but the behaviour block declares no intent",
                      "add e.g.: intent approach { trend rising  action (L-,R-)  exercises RETREAT }")
    return synth


BOUND_QUANTITIES = tuple(q.value for q in m.Quantity)


def _resolve_bounds(d: p.BoundsDecl, stimulus: m.Stimulus | None, circuit: m.Circuit, out: _Collector,
                    limits: SpecLimits) -> m.Bounds:
    """The ``bounds`` block: known quantities, each once, as ``<=`` limits, owed over one control window."""
    if stimulus is None:
        out.error(d.span, "activity bounds need a stimulus model: they are owed over every input it allows",
                  'import one, e.g.: import "models/stimulus/crossing.bvm"')
    window = stimulus.window if stimulus is not None else 1
    for _, span in d.steps:
        out.error(span, "a bound is owed over one control window from rest; a bounds block gives no steps",
                  "drop the steps line; runs of several windows, never reset, are `bvverify check --activity K` "
                  "(spec/SEMANTICS.md, Activity bounds)")
    if not d.limits:
        out.error(d.span, "the bounds block declares no limit",
                  f"add e.g.: spikes-per-step <= 4  (quantities: {', '.join(BOUND_QUANTITIES)})")
    seen: dict[str, Span | None] = {}
    declared: list[m.Bound] = []
    for item in d.limits:
        name = item.quantity.name
        if name not in BOUND_QUANTITIES:
            out.error(item.quantity.span, f"{name!r} is not a quantity a bound can limit",
                      *_suggest(name, BOUND_QUANTITIES))
            continue
        if item.op.name != "<=":
            out.error(item.op.span, f"a bound is an upper limit: write {name} <= N, not {name} {item.op.name} N")
            continue
        if name in seen:
            out.error(item.quantity.span, f"the bound on {name} is given twice", f"first given at {seen[name]}")
            continue
        seen[name] = item.quantity.span
        if not 0 <= item.limit <= limits.bound_limit:
            out.error(item.limit_span, f"limit {item.limit} is out of range 0..{limits.bound_limit}")
        declared.append(m.Bound(m.Quantity(name), item.limit, item.quantity.span))
    order = {q: k for k, q in enumerate(m.Quantity)}
    declared.sort(key=lambda b: order[b.quantity])
    return m.Bounds(tuple(declared), window, d.span)


CONTRACT_EPISODES = ("approach", "retreat", "run")
# name -> (what follows it: "none" | "compare" | "range", allowed comparisons, allowed on episodes)
_Vocabulary = dict[str, tuple[str, tuple[str, ...], tuple[str, ...]]]
CONTRACT_ASSUMPTIONS: _Vocabulary = {
    "ticks": ("compare", (">=",), ("approach", "retreat")),
    "start-in-view": ("none", (), ("approach", "retreat")),
    "speed": ("range", (), ("approach", "retreat")),
    "settle": ("value", (), ("approach", "retreat")),
}
CONTRACT_GUARANTEES: _Vocabulary = {
    "escape-faster": ("none", (), ("approach",)),
    "follow-toward": ("none", (), ("retreat",)),
    "follow-slower": ("none", (), ("retreat",)),
    "in-view": ("compare", (">=",), ("approach", "retreat", "run")),
    "clearance": ("compare", (">",), ("approach", "retreat", "run")),
}
_CLAUSE_USAGE = {"compare": "{name} {op} NUMBER", "range": "{name} LOW .. HIGH", "value": "{name} NUMBER",
                 "none": "{name}"}


def _resolve_contracts(raw: Sequence[p.ContractDecl],
                       check_requirements: _LinkCheck, out: _Collector) -> tuple[m.Contract, ...]:
    """Each ``contract``: one ``episode`` kind, assumptions and guarantees from a fixed vocabulary
    (spec/SEMANTICS.md, *Closed-loop contracts*), at least one guarantee."""
    _unique([(c.id, c.span) for c in raw], "contract", out)
    result = []
    for c in raw:
        where = f"contract {c.id!r}"
        reqs = check_requirements(c.exercises, where)
        if not c.episodes:
            out.error(c.span, f"{where} has no episode", "add one of: episode approach | episode retreat | episode run")
            continue
        for extra in c.episodes[1:]:
            out.error(extra.span, f"{where} has more than one episode line")
        episode = c.episodes[0]
        if episode.name not in CONTRACT_EPISODES:
            out.error(episode.span, f"{where}: unknown episode kind {episode.name!r}",
                      "one of: " + ", ".join(CONTRACT_EPISODES))
            continue
        if not c.guarantees:
            out.error(c.span, f"{where} guarantees nothing", "add e.g.: guarantee clearance > 0.2")
        ok = True
        for clauses, vocabulary, word in ((c.assumptions, CONTRACT_ASSUMPTIONS, "assumption"),
                                          (c.guarantees, CONTRACT_GUARANTEES, "guarantee")):
            seen: set[str] = set()
            for clause in clauses:
                ok &= _check_clause(clause, vocabulary, word, episode.name, where, out)
                if clause.name in seen:
                    out.error(clause.span, f"{where}: {word} {clause.name!r} given twice")
                    ok = False
                seen.add(clause.name)
        well_formed, statistical = _resolve_statistical(c.statistical, where, out)
        expectation = _resolve_expectation(c.expectations, where, out)
        if statistical is not None and expectation is not None:
            out.error(expectation.span, f"{where}: a statistical guarantee carries no expected finding",
                      "the estimate decides it (statistical/ID): drop the expect line, or the probability line")
            well_formed = False
        if ok and well_formed:
            result.append(m.Contract(c.id, c.text, episode.name, c.assumptions, c.guarantees, reqs, c.span,
                                     statistical=statistical, expectation=expectation))
    return tuple(result)


def _resolve_statistical(raw: Sequence[p.StatisticalDecl], where: str,
                         out: _Collector) -> tuple[bool, m.StatisticalClaim | None]:
    """A contract's ``probability >= P [confidence C] [samples N] [seed S]`` line (at most one), its
    defaults filled in (:data:`~verifier.model.STATISTICAL_DEFAULTS`): (whether it is well formed, the claim or None)."""

    if not raw:
        return True, None
    for extra in raw[1:]:
        out.error(extra.span, f"{where} has more than one probability line")
    line = raw[0]
    ok = len(raw) == 1
    if line.op != ">=":
        out.error(line.span, f"{where}: a statistical guarantee claims a lower bound: probability >= P, not "
                  f"probability {line.op} P")
        ok = False
    if not 0.0 < line.probability < 1.0:
        out.error(line.value_span, f"{where}: probability {line.probability:g} is outside (0, 1)",
                  "a statistical guarantee claims 0 < P < 1; a claim on every motion has no probability line")
        ok = False
    values: dict[str, float] = {}
    for option in line.options:
        if option.name in values:
            out.error(option.span, f"{where}: {option.name} given twice")
            ok = False
        values[option.name] = option.value
        if option.name == "confidence" and not 0.0 < option.value < 1.0:
            out.error(option.span, f"{where}: confidence {option.value:g} is outside (0, 1)", "e.g. confidence 0.95")
            ok = False
        if option.name == "samples" and not 1 <= option.value <= input_limits.STATISTICAL_SAMPLES:
            out.error(option.span, f"{where}: samples {option.value:.0f} is outside 1 .. {input_limits.STATISTICAL_SAMPLES:,}",
                      "the number of closed-loop runs the estimate rests on (spec/README.md, SpecLimits)")
            ok = False
        if option.name == "seed" and not 0 <= option.value <= input_limits.STATISTICAL_SEED:
            out.error(option.span, f"{where}: seed {option.value:.0f} is outside 0 .. {input_limits.STATISTICAL_SEED:,}")
            ok = False
    if not ok:
        return False, None
    return True, m.StatisticalClaim(line.probability, values.get("confidence", m.STATISTICAL_DEFAULTS["confidence"]),
                              int(values.get("samples", m.STATISTICAL_DEFAULTS["samples"])),
                              int(values.get("seed", m.STATISTICAL_DEFAULTS["seed"])),
                              line.span)


def _resolve_expectation(raw: Sequence[p.ExpectDecl], where: str, out: _Collector) -> m.Expectation | None:
    """A contract's ``expect violated [on check|fuzz] "reason"``: at most one, naming ``violated``, a known
    scope and a reason that is not empty (spec/SEMANTICS.md, *Expected findings*)."""
    for extra in raw[1:]:
        out.error(extra.span, f"{where} has more than one expect line",
                  "one expected finding per contract; join the reasons in one string")
    if not raw:
        return None
    e = raw[0]
    ok = True
    if e.verdict.name != "violated":
        out.error(e.verdict.span, f"{where}: cannot expect {e.verdict.name!r}; an expected finding is a violation",
                  'write: expect violated "why this contract is known to fail"')
        ok = False
    if e.scope is not None and e.scope.name not in m.EXPECTATION_SCOPES:
        out.error(e.scope.span, f"{where}: unknown scope {e.scope.name!r} of the expectation",
                  "one of: on " + ", on ".join(m.EXPECTATION_SCOPES) + " (none: judged by both)")
        ok = False
    if not e.reason.strip():
        out.error(e.span, f"{where}: the expected finding gives no reason",
                  'say why the contract is known to fail, e.g. expect violated "no design of this family can ..."')
        ok = False
    if not ok:
        return None
    scopes = (e.scope.name,) if e.scope is not None else m.EXPECTATION_SCOPES
    return m.Expectation(e.verdict.name, e.reason, scopes, e.span)


def _check_expectations_judged(simulate_lines: Sequence[p.ImportDecl], contracts: Sequence[m.Contract],
                               out: _Collector) -> None:
    """An expectation judged by ``check`` only needs a simulated motion for check to judge it on (one without
    ``on`` is judged by fuzz as well, and by check on the simulated motions if there are any)."""
    if simulate_lines:
        return
    for c in contracts:
        if c.expectation is not None and c.expectation.scopes == ("check",):
            out.error(c.expectation.span, f"contract {c.id!r}: check judges this expectation on the simulated "
                      "motions, but the spec simulates none",
                      'add a simulate line, or write: expect violated on fuzz "..." (judged by bvverify fuzz only)')


def _check_clause(clause: m.ContractClause, vocabulary: _Vocabulary,
                  word: str, episode: str, where: str, out: _Collector) -> bool:
    """Whether ``clause`` is a known name, written in its form, on an episode kind it applies to."""
    if clause.name not in vocabulary:
        out.error(clause.span, f"{where}: unknown {word} {clause.name!r}", "one of: " + ", ".join(vocabulary))
        return False
    form, ops, episodes = vocabulary[clause.name]
    given = ("range" if clause.high is not None else "compare" if clause.op is not None
             else "value" if clause.value is not None else "none")
    usage = _CLAUSE_USAGE[form].format(name=clause.name, op=ops[0] if ops else "")
    if given != form or (form == "compare" and clause.op not in ops):
        out.error(clause.span, f"{where}: {word} {clause.text()!r} is not of the form {usage!r}")
        return False
    if episode not in episodes:
        out.error(clause.span, f"{where}: {word} {clause.name!r} does not apply to episode {episode}",
                  "it applies to: " + ", ".join(episodes))
        return False
    if form == "range" and not (clause.value is not None and clause.high is not None and clause.value <= clause.high):
        out.error(clause.span, f"{where}: {word} {clause.text()!r} has its low end above its high end")
        return False
    if clause.name == "settle" and clause.value is not None and clause.value != int(clause.value):
        out.error(clause.span, f"{where}: settle is a whole number of ticks")
        return False
    if clause.name in ("in-view",) and clause.value is not None and clause.value > 1:
        out.error(clause.span, f"{where}: in-view is a share of the episode's ticks, 0 .. 1")
        return False
    return True


def _resolve_situations(raw: Sequence[p.SituationDecl], stimulus: m.Stimulus | None,
                        check_requirements: _LinkCheck, out: _Collector) -> tuple[m.Situation, ...]:
    """Each ``situation``: one ``window`` of exactly ``stimulus.window`` steps, each ``_`` (out of
    view), a sector (at any proximity level) or a sector with a level (``C3``); one action."""
    _unique([(q.id, q.span) for q in raw], "situation", out)
    result = []
    for q in raw:
        where = f"situation {q.id!r}"
        if not q.windows:
            out.error(q.span, f"{where} has no window", "add e.g.: window C C C C")
        if not q.actions:
            out.error(q.span, f"{where} has no intended action", "add e.g.: action (L-,R-)")
        for _, span in q.windows[1:]:
            out.error(span, f"{where} has more than one window", "declare another situation for another window")
        for _, span in q.actions[1:]:
            out.error(span, f"{where} has more than one intended action")
        reqs = check_requirements(q.exercises, where)
        if stimulus is None:
            out.error(q.span, "situations need a stimulus model to become sensor input",
                      'import one, e.g.: import "models/stimulus/crossing.bvm"')
            continue
        if not q.windows or not q.actions:
            continue
        steps = _window_steps(q.windows[0], stimulus, where, _situation_step, out)
        if steps is not None:
            result.append(m.Situation(q.id, q.text, steps, q.actions[0][0], reqs, q.span, q.actions[0][1]))
    return tuple(result)


_Step = TypeVar("_Step")


def _window_steps(window: tuple[tuple[p.Named, ...], Span | None], stimulus: m.Stimulus, where: str,
                  read: Callable[[p.Named, m.Stimulus], tuple[_Step | None, str]],
                  out: _Collector) -> tuple[_Step, ...] | None:
    """A ``window`` line of a situation or an intent: one step per step of the stimulus window, each read
    by ``read``; None (with located errors) if any is wrong."""
    tokens, span = window
    if len(tokens) != stimulus.window:
        out.error(span, f"{where}: the window has {len(tokens)} steps, but stimulus {stimulus.id} has "
                  f"window {stimulus.window}", "give one step per step of the stimulus window")
    steps = []
    for token in tokens:
        step, problem = read(token, stimulus)
        if step is None:
            out.error(token.span, f"{where}: {problem}")
        else:
            steps.append(step)
    return tuple(steps) if len(steps) == len(tokens) else None


def _resolve_intents(raw: Sequence[p.IntentDecl], stimulus: m.Stimulus | None,
                     check_requirements: _LinkCheck, out: _Collector) -> tuple[m.Intent, ...]:
    """Each ``intent``: one ``window`` of exactly ``stimulus.window`` pattern steps, at most one
    ``trend``, one action (spec/SEMANTICS.md, *Intent and exhaustiveness*)."""
    _unique([(q.id, q.span) for q in raw], "intent", out)
    result = []
    trends = {t.value: t for t in m.Trend}
    sweeps = {s.value: s for s in m.Sweep}
    for q in raw:
        where = f"intent {q.id!r}"
        if not q.actions:
            out.error(q.span, f"{where} has no intended action", "add e.g.: action (L-,R-)")
        for _, span in q.windows[1:]:
            out.error(span, f"{where} has more than one window", "declare another intent for another window")
        for _, span in q.actions[1:]:
            out.error(span, f"{where} has more than one intended action")
        trend = _one_of(q.trends, trends, m.Trend.ANY, f"{where}: trend", out)
        sweep = _one_of(q.sweeps, sweeps, m.Sweep.ANY, f"{where}: sweep", out)
        looming = _intent_looming(q.loomings, stimulus, where, out)
        reqs = check_requirements(q.exercises, where)
        if stimulus is None:
            out.error(q.span, "intents need a stimulus model to become sensor input",
                      'import one, e.g.: import "models/stimulus/crossing.bvm"')
            continue
        if not q.actions or not 1 <= stimulus.window <= input_limits.WINDOW:
            continue  # (a window out of range is already an error of the stimulus model)
        if not q.windows:  # no window line: every step is *, the pattern is its trend and sweep
            result.append(m.Intent(q.id, q.text, tuple(m.PatternStep("*", anything=True, span=q.span)
                                                       for _ in range(stimulus.window)), trend, q.actions[0][0], reqs,
                                   q.span, q.actions[0][1], sweep, written=False, looming=looming))
            continue
        pattern = _window_steps(q.windows[0], stimulus, where, _pattern_step, out)
        if pattern is not None:
            result.append(m.Intent(q.id, q.text, pattern, trend, q.actions[0][0], reqs, q.span, q.actions[0][1], sweep,
                                   looming=looming))
    return tuple(result)


def _intent_looming(given: Sequence[p.Named], stimulus: m.Stimulus | None, where: str,
                    out: _Collector) -> tuple[str | None, ...] | None:
    """An intent's ``looming LEVEL|LEVEL|_`` (at most one line): the range-rate levels it admits, ``_`` for
    no reading; None without the line."""
    for extra in given[1:]:
        out.error(extra.span, f"{where}: looming given more than once")
    if not given:
        return None
    if stimulus is not None and not stimulus.rates:
        out.error(given[0].span, f"{where}: stimulus {stimulus.id!r} declares no range-rate levels for looming to name",
                  "add to the stimulus model: rates approaching still receding")
        return None
    levels: list[str | None] = []
    for name in given[0].name.split("|"):
        if name == "_":
            levels.append(None)
        elif stimulus is not None and name not in stimulus.rates:
            out.error(given[0].span, f"{where}: looming {name!r} is not a range-rate level of stimulus {stimulus.id!r}",
                      *_suggest(name, stimulus.rates), "_ stands for no reading")
            return None
        else:
            levels.append(name)
    return tuple(dict.fromkeys(levels))


def _one_of(given: Sequence[p.Named], names: Mapping[str, _E], default: _E, what: str, out: _Collector) -> _E:
    """The one value named in ``given`` (at most one line; ``default`` when none)."""
    for extra in given[1:]:
        out.error(extra.span, f"{what} given more than once")
    if not given:
        return default
    if given[0].name not in names:
        out.error(given[0].span, f"{what} {given[0].name!r} is unknown", "use one of: " + ", ".join(names))
        return default
    return names[given[0].name]


ROBUST_SPEED = Fraction(64)
"""The largest mate speed a ``robust`` claim may name, in sectors per step (any faster mate skips every
sector but the first)."""


def _resolve_robust(raw: Sequence[p.RobustDecl], stimulus: m.Stimulus | None, out: _Collector) -> m.RobustClaim | None:
    """The behaviour block's one ``robust speeds LOW .. HIGH``: two speeds, fractions or decimals,
    ``0 < LOW <= HIGH <= 64``."""
    for extra in raw[1:]:
        out.error(extra.span, "the behaviour claims a speed range twice", "keep one robust line")
    if not raw:
        return None
    decl = raw[0]
    speeds = []
    for token in (decl.low, decl.high):
        text = token.name
        try:
            value = Fraction(text)
        except (ValueError, ZeroDivisionError):
            out.error(token.span, f"speed {text!r} is not a number", "write e.g. 1/3, 0.5 or 2")
            return None
        if len(text) > 16 or not 0 < value <= ROBUST_SPEED:
            out.error(token.span, f"speed {text} is out of range: more than 0, at most {ROBUST_SPEED} sectors per step")
            return None
        speeds.append(value)
    if speeds[0] > speeds[1]:
        out.error(decl.low.span, f"the speed range {decl.low.name} .. {decl.high.name} is empty")
        return None
    if stimulus is None:
        out.error(decl.span, "robust needs a stimulus model (its speeds are in sectors per step)",
                  'import one, e.g.: import "models/stimulus/crossing.bvm"')
        return None
    return m.RobustClaim(speeds[0], speeds[1], decl.span)


def _pattern_step(token: p.Named, stimulus: m.Stimulus) -> tuple[m.PatternStep | None, str]:
    """An intent window step (``*``, ``?``, ``_``, or ``|``-separated sectors with optional levels, ``_``
    allowed among them), or None and what is wrong with it."""
    name = token.name
    if name == "*":
        return m.PatternStep(name, anything=True, span=token.span), ""
    if name == "?":
        return m.PatternStep(name, any_in_view=True, span=token.span), ""
    parts = name.split("|")
    if any(not part for part in parts):
        return None, f"step {name!r} has an empty alternative"
    out_of_view = False
    sectors: list[tuple[str, int | None]] = []
    for part in parts:
        if part in ("*", "?"):
            return None, f"step {name!r}: {part!r} stands alone, not in a set"
        step, problem = _situation_step(p.Named(part, token.span), stimulus)
        if step is None:
            return None, problem.replace(f"step {part!r}", f"step {name!r}: {part!r}", 1)
        if step.sector is None:
            out_of_view = True
        elif (step.sector, step.level) not in sectors:
            sectors.append((step.sector, step.level))
    return m.PatternStep(name, out_of_view=out_of_view, sectors=tuple(sectors), span=token.span), ""


def _check_intent_overlaps(intents: Sequence[m.Intent], situations: Sequence[m.Situation],
                           scenarios: Sequence[m.Scenario], stimulus: m.Stimulus, out: _Collector) -> None:
    """Two patterns (an intent, a situation, or a scenario's class in its general meaning) that intend
    different actions must not match a common window: the later intent is the error, with the window."""
    from verifier.smt.patterns import intent_overlaps

    for intent, other, window in intent_overlaps(stimulus, intents, situations, scenarios):
        out.error(intent.span, f"intent {intent.id!r} ({intent.action}) and {other} both match the window "
                  f"{window}, but intend different actions",
                  "narrow one of the two patterns, or give them the same action")


def _level(digits: str) -> int:
    """The level a step's ASCII digits name; one with more digits than any level has is past every limit
    (without converting it: Python refuses to convert more than 4,300 digits)."""
    digits = digits.lstrip("0") or "0"
    return int(digits) if len(digits) <= 12 else 10 ** 12


def _situation_step(token: p.Named, stimulus: m.Stimulus) -> tuple[m.SituationStep | None, str]:
    """A window step, or None and what is wrong with it.  ``SECTOR`` + digits is that sector at that
    level; a name that reads both as a sector and as a sector with a level is refused."""
    name = token.name
    if name == "_":
        return m.SituationStep(None, None, token.span), ""
    top = stimulus.max_intensity
    splits = [(name[:i], _level(name[i:])) for i in range(1, len(name))
              if name[i:].isascii() and name[i:].isdigit() and name[:i] in stimulus.sectors]
    readings = ([f"sector {name} at any level"] if name in stimulus.sectors else []) + \
        [f"sector {sector} at level {level}" for sector, level in splits]
    if len(readings) > 1:
        return None, f"step {name!r} is ambiguous: " + " or ".join(readings) + "; rename a sector"
    if name in stimulus.sectors:
        return m.SituationStep(name, None, token.span), ""
    if splits:
        sector, level = splits[0]
        if 1 <= level <= top:
            return m.SituationStep(sector, level, token.span), ""
        shown = str(level) if level < 10**12 else name[len(sector):][:12] + "..."
        return None, f"step {name!r}: proximity level {shown} is outside 1..{top} of stimulus {stimulus.id}"
    if not stimulus.sectors:
        return None, f"step {name!r} is not '_' (out of view), and stimulus {stimulus.id} has no sectors"
    return None, (f"step {name!r} is neither '_' (out of view), a sector of stimulus {stimulus.id} "
                  f"({', '.join(stimulus.sectors)}) nor a sector with a proximity level 1..{top} "
                  f"(e.g. {stimulus.sectors[0]}{top})")


def _check_unrolled_size(stimulus: m.Stimulus, circuit: m.Circuit, out: _Collector, limits: SpecLimits) -> None:
    """The transition system unrolled over the window stays within ``neuron_steps`` and ``synapse_steps``
    (a window out of range is that error alone, at the window line)."""
    if not 1 <= stimulus.window <= limits.window:
        return
    for count, what, limit in ((len(circuit.neurons), "neurons", limits.neuron_steps),
                               (len(circuit.synapses), "synapses", limits.synapse_steps)):
        if stimulus.window * count > limit:
            out.error(stimulus.span, f"a window of {stimulus.window} steps over {count} {what} unrolls to "
                      f"{stimulus.window * count} {what[:-1]}-steps, more than the limit of {limit}",
                      "shorten the window or split the circuit")


def _resolve_stimulus(d: p.StimulusDecl, out: _Collector, limits: SpecLimits) -> m.Stimulus:
    for _, span in d.windows[1:]:
        out.error(span, f"stimulus {d.id!r} gives its window twice")
    for extra in d.sectors[1:]:
        out.error(extra[0].span, f"stimulus {d.id!r} lists its sectors twice")
    for _, span in d.intensities[1:]:
        out.error(span, f"stimulus {d.id!r} gives its maximum intensity twice")
    window = 0
    if not d.windows:
        out.error(d.span, f"stimulus {d.id!r} has no window", "add: window 4")
    else:
        window, span = d.windows[0]
        if not 1 <= window <= limits.window:
            out.error(span, f"window {window} is out of range 1..{limits.window}")
    sectors: tuple[str, ...] = ()
    if not d.sectors:
        out.error(d.span, f"stimulus {d.id!r} lists no bearing sectors", "add: sectors R C L  (right to left)")
    else:
        _unique([(s.name, s.span) for s in d.sectors[0]], "sector", out)
        sectors = tuple(s.name for s in d.sectors[0])
        if len(sectors) > limits.sectors:
            out.error(d.sectors[0][limits.sectors].span, f"more than {limits.sectors} sectors")
        elif window and len(sectors) > window:
            out.error(d.sectors[0][0].span, f"the sweep over {len(sectors)} sectors does not fit the window of {window}")
    max_intensity = 0
    if not d.intensities:
        out.error(d.span, f"stimulus {d.id!r} states no maximum intensity", "add: intensity max 3")
    else:
        max_intensity, span = d.intensities[0]
        if not 1 <= max_intensity <= limits.intensity:
            out.error(span, f"maximum intensity {max_intensity} is out of range 1..{limits.intensity}")
        elif sectors and len(sectors) <= limits.sectors and max_intensity ** len(sectors) > limits.class_windows:
            out.error(span, f"intensity max {max_intensity} over {len(sectors)} sectors gives "
                      f"{max_intensity}^{len(sectors)} windows per perception class, more than the limit of "
                      f"{limits.class_windows}", "the perception obligations check every one of them; "
                      "use fewer sectors or a lower maximum intensity")
    proximity: list[tuple[m.Depth, tuple[int, ...]]] = []
    spans: dict[m.Depth, Span | None] = {}
    seen: set[m.Depth] = set()
    for depth, levels, span in d.proximity:
        if depth in seen:
            out.error(span, f"proximity for {depth.value} is given twice")
            continue
        seen.add(depth)
        if sectors and len(levels) != len(sectors):
            out.error(span, f"proximity for {depth.value} has {len(levels)} levels; the sweep has {len(sectors)} steps",
                      f"the sweep's sectors are listed at {d.sectors[0][0].span}: one of the two lines is wrong")
        for level in levels:
            if max_intensity and not 1 <= level <= max_intensity:
                out.error(span, f"proximity level {level} is out of range 1..{max_intensity}",
                          f"the maximum intensity is stated at {d.intensities[0][1]}: one of the two lines is wrong")
        proximity.append((depth, levels))
        spans[depth] = span
    for depth in m.Depth:
        if depth not in seen:
            out.error(d.span, f"stimulus {d.id!r} gives no proximity levels for {depth.value}")
    order = {depth: i for i, depth in enumerate(m.Depth)}
    proximity.sort(key=lambda item: order[item[0]])
    sectors_span = d.sectors[0][0].span if d.sectors and d.sectors[0] else None
    rates, wheels = _tick_channels(d, sectors, out, limits)
    looming: list[tuple[m.Depth, tuple[str, ...]]] = []
    for depth, names, span in d.looming:
        if any(depth is known for known, _ in looming):
            out.error(span, f"looming for {depth.value} is given twice")
            continue
        if not rates:
            out.error(span, f"stimulus {d.id!r} declares no range-rate levels for looming to name",
                      "add: rates approaching still receding")
        for name in names:
            if rates and name.name not in rates:
                out.error(name.span, f"{name.name!r} is not a range-rate level of stimulus {d.id!r}",
                          *_suggest(name.name, rates))
        looming.append((depth, tuple(dict.fromkeys(n.name for n in names))))
    return m.Stimulus(d.id, window, sectors, tuple(proximity), max_intensity, d.span, sectors_span,
                      tuple(spans.get(depth) for depth, _ in proximity), rates, wheels, tuple(looming))


def _tick_channels(d: p.StimulusDecl, sectors: Sequence[str], out: _Collector,
                   limits: SpecLimits) -> tuple[tuple[str, ...], tuple[int, int] | None]:
    """The stimulus model's per-tick channels: range-rate levels and own wheel-speed levels."""
    for _, span in d.rates[1:]:
        out.error(span, f"stimulus {d.id!r} lists its range-rate levels twice")
    for _, _, span in d.wheels[1:]:
        out.error(span, f"stimulus {d.id!r} gives its wheel-speed levels twice")
    rates: tuple[str, ...] = ()
    if d.rates:
        names, span = d.rates[0]
        _unique([(n.name, n.span) for n in names], "range-rate level", out)
        for name in names:
            if name.name in sectors:
                out.error(name.span, f"range-rate level {name.name!r} is also a sector", "rename one of them")
        if not 2 <= len(names) <= limits.rate_levels:
            out.error(span, f"{len(names)} range-rate levels; a stimulus model has 2..{limits.rate_levels}")
        rates = tuple(n.name for n in names)
    wheels: tuple[int, int] | None = None
    if d.wheels:
        low, high, span = d.wheels[0]
        if not -limits.wheel_level <= low <= 0 <= high <= limits.wheel_level or low == high:
            out.error(span, f"wheel-speed levels {low} .. {high}: need -{limits.wheel_level} <= low <= 0 <= high <= "
                      f"{limits.wheel_level}, low < high", "level 0 is standing still; e.g. wheels -2 .. 2")
        else:
            wheels = (low, high)
    return rates, wheels


def _tick_sensor(s: p.SensorDecl, stimulus: m.Stimulus | None, out: _Collector) -> m.Sensor:
    """A rate sensor (``sensor X rate LEVEL``) or a wheel sensor (``sensor X wheel left|right
    forward|backward``), checked against the stimulus model's per-tick channels."""
    args = s.arguments
    if s.kind is m.SensorKind.RATE:
        if len(args) != 1:
            out.error(args[1].span if len(args) > 1 else s.span, f"rate sensor {s.id!r} takes one range-rate level",
                      f"write: sensor {s.id} rate approaching")
            return m.Sensor(s.id, s.kind, None, s.span)
        level = args[0]
        if stimulus is not None and level.name not in stimulus.rates:
            if not stimulus.rates:
                out.error(level.span, f"stimulus {stimulus.id!r} declares no range-rate levels",
                          "add to the stimulus model: rates approaching still receding")
            else:
                out.error(level.span, f"{level.name!r} is not a range-rate level of stimulus {stimulus.id!r}",
                          *_suggest(level.name, stimulus.rates))
        return m.Sensor(s.id, s.kind, None, s.span, rate_level=level.name)
    if len(args) != 2:
        out.error(args[2].span if len(args) > 2 else s.span, f"wheel sensor {s.id!r} takes a side and a direction",
                  f"write: sensor {s.id} wheel left forward")
        return m.Sensor(s.id, s.kind, None, s.span)
    side, direction = args
    if side.name not in m.WHEEL_SIDES:
        out.error(side.span, f"wheel side {side.name!r} is not left or right")
    if direction.name not in m.WHEEL_DIRECTIONS:
        out.error(direction.span, f"wheel direction {direction.name!r} is not forward or backward")
    if stimulus is not None and stimulus.wheels is None:
        out.error(s.span, f"stimulus {stimulus.id!r} declares no wheel-speed levels",
                  "add to the stimulus model: wheels -2 .. 2")
    return m.Sensor(s.id, s.kind, None, s.span, wheel=(side.name, direction.name))


def _resolve_circuit(
    blocks: Sequence[p.CircuitDecl],
    partition_ids: dict[str, Span | None],
    stimulus: m.Stimulus | None,
    out: _Collector,
    limits: SpecLimits,
    main_file: str,
    require_thresholds: bool = True,
) -> m.Circuit:
    items = [item for block in blocks for item in block.items]
    sensor_decls = [i for i in items if isinstance(i, p.SensorDecl)]
    neuron_decls = [i for i in items if isinstance(i, p.NeuronDecl)]
    declared: list[tuple[str, Span | None]] = [(i.id, i.span) for i in sensor_decls]
    declared += [(i.id, i.span) for i in neuron_decls]
    names = _unique(declared, "sensor or neuron", out)
    declaring = sorted({span.file for _, span in declared if span is not None})

    def declared_elsewhere(span: Span | None) -> tuple[str, ...]:
        """A note for a name used in one file and declared in another: the declaration may be what is wrong."""
        if span is None or not declaring or span.file in declaring:
            return ()
        return (f"the sensors and neurons are declared in {', '.join(declaring)}: if the name is right here, "
                "its declaration there is misspelt or missing",)

    sensor_ids = {s.id for s in sensor_decls}
    neuron_ids = {n.id for n in neuron_decls} - sensor_ids
    if len(neuron_decls) > limits.neurons:
        out.error(neuron_decls[limits.neurons].span, f"more than {limits.neurons} neurons")

    sensors: list[m.Sensor] = []
    for s in sensor_decls:
        sector = s.sector.name if s.sector else None
        if s.kind is m.SensorKind.BEARING and s.sector is None:
            out.error(s.span, f"bearing sensor {s.id!r} needs the sector it watches", f"write: sensor {s.id} bearing R")
        if s.kind in (m.SensorKind.RATE, m.SensorKind.WHEEL):
            sensors.append(_tick_sensor(s, stimulus, out))
            continue
        if s.kind is m.SensorKind.RANGE and s.sector is not None:
            out.error(s.sector.span, f"range sensor {s.id!r} watches no sector")
        for extra in s.arguments[1:]:
            out.error(extra.span, f"{s.kind.value} sensor {s.id!r} takes at most one name after its kind")
        if s.sector is not None and stimulus is not None and s.sector.name not in stimulus.sectors:
            listed = (f"the stimulus lists its sectors at {stimulus.sectors_span}: one of the two lines is wrong",) \
                if stimulus.sectors_span is not None else ()
            out.error(s.sector.span, f"sector {s.sector.name!r} is not a sector of stimulus {stimulus.id!r}",
                      *_suggest(s.sector.name, stimulus.sectors), *listed)
        sensors.append(m.Sensor(s.id, s.kind, sector, s.span))

    thresholds: dict[str, tuple[int, Span | None]] = {}
    for n in neuron_decls:
        if n.partition is not None and n.partition.name not in partition_ids:
            out.error(n.partition.span, f"neuron {n.id!r} is in {n.partition.name!r}, which is not a partition",
                      *_suggest(n.partition.name, partition_ids))
        if n.threshold is not None:
            thresholds[n.id] = n.threshold
    for t in (i for i in items if isinstance(i, p.ThresholdDecl)):
        if t.neuron.name not in neuron_ids:
            out.error(t.neuron.span, f"threshold for unknown neuron {t.neuron.name!r}", *_suggest(t.neuron.name, neuron_ids),
                      *declared_elsewhere(t.neuron.span))
        elif t.neuron.name in thresholds:
            out.error(t.span, f"the threshold of neuron {t.neuron.name!r} is set twice",
                      f"first set at {thresholds[t.neuron.name][1]}")
        else:
            thresholds[t.neuron.name] = (t.value, t.value_span)
    for value, span in thresholds.values():
        if not 1 <= value <= limits.threshold:
            out.error(span, f"threshold {value} is out of range 1..{limits.threshold}")
    neurons: list[m.Neuron] = []
    for n in neuron_decls:
        if n.id in sensor_ids:
            continue
        if n.id not in thresholds and require_thresholds:
            setters = sorted({t.span.file for t in items if isinstance(t, p.ThresholdDecl) and t.span is not None})
            where = (f"the thresholds are set in {', '.join(setters)}, which sets none for {n.id!r}",) if setters else ()
            out.error(n.span, f"neuron {n.id!r} has no threshold",
                      f"give one (neuron {n.id} threshold 1) or generate the circuit with: bvverify synth", *where)
        value = thresholds.get(n.id, (1, None))[0]
        carry = None
        if n.carry is not None:
            carry, carry_span = n.carry
            if not 1 <= carry <= limits.carry:
                out.error(carry_span, f"carry ceiling {carry} is out of range 1..{limits.carry}")
        neurons.append(m.Neuron(n.id, n.partition.name if n.partition else None, value, n.span, carry,
                                thresholds.get(n.id, (1, n.span))[1] or n.span))

    synapses: list[m.Synapse] = []
    seen_pairs: dict[tuple[str, str], Span | None] = {}
    synapse_decls = [i for i in items if isinstance(i, p.SynapseDecl)]
    if len(synapse_decls) > limits.synapses:
        out.error(synapse_decls[limits.synapses].span, f"more than {limits.synapses} synapses")
    for s in synapse_decls:
        ok = True
        if s.source.name not in names:
            out.error(s.source.span, f"synapse from unknown neuron or sensor {s.source.name!r}",
                      *_suggest(s.source.name, names), *declared_elsewhere(s.source.span))
            ok = False
        if s.target.name in sensor_ids:
            out.error(s.target.span, f"synapse into sensor {s.target.name!r}", "a sensor has no inputs; target a neuron")
            ok = False
        elif s.target.name not in neuron_ids:
            out.error(s.target.span, f"synapse into unknown neuron {s.target.name!r}", *_suggest(s.target.name, neuron_ids),
                      *declared_elsewhere(s.target.span))
            ok = False
        if not 1 <= s.magnitude <= limits.weight:
            out.error(s.magnitude_span, f"weight {s.magnitude} is out of range 1..{limits.weight}",
                      "the sign comes from 'excitatory' or 'inhibitory'; the weight is its size")
            ok = False
        if not 0 <= s.delay <= limits.delay:
            out.error(s.delay_span, f"delay {s.delay} is out of range 0..{limits.delay}")
            ok = False
        pair = (s.source.name, s.target.name)
        if pair in seen_pairs:
            out.error(s.span, f"a second synapse {pair[0]} -> {pair[1]}", f"the first is at {seen_pairs[pair]}")
            ok = False
        seen_pairs[pair] = s.span
        if ok:
            synapses.append(m.Synapse(s.source.name, s.target.name, s.kind, s.magnitude, s.delay, s.span))
    _report_zero_delay_cycles(synapses, sensor_ids, out)

    outputs: list[str] = []
    output_spans: dict[str, Span | None] = {}
    for o in (i for i in items if isinstance(i, p.OutputDecl)):
        for ref in o.neurons:
            if ref.name not in neuron_ids:
                out.error(ref.span, f"output {ref.name!r} is not a neuron", *_suggest(ref.name, neuron_ids))
            elif ref.name in output_spans:
                out.error(ref.span, f"{ref.name!r} is declared an output twice")
            else:
                outputs.append(ref.name)
                output_spans[ref.name] = ref.span
    readouts = [i for i in items if isinstance(i, p.ReadoutDecl)]
    readout = 1
    readout_span = None
    if readouts:
        readout, readout_span = readouts[0].level, readouts[0].span
        for extra in readouts[1:]:
            out.error(extra.span, "the readout level is set twice", f"first set at {readouts[0].span}")
        if not 1 <= readout <= limits.threshold:
            out.error(readout_span, f"readout level {readout} is out of range 1..{limits.threshold}")
    span = blocks[0].span if blocks else Span(main_file, 1, 1)
    return m.Circuit(tuple(sensors), tuple(neurons), tuple(synapses), tuple(outputs), readout, span, readout_span)


def _report_zero_delay_cycles(synapses: Sequence[m.Synapse], sensors: set[str], out: _Collector) -> None:
    edges: dict[str, list[m.Synapse]] = {}
    for s in synapses:
        if s.delay == 0 and s.source not in sensors:
            edges.setdefault(s.source, []).append(s)
    # Iterative depth-first search (a long delay-0 chain must not exhaust Python's stack).  Every
    # back edge closes one cycle, reported once; nodes are finished properly after a report, so a
    # later search that reaches an already reported loop does not report it again.
    state: dict[str, int] = {}  # 0 unseen, 1 on the current path, 2 finished
    for root in sorted(edges):
        if state.get(root, 0):
            continue
        state[root] = 1
        path: list[m.Synapse] = []
        stack: list[tuple[str, Iterator[m.Synapse]]] = [(root, iter(edges.get(root, ())))]
        while stack:
            node, pending = stack[-1]
            s = next(pending, None)
            if s is None:
                state[node] = 2
                stack.pop()
                if path:
                    path.pop()
                continue
            if state.get(s.target, 0) == 1:
                loop = [*path, s]
                first = next(i for i, x in enumerate(loop) if x.source == s.target)
                names = " -> ".join([s.target, *[x.target for x in loop[first:]]])
                out.error(s.span, f"a cycle of zero-delay synapses: {names}",
                          "a spike cannot arrive in the step it is fired around a loop; give one synapse a delay >= 1")
            elif state.get(s.target, 0) == 0:
                state[s.target] = 1
                path.append(s)
                stack.append((s.target, iter(edges.get(s.target, ()))))


def _guard_refs(expr: m.Expr) -> Iterable[m.Ref]:
    """The references of a guard in reading order (iteratively: guards may be long chains)."""
    stack: list[m.Expr] = [expr]
    while stack:
        e = stack.pop()
        if isinstance(e, m.Ref):
            yield e
        elif isinstance(e, m.Not):
            stack.append(e.operand)
        else:
            stack.extend((e.right, e.left))


def _resolve_actuation(d: p.ActuationDecl, circuit: m.Circuit, check_requirements: _LinkCheck,
                       out: _Collector) -> m.Actuation:
    neuron_ids = {n.id for n in circuit.neurons}
    cases: list[m.Case] = []
    actions: dict[m.WheelAction, Span | None] = {}
    otherwise = [c for c in d.cases if c.guard is None]
    for extra in otherwise[1:]:
        out.error(extra.span, "more than one otherwise case", f"the first is at {otherwise[0].span}")
    if otherwise and d.cases[-1].guard is not None:
        out.error(otherwise[0].span, "the otherwise case must come last")
    for c in d.cases:
        if c.action in actions:
            out.error(c.span, f"a second case for {c.action}", f"the first is at {actions[c.action]}",
                      "join the guards with 'or' in one case")
        actions.setdefault(c.action, c.span)
        if c.guard is not None:
            for ref in _guard_refs(c.guard):
                if ref.name in circuit.outputs:
                    continue
                if ref.name in neuron_ids:
                    out.error(ref.span, f"the guard reads neuron {ref.name!r}, which is not an output",
                              f"the logic may read only output neurons: {', '.join(circuit.outputs) or 'none declared'}",
                              f"or declare it: output {ref.name}")
                else:
                    out.error(ref.span, f"the guard reads {ref.name!r}, which is not a neuron",
                              *_suggest(ref.name, circuit.outputs))
        reqs = check_requirements(c.traces, f"case {c.action}")
        cases.append(m.Case(c.action, c.guard, reqs, c.span))
    return m.Actuation(d.mode, tuple(cases), d.span)


def _resolve_table(
    d: p.TableDecl, neuron_ids: set[str], scenario_ids: dict[str, Span | None], out: _Collector, limits: SpecLimits
) -> m.Table:
    columns: tuple[str, ...] = ()
    if not d.columns:
        out.error(d.span, f"table {d.id!r} has no columns line", "add: columns 1 2 3 A B")
    else:
        for extra in d.columns[1:]:
            out.error(extra[0].span if extra else d.span, f"table {d.id!r} has a second columns line")
        _unique([(c.name, c.span) for c in d.columns[0]], "column", out)
        for c in d.columns[0]:
            if c.name not in neuron_ids:
                out.error(c.span, f"column {c.name!r} is not a neuron", *_suggest(c.name, neuron_ids))
        columns = tuple(c.name for c in d.columns[0])
    aggregates: list[m.Aggregate] = []
    _unique([(a.id, a.span) for a in d.aggregates], "aggregate", out)
    for a in d.aggregates:
        for c in a.columns:
            if c.name not in columns:
                out.error(c.span, f"aggregate {a.id!r} sums {c.name!r}, which is not a column of the table")
        aggregates.append(m.Aggregate(a.id, a.meaning, a.function, tuple(c.name for c in a.columns), a.span))
    rows: list[m.Row] = []
    _unique([(r.scenario.name, r.scenario.span) for r in d.rows], "row", out)
    for r in d.rows:
        if r.scenario.name not in scenario_ids:
            out.error(r.scenario.span, f"row {r.scenario.name!r} is not a scenario", *_suggest(r.scenario.name, scenario_ids))
        if columns and len(r.cells) != len(columns):
            # too many: point at the first cell past the last column; too few: at the last cell given
            span = r.cells[min(len(r.cells) - 1, len(columns))].span if r.cells else r.span
            out.error(span, f"row {r.scenario.name!r} has {len(r.cells)} cells; the table has {len(columns)} columns",
                      "write '.' for a cell printed blank",
                      f"the columns are listed at {d.columns[0][0].span}: one of the two lines is wrong")
        if len(r.aggregates) != len(aggregates):
            out.error(r.span, f"row {r.scenario.name!r} has {len(r.aggregates)} aggregate cells after '|'; "
                      f"the table declares {len(aggregates)} aggregates")
        for cell in (*r.cells, *r.aggregates):
            if not 0 <= cell.value <= limits.cell:
                out.error(cell.span, f"cell value {cell.value} is out of range 0..{limits.cell}")
        cells = tuple(m.Cell(col, c.value, c.blank, c.span) for col, c in zip(columns, r.cells, strict=False))
        aggs = tuple(m.Cell(a.id, c.value, c.blank, c.span) for a, c in zip(aggregates, r.aggregates, strict=False))
        rows.append(m.Row(r.scenario.name, cells, aggs, r.span))
    return m.Table(d.id, d.title, columns, tuple(aggregates), tuple(rows), d.span)


def _resolve_synth(
    d: p.SynthDecl, circuit: m.Circuit, partition_ids: dict[str, Span | None], out: _Collector, limits: SpecLimits
) -> m.SynthTemplate:
    bounds = {"thresholds": (1, 3), "weights": (1, 3), "delays": (0, 2)}
    caps = {"thresholds": (1, limits.threshold), "weights": (1, limits.weight), "delays": (0, limits.delay)}
    seen_ranges: dict[str, Span | None] = {}
    for r in d.ranges:
        if r.param in seen_ranges:
            out.error(r.span, f"the {r.param} range is given twice", f"first given at {seen_ranges[r.param]}")
        seen_ranges.setdefault(r.param, r.span)
        lo_cap, hi_cap = caps[r.param]
        if not lo_cap <= r.low <= r.high <= hi_cap:
            out.error(r.span, f"{r.param} range {r.low}..{r.high} must lie within {lo_cap}..{hi_cap}, low <= high")
        bounds[r.param] = (r.low, r.high)
    groups = {k.value for k in m.SensorKind} | set(partition_ids) | {m.OUTPUTS_GROUP}
    allows: list[m.Allow] = []
    for a in d.allows:
        for ref in (*a.sources, *a.targets):
            if ref.name not in groups:
                out.error(ref.span, f"{ref.name!r} is not a group", "groups are sensor kinds (bearing, range), "
                          f"partition ids and '{m.OUTPUTS_GROUP}'", *_suggest(ref.name, groups))
        lo, hi = a.delays if a.delays else (None, None)
        if a.delays and not 0 <= a.delays[0] <= a.delays[1] <= limits.delay:
            out.error(a.span, f"delay range {a.delays[0]}..{a.delays[1]} must lie within 0..{limits.delay}")
        allows.append(m.Allow(tuple(s.name for s in a.sources), tuple(t.name for t in a.targets), lo, hi, a.span))
    if not d.allows:
        out.error(d.span, "the synth block allows no connections", "add e.g.: allow bearing -> horizontal")
    for _, extra_span in d.outputs[1:]:
        out.error(extra_span, "the synth block names more than one output file", f"the first is at {d.outputs[0][1]}")
    output_file, output_span = (d.outputs[0] if d.outputs else (None, None))
    requires: dict[str, Span | None] = {}
    for req in d.requires:
        if req.name not in SYNTH_REQUIREMENTS:
            out.error(req.span, f"{req.name!r} is not something synthesis can require",
                      *_suggest(req.name, set(SYNTH_REQUIREMENTS)))
        elif req.name in requires:
            out.error(req.span, f"require {req.name} is given twice", f"first given at {requires[req.name]}")
        else:
            requires[req.name] = req.span
    excludes: dict[str, Span | None] = {}
    for ref in d.excludes:
        if ref.name not in partition_ids:
            out.error(ref.span, f"{ref.name!r} is not a partition", "exclude names the partitions whose neurons "
                      "synthesis leaves out", *_suggest(ref.name, set(partition_ids)))
        elif ref.name in excludes:
            out.error(ref.span, f"exclude {ref.name} is given twice", f"first given at {excludes[ref.name]}")
        else:
            excludes[ref.name] = ref.span
    return m.SynthTemplate(bounds["thresholds"], bounds["weights"], bounds["delays"], tuple(allows),
                           output_file, output_span, d.span, tuple(requires), tuple(excludes),
                           d.excludes[0].span if d.excludes else None)
