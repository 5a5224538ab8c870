"""Counterexamples you can step through: a violated obligation's run as VCD (for GTKWave and any VCD
reader) and as CSV, and as SARIF ``codeFlows`` steps.

A *run counterexample* is one that replays a window (:func:`verifier.counterexamples.run_of`): per step ``t`` the
mate's position, every sensor input, every neuron's potential ``u`` (before the spike test) and
residual ``v`` (after the reset), and the spiking neurons; then the final potentials, the outputs
(final potential at least the readout) and the actions the logic selects.  The VCD has one signal per
sensor (``sensors.<id>``, integer), per neuron potential and residual (``potential.<id>``,
``residual.<id>``, integer), per spike (``spike.<id>``, 1 bit), per output (``output.<id>``, 1 bit, set
at the end of the window) and per wheel action of the logic (``action.L-R+`` for ``(L-,R+)``, 1 bit:
selected at the end).  One time unit is one circuit step; the file has no date, so the same run gives the same
bytes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from verifier.counterexamples import Replay, RunStep, run_of
from verifier.notation import output_vector, vcd_codes
from verifier.results import Obligation, Status

__all__ = ["trace_csv_text", "sarif_code_flow", "trace_files", "trace_vcd_text"]


def _mate(step: RunStep) -> str:
    return "-" if step.where is None else f"{step.where[0]}{step.where[1]}"


def trace_vcd_text(obligation_id: str, spec: str, run: Replay, actions: Sequence[str]) -> str:
    """``run`` as a VCD file (module docstring); ``actions`` lists the logic's actions."""
    sensors, neurons = run.sensors, run.neurons
    outputs = list(run.outputs)
    selected = set(run.selected)
    codes = vcd_codes()
    signals: list[tuple[str, str, str, int]] = []  # (scope, name, code, width)
    for scope, names, width in (("sensors", sensors, 32), ("potential", neurons, 32), ("residual", neurons, 32),
                                ("spike", neurons, 1), ("output", outputs, 1), ("action", list(actions), 1)):
        for name in names:
            shown = name.strip("()").replace(",", "") if scope == "action" else name
            signals.append((scope, shown, next(codes), width))
    lines = [f"$comment bvverify counterexample {obligation_id} of {spec} $end",
             "$timescale 1 s $end", "$scope module circuit $end"]
    current = None
    for scope, name, code, width in signals:
        if scope != current:
            if current is not None:
                lines.append("$upscope $end")
            lines.append(f"$scope module {scope} $end")
            current = scope
        kind = "integer" if width > 1 else "wire"
        lines.append(f"$var {kind} {width} {code} {name} $end")
    lines += ["$upscope $end", "$upscope $end", "$enddefinitions $end"]
    code_of = {(scope, name): code for scope, name, code, _ in signals}

    def value(scope: str, name: str, number: int | bool, width: int) -> str:
        code = code_of[(scope, name)]
        return f"{int(number)}{code}" if width == 1 else f"b{int(number):b} {code}"

    lines.append("#0")
    lines.append("$dumpvars")
    for scope, name, _, width in signals:
        lines.append(value(scope, name, 0, width))
    lines.append("$end")
    for step in run.steps:
        lines.append(f"#{step.t}")
        for name in sensors:
            lines.append(value("sensors", name, step.inputs[name], 32))
        for name in neurons:
            lines.append(value("potential", name, step.potentials[name], 32))
            lines.append(value("residual", name, step.residuals[name], 32))
            lines.append(value("spike", name, name in step.spikes, 1))
    end = len(run.steps) + 1
    lines.append(f"#{end}")
    for name in neurons:
        lines.append(value("spike", name, False, 1))
    for name in outputs:
        lines.append(value("output", name, bool(run.outputs[name]), 1))
    for name in actions:
        lines.append(value("action", name.strip("()").replace(",", ""), name in selected, 1))
    return "\n".join(lines) + "\n"


def trace_csv_text(run: Replay) -> str:
    """One row per circuit step: ``t``, the mate, each sensor input, each neuron's ``u``, ``v`` and spike."""
    sensors, neurons = run.sensors, run.neurons
    header = ["t", "mate", *(f"in:{s}" for s in sensors), *(f"u:{n}" for n in neurons),
              *(f"v:{n}" for n in neurons), *(f"spike:{n}" for n in neurons)]
    rows = [",".join(header)]
    for step in run.steps:
        rows.append(",".join([str(step.t), _mate(step), *(str(step.inputs[s]) for s in sensors),
                              *(str(step.potentials[n]) for n in neurons),
                              *(str(step.residuals[n]) for n in neurons),
                              *("1" if n in step.spikes else "0" for n in neurons)]))
    return "\n".join(rows) + "\n"


def trace_files(obligations: Sequence[Obligation], spec: str, actions: Sequence[str]) -> dict[str, str]:
    """``<obligation id, / as __>.vcd`` and ``.csv`` for every violated obligation with a run counterexample."""
    files: dict[str, str] = {}
    for o in obligations:
        run = run_of(o.counterexample)
        if o.status is not Status.VIOLATED or run is None:
            continue
        stem = o.id.replace("/", "__")
        files[f"{stem}.vcd"] = trace_vcd_text(o.id, spec, run, actions)
        files[f"{stem}.csv"] = trace_csv_text(run)
    return files


def sarif_code_flow(run: Replay, location: Mapping[str, object]) -> dict[str, object]:
    """A SARIF ``codeFlow``: one thread-flow location per circuit step (at the obligation's spec line),
    saying where the mate is, which sensors read what and which neurons spike."""
    flow = []
    for step in run.steps:
        inputs = ", ".join(f"{s}={v}" for s, v in step.inputs.items() if v)
        spikes = ", ".join(step.spikes) or "none"
        flow.append({"location": {**location, "message": {
            "text": f"step {step.t}: mate {_mate(step)}; inputs {inputs or 'all 0'}; spiking {spikes}"}},
            "state": {"step": {"text": str(step.t)}}})
    outputs = output_vector(run.outputs.values())
    selected = ", ".join(run.selected) or "nothing"
    return {"message": {"text": f"the window step by step; outputs {outputs}, selected {selected}"},
            "threadFlows": [{"locations": flow}]}
