"""Hand-drawn SVG: the spike raster of one scenario (neurons x steps, spikes as marks, final potentials)."""

from __future__ import annotations

from html import escape
from typing import Any

CELL_W, ROW_H, LABEL_W, FINAL_W, TOP = 46, 20, 64, 70, 46
SPIKE = "#1f5fbf"
INPUT = "#7a7a7a"


def _text(x: float, y: float, text: object, size: int = 11, anchor: str = "middle", fill: str = "#222222",
          weight: str = "normal") -> str:
    return (f'<text x="{x:g}" y="{y:g}" font-size="{size}" text-anchor="{anchor}" fill="{fill}" '
            f'font-weight="{weight}">{escape(str(text))}</text>')


def raster_svg(scenario: dict[str, Any], outputs: list[str], readout: int, prefix: str) -> str:
    """One scenario's run: a row per sensor (its input intensity) and per neuron.

    A neuron's cell shows its potential u(t) before the spike test; a spike is a filled blue
    mark with the potential in white.  The last column is the final potential v(T); output
    neurons at or above the readout are marked true.
    """
    sensors = list(scenario["inputs"])
    neurons = list(scenario["potentials"])
    window = len(next(iter(scenario["inputs"].values()), [])) if sensors else len(next(iter(scenario["potentials"].values()), []))
    rows = len(sensors) + len(neurons)
    footer = (f"outputs {''.join(outputs)} = {scenario['outputs']}; selected: "
              f"{', '.join(scenario['selected']) or 'nothing'}; intended: {scenario['intended']}")
    flagged = "VIOLATED: " + ", ".join(scenario.get("failing", [])) if scenario.get("failing") else ""
    heading = f"{scenario['scenario']}: {scenario['motion']}"
    width = max(LABEL_W + CELL_W * window + FINAL_W + 10, int(len(footer) * 6.2) + 16,
                int(len(heading) * 7.8 + len(flagged) * 6.8) + 24)
    height = TOP + ROW_H * rows + 16 + (8 if sensors else 0)
    title = f"Spike raster of {scenario['scenario']} ({scenario['motion']}; mate per step: {scenario['track']})"
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
             f'viewBox="0 0 {width} {height}" role="img" aria-labelledby="{prefix}-title" '
             f'font-family="DejaVu Sans, Helvetica, Arial, sans-serif">',
             f'<title id="{prefix}-title">{escape(title)}</title>',
             f'<rect x="0" y="0" width="{width}" height="{height}" fill="#ffffff"/>',
             _text(6, 16, f"{scenario['scenario']}: {scenario['motion']}", 13, "start", weight="bold"),
             *([_text(width - 6, 16, flagged, 11, "end", "#c0141c", weight="bold"),
                f'<rect x="1" y="1" width="{width - 2}" height="{height - 2}" fill="none" stroke="#c0141c" '
                f'stroke-width="2"/>'] if scenario.get("failing") else []),
             _text(LABEL_W - 8, TOP - 8, "t =", 10, "end", "#555555")]
    for k in range(window):
        parts.append(_text(LABEL_W + CELL_W * k + CELL_W / 2, TOP - 8, k + 1, 10, fill="#555555"))
    parts.append(_text(LABEL_W + CELL_W * window + FINAL_W / 2, TOP - 8, "final v", 10, fill="#555555"))
    y = TOP
    for s in sensors:
        parts.append(_text(LABEL_W - 8, y + 14, s, 11, "end", INPUT))
        for k, value in enumerate(scenario["inputs"][s]):
            x = LABEL_W + CELL_W * k
            if value:
                shade = min(1.0, 0.25 + 0.25 * value)
                parts.append(f'<rect x="{x + 3}" y="{y + 3}" width="{CELL_W - 6}" height="{ROW_H - 6}" rx="2" '
                             f'fill="{INPUT}" fill-opacity="{shade:.2f}"/>')
                parts.append(_text(x + CELL_W / 2, y + 14, value, 10, fill="#ffffff", weight="bold"))
            else:
                parts.append(_text(x + CELL_W / 2, y + 14, "·", 10, fill="#bbbbbb"))
        y += ROW_H
    if sensors:
        parts.append(f'<line x1="4" y1="{y + 4}" x2="{width - 4}" y2="{y + 4}" stroke="#cccccc"/>')
        y += 8
    out = set(outputs)
    for n in neurons:
        spikes = set(scenario["spikes"][n])
        parts.append(_text(LABEL_W - 8, y + 14, n, 11, "end", weight="bold" if n in out else "normal"))
        parts.append(f'<line x1="{LABEL_W}" y1="{y + ROW_H / 2}" x2="{LABEL_W + CELL_W * window}" '
                     f'y2="{y + ROW_H / 2}" stroke="#eeeeee"/>')
        for k, u in enumerate(scenario["potentials"][n]):
            x = LABEL_W + CELL_W * k
            if k + 1 in spikes:
                parts.append(f'<rect x="{x + 6}" y="{y + 2}" width="{CELL_W - 12}" height="{ROW_H - 4}" rx="3" '
                             f'fill="{SPIKE}"><title>{escape(n)} spikes at t={k + 1} (u={u})</title></rect>')
                parts.append(_text(x + CELL_W / 2, y + 14, u, 10, fill="#ffffff", weight="bold"))
            else:
                parts.append(_text(x + CELL_W / 2, y + 14, u, 10, fill="#888888" if u else "#cccccc"))
        final = scenario["final"][n]
        fx = LABEL_W + CELL_W * window + FINAL_W / 2
        if n in out:
            true = final >= readout
            parts.append(_text(fx, y + 14, f"{final} → {'1' if true else '0'}", 11,
                               fill="#1d6b2a" if true else "#555555", weight="bold"))
        else:
            parts.append(_text(fx, y + 14, final, 11))
        y += ROW_H
    parts.append(_text(6, height - 4, footer, 10, "start", "#333333"))
    parts.append("</svg>")
    return "\n".join(parts)
