"""The graphviz figures: the process (the paper's Fig. 1), the circuit (Fig. 2) and the traceability graph.

Each ``*_dot`` function returns DOT source (pure, deterministic); :func:`render_svg` lays it
out with ``dot -Tsvg`` through the ``graphviz`` python package, imported lazily so that the
rest of bvverify works without it.  The SVG is cleaned for inlining (no XML prolog, no
comments, so no graphviz version either; ids prefixed so several figures share one page).
"""

from __future__ import annotations

import html
import re
from typing import Any

from verifier import model as m
from verifier.obligations.trace import build_graph, split

FONT = "DejaVu Sans,Helvetica,Arial,sans-serif"
INHIBITORY = "#c0392b"
EXCITATORY = "#1f2d3d"
KIND_STYLE = {  # traceability graph: node shape and fill per kind
    "requirement": ("note", "#fde9c9"),
    "partition": ("folder", "#dbe9f6"),
    "sensor": ("box", "#e8e8e8"),
    "neuron": ("circle", "#ffffff"),
    "case": ("hexagon", "#e3f4e1"),
    "scenario": ("component", "#f3e1f4"),
    "situation": ("component", "#fbe3e3"),
    "table": ("tab", "#eeeeee"),
}
LINK_COLOR = {  # one colour per kind of link, so the legend tells them apart
    "realizes": "#2b6cb0", "within": "#63b3ed", "in": "#00838f", "synapse": "#555555",
    "read by": "#2f855a", "traces": "#9ac12f", "exercises": "#805ad5", "intended action": "#d53f8c",
    "published row": "#b7791f", "table cell": "#bbbbbb",
}


class DiagramUnavailable(Exception):
    """graphviz (the python package or the ``dot`` program) is missing; the message says how to install it."""


def q(text: str) -> str:
    """A DOT double-quoted string."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def h(text: object) -> str:
    """Text for a DOT HTML-like label."""
    return html.escape(str(text), quote=True)


def render_svg(dot_source: str) -> str:
    """Lay out ``dot_source`` with ``dot -Tsvg``; raises :class:`DiagramUnavailable` without graphviz."""
    try:
        import graphviz
    except ImportError:
        raise DiagramUnavailable("the graphviz python package is not installed (pip install graphviz)") from None
    try:
        data = graphviz.Source(dot_source).pipe(format="svg", engine="dot")
    except graphviz.ExecutableNotFound:
        raise DiagramUnavailable("the graphviz program dot is not installed (apt-get install graphviz)") from None
    return data.decode("utf-8")


_PROLOG = re.compile(r"<\?xml.*?\?>|<!DOCTYPE.*?>|<!--.*?-->", re.S)
_ID = re.compile(r'\bid="([^"]*)"')


# the ways an SVG refers to one of its own ids: href="#x" / xlink:href="#x" (<use>, glyphs of
# matplotlib's text), url(#x) in attributes and style (clip paths, markers, gradients)
_REFERENCE = re.compile(r'(?P<attr>\b(?:xlink:)?href=")#(?P<href>[^"]*)"|url\(\s*#(?P<url>[^)\s]*)\s*\)')


def clean_svg(svg: str, prefix: str) -> str:
    """The ``<svg>`` element alone: no prolog, doctype or comments; every id prefixed.

    Every reference to an id of the same SVG is prefixed too, so that several figures share one
    page without their ids colliding and without a reference dangling (matplotlib draws text as
    ``<use xlink:href="#glyph">``: a dangling reference is a figure without its text).
    """
    body = _PROLOG.sub("", svg).strip()
    defined = set(_ID.findall(body))

    def reference(match: re.Match[str]) -> str:
        if match.group("attr") is not None:
            target = match.group("href")
            return f'{match.group("attr")}#{prefix}-{target}"' if target in defined else match.group(0)
        target = match.group("url")
        return f"url(#{prefix}-{target})" if target in defined else match.group(0)

    body = _REFERENCE.sub(reference, body)
    body = _ID.sub(lambda match: f'id="{prefix}-{match.group(1)}"', body)
    body = re.sub(r"\n\s*\n", "\n", body)
    return body


def standalone_svg(inline: str) -> str:
    """An SVG file for report.md: the inline element with an XML prolog."""
    return '<?xml version="1.0" encoding="UTF-8" standalone="no"?>\n' + inline + "\n"


# Fig. 1 -------------------------------------------------------------------------------------------


PANEL_ITEMS = 10  # ids listed per line of a process panel; the rest are counted


def _ids(names: list[str]) -> str:
    shown = ", ".join(names[:PANEL_ITEMS])
    return shown + (f", … (+{len(names) - PANEL_ITEMS} more)" if len(names) > PANEL_ITEMS else "")


GUARD_CHARS = 120
"""A guard longer than this is cut in the process panel (a line of thousands of characters makes the figure
tens of thousands of points wide); the whole guard is in the truth table, report.json and the spec."""


def _clipped(guard: str) -> str:
    if len(guard) <= GUARD_CHARS:
        return guard
    cut = guard[:GUARD_CHARS].rsplit(" ", 1)[0]
    return f"{cut} … ({len(guard):,} characters in all)"


def _panel(title: str, rows: list[str], colour: str) -> str:
    cells = "".join(f'<TR><TD ALIGN="LEFT" BALIGN="LEFT">{r}</TD></TR>' for r in rows) or '<TR><TD>(none)</TD></TR>'
    return (f'<<TABLE BORDER="1" CELLBORDER="0" CELLSPACING="0" CELLPADDING="4" BGCOLOR="{colour}">'
            f'<TR><TD><B>{h(title)}</B></TD></TR>{cells}</TABLE>>')


def process_dot(process: dict[str, Any]) -> str:
    """Behaviour -> partitions -> circuit -> actuation, each phase a panel listing its items."""
    b = process["behaviour"]
    behaviour = [f"<B>{h(r['id'])}</B>" for r in b["requirements"][:PANEL_ITEMS]]
    behaviour += [f"{h(s['id'])}: {h(s['motion'])} → {h(s['action'])}" for s in b["scenarios"][:PANEL_ITEMS]]
    situations = b.get("situations", [])
    behaviour += [f"{h(q['id'])}: window {h(q['window'])} → {h(q['action'])}" for q in situations[:PANEL_ITEMS]]
    for what, items in (("requirements", b["requirements"]), ("scenarios", b["scenarios"]), ("situations", situations)):
        if len(items) > PANEL_ITEMS:
            behaviour.append(f"… (+{len(items) - PANEL_ITEMS} more {what})")
    depth: dict[str, int] = {}
    for p in process["partitions"]:
        parent = p["within"]
        depth[p["id"]] = depth.get(parent, -1) + 1 if parent else 0
    partitions = [("  " * depth[p["id"]]).replace(" ", "&#160;") + f"<B>{h(p['id'])}</B>&#160;realizes "
                  f"{h(', '.join(p['realizes']) or '-')}" for p in process["partitions"]]
    c = process["circuit"]
    circuit = ["sensors: " + h(_ids([s["id"] for s in c["sensors"]]) or "-")]
    groups: dict[str, list[str]] = {}
    for n in c["neurons"]:
        groups.setdefault(n["partition"] or "(no partition)", []).append(n["id"])
    circuit += [f"{h(k)}: {h(_ids(v))}" for k, v in groups.items()]
    circuit += [f"outputs: {h(_ids(c['outputs']))} (true when final potential ≥ {c['readout']})",
                f"{len(c['synapses'])} synapses"]
    a = process["actuation"]
    actuation = [f"{h(k['action'])} when {h(_clipped(k['guard']))}" if k["guard"] != "otherwise"
                 else f"otherwise {h(k['action'])}" for k in a["cases"]]
    actuation.insert(0, f"<I>{h(a['mode'])} cases</I>")
    panels = [("behaviour", "1. Behaviour definition", behaviour, "#fdf1dc"),
              ("partitions", "2. Behaviour partitioning", partitions, "#e5eff9"),
              ("circuit", "3. Partition realization (SNN)", circuit, "#f0f0f0"),
              ("actuation", "4. Actuation (wheel logic)", actuation, "#e7f5e5")]
    lines = ["digraph process {", "  rankdir=LR; nodesep=0.3; ranksep=0.5;",
             f"  node [shape=plaintext fontname={q(FONT)} fontsize=11]; edge [penwidth=1.6 color=\"#444444\"];"]
    for key, title, rows, colour in panels:
        lines.append(f"  {key} [label={_panel(title, rows, colour)}];")
    lines.append("  behaviour -> partitions -> circuit -> actuation;")
    lines.append("}")
    return "\n".join(lines) + "\n"


# Fig. 2 -------------------------------------------------------------------------------------------


def circuit_dot(vehicle: m.Vehicle) -> str:
    """The circuit like the paper's Fig. 2: sensors at the left, partitions as nested clusters.

    Excitatory synapses are plain dark arrows, inhibitory ones red with a bar (``tee``) head;
    each synapse is labelled with its signed weight and delay, each neuron shows its threshold.
    """
    c = vehicle.circuit
    outputs = set(c.outputs)
    lines = ["digraph circuit {",
             "  rankdir=LR; newrank=true; nodesep=0.25; ranksep=0.8; compound=true;",
             f"  graph [fontname={q(FONT)} fontsize=11 labeljust=l];",
             f"  node [fontname={q(FONT)} fontsize=11]; edge [fontname={q(FONT)} fontsize=9 arrowsize=0.7];"]
    lines.append('  subgraph "cluster_sensors" { label="sensors"; style="rounded,dashed"; color="#888888"; rank=same;')
    for s in c.sensors:
        what = f"bearing {s.sector}" if s.kind is m.SensorKind.BEARING else s.kind.value
        lines.append(f"    {q(s.id)} [shape=box style=\"rounded,filled\" fillcolor=\"#eeeeee\" label={q(s.id + chr(10) + what)}];")
    lines.append("  }")

    children: dict[str | None, list[m.Partition]] = {}
    for p in vehicle.partitions:
        children.setdefault(p.parent, []).append(p)

    def neuron_line(n: m.Neuron, indent: str) -> str:
        shape = "doublecircle" if n.id in outputs else "circle"
        fill = "#fff7d6" if n.id in outputs else "#ffffff"
        label = f"{n.id}\nθ={n.threshold}" if n.threshold is not None else n.id
        return f"{indent}{q(n.id)} [shape={shape} style=filled fillcolor=\"{fill}\" margin=0.02 label={q(label)}];"

    def cluster(p: m.Partition, indent: str) -> None:
        realizes = f" ({', '.join(p.requirements)})" if p.requirements else ""
        lines.append(f"{indent}subgraph {q('cluster_p_' + p.id)} {{ label={q(p.id + realizes)}; style=rounded; "
                     f"color=\"#2b6cb0\"; fontcolor=\"#2b6cb0\";")
        for n in c.neurons:
            if n.partition == p.id:
                lines.append(neuron_line(n, indent + "  "))
        for child in children.get(p.id, []):
            cluster(child, indent + "  ")
        lines.append(f"{indent}}}")

    for root in children.get(None, []):
        cluster(root, "  ")
    known = {p.id for p in vehicle.partitions}
    for n in c.neurons:
        if n.partition is None or n.partition not in known:
            lines.append(neuron_line(n, "  "))
    for s in c.synapses:
        label = f"w{s.weight:+d} d{s.delay}"
        if s.kind is m.SynapseKind.INHIBITORY:
            attrs = f'color="{INHIBITORY}" fontcolor="{INHIBITORY}" arrowhead=tee penwidth=1.4'
        else:
            attrs = f'color="{EXCITATORY}" fontcolor="{EXCITATORY}" arrowhead=normal'
        lines.append(f"  {q(s.source)} -> {q(s.target)} [label={q(label)} {attrs}];")
    if len(c.outputs) > 1:  # outputs in one column at the right, like the wheels' inputs
        lines.append("  { rank=same; " + " ".join(q(o) for o in c.outputs) + " }")
    lines.append("}")
    return "\n".join(lines) + "\n"


# Traceability graph ----------------------------------------------------------------------------------


def trace_dot(vehicle: m.Vehicle, omit: frozenset[str] = frozenset({"table cell"})) -> str:
    """The graph of :func:`verifier.obligations.trace.build_graph`; an arrow u -> v means v depends on u.

    Links in ``omit`` (by default the many neuron -> scenario table-cell links) are left out
    of the drawing; the traceability matrix lists them.
    """
    g = build_graph(vehicle)
    lines = ["digraph trace {", "  rankdir=LR; newrank=true; nodesep=0.15; ranksep=1.0;",
             f"  node [fontname={q(FONT)} fontsize=10 style=filled]; edge [arrowsize=0.6];"]
    by_kind: dict[str, list[str]] = {}
    for key in g.nodes:
        by_kind.setdefault(split(key)[0], []).append(key)
    for kind in ("sensor", "neuron", "partition", "table", "case", "scenario", "situation", "requirement"):
        keys = by_kind.get(kind, [])
        if not keys:
            continue
        shape, fill = KIND_STYLE.get(kind, ("box", "#ffffff"))
        lines.append("  { rank=same;" if kind not in ("neuron",) else "  {")
        for key in keys:
            name = split(key)[1]
            width = ' width=0.4 fixedsize=false margin=0.02' if kind == "neuron" else ""
            lines.append(f"    {q(key)} [shape={shape} fillcolor=\"{fill}\" label={q(name)} "
                         f"tooltip={q(kind + ' ' + name)}{width}];")
        lines.append("  }")
    for u, v, attrs in g.edges(data=True):
        link = attrs.get("link", "")
        if link in omit:
            continue
        colour = LINK_COLOR.get(link, "#555555")
        lines.append(f"  {q(u)} -> {q(v)} [color=\"{colour}\" tooltip={q(link)}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def legend_links() -> list[tuple[str, str]]:
    return [(k, v) for k, v in LINK_COLOR.items() if k != "table cell"]
