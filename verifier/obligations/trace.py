"""The traceability graph across the four phases, the ``trace`` obligations and impact analysis.

Nodes are ``"kind:id"`` strings (``requirement:FOLLOW``, ``neuron:5``, ``case:(L-,R+)``);
an edge ``u -> v`` means *v depends on u*: a change to u may change v.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from verifier.concrete import logic
from verifier import model as m
from verifier.counterexamples import Orphans
from verifier.results import Kind, Obligation, Status, obligation_id
from verifier.records import record

if TYPE_CHECKING:
    import networkx as nx

KINDS = ("requirement", "partition", "sensor", "neuron", "case", "scenario", "situation", "table")


def node(kind: str, name: str) -> str:
    return f"{kind}:{name}"


def split(key: str) -> tuple[str, str]:
    kind, _, name = key.partition(":")
    return kind, name


def _items(vehicle: m.Vehicle) -> tuple[list[tuple[str, dict[str, object]]], list[tuple[str, str, dict[str, object]]]]:
    """The nodes (with their attributes) and edges of :func:`build_graph`, in insertion order."""
    nodes: list[tuple[str, dict[str, object]]] = []
    edges: list[tuple[str, str, dict[str, object]]] = []
    for r in vehicle.requirements:
        nodes.append((node("requirement", r.id), {"span": r.span}))
    for p in vehicle.partitions:
        nodes.append((node("partition", p.id), {"span": p.span}))
    for s in vehicle.circuit.sensors:
        nodes.append((node("sensor", s.id), {"span": s.span}))
    for n in vehicle.circuit.neurons:
        nodes.append((node("neuron", n.id), {"span": n.span}))
    for c in vehicle.actuation.cases:
        nodes.append((node("case", c.id), {"span": c.span}))
    for s in vehicle.scenarios:
        nodes.append((node("scenario", s.id), {"span": s.span}))
    for q in vehicle.situations:
        nodes.append((node("situation", q.id), {"span": q.span}))
    for t in vehicle.tables:
        nodes.append((node("table", t.id), {"span": t.span}))

    for p in vehicle.partitions:
        for r in p.requirements:
            edges.append((node("partition", p.id), node("requirement", r), {"link": "realizes"}))
        if p.parent:
            edges.append((node("partition", p.id), node("partition", p.parent), {"link": "within"}))
    for n in vehicle.circuit.neurons:
        if n.partition:
            edges.append((node("neuron", n.id), node("partition", n.partition), {"link": "in"}))
    sensors = {s.id for s in vehicle.circuit.sensors}
    for syn in vehicle.circuit.synapses:
        kind = "sensor" if syn.source in sensors else "neuron"
        edges.append((node(kind, syn.source), node("neuron", syn.target), {"link": "synapse"}))
    for c in vehicle.actuation.cases:
        if c.guard is not None:
            for name in dict.fromkeys(logic.references(c.guard)):
                edges.append((node("neuron", name), node("case", c.id), {"link": "read by"}))
        for r in c.requirements:
            edges.append((node("case", c.id), node("requirement", r), {"link": "traces"}))
    by_action = {c.action: c for c in vehicle.actuation.cases}
    for s in vehicle.scenarios:
        for r in s.requirements:
            edges.append((node("scenario", s.id), node("requirement", r), {"link": "exercises"}))
        case = by_action.get(s.action)
        if case is not None:
            edges.append((node("case", case.id), node("scenario", s.id), {"link": "intended action"}))
    for q in vehicle.situations:
        for r in q.requirements:
            edges.append((node("situation", q.id), node("requirement", r), {"link": "exercises"}))
        case = by_action.get(q.action)
        if case is not None:
            edges.append((node("case", case.id), node("situation", q.id), {"link": "intended action"}))
    for t in vehicle.tables:
        for row in t.rows:
            edges.append((node("table", t.id), node("scenario", row.scenario), {"link": "published row"}))
            for cell in row.cells:
                edges.append((node("neuron", cell.column), node("scenario", row.scenario), {"link": "table cell"}))
    return nodes, edges


def build_graph(vehicle: m.Vehicle) -> nx.DiGraph:
    """Every item of every phase and every link between them."""
    import networkx as nx  # only trace and report need the graph object; check does not

    g = nx.DiGraph()
    nodes, edges = _items(vehicle)
    for key, attrs in nodes:
        g.add_node(key, **attrs)
    for u, v, attrs in edges:
        g.add_edge(u, v, **attrs)
    return g


def _ancestors(edges: list[tuple[str, str, dict[str, object]]], key: str) -> set[str]:
    """Every node with a path to ``key`` (``key`` itself excluded), as ``networkx.ancestors``."""
    preds: dict[str, list[str]] = {}
    for u, v, _ in edges:
        preds.setdefault(v, []).append(u)
    seen: set[str] = set()
    stack = [key]
    while stack:
        for u in preds.get(stack.pop(), ()):
            if u not in seen:
                seen.add(u)
                stack.append(u)
    seen.discard(key)
    return seen


def partition_members(vehicle: m.Vehicle, partition: str) -> set[str]:
    """Neurons in the partition or any partition within it."""
    return vehicle.partition_members(partition)


def _obligation(name: str, items: list[str], ok_message: str, bad_message: str,
                span: m.Span | None, **details: object) -> Obligation:
    if items:
        return Obligation(id=obligation_id(Kind.TRACE, name), kind=Kind.TRACE, subject=name, status=Status.VIOLATED,
                          message=f"{bad_message}: {', '.join(items)}", counterexample=Orphans(tuple(items)), span=span,
                              details=dict(details) or None)
    return Obligation(id=obligation_id(Kind.TRACE, name), kind=Kind.TRACE, subject=name, status=Status.PROVED, message=ok_message,
                      span=span)


@record
class TraceRule:
    """One of the trace rules (spec/README.md): its id, the items breaking it, and how to say both."""

    id: str
    offenders: tuple[str, ...]
    holds: str
    fails: str
    span: m.Span | None


def trace_rules(vehicle: m.Vehicle) -> list[TraceRule]:
    """Every trace rule on ``vehicle``, in order: the one place they are written (``check`` turns each
    into a ``trace/<id>`` obligation; the report's matrix lists their offenders)."""
    realized = {r for p in vehicle.partitions for r in p.requirements}
    exercised = {r for s in vehicle.exercisers() for r in s.requirements}
    traced = {r for c in vehicle.actuation.cases for r in c.requirements}
    read = {name for c in vehicle.actuation.cases if c.guard is not None for name in logic.references(c.guard)}
    sensors_used = {s.source for s in vehicle.circuit.synapses}
    fed = {s.target for s in vehicle.circuit.synapses}
    outputs = set(vehicle.circuit.outputs)
    _, edges = _items(vehicle)
    reaching_outputs: set[str] = set()
    for out in outputs:
        reaching_outputs |= {split(a)[1] for a in _ancestors(edges, node("neuron", out)) if split(a)[0] == "neuron"}
        reaching_outputs.add(out)
    file_span, circuit_span = vehicle.span, vehicle.circuit.span
    situations = bool(vehicle.situations)
    untabled = [s for s in vehicle.scenarios if not any(row.scenario == s.id for t in vehicle.tables for row in t.rows)]
    unexercised = [r.id for r in vehicle.requirements if r.id not in exercised]
    only_traced = [r for r in unexercised if r in traced]
    rules = [
        ("requirements-realized", [r.id for r in vehicle.requirements if r.id not in realized],
         "every requirement is realized by a partition", "requirements realized by no partition", file_span),
        # a case tracing a requirement does not exercise it: nothing would check the case's action against an
        # intended one (consistency skips requirements nothing exercises), so it would pass unexamined
        ("requirements-exercised", unexercised,
         "every requirement is exercised by a scenario, situation or intent",
         "requirements no scenario, situation or intent exercises"
         + (f" ({', '.join(only_traced)}: traced by a case, which does not exercise it)" if only_traced else ""),
         file_span),
        ("partitions-realized", [p.id for p in vehicle.partitions if not partition_members(vehicle, p.id)],
         "every partition is realized by circuit neurons", "partitions with no neuron", file_span),
        ("neurons-placed", [n.id for n in vehicle.circuit.neurons if n.partition is None],
         "every neuron belongs to a partition", "neurons in no partition", circuit_span),
        ("sensors-used", [s.id for s in vehicle.circuit.sensors if s.id not in sensors_used],
         "every sensor feeds the circuit", "sensors that feed no synapse", circuit_span),
        ("neurons-fed", [n.id for n in vehicle.circuit.neurons if n.id not in fed],
         "every neuron receives a synapse", "neurons no synapse reaches", circuit_span),
        ("neurons-reach-outputs", [n.id for n in vehicle.circuit.neurons if n.id not in reaching_outputs],
         "every neuron reaches an output neuron", "neurons whose spikes reach no output", circuit_span),
        ("outputs-read", [o for o in vehicle.circuit.outputs if o not in read],
         "every output neuron is read by the logic", "output neurons the logic never reads", circuit_span),
        ("cases-traced", [c.id for c in vehicle.actuation.cases if not c.requirements],
         "every logic case traces to a requirement", "cases that trace to no requirement", vehicle.actuation.span),
        ("scenarios-traced", [s.id for s in vehicle.exercisers() if not s.requirements],
         f"every scenario{', situation and intent' if situations or vehicle.intents else ''} traces to a requirement",
         f"scenarios{', situations or intents' if situations or vehicle.intents else ''} that exercise no requirement",
         file_span),
        ("scenarios-tabled", [s.id for s in untabled],
         "every scenario has a published table row",
         "scenarios with no table row" + "".join(f" ({row})" for s in untabled for row in [_untabled(vehicle, s)] if row),
         untabled[0].span if untabled else file_span),
    ]
    found = [TraceRule(ident, tuple(offenders), holds, fails, span) for ident, offenders, holds, fails, span in rules]
    return [*found, _consistency_rule(vehicle)]


def _untabled(vehicle: m.Vehicle, scenario: m.Scenario) -> str:
    """A scenario with no table row, and the row the circuit computes for it (to check against the paper,
    then paste), when there is a table and the circuit's final potentials depend on the track alone."""
    from verifier.concrete.semantics import compile_circuit, run_circuit
    from verifier.concrete.stimulus import mate_track, reads_context, sensor_inputs

    stimulus = vehicle.stimulus
    if not vehicle.tables or stimulus is None or reads_context(vehicle.circuit):
        return ""
    table = vehicle.tables[0]
    track = mate_track(stimulus, scenario.motion)
    final = run_circuit(compile_circuit(vehicle.circuit), sensor_inputs(stimulus, vehicle.circuit, track),
                     stimulus.window).final
    cells = " ".join("." if final[c] == 0 else str(final[c]) for c in table.columns)
    aggregates = " ".join(str(a.value(table.columns, final)) for a in table.aggregates)
    return f"the circuit computes, for table {table.id}: row {scenario.id}: {cells}" + \
        (f" | {aggregates}" if aggregates else "")


def _consistency_rule(vehicle: m.Vehicle) -> TraceRule:
    """``consistency``: each ``case`` (a guarded case; the ``otherwise`` default is a fallback, not a
    claim) that traces a requirement selects an action some scenario, situation or intent exercising that
    requirement intends -- a requirement all of whose scenarios back off cannot be realized by a turn.
    Requirements nothing exercises are left to ``requirements-exercised``.  Located at the first
    offending case line."""
    intended: dict[str, set[str]] = {}
    for item in vehicle.exercisers():
        for requirement in item.requirements:
            intended.setdefault(requirement, set()).add(str(item.action))
    offenders: list[str] = []
    span: m.Span | None = None
    for case in vehicle.actuation.cases:
        if case.guard is None:
            continue
        for requirement in case.requirements:
            wanted = intended.get(requirement)
            if wanted is not None and str(case.action) not in wanted:
                offenders.append(f"{case.id} traces {requirement}, whose scenarios intend {', '.join(sorted(wanted))}")
                span = span or case.span
    return TraceRule("consistency", tuple(offenders),
                     "every case selects an action some scenario of each requirement it traces intends",
                     "cases whose action no scenario of the requirement they trace intends",
                     span or vehicle.actuation.span)


def check_trace(vehicle: m.Vehicle) -> list[Obligation]:
    """Forward (requirement -> partition -> circuit -> logic) and backward links, orphans named."""
    return [_obligation(rule.id, list(rule.offenders), rule.holds, rule.fails, rule.span) for rule in trace_rules(vehicle)]


@record
class Impact:
    item: str
    depends_on: dict[str, tuple[str, ...]]
    dependents: dict[str, tuple[str, ...]]


def find_item(vehicle: m.Vehicle, name: str) -> list[str]:
    """Nodes whose id is ``name`` (or ``kind:name`` exactly)."""
    g = build_graph(vehicle)
    if name in g:
        return [name]
    return sorted(k for k in g.nodes if split(k)[1] == name)


def impact(vehicle: m.Vehicle, key: str) -> Impact:
    """What ``key`` depends on, and what depends on it, grouped by kind in phase order."""
    import networkx as nx

    g = build_graph(vehicle)

    def grouped(keys: set[str]) -> dict[str, tuple[str, ...]]:
        result: dict[str, tuple[str, ...]] = {}
        for kind in KINDS:
            names = sorted((split(k)[1] for k in keys if split(k)[0] == kind), key=_natural)
            if names:
                result[kind] = tuple(names)
        return result

    return Impact(key, grouped(nx.ancestors(g, key)), grouped(nx.descendants(g, key)))


def _natural(text: str) -> tuple[int, int, str]:
    """Numeric names in numeric order (compared as digit strings: no conversion, whatever their length),
    then the others."""
    if text.isascii() and text.isdigit():
        digits = text.lstrip("0")
        return (0, len(digits), digits)
    return (1, 0, text)
