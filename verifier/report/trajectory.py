"""Hand-drawn SVG: a simulated run's trajectory figure, for the report.

It draws what ``bvverify sim``'s matplotlib figure draws (verifier/sim/output.py), from the same rules:
both paths through exactly the rows of ``samples.csv`` (:func:`~verifier.sim.output.plotted_paths`),
the direction arrows, the time marks and the ticks with an ambiguous logic from the same functions,
start and end marks, equal scales on both axes, a grid and a legend beside the plot.  The report does
not use matplotlib for it because importing and drawing with matplotlib took 1 of the report's
1.2 s (issue 16); this is a few milliseconds, and its bytes depend on the run alone.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from html import escape

from verifier.sim.contracts import Sample
from verifier.sim.mate import MatePath
from verifier.sim.output import (FIGSIZE, MATE_COLOUR, VEHICLE_COLOUR, arrow_points, figure_title, odd_ticks,
                                 plotted_paths, time_marks)
from verifier.sim.run import Trajectory

__all__ = ["trajectory_svg"]

PX = 100  # pixels per inch of output.FIGSIZE
WIDTH, HEIGHT = int(FIGSIZE[0] * PX), int(FIGSIZE[1] * PX)
LEFT, TOP, PLOT_W, PLOT_H = 64, 40, 500, 500
ODD = "#e08000"
GREY = "#595959"


def _n(value: float) -> str:
    """A pixel coordinate, to a hundredth (fixed text: the same run gives the same bytes)."""
    text = f"{value:.2f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _tick_step(span: float) -> float:
    """A round grid interval (1, 2 or 5 times a power of ten) giving at most 8 intervals over ``span``."""
    if span <= 0:
        return 1.0
    power = 10.0 ** math.floor(math.log10(span / 8))
    for factor in (1, 2, 5, 10):
        if span / (factor * power) <= 8:
            return factor * power
    return 10 * power


def _label(value: float, step: float) -> str:
    decimals = max(0, -math.floor(math.log10(step) + 1e-9)) if step < 1 else 0
    text = f"{value:.{decimals}f}"
    return "0" if float(text) == 0 else text.replace("-", "−")


def _limits(xs: Sequence[float], ys: Sequence[float]) -> tuple[float, float, float, float]:
    """Data limits with an 8 % margin, widened on one axis so that a metre is as long on both."""
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    dx, dy = max(x1 - x0, 1e-6), max(y1 - y0, 1e-6)
    x0, x1, y0, y1 = x0 - 0.08 * dx, x1 + 0.08 * dx, y0 - 0.08 * dy, y1 + 0.08 * dy
    scale = min(PLOT_W / (x1 - x0), PLOT_H / (y1 - y0))
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    half_x, half_y = PLOT_W / scale / 2, PLOT_H / scale / 2
    return cx - half_x, cx + half_x, cy - half_y, cy + half_y


def trajectory_svg(trajectory: Trajectory, mate_path: MatePath, run_samples: Sequence[Sample],
                   title: str | None = None) -> str:
    """The figure as an SVG document (no ids: it can be inlined any number of times)."""
    vx, vy, mx, my = plotted_paths(run_samples)
    x0, x1, y0, y1 = _limits(vx + mx, vy + my)

    def px(x: float) -> float:
        return LEFT + (x - x0) / (x1 - x0) * PLOT_W

    def py(y: float) -> float:
        return TOP + (y1 - y) / (y1 - y0) * PLOT_H

    def points(xs: Sequence[float], ys: Sequence[float]) -> str:
        return " ".join(f"{_n(px(x))},{_n(py(y))}" for x, y in zip(xs, ys))

    heading = title or figure_title(trajectory, mate_path)
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" viewBox="0 0 {WIDTH} {HEIGHT}" '
             'role="img" font-family="DejaVu Sans, Helvetica, Arial, sans-serif">',
             f"<title>{escape(heading)}: vehicle red, mate black</title>",
             f'<rect x="0" y="0" width="{WIDTH}" height="{HEIGHT}" fill="#ffffff"/>',
             f'<text x="{LEFT + PLOT_W / 2:g}" y="{TOP - 14}" font-size="12" text-anchor="middle" fill="#222222">'
             f"{escape(heading)}</text>"]
    step = _tick_step(max(x1 - x0, y1 - y0))
    grid, labels = [], []
    for k in range(math.ceil(x0 / step), math.floor(x1 / step) + 1):
        x = px(k * step)
        grid.append(f'<line x1="{_n(x)}" y1="{TOP}" x2="{_n(x)}" y2="{TOP + PLOT_H}"/>')
        labels.append(f'<text x="{_n(x)}" y="{TOP + PLOT_H + 16}" text-anchor="middle">{_label(k * step, step)}</text>')
    for k in range(math.ceil(y0 / step), math.floor(y1 / step) + 1):
        y = py(k * step)
        grid.append(f'<line x1="{LEFT}" y1="{_n(y)}" x2="{LEFT + PLOT_W}" y2="{_n(y)}"/>')
        labels.append(f'<text x="{LEFT - 6}" y="{_n(y + 4)}" text-anchor="end">{_label(k * step, step)}</text>')
    parts += ['<g stroke="#e0e0e0" stroke-width="0.8">', *grid, "</g>",
              '<g font-size="11" fill="#333333">', *labels, "</g>",
              f'<rect x="{LEFT}" y="{TOP}" width="{PLOT_W}" height="{PLOT_H}" fill="none" stroke="#333333" stroke-width="1"/>',
              f'<text x="{LEFT + PLOT_W / 2:g}" y="{TOP + PLOT_H + 36}" font-size="12" text-anchor="middle">x [m]</text>',
              f'<text x="{LEFT - 44}" y="{TOP + PLOT_H / 2:g}" font-size="12" text-anchor="middle" '
              f'transform="rotate(-90 {LEFT - 44} {TOP + PLOT_H / 2:g})">y [m]</text>',
              f'<svg x="{LEFT}" y="{TOP}" width="{PLOT_W}" height="{PLOT_H}" viewBox="{LEFT} {TOP} {PLOT_W} {PLOT_H}" '
              'overflow="hidden">',
              f'<polyline points="{points(mx, my)}" fill="none" stroke="{MATE_COLOUR}" stroke-width="1.9" '
              'stroke-linejoin="round"/>',
              f'<polyline points="{points(vx, vy)}" fill="none" stroke="{VEHICLE_COLOUR}" stroke-width="2.2" '
              'stroke-linejoin="round"/>']
    for xs, ys, colour in ((mx, my, MATE_COLOUR), (vx, vy, VEHICLE_COLOUR)):
        for tail, head in arrow_points(xs, ys):
            parts.append(_arrow(px(xs[tail]), py(ys[tail]), px(xs[head]), py(ys[head]), colour))
    for xs, ys, colour in ((mx, my, MATE_COLOUR), (vx, vy, VEHICLE_COLOUR)):
        parts.append(f'<circle cx="{_n(px(xs[0]))}" cy="{_n(py(ys[0]))}" r="4.2" fill="{colour}"/>')
        parts.append(f'<rect x="{_n(px(xs[-1]) - 4)}" y="{_n(py(ys[-1]) - 4)}" width="8" height="8" fill="#ffffff" '
                     f'stroke="{colour}" stroke-width="1.8"/>')
    interval, marks = time_marks(trajectory, run_samples)
    for t, index in marks:
        at = run_samples[index]  # a row of samples.csv (the plotted paths may be thinned)
        for x, y, colour in ((at.x, at.y, VEHICLE_COLOUR), (at.mate_x, at.mate_y, MATE_COLOUR)):
            parts.append(f'<circle cx="{_n(px(x))}" cy="{_n(py(y))}" r="2" fill="{colour}"/>')
            parts.append(f'<text x="{_n(px(x) + 5)}" y="{_n(py(y) - 4)}" font-size="9" fill="{colour}">{t:g}</text>')
    odd = odd_ticks(trajectory)
    for x, y in odd:
        parts.append(_cross(px(x), py(y)))
    parts.append("</svg>")
    parts += _legend(interval if marks else None, len(odd))
    parts.append("</svg>")
    return "\n".join(parts) + "\n"


def _arrow(x0: float, y0: float, x1: float, y1: float, colour: str) -> str:
    """A filled arrowhead at (x1, y1) pointing away from (x0, y0)."""
    length = math.hypot(x1 - x0, y1 - y0)
    if length < 1e-9:
        return ""
    ux, uy = (x1 - x0) / length, (y1 - y0) / length
    size, half = 11.0, 4.5
    bx, by = x1 - ux * size, y1 - uy * size
    return (f'<polygon points="{_n(x1)},{_n(y1)} {_n(bx - uy * half)},{_n(by + ux * half)} '
            f'{_n(bx + uy * half)},{_n(by - ux * half)}" fill="{colour}"/>')


def _cross(x: float, y: float, size: float = 4.0) -> str:
    return (f'<path d="M{_n(x - size)},{_n(y - size)}L{_n(x + size)},{_n(y + size)}M{_n(x - size)},{_n(y + size)}'
            f'L{_n(x + size)},{_n(y - size)}" stroke="{ODD}" stroke-width="1.8"/>')


def _legend(interval: float | None, odd: int) -> list[str]:
    """Beside the plot, never over a path: one row per mark, the mark drawn at the row's height."""
    x, y = LEFT + PLOT_W + 24, TOP

    def line(colour: str, width: float) -> Callable[[float], str]:
        return lambda row: (f'<line x1="{x + 8}" y1="{_n(row)}" x2="{x + 32}" y2="{_n(row)}" stroke="{colour}" '
                            f'stroke-width="{width:g}"/>')

    def dot(radius: float) -> Callable[[float], str]:
        return lambda row: f'<circle cx="{x + 20}" cy="{_n(row)}" r="{radius:g}" fill="{GREY}"/>'

    def square(row: float) -> str:
        return (f'<rect x="{x + 16}" y="{_n(row - 4)}" width="8" height="8" fill="#ffffff" stroke="{GREY}" '
                'stroke-width="1.8"/>')

    entries: list[tuple[Callable[[float], str], str]] = [
        (line(VEHICLE_COLOUR, 2.2), "vehicle"), (line(MATE_COLOUR, 1.9), "mate"), (dot(4.2), "start"), (square, "end")]
    if interval is not None:
        entries.append((dot(2), f"every {interval:g} s"))
    if odd:
        entries.append((lambda row: _cross(x + 20, row), f"logic ambiguous ({odd} ticks)"))
    height = 12 + 20 * len(entries)
    width = 12 + 40 + max(len(text) for _, text in entries) * 7
    parts = [f'<rect x="{x}" y="{y}" width="{width}" height="{height}" fill="#ffffff" stroke="#b3b3b3" rx="3"/>']
    for k, (mark, text) in enumerate(entries):
        row = y + 16 + 20 * k
        parts.append(mark(row))
        parts.append(f'<text x="{x + 42}" y="{_n(row + 4)}" font-size="11" fill="#222222">{escape(text)}</text>')
    return parts
