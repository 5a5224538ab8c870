"""``report.md``: readable as plain text and on a code-hosting site (GitHub-flavoured tables).

Diagrams are separate ``.svg`` files next to it, referenced by relative path; mismatches,
gaps and ambiguous rows are in **bold** with a word saying what they are, so the
highlighting survives plain text.
"""

from __future__ import annotations

from typing import Any

from verifier.counterexamples import run_of
from verifier.report.terminal import render_counterexample, unknown_note
from verifier.report.data import FUZZ_STATUS_TEXT, skipped
from verifier.results import CheckReport, Status


def c(value: object) -> str:
    """A table cell: pipes escaped, newlines folded."""
    return " ".join(str(value).split()).replace("|", "\\|")


def table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(c(h) for h in header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(c(x) for x in row) + " |" for row in rows]
    return lines + [""]


def image(files: dict[str, str], key: str, alt: str, reason: str | None) -> list[str]:
    name = files.get(key)
    if name is None:
        return [f"> Not shown: {reason or 'not drawn'}.", ""]
    return [f"![{alt}]({name})", ""]


def simulation_md(figures: list[tuple[str, str]] | None) -> list[str]:
    """HOOK for simulation figures: ``(relative file name, caption)`` pairs."""
    if not figures:
        return ["> Simulation figures: none yet. This section is the hook for them — pass figure files to "
                "`bvverify report --figure FILE` (or `build_files(..., figures=[...])`).", ""]
    lines: list[str] = []
    for name, caption in figures:
        lines += [f"![{caption}]({name})", "", f"*{caption}*", ""]
    return lines


def render_markdown(report: CheckReport, data: dict[str, Any], files: dict[str, str], svg_errors: dict[str, str],
                    figures: list[tuple[str, str]] | None = None) -> str:
    """``files`` maps figure keys (``process``, ``circuit``, ``trace``, ``raster:<id>``) to .svg file names."""
    s = data["summary"]
    n = s["counts"]
    out = [f"# bvverify report: {report.vehicle}", "",
           f"Spec `{report.spec}`; reproduce with `bvverify report {report.spec}`. Verdicts: proved (the negation is "
           "unsat), holds (a closed-loop claim shown on the simulated or sampled motions: evidence, not a proof), "
           "violated (with a counterexample), unknown (a solver limit reached, or a claim the simulated "
           "motion never exercised; never a pass).", "",
           *([f"bvverify {report.provenance.tool_version}, z3 {report.provenance.z3_version}; spec sha256 "
              f"`{report.provenance.spec.sha256[:16]}…` and {len(report.provenance.files) - 1} model files "
              "(all hashes under *Inputs and tool versions*).", ""] if report.provenance is not None else []),
           "## Summary", "",
           f"**{s['verdict'].capitalize()}.** {n['proved']} proved, {n['holds']} held, {n['violated']} violated, "
           f"{n['unknown']} unknown"
           + (f", {n['expected']} expected" if s["expected"] else "")
           + f" of {s['total']} obligations (exit code {s['exit_code']}).", ""]
    rows = [[r["kind"], r["meaning"], str(r["proved"] + r["holds"]), str(r["violated"]), str(r["unknown"])]
            for r in s["evidence"]]
    fuzz = s.get("fuzz")
    if fuzz is None:
        rows.append(["fuzzing", "not part of this report (bvverify fuzz SPEC --json; report --fuzz FILE)", "-", "-", "-"])
    else:
        rows += [["fuzzing", f"{p['property']}: {p['examples']} examples, {p['exercised']} exercised, {p['beyond_body']} "
                  f"beyond the body (seed {fuzz['seed']}){' (weakly tested)' if p['weakly_tested'] else ''}"
                  f"{FUZZ_STATUS_TEXT.get(p['status'], '')}",
                  str(p["passed"]), str(p["failed"]), "-"] for p in fuzz["properties"]]
    out += ["Kinds of evidence, kept apart:", ""]
    out += table(["evidence", "what it covers", "proved / held", "violated / failed", "unknown"], rows) + [""]
    found = [p for p in (fuzz or {}).get("properties", []) if p.get("failure")]
    if found:
        out += ["Fuzz findings:", ""]
        for p in found:
            f = p["failure"]
            figure = "" if f["figure"] is None else f" (margin {f['figure']:.4g}: negative by how much it failed)"
            replay = f"replay: `{f['replay']}`" if f["replay"] else "not saved to a file (the motion is below)"
            out += [f"- *{p['status']}* `{p['property']}`: {c(f['message'] or '')}{figure}; {replay}", "",
                    "  ```", *(f"  {line}" for line in (f["motion"] or "").splitlines()), "  ```", ""]
    expected = any(v.get("expected") for v in s["by_kind"].values())  # a column only when some are
    held = any(v.get("holds") for v in s["by_kind"].values())
    out += table(["kind", "proved"] + (["holds"] if held else []) + ["violated", "unknown"]
                 + (["expected"] if expected else []),
                 [[k, str(v["proved"])] + ([str(v.get("holds", 0))] if held else [])
                  + [f"**{v['violated']}**" if v["violated"] else "0", str(v["unknown"])]
                  + ([str(v.get("expected", 0))] if expected else []) for k, v in s["by_kind"].items()])
    if s["expected"]:
        out += ["Expected findings (violations the spec declares with their reason, `expect violated`: neither a pass "
                "nor a failure while still found; one no longer found is a stale expectation, a violation):", ""]
        out += [f"- *{f['status']}* `{f['id']}`"
                + ("" if f["judged_here"] else f" (judged by bvverify fuzz only; check's simulated motions: {f['status']})")
                + f": {c(f['reason'])} (declared at `{f['declared']}`)" for f in s["expected"]]
        out.append("")
    if s["fails"]:
        out += ["What does not hold:", ""]
        out += [f"- **{f['status'].upper()}** `{f['id']}`: {c(f['message'])}" for f in s["fails"]]
        out.append("")
    out += ["What holds:", ""] + [f"- {f['status']} `{f['id']}`: {c(f['message'])}" for f in s["holds"]] + [""]
    if data["skipped"]:
        out += ["Parts of this report not computed or not drawn:", ""]
        out += [f"- {x['part']}: {c(x['reason'])}" for x in data["skipped"]] + [""]

    out += ["## The process (Fig. 1)", ""]
    out += image(files, "process", "behaviour → partitions → circuit → actuation", svg_errors.get("process"))
    p = data["process"]
    out += ["1. **Behaviour definition**: requirements " + ", ".join(r["id"] for r in p["behaviour"]["requirements"])
            + "; scenarios " + "; ".join(f"{x['id']} ({x['motion']} → {x['action']})" for x in p["behaviour"]["scenarios"])
            + "".join(f"; situation {x['id']} (window {x['window']} → {x['action']})"
                      for x in p["behaviour"].get("situations", [])),
            "2. **Behaviour partitioning**: " + "; ".join(
                f"{x['id']}" + (f" within {x['within']}" if x["within"] else "") + f" realizes {', '.join(x['realizes']) or '-'}"
                for x in p["partitions"]),
            "3. **Partition realization**: sensors " + ", ".join(x["id"] for x in p["circuit"]["sensors"])
            + f"; {len(p['circuit']['neurons'])} neurons; outputs {', '.join(p['circuit']['outputs'])}; "
            f"{len(p['circuit']['synapses'])} synapses",
            f"4. **Actuation** ({p['actuation']['mode']}): " + "; ".join(
                f"{k['action']} when {k['guard']}" if k["guard"] != "otherwise" else f"otherwise {k['action']}"
                for k in p["actuation"]["cases"]), ""]

    out += ["## The circuit (Fig. 2)", ""]
    out += image(files, "circuit", "the spiking circuit", skipped(data, "circuit diagram") or svg_errors.get("circuit"))
    out += ["Excitatory synapses are dark arrows, inhibitory ones red with a bar head; `w±n dk` is the signed "
            "weight and the delay in steps; θ is the threshold; double circles are outputs.", ""]
    thresholds = {x["id"]: x["threshold"] for x in p["circuit"]["neurons"]}
    out += ["<details><summary>Synapses as a table</summary>", ""]
    out += table(["source", "target", "kind", "weight", "delay", "target threshold"],
                 [[x["source"], x["target"], x["kind"], f"{x['weight']:+d}", str(x["delay"]), str(thresholds.get(x["target"]))]
                  for x in p["circuit"]["synapses"]])
    out += ["</details>", ""]

    out += ["## Traceability", "", "### Traceability graph", ""]
    out += image(files, "trace", "traceability graph", skipped(data, "traceability graph") or svg_errors.get("trace"))
    out += ["An arrow u → v means v depends on u. The neuron → scenario table-cell links are not drawn.", "",
            "### Traceability matrix", ""]
    t = data["traceability"]
    rows = []
    for r in t["rows"]:
        row = [f"**{r['requirement']}**"]
        for col in ("partitions", "neurons", "cases", "scenarios"):
            row.append("**GAP: none**" if col in r["gaps"] else (", ".join(r[col]) or "—"))
        rows.append(row)
    out += table(["requirement", "partitions", "neurons", "cases", "scenarios"], rows)
    out += table(["items linked to nothing", "items"],
                 [[k, f"**GAP: {', '.join(v)}**" if v else "none"] for k, v in t["unlinked"].items()])
    out += [f"{t['gap_count']} gaps." if t["gap_count"] else "No gaps.", ""]

    out += ["## Table 1: published vs computed", ""]
    for tb in data["tables"]:
        out += [f"### {tb['id']}: {tb['title']}", ""]
        if not tb["computed"]:
            out += ["> Nothing computed: the spec has no stimulus model or the circuit cannot be simulated.", ""]
        rows = []
        for r in tb["rows"]:
            cells = [f"**{r['scenario']}**"]
            for x in r["cells"]:
                shown = "." if x["blank"] else str(x["published"])
                cells.append(f"**{shown} → {x['computed']}**" if x["match"] is False else shown)
            cells.append(f"**{r['mismatches']}**" if r["mismatches"] else "0")
            rows.append(cells)
        out += table(["scenario"] + tb["columns"] + ["mismatches"], rows)
        out += [f"A cell shows the published value; **published → computed** where the circuit computes another "
                f"final potential. `.` is a printed blank (0). {tb['mismatches']} mismatching cells.", ""]

    rob = data["robustness"]
    if rob.get("computed"):
        out += ["## Mate speed: the classes at other speeds", "",
                (f"The spec claims speeds {rob['claimed']} (obligations `robust/*`)." if rob["claimed"] else
                 "The spec claims no speed range; the default range 1/3 .. 2 is shown.")
                + " Each cell is the action selected on the class's crossing at that speed (sectors per step; "
                "Table 1's sweep is 1); **bold** marks an action other than the intended one.", ""]
        out += table(["scenario", "intended", *rob["speeds"]],
                     [[row["scenario"], row["intended"], *[c["action"] if c["intended"] else f"**{c['action']}**"
                                                           for c in row["cells"]]] for row in rob["rows"]])
        out += [""]
    out += ["## The wheel logic: truth table", ""]
    tt = data["truth_table"]
    if not tt["computed"]:
        out += [f"> Not computed: {tt['reason']}.", ""]
    else:
        out += ["Guards (" + tt["mode"] + "): " + "; ".join(f"`{g['action']}` when `{g['guard']}`" if g["guard"] != "otherwise"
                                             else f"otherwise `{g['action']}`" for g in tt["guards"]), ""]
        reach = tt["reachability"]
        if reach.get("computed"):
            out += [f"Reachable: the circuit run on every input the stimulus model allows "
                    f"({reach['choices_per_step']} mate positions per step, {reach['runs']} inputs).", ""]
        else:
            out += [f"> Reachability not computed: {reach.get('reason')}.", ""]
        rows = []
        for r in tt["rows"]:
            flag = "**AMBIGUOUS**" if r["ambiguous"] else ("**no action**" if r["undefined"] else "")
            reachable = {True: "yes", False: "no", None: "not computed"}[r["reachable"]]
            rows.append([str(v) for v in r["values"].values()] + [
                ", ".join(r["guards_holding"]) or "—", ", ".join(r["selected"]) or "nothing", flag, reachable,
                f"`{r['example_input']}`" if r["example_input"] else "", ", ".join(r["scenarios"])])
        out += table(tt["outputs"] + ["guards holding", "selected", "ambiguous", "reachable", "an input reaching it",
                                      "Table 1 scenarios"], rows)
        out += [f"Ambiguous states: {', '.join(tt['ambiguous']) or 'none'}; reachable among them: "
                f"{', '.join(tt['ambiguous_reachable']) or 'none'}.", ""]

    out += ["## Spike raster per scenario", ""]
    reason = skipped(data, "spike rasters")
    if reason:
        out += [f"> Not shown: {reason}.", ""]
    for sc in ([] if reason else data["scenarios"]):
        out += [f"### {sc['scenario']} ({sc['motion']})", ""]
        key = f"raster:{sc['scenario']}"
        out += image(files, key, f"spike raster of {sc['scenario']}", svg_errors.get(key))
        spikes = "; ".join(f"{k}@{','.join(map(str, v))}" for k, v in sc["spikes"].items() if v) or "none"
        out += [f"Mate per step: `{sc['track']}`. Spikes (neuron@steps): {spikes}. Final potentials: "
                + " ".join(f"{k}={v}" for k, v in sc["final"].items())
                + f". Outputs {sc['outputs']}; selected {', '.join(sc['selected']) or 'nothing'}; intended {sc['intended']}.", ""]

    out += ["## Simulation figures", ""] + simulation_md(figures)

    out += ["## Every obligation", ""]
    if report.causes:
        out += ["Violations grouped by cause: the one line that, changed, removes each group (found by search over "
                "single-line edits, verifier/obligations/diagnose.py; a hint where to look, never a verdict).", ""]
        out += [f"- at `{cause.span}`: {c(cause.text())} — explains {', '.join(f'`{oid}`' for oid in cause.explains)}"
                for cause in report.causes] + [""]
    out += table(["status", "obligation", "message", "location"],
                 [[o.status.value if o.status.passed else f"*{o.status.value}*"
                   if o.status is Status.EXPECTED
                   else f"**{o.status.value.upper()}**", f"`{o.id}`",
                   o.message, f"`{o.span}`" if o.span else ""] for o in report.obligations])
    limit = data["limits"]["counterexample_neurons"]
    for o in report.obligations:
        if o.status.passed:
            continue
        out += [f"### {o.status.value.upper()} `{o.id}`", "", c(o.message) + (f" — at `{o.span}`" if o.span else ""), ""]
        if o.expectation is not None and o.status is Status.EXPECTED:
            out += [f"Expected finding, still as stated: {c(o.expectation.reason)}", ""]
        out += [f"> note: {c(note)}" for note in o.notes] + ([""] if o.notes else [])
        cex = o.counterexample
        if cex:
            run = run_of(cex)
            if run is not None and len(run.neurons) > limit:
                out += [f"> Step table not shown: {len(run.neurons)} neurons is above the limit of {limit} "
                        "columns; report.json has every step.", ""]
            else:
                lines = render_counterexample(cex, indent="")
                if lines:
                    out += ["```text"] + lines + ["```", ""]
        elif o.status is Status.UNKNOWN:
            out += [unknown_note(o), ""]

    out += ["## Provenance notes", ""]
    out += [f"- **{x['id']}** (`{x['location']}`): {c(x['text'])}" for x in data["notes"]] or ["The spec has no notes."]
    out += ["", "## Inputs and tool versions", ""]
    p = report.provenance
    if p is None:
        out += ["> No provenance recorded for this check."]
    else:
        out += [f"Checked with bvverify {p.tool_version} and z3 {p.z3_version}. The same files with the same versions "
                "give this report byte for byte.", ""]
        out += table(["file", "role", "sha256"], [[f"`{f.path}`", f.role, f"`{f.sha256}`"] for f in p.files])
    return "\n".join(out).rstrip("\n") + "\n"
