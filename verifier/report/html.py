"""``index.html``: one self-contained page (inline CSS and SVG, no script, no network)."""

from __future__ import annotations

import re

from html import escape
from typing import Any

from verifier.counterexamples import (Collisions, ContractFailure, Counterexample, DeadCases, IntentFailure, Orphans,
                                      Overlap, PerceptionFailure, Replay, SituationFailure, StaleExpectation, TableMismatch,
                                      Unclassified, WrongAction, run_of)
from verifier.report.terminal import render_behaviour_counterexample, unknown_note
from verifier.report.data import FUZZ_STATUS_TEXT, skipped
from verifier.results import CheckReport, Status

CSS = """
:root { --ok: #1d6b2a; --ok-bg: #e3f4e1; --bad: #a4161a; --bad-bg: #fde2e1; --unk: #8a5a00; --unk-bg: #fff1cc;
  --exp: #3d3d8f; --exp-bg: #e6e6f7; --held: #1f5f8b; --held-bg: #e1eef8; --line: #d0d7de; --muted: #57606a; --accent: #2b6cb0; }
* { box-sizing: border-box; }
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; font-size: 14px; line-height: 1.45; color: #1f2328;
  margin: 0 auto; padding: 16px 28px 48px; max-width: 1240px; background: #ffffff; }
h1 { font-size: 24px; margin: 8px 0 4px; }
h2 { font-size: 19px; margin: 32px 0 8px; padding-bottom: 4px; border-bottom: 2px solid var(--line); }
h3 { font-size: 15px; margin: 18px 0 6px; }
p { margin: 6px 0; }
code, .mono { font-family: "DejaVu Sans Mono", Menlo, Consolas, monospace; font-size: 12.5px; }
nav ol { margin: 4px 0; padding-left: 22px; columns: 2; max-width: 640px; }
.muted { color: var(--muted); }
p.expected { color: var(--exp); }
.verdict { padding: 10px 14px; border-radius: 6px; font-size: 16px; margin: 10px 0; border: 1px solid; }
.verdict.v0 { background: var(--ok-bg); color: var(--ok); border-color: var(--ok); }
.verdict.v1 { background: var(--bad-bg); color: var(--bad); border-color: var(--bad); }
.verdict.v3 { background: var(--unk-bg); color: var(--unk); border-color: var(--unk); }
table { border-collapse: collapse; margin: 8px 0 12px; }
th, td { border: 1px solid var(--line); padding: 3px 7px; text-align: left; vertical-align: top; }
th { background: #f6f8fa; font-weight: 600; }
td.num, th.num { text-align: center; }
.badge { display: inline-block; padding: 0 7px; border-radius: 10px; font-size: 12px; font-weight: 700; }
.badge.proved { background: var(--ok-bg); color: var(--ok); }
.badge.holds { background: var(--held-bg); color: var(--held); border: 1px dashed var(--held); }
.badge.violated, .badge.failed, .badge.stale { background: var(--bad-bg); color: var(--bad); }
.badge.counterexample { background: var(--unk-bg); color: var(--unk); }
.badge.passed { background: var(--ok-bg); color: var(--ok); }
.badge.unknown { background: var(--unk-bg); color: var(--unk); }
.badge.expected { background: var(--exp-bg); color: var(--exp); }
td.bad { background: var(--bad-bg); color: var(--bad); font-weight: 700; }
td.good { background: var(--ok-bg); color: var(--ok); }
tr.bad td { background: var(--bad-bg); }
tr.exp td { background: var(--exp-bg); }
td.gap { background: var(--bad-bg); color: var(--bad); font-weight: 700; }
tr.amb td { background: var(--unk-bg); }
tr.amb td.flag { color: var(--unk); font-weight: 700; }
tr.unreached td { color: #8c959f; }
td.blank { color: #8c959f; }
td.spike { background: #dbe7fb; color: #1f5fbf; font-weight: 700; }
figure { margin: 10px 0 14px; overflow-x: auto; }
figure svg { max-width: 100%; height: auto; }
figure .wide { overflow: auto; max-height: 85vh; border: 1px solid #d0d7de; }
figure .wide svg { max-width: none; }
figcaption { color: var(--muted); font-size: 12.5px; margin-top: 4px; max-width: 980px; }
.legend span { margin-right: 14px; white-space: nowrap; }
.swatch { display: inline-block; width: 22px; height: 0; border-top: 2px solid; vertical-align: middle; margin-right: 4px; }
details { margin: 4px 0 10px; }
summary { cursor: pointer; color: var(--accent); }
.skip { background: #f6f8fa; border-left: 4px solid #8c959f; padding: 6px 10px; color: var(--muted); margin: 6px 0; }
.hook { border: 2px dashed var(--line); padding: 8px 12px; color: var(--muted); }
.scroll { overflow-x: auto; }
.rasters { display: flex; flex-wrap: wrap; gap: 6px 22px; align-items: flex-start; }
.rasters figure { margin: 4px 0; }
.rasters figcaption { max-width: 360px; }
ul.tight { margin: 4px 0; padding-left: 20px; }
"""

DASH = '<td><span class="muted">—</span></td>'

SECTIONS = [("summary", "Summary"), ("process", "The process (Fig. 1)"), ("circuit", "The circuit (Fig. 2)"),
            ("traceability", "Traceability"), ("table", "Table 1: published vs computed"),
            ("truth-table", "The wheel logic: truth table"), ("speed", "Mate speed: the classes at other speeds"),
            ("rasters", "Spike rasters per scenario"),
            ("simulation", "Simulation figures"), ("obligations", "Every obligation"), ("notes", "Provenance notes"),
            ("inputs", "Inputs and tool versions")]


def e(value: object) -> str:
    return escape(str(value), quote=True)


def anchor(oid: str) -> str:
    return "ob-" + "".join(ch if ch.isalnum() else "-" for ch in oid)


def badge(status: str) -> str:
    return f'<span class="badge {e(status)}">{e(status)}</span>'


def skip_note(reason: str) -> str:
    return f'<p class="skip">Not shown: {e(reason)}.</p>'


WIDE_PT = 1800
"""A figure wider than this (graphviz points) is shown at its own size in a scrolling box: scaled to the
page, its labels would be too small to read (the follower's circuit is 3,900 points wide, its process
figure 32,000)."""

_SVG_WIDTH = re.compile(r'<svg[^>]*?\swidth="([0-9.]+)pt"')


def figure_block(svg: str | None, caption: str, reason: str | None = None) -> str:
    if svg is None:
        return skip_note(reason or "not drawn")
    width = _SVG_WIDTH.search(svg[:2000])
    if width is not None and float(width.group(1)) > WIDE_PT:
        return (f'<figure>\n<div class="wide">\n{svg}\n</div>\n<figcaption>{caption} (Shown at its own size, '
                f"{float(width.group(1)):,.0f} points wide: scroll to see all of it.)</figcaption>\n</figure>")
    return f"<figure>\n{svg}\n<figcaption>{caption}</figcaption>\n</figure>"


# Sections ---------------------------------------------------------------------------------------------


def _fuzz_findings_html(fuzz: dict[str, Any] | None) -> list[str]:
    """Every failure the fuzz document holds: what failed, by how much, the motion and how to replay it."""
    found = [p for p in (fuzz or {}).get("properties", []) if p.get("failure")]
    if not found:
        return []
    out = ["<h3>Fuzz findings</h3><ul>"]
    for p in found:
        f = p["failure"]
        figure = ("" if f["figure"] is None else
                  f' <span class="muted">(margin {f["figure"]:.4g}: negative by how much it failed)</span>')
        how = "the first failing motion, not shrunk" if not f["shrunk"] else "the shrunk motion"
        replay = (f'<p>replay: <code>{e(f["replay"])}</code></p>' if f["replay"] else
                  '<p class="muted">not saved to a file: save the motion below as a .mate file and replay it with '
                  '<code>bvverify sim SPEC --mate FILE -o DIR</code></p>')
        out.append(f'<li>{badge(p["status"])} <code>{e(p["property"])}</code>: {e(f["message"] or "")}{figure}'
                   f'{replay}<details><summary>{how}</summary><pre>{e(f["motion"] or "")}</pre></details></li>')
    out.append("</ul>")
    return out


def summary_html(data: dict[str, Any], report: CheckReport) -> str:
    s = data["summary"]
    c = s["counts"]
    expected = f', {c["expected"]} expected' if s["expected"] else ""
    banner = 1 if s.get("fuzz_failed") else s["exit_code"]  # a fuzzed failure is a failure, whatever check says
    out = [f'<p class="verdict v{banner}"><strong>{e(s["verdict"].capitalize())}.</strong> '
           f'{c["proved"]} proved, {c["holds"]} held, {c["violated"]} violated, {c["unknown"]} unknown{expected} '
           f'of {s["total"]} obligations '
           f'(exit code {s["exit_code"]}).</p>']
    out.append("<h3>Kinds of evidence, kept apart</h3>")
    out.append('<table><thead><tr><th>evidence</th><th>what it covers</th><th class="num">proved / held</th>'
               '<th class="num">violated / failed</th><th class="num">unknown</th></tr></thead><tbody>')
    for row in s["evidence"]:
        out.append(f'<tr><td>{e(row["kind"])}</td><td>{e(row["meaning"])}</td><td class="num">{row["proved"] + row["holds"]}</td>'
                   f'<td class="num">{row["violated"]}</td><td class="num">{row["unknown"]}</td></tr>')
    fuzz = s.get("fuzz")
    if fuzz is None:
        out.append('<tr><td>fuzzing</td><td>not part of this report (bvverify fuzz SPEC --json; report --fuzz FILE)</td>'
                   '<td class="num">-</td><td class="num">-</td><td class="num">-</td></tr>')
    else:
        for p in fuzz["properties"]:
            weak = " (weakly tested)" if p["weakly_tested"] else ""
            out.append(f'<tr><td>fuzzing</td><td>{e(p["property"])}: {p["examples"]} examples, {p["exercised"]} '
                       f'exercised, {p["beyond_body"]} beyond the body (seed {fuzz["seed"]}){e(weak)}'
                       f'{e(FUZZ_STATUS_TEXT.get(p["status"], ""))}</td>'
                       f'<td class="num">{p["passed"]}</td><td class="num">{p["failed"]}</td><td class="num">-</td></tr>')
    out.append("</tbody></table>")
    out.extend(_fuzz_findings_html(fuzz))
    expected = any(counts.get("expected") for counts in s["by_kind"].values())  # a column only when some are
    held = any(counts.get("holds") for counts in s["by_kind"].values())
    out.append('<table><thead><tr><th>kind</th><th class="num">proved</th>' + ('<th class="num">holds</th>' if held else "")
               + '<th class="num">violated</th><th class="num">unknown</th>'
               + ('<th class="num">expected</th>' if expected else "") + '</tr></thead><tbody>')
    for kind, counts in s["by_kind"].items():
        cls = ' class="bad"' if counts["violated"] else ""
        out.append(f'<tr{cls}><td>{e(kind)}</td><td class="num">{counts["proved"]}</td>'
                   + (f'<td class="num">{counts.get("holds", 0)}</td>' if held else "")
                   + f'<td class="num">{counts["violated"]}</td><td class="num">{counts["unknown"]}</td>'
                   + (f'<td class="num">{counts.get("expected", 0)}</td>' if expected else "") + '</tr>')
    out.append("</tbody></table>")
    if s["expected"]:
        out.append("<h3>Expected findings</h3><p>Violations the spec declares with their reason "
                   "(<code>expect violated</code>): neither a pass nor a failure while they are still found; one no "
                   "longer found is a stale expectation, a violation.</p><ul class=\"tight\">")
        for f in s["expected"]:
            judged = ("" if f["judged_here"] else
                      f' (judged by bvverify fuzz only; check\'s simulated motions: {e(f["status"])})')
            out.append(f'<li>{badge(f["status"])} <a href="#{anchor(f["id"])}"><code>{e(f["id"])}</code></a>{judged}: '
                       f'{e(f["reason"])} <span class="muted">(declared at <code>{e(f["declared"] or "")}</code>)</span></li>')
        out.append("</ul>")
    if s["fails"]:
        out.append("<h3>What does not hold</h3><ul class=\"tight\">")
        for f in s["fails"]:
            out.append(f'<li>{badge(f["status"])} <a href="#{anchor(f["id"])}"><code>{e(f["id"])}</code></a>: '
                       f'{e(f["message"])}</li>')
        out.append("</ul>")
    out.append("<h3>What holds</h3>")
    if s["holds"]:
        proved = sum(1 for f in s["holds"] if f["status"] == "proved")
        held = len(s["holds"]) - proved
        out.append("<details><summary>" + f'{proved} proved obligation{"" if proved == 1 else "s"}'
                   + (f', {held} held on simulated or sampled motions (evidence, not proofs)' if held else "")
                   + '</summary><ul class="tight">')
        for f in s["holds"]:
            out.append(f'<li>{badge(f["status"])} <a href="#{anchor(f["id"])}"><code>{e(f["id"])}</code></a>: '
                       f'{e(f["message"])}</li>')
        out.append("</ul></details>")
    else:
        out.append("<p>Nothing is proved.</p>")
    if data["skipped"]:
        out.append("<h3>Parts of this report not computed or not drawn</h3><ul class=\"tight\">")
        for item in data["skipped"]:
            out.append(f"<li><strong>{e(item['part'])}</strong>: {e(item['reason'])}</li>")
        out.append("</ul>")
    return "\n".join(out)


def circuit_legend() -> str:
    return ('<p class="legend"><span><span class="swatch" style="border-color:#1f2d3d"></span>excitatory synapse '
            '(arrow)</span><span><span class="swatch" style="border-color:#c0392b"></span>inhibitory synapse '
            '(red, bar head ⊣)</span><span>label <code>w±n dk</code>: signed weight n, delay k steps</span>'
            '<span>θ: threshold</span><span>double circle: output neuron</span></p>')


def trace_legend(colors: list[tuple[str, str]]) -> str:
    items = "".join(f'<span><span class="swatch" style="border-color:{c}"></span>{e(k)}</span>' for k, c in colors)
    return f'<p class="legend">{items}</p>'


def matrix_html(t: dict[str, Any]) -> str:
    out = ['<div class="scroll"><table><thead><tr><th>requirement</th><th>partitions</th><th>neurons</th>'
           '<th>cases</th><th>scenarios</th></tr></thead><tbody>']
    for row in t["rows"]:
        cells = [f"<td><strong>{e(row['requirement'])}</strong></td>"]
        for col in ("partitions", "neurons", "cases", "scenarios"):
            items = row[col]
            if col in row["gaps"]:
                cells.append('<td class="gap">gap: none</td>')
            else:
                cells.append(f"<td>{e(', '.join(items))}</td>" if items else DASH)
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table></div>")
    out.append('<table><thead><tr><th>items linked to nothing</th><th>items</th></tr></thead><tbody>')
    for label, items in t["unlinked"].items():
        cls = ' class="gap"' if items else ""
        out.append(f"<tr><td>{e(label)}</td><td{cls}>{e(', '.join(items)) if items else 'none'}</td></tr>")
    out.append("</tbody></table>")
    gaps = t["gap_count"]
    verdict = "No gaps: every requirement is realized and exercised, every item is linked." if not gaps \
        else f"{gaps} gaps, highlighted in red."
    out.append(f"<p>{verdict}"
               " A dash is an empty cell the trace rules do not require (a requirement needs a partition with "
               "neurons and a scenario or a case).</p>")
    return "\n".join(out)


def table_html(tables: list[dict[str, Any]]) -> str:
    out = []
    for t in tables:
        out.append(f"<h3>{e(t['id'])}: {e(t['title'])}</h3>")
        if not t["computed"]:
            out.append(skip_note("nothing computed: the spec has no stimulus model or the circuit cannot be simulated"))
        header = "".join(f'<th class="num">{e(c)}</th>' for c in t["columns"])
        out.append(f'<div class="scroll"><table><thead><tr><th>scenario</th>{header}<th>mismatches</th></tr></thead><tbody>')
        for row in t["rows"]:
            cells = [f"<td><strong>{e(row['scenario'])}</strong></td>"]
            for c in row["cells"]:
                shown = "." if c["blank"] else str(c["published"])
                if c["match"] is False:
                    cells.append(f'<td class="num bad" title="published {c["published"]}, computed {c["computed"]}">'
                                 f'{e(shown)} → {c["computed"]}</td>')
                elif c["blank"]:
                    cells.append(f'<td class="num blank">{e(shown)}</td>')
                else:
                    cells.append(f'<td class="num">{e(shown)}</td>')
            cells.append(f'<td class="num{" bad" if row["mismatches"] else ""}">{row["mismatches"]}</td>')
            out.append("<tr>" + "".join(cells) + "</tr>")
        out.append("</tbody></table></div>")
        for a in t["aggregates"]:
            cols = a["columns"] if isinstance(a["columns"], str) else ", ".join(a["columns"])
            out.append(f"<p>{e(a['id'])}: {e(a['meaning'])} ({e(a['function'])} over {e(cols)} columns).</p>")
        out.append(f"<p>Each cell shows the published value; where the circuit computes another final potential "
                   f"it shows <span class=\"badge violated\">published → computed</span>. A printed blank is "
                   f"<code>.</code> and reads as 0. {t['mismatches']} mismatching cells.</p>")
    return "\n".join(out) if out else "<p>The spec has no table.</p>"


def truth_html(tt: dict[str, Any]) -> str:
    if not tt["computed"]:
        return skip_note(tt["reason"])
    out = ["<p>Guards (" + e(tt["mode"]) + " cases): " +
           "; ".join(f"<code>{e(g['action'])}</code> when <code>{e(g['guard'])}</code>" if g["guard"] != "otherwise"
                     else f"otherwise <code>{e(g['action'])}</code>" for g in tt["guards"]) + ".</p>"]
    reach = tt["reachability"]
    if reach.get("computed"):
        out.append(f"<p>Reachable: by running the circuit on every input the stimulus model allows "
                   f"({reach['choices_per_step']} mate positions per step, {reach['runs']} inputs).</p>")
    else:
        out.append(skip_note("reachability " + reach.get("reason", "not computed")))
    heads = "".join(f'<th class="num">{e(o)}</th>' for o in tt["outputs"])
    out.append(f'<div class="scroll"><table><thead><tr>{heads}<th>guards holding</th><th>selected</th><th>ambiguous</th>'
               f'<th>reachable</th><th>an input reaching it</th><th>Table 1 scenarios</th></tr></thead><tbody>')
    for r in tt["rows"]:
        classes = []
        if r["ambiguous"] or r["undefined"]:
            classes.append("amb")
        if r["reachable"] is False:
            classes.append("unreached")
        cls = f' class="{" ".join(classes)}"' if classes else ""
        bits = "".join(f'<td class="num">{v}</td>' for v in r["values"].values())
        reachable = {True: "yes", False: "no", None: "not computed"}[r["reachable"]]
        flag = "AMBIGUOUS" if r["ambiguous"] else ("no action" if r["undefined"] else "")
        out.append(f"<tr{cls}>{bits}<td>{e(', '.join(r['guards_holding']) or '—')}</td>"
                   f"<td>{e(', '.join(r['selected']) or 'nothing')}</td><td class=\"flag\">{flag}</td>"
                   f"<td>{reachable}</td><td class=\"mono\">{e(r['example_input'] or '')}</td>"
                   f"<td>{e(', '.join(r['scenarios']))}</td></tr>")
    out.append("</tbody></table></div>")
    amb = tt["ambiguous"]
    out.append(f"<p>{len(amb)} ambiguous states ({e(', '.join(amb) or 'none')}); reachable among them: "
               f"{e(', '.join(tt['ambiguous_reachable']) or 'none')}. The example input lists the mate per step "
               f"(<code>sector@proximity</code>, <code>-</code> out of view).</p>")
    return "\n".join(out)


def speed_html(r: dict[str, Any]) -> str:
    """The robustness heat map: a cell per class and speed interval, green where the intended action is
    selected, red where not."""
    if not r.get("computed"):
        return skip_note("no stimulus model or no circuit to run: nothing to tabulate")
    claim = (f"The spec claims speeds {e(r['claimed'])} (obligations <code>robust/*</code>)." if r["claimed"]
             else "The spec claims no speed range; the default range 1/3 .. 2 is shown.")
    head = "".join(f'<th class="num">{e(s)}</th>' for s in r["speeds"])
    out = [f"<p>{claim} A mate at speed <i>s</i> is at sweep position floor((k-1)&middot;<i>s</i>) at step "
           "<i>k</i>: slower than Table 1's sweep (1 sector per step) it dwells in a sector, faster it skips "
           "sectors. Each cell is the action the logic selects on the class's crossing at that speed; green: the "
           "intended action, red: another one.</p>",
           f'<div class="scroll"><table><thead><tr><th>scenario</th><th>intended</th>{head}</tr></thead><tbody>']
    for row in r["rows"]:
        cells = "".join(f'<td class="num {"good" if c["intended"] else "bad"}">{e(c["action"])}</td>'
                        for c in row["cells"])
        out.append(f"<tr><td>{e(row['scenario'])}</td><td>{e(row['intended'])}</td>{cells}</tr>")
    out.append("</tbody></table></div>")
    return "\n".join(out)


def counterexample_html(cex: Counterexample, max_neurons: int) -> str:
    match cex:
        case ContractFailure():
            items = "".join(f"<li>{e(line)}</li>" for line in render_behaviour_counterexample(cex))
            return f'<ul class="tight">{items}</ul>'
        case StaleExpectation():
            return (f'<ul class="tight"><li>expected: {e(cex.expected)} ({e(cex.reason)})</li>'
                    f'<li>found by {e(cex.decider)}: {e(cex.found)}: {e(cex.message)}</li></ul>')
        case Collisions(collisions=collisions, unreachable=unreachable):
            out = ["<ul class=\"tight\">"]
            out += [f"<li>{e(c.scenarios[0])}, needing {e(c.actions[0])}, and {e(c.scenarios[1])}, "
                    f"needing {e(c.actions[1])}, both give outputs <code>{e(c.outputs)}</code>. {e(c.verdict)}. "
                    f"Phase to change: {e(c.phase)}.</li>" for c in collisions]
            out += [f"<li>{e(u.action)}: {e(u.reason)}</li>" for u in unreachable]
            out.append("</ul>")
            return "\n".join(out)
        case Orphans(orphans=names):
            return f"<p>orphans: {e(', '.join(names))}</p>"
        case DeadCases(dead=names):
            return f"<p>dead: {e(', '.join(names))}</p>"
        case Unclassified(kinds=kinds):
            rows = "".join(f"<li>{e(k.kind)}: {k.count if k.count is not None else 'some'} window(s), e.g. "
                           f"<code>{e(k.example)}</code></li>" for k in kinds)
            return f'<ul class="tight">{rows}</ul>'

    run = run_of(cex)
    intended = cex.intended if isinstance(cex, (WrongAction, PerceptionFailure, SituationFailure, IntentFailure)) else None
    out = [] if run is None else [run_html(run, max_neurons, intended)]
    if isinstance(cex, TableMismatch):
        out += [f"<p>Cell {e(x.column)}: published {x.published}, computed {x.computed} (<code>{e(x.at)}</code>).</p>"
                for x in cex.mismatches]
    if isinstance(cex, Overlap) and cex.scenarios_reaching_state:
        out.append(f"<p>Table 1 scenarios reaching this state: {e(', '.join(cex.scenarios_reaching_state))}.</p>")
    return "\n".join(out)


def run_html(run: Replay, max_neurons: int, intended: str | None) -> str:
    """A replayed window as a table (mate, sensor inputs, potentials with spikes, final potentials) and
    what the logic makes of its outputs."""
    out = []
    sensors, neurons = run.sensors, run.neurons
    if len(neurons) > max_neurons:
        out.append(skip_note(f"the step table ({len(neurons)} neurons) is above the limit of {max_neurons} "
                             "columns; report.json has every step"))
    else:
        head = "".join(f'<th class="num">{e(s)}</th>' for s in sensors) + "".join(
            f'<th class="num">{e(n)}</th>' for n in neurons)
        out.append('<div class="scroll"><table class="mono"><thead><tr><th>t</th><th>mate</th>'
                   f'{head}</tr></thead><tbody>')
        out.append(f'<tr><th colspan="2"></th><th colspan="{len(sensors)}">sensor inputs</th>'
                   f'<th colspan="{len(neurons)}">potential u (spike: blue, *)</th></tr>')
        for step in run.steps:
            where = f"{step.where[0]}@{step.where[1]}" if step.where else "-"
            cells = "".join(f'<td class="num">{step.inputs[s]}</td>' for s in sensors)
            for n in neurons:
                if n in step.spikes:
                    cells += f'<td class="num spike">{step.potentials[n]}*</td>'
                else:
                    cells += f'<td class="num">{step.potentials[n]}</td>'
            out.append(f'<tr><td>{step.t}</td><td>{e(where)}</td>{cells}</tr>')
        out.append(f'<tr><td colspan="{2 + len(sensors)}">final potential v</td>' +
                   "".join(f'<td class="num">{run.final.get(n, "")}</td>' for n in neurons) + "</tr>")
        out.append("</tbody></table></div>")
    outputs = " ".join(f"{k}={'1' if v else '0'}" for k, v in run.outputs.items())
    out.append(f"<p>Outputs <code>{e(outputs)}</code>; guards holding: {e(', '.join(run.guards_holding) or 'none')}; "
               f"selected: {e(', '.join(run.selected) or 'nothing')}"
               + (f"; intended: {e(intended)}" if intended else "") + ".</p>")
    return "\n".join(out)


def obligations_html(report: CheckReport, max_neurons: int) -> str:
    out = []
    if report.causes:
        out.append("<p>Violations grouped by cause: the one line that, changed, removes each group (found by search "
                   "over single-line edits, verifier/obligations/diagnose.py; a hint where to look, never a verdict).</p><ul>")
        for cause in report.causes:
            links = ", ".join(f'<a href="#{anchor(oid)}"><code>{e(oid)}</code></a>' for oid in cause.explains)
            out.append(f"<li>at <code>{e(cause.span)}</code>: {e(cause.text())} — explains {links}</li>")
        out.append("</ul>")
    out += ['<div class="scroll"><table><thead><tr><th>status</th><th>obligation</th><th>message</th><th>location</th>'
           '<th>requirements</th></tr></thead><tbody>']
    for o in report.obligations:
        cls = ("" if o.status.passed else ' class="bad"' if o.status is Status.VIOLATED
               else ' class="exp"' if o.status is Status.EXPECTED else "")
        out.append(f'<tr id="{anchor(o.id)}"{cls}><td>{badge(o.status.value)}</td><td><code>{e(o.id)}</code></td>'
                   f'<td>{e(o.message)}</td><td><code>{e(o.span) if o.span else ""}</code></td>'
                   f'<td>{e(", ".join(o.requirements))}</td></tr>')
    out.append("</tbody></table></div>")
    for o in report.obligations:
        if o.status.passed:
            continue
        out.append(f"<h3>{badge(o.status.value)} <code>{e(o.id)}</code></h3>")
        out.append(f"<p>{e(o.message)}" + (f" — at <code>{e(o.span)}</code>" if o.span else "") + "</p>")
        if o.expectation is not None and o.status is Status.EXPECTED:
            out.append(f'<p class="expected">Expected finding, still as stated: {e(o.expectation.reason)}</p>')
        out.extend(f'<p class="muted">note: {e(note)}</p>' for note in o.notes)
        if o.counterexample:
            out.append("<p>Counterexample:</p>" + counterexample_html(o.counterexample, max_neurons))
        elif o.status is Status.UNKNOWN:
            out.append(f"<p>{e(unknown_note(o))}</p>")
    return "\n".join(out)


def notes_html(notes: list[dict[str, Any]]) -> str:
    if not notes:
        return "<p>The spec has no notes.</p>"
    rows = "".join(f"<tr><td><code>{e(n['id'])}</code></td><td>{e(n['text'])}</td><td><code>{e(n['location'] or '')}</code></td></tr>"
                   for n in notes)
    return f"<table><thead><tr><th>note</th><th>text</th><th>where</th></tr></thead><tbody>{rows}</tbody></table>"


def inputs_html(report: CheckReport) -> str:
    """The provenance: tool and z3 versions and the sha256 of every input file (no date, so the page is reproducible)."""
    p = report.provenance
    if p is None:
        return skip_note("no provenance recorded for this check")
    rows = "".join(f"<tr><td><code>{e(f.path)}</code></td><td>{e(f.role)}</td><td class=\"mono\">{e(f.sha256)}</td></tr>"
                   for f in p.files)
    return (f"<p>Checked with bvverify {e(p.tool_version)} and z3 {e(p.z3_version)}. The same files with the same "
            f"versions give this page byte for byte.</p><table><thead><tr><th>file</th><th>role</th><th>sha256</th>"
            f"</tr></thead><tbody>{rows}</tbody></table>")


def provenance_line(report: CheckReport) -> str:
    """One line for the page header: versions and the spec's hash."""
    p = report.provenance
    if p is None:
        return ""
    return (f'<p class="muted">bvverify {e(p.tool_version)}, z3 {e(p.z3_version)}; spec sha256 '
            f'<code>{e(p.spec.sha256[:16])}…</code> and {len(p.files) - 1} model files (<a href="#inputs">all hashes</a>).</p>')


def simulation_html(figures: list[tuple[str, str]] | None) -> str:
    """HOOK for simulation figures (to be filled by the simulation work): ``(inline markup, caption)`` pairs.

    :func:`verifier.report.write.figure_markup` turns a figure file into the inline markup.
    """
    if not figures:
        return ('<p class="hook">Simulation figures: none yet. This section is the hook for them — pass figure '
                'files to <code>bvverify report --figure FILE</code> (or <code>build_files(..., figures=[...])</code>).</p>')
    return "\n".join(figure_block(markup, e(caption)) for markup, caption in figures)


def render_html(report: CheckReport, data: dict[str, Any], svgs: dict[str, str | None], svg_errors: dict[str, str],
                figures: list[tuple[str, str]] | None = None) -> str:
    """The whole page; ``svgs`` maps figure keys (``process``, ``circuit``, ``trace``, ``raster:<id>``) to inline SVG."""
    from verifier.report.diagrams import legend_links

    def reason(key: str, part: str) -> str | None:
        return skipped(data, part) or svg_errors.get(key)

    title = f"bvverify report: {report.vehicle}"
    toc = "".join(f'<li><a href="#{k}">{e(v)}</a></li>' for k, v in SECTIONS)
    parts = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
             '<meta name="viewport" content="width=device-width, initial-scale=1">', f"<title>{e(title)}</title>",
             f"<style>{CSS}</style>", "</head>", "<body>", "<header>", f"<h1>{e(title)}</h1>",
             f"<p class=\"muted\">Spec <code>{e(report.spec)}</code>; reproduce with <code>bvverify report "
             f"{e(report.spec)}</code>. Verdicts: proved (the negation is unsat), holds (a closed-loop claim shown on "
             f"the simulated or sampled motions: evidence, not a proof), violated (with a counterexample), "
             f"unknown (a solver limit reached, or a claim the simulated motion never exercised; never a pass).</p>",
             provenance_line(report), f"<nav><ol>{toc}</ol></nav>", "</header>", "<main>"]

    def section(key: str, body: str) -> None:
        parts.append(f'<section id="{key}">\n<h2>{e(dict(SECTIONS)[key])}</h2>\n{body}\n</section>')

    section("summary", summary_html(data, report))
    section("process", figure_block(svgs.get("process"), "The four phases of the process, each with its items: behaviour "
                              "definition → behaviour partitioning → partition realization by a spiking circuit → "
                              "actuation by wheel logic.", reason("process", "process diagram")))
    window = data["window"]
    section("circuit", circuit_legend() + figure_block(
        svgs.get("circuit"), "The spiking circuit: sensors at the left, partitions as nested clusters (labelled with "
        f"the requirements they realize), thresholds inside the neurons. Window: {window} steps.",
        reason("circuit", "circuit diagram")))
    section("traceability", "<h3>Traceability graph</h3>" + trace_legend(legend_links()) + figure_block(
        svgs.get("trace"), "An arrow u → v means v depends on u (a change to u may change v). The neuron → scenario "
        "table-cell links are not drawn; the matrix below covers them.", reason("trace", "traceability graph"))
        + "<h3>Traceability matrix</h3>" + matrix_html(data["traceability"]))
    section("table", table_html(data["tables"]))
    section("truth-table", truth_html(data["truth_table"]))
    section("speed", speed_html(data["robustness"]))
    rasters = []
    raster_skip = skipped(data, "spike rasters")
    if raster_skip:
        rasters.append(skip_note(raster_skip))
    elif not data["scenarios"]:
        rasters.append(skip_note("no scenario could be simulated"))
    else:
        rasters.append("<p>Rows: sensor inputs (grey, intensity), then neurons; a blue mark is a spike, the number "
                       "is the potential u(t) before the spike test; the last column is the final potential "
                       "(for outputs, → its Boolean reading).</p>")
        rasters.append('<div class="rasters">')
        for sc in data["scenarios"]:
            key = f"raster:{sc['scenario']}"
            rasters.append(figure_block(svgs.get(key), f"{e(sc['scenario'])}: mate per step <code>{e(sc['track'])}</code>.",
                                  svg_errors.get(key)))
        rasters.append("</div>")
    section("rasters", "\n".join(rasters))
    section("simulation", simulation_html(figures))
    section("obligations", obligations_html(report, data["limits"]["counterexample_neurons"]))
    section("notes", notes_html(data["notes"]))
    section("inputs", inputs_html(report))
    parts += ["</main>", "</body>", "</html>"]
    return "\n".join(parts) + "\n"

