"""Writing a simulated run: ``trajectory.csv``, ``trajectory.png``, ``trajectory.svg``, ``metrics.json``.

Every file is written atomically (a temporary file in the same directory, then
:func:`os.replace`) and deterministically: the same run gives the same bytes (fixed
float formatting; the figures have a fixed size, dpi, SVG hash salt and no dates).
matplotlib is imported only inside :func:`write_figures`, with the Agg canvas.
"""

from __future__ import annotations

import bisect
import io
import json
import math
from pathlib import Path
from typing import Any

from collections.abc import Iterator, Sequence

from verifier.lang.files import write_atomically
from verifier.sim.contracts import Sample, Samples
from verifier.sim.mate import MatePath
from verifier.sim.run import AMBIGUOUS, NONE, Trajectory
from verifier.notation import output_vector, track_text, vcd_codes

__all__ = ["CSV_COLUMNS", "SAMPLE_COLUMNS", "arrow_points", "csv_lines", "csv_text", "figure_title", "metrics_text",
           "odd_ticks", "plotted_paths", "samples_lines", "samples_text", "time_marks", "vcd_header", "vcd_lines", "vcd_text",
           "write_all",
           "write_figures"]

CSV_COLUMNS = ("tick", "time", "x", "y", "heading_deg", "mate_x", "mate_y", "mate_heading_deg", "phase",
               "left", "right", "track", "outputs", "action", "candidates")
CONTEXT_COLUMNS = ("rate", "left_level", "right_level", "carried")
FIGSIZE = (8.0, 6.0)  # inches: the plot square on the left, the legend beside it
AXES = (0.09, 0.09, 0.62, 0.84)
"""Where the plot sits in the figure (left, bottom, width, height): fixed, so no layout pass is run."""
DPI = 150
VEHICLE_COLOUR = "#c0141c"  # red, as in the paper's figures
MATE_COLOUR = "black"
INSTALL_HINT = "bvverify sim needs matplotlib for its figures: pip install 'matplotlib>=3.7'"


def _f(value: float) -> str:
    text = f"{value:.6f}"
    return "0.000000" if text == "-0.000000" else text


def _deg(radians: float) -> str:
    degrees = math.degrees(radians) % 360.0
    if degrees > 180.0:
        degrees -= 360.0
    return _f(degrees)


def _track(track: tuple[tuple[str | None, int], ...]) -> str:
    return track_text(track)


def csv_text(trajectory: Trajectory) -> str:
    """One row per control tick (columns :data:`CSV_COLUMNS`); speeds are those during the tick.  A circuit
    that reads the tick context adds :data:`CONTEXT_COLUMNS`: the range-rate level read (empty: none), the
    wheel levels, and the carried potentials the window started with (space-separated)."""
    return "".join(csv_lines(trajectory))


def csv_lines(trajectory: Trajectory) -> Iterator[str]:
    """:func:`csv_text` line by line (each with its ``\\n``): what ``sim`` streams to the file."""
    contextual = any(tick.context is not None for tick in trajectory.ticks)
    yield ",".join(CSV_COLUMNS + (CONTEXT_COLUMNS if contextual else ())) + "\n"
    for n, tick in enumerate(trajectory.ticks):
        outputs = output_vector(tick.outputs)
        extra: tuple[str, ...] = ()
        if contextual:
            context = tick.context
            extra = ("", "", "", "") if context is None else (
                context.rate or "", str(context.left), str(context.right), " ".join(map(str, context.carried)))
        yield ",".join((
            str(n), _f(tick.time), _f(tick.pose[0]), _f(tick.pose[1]), _deg(tick.pose[2]),
            _f(tick.mate[0]), _f(tick.mate[1]), _deg(tick.mate[2]), tick.phase or "",
            _f(tick.left), _f(tick.right), _track(tick.track), outputs, f'"{tick.action}"',
            '"' + " ".join(tick.candidates) + '"', *extra,
        )) + "\n"


def _rounded(value: Any) -> Any:
    if isinstance(value, float):
        if not math.isfinite(value):
            return None
        rounded = round(value, 6)
        return 0.0 if rounded == 0 else rounded
    if isinstance(value, dict):
        return {str(key): _rounded(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_rounded(item) for item in value]
    return value


def metrics_text(figures: dict[str, object]) -> str:
    """``metrics.json``: sorted keys, floats rounded to 6 decimals."""
    return json.dumps(_rounded(figures), sort_keys=True, indent=2, ensure_ascii=False) + "\n"


SAMPLE_COLUMNS = ("tick", "step", "time", "x", "y", "heading_deg", "mate_x", "mate_y", "distance")


def samples_text(run_samples: Sequence[Sample]) -> str:
    """``samples.csv``: every sub-step sample (:func:`verifier.sim.contracts.samples`), the
    points the figures draw and the distances ``clearance`` is judged on."""
    return "".join(samples_lines(run_samples))


def samples_lines(run_samples: Sequence[Sample]) -> Iterator[str]:
    """:func:`samples_text` line by line (each with its ``\\n``)."""
    yield ",".join(SAMPLE_COLUMNS) + "\n"
    for s in run_samples:
        yield ",".join((str(s.tick), str(s.step), _f(s.time), _f(s.x), _f(s.y), _deg(s.heading),
                        _f(s.mate_x), _f(s.mate_y), _f(s.distance))) + "\n"


def arrow_points(xs: Sequence[float], ys: Sequence[float], count: int = 5) -> list[tuple[int, int]]:
    """Where the figures draw their direction arrows: ``count`` (tail, head) index pairs at evenly spaced
    points along the path (by arc length), the head at least 1 % of the path beyond the tail."""
    lengths = [0.0]
    for k in range(1, len(xs)):
        lengths.append(lengths[-1] + math.hypot(xs[k] - xs[k - 1], ys[k] - ys[k - 1]))
    total = lengths[-1]
    if total <= 1e-9:
        return []
    pairs, index = [], 0
    for j in range(1, count + 1):
        target = total * j / (count + 1)
        while index + 1 < len(lengths) and lengths[index + 1] < target:
            index += 1
        ahead = index + 1
        while ahead + 1 < len(lengths) and lengths[ahead] - lengths[index] < total * 0.01:
            ahead += 1
        if ahead < len(xs):
            pairs.append((index, ahead))
    return pairs


def _arrows(ax: Any, xs: list[float], ys: list[float], colour: str) -> None:
    for index, ahead in arrow_points(xs, ys):
        ax.annotate("", xy=(xs[ahead], ys[ahead]), xytext=(xs[index], ys[index]),
                    arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.2, "mutation_scale": 13,
                                "shrinkA": 0, "shrinkB": 0}, zorder=4)


def time_marks(trajectory: Trajectory, run_samples: Sequence[Sample]) -> tuple[float, list[tuple[float, int]]]:
    """The figures' time marks: a round interval, and each mark's time with the index of the sample
    (row of ``samples.csv``) nearest to it."""
    times = run_samples.times() if isinstance(run_samples, Samples) else [s.time for s in run_samples]
    step = _time_step(trajectory.end_time)
    marks = [k * step for k in range(1, int(trajectory.end_time / step + 1e-9) + 1)
             if k * step < trajectory.end_time - 1e-9]
    ordered = all(a <= b for a, b in zip(times, times[1:]))
    return step, [(t, _nearest(times, t) if ordered else min(range(len(times)), key=lambda i: (abs(times[i] - t), i)))
                  for t in marks]


def _nearest(times: Sequence[float], t: float) -> int:
    """The index ``i`` of the non-decreasing ``times`` nearest to ``t`` (the first of equal ones): the
    smallest ``(|times[i] - t|, i)``, found by bisection instead of a pass over a million samples."""
    here = bisect.bisect_left(times, t)
    best: tuple[float, int] | None = None
    for i in (here - 1, here):
        if 0 <= i < len(times):
            first = bisect.bisect_left(times, times[i])
            key = (abs(times[first] - t), first)
            best = key if best is None or key < best else best
    assert best is not None
    return best[1]


def odd_ticks(trajectory: Trajectory) -> list[tuple[float, float]]:
    """Where the vehicle was on the ticks whose logic selected no action or more than one."""
    return [(t.pose[0], t.pose[1]) for t in trajectory.ticks if t.action in (AMBIGUOUS, NONE)]


def figure_title(trajectory: Trajectory, mate_path: MatePath) -> str:
    return f"{trajectory.vehicle} and mate '{mate_path.name}', {trajectory.end_time:g} s, dt = {trajectory.dt:g} s"


def _time_step(duration: float) -> float:
    """A round interval giving about 4 to 10 time marks over ``duration``."""
    for step in (1, 2, 5, 10, 20, 30, 60, 120, 300, 600, 1200, 3600):
        if duration / step <= 10:
            return float(step)
    return duration / 10


MAX_PLOTTED_POINTS = 100_000
"""Most points a figure draws per path: a longer run draws every k-th row of ``samples.csv`` (and the
last), so that a run at sim's own tick limit (4,000,001 rows) is not a figure of 4 million points
(hundreds of megabytes of SVG, and as much memory to make it)."""


def plotted_paths(run_samples: Sequence[Sample]) -> tuple[list[float], list[float], list[float], list[float]]:
    """The vehicle's and the mate's polylines as the figures draw them: exactly the rows of ``samples.csv``,
    or above :data:`MAX_PLOTTED_POINTS` rows every k-th of them and the last."""
    chosen: Sequence[Sample] = run_samples
    if len(run_samples) > MAX_PLOTTED_POINTS:
        step = math.ceil(len(run_samples) / MAX_PLOTTED_POINTS)
        chosen = [run_samples[k] for k in range(0, len(run_samples), step)]
        if (len(run_samples) - 1) % step:
            chosen.append(run_samples[-1])
    return ([s.x for s in chosen], [s.y for s in chosen], [s.mate_x for s in chosen], [s.mate_y for s in chosen])


def write_figures(trajectory: Trajectory, mate_path: MatePath, run_samples: Sequence[Sample], png: Path,
                  svg: Path, title: str | None = None) -> None:
    """Plot the two paths (vehicle red, mate black) through exactly the points of ``samples.csv``
    (:func:`samples_text`) and write them as PNG and SVG.  The report draws the same figure by hand
    (verifier/report/trajectory.py), from the same rules (:func:`arrow_points`, :func:`time_marks`,
    :func:`odd_ticks`), without matplotlib."""
    try:
        import matplotlib
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.lines import Line2D
    except ImportError as error:
        raise RuntimeError(INSTALL_HINT) from error

    vx, vy, mx, my = plotted_paths(run_samples)

    style: Any = {
        "svg.hashsalt": "bvverify",
        "svg.fonttype": "path",
        "font.family": "DejaVu Sans",
        "font.size": 9,
        "axes.linewidth": 0.8,
        "path.simplify": False,
    }
    with matplotlib.rc_context(style):
        figure = Figure(figsize=FIGSIZE, dpi=DPI)
        FigureCanvasAgg(figure)
        ax = figure.add_axes(AXES)
        ax.plot(mx, my, color=MATE_COLOUR, lw=1.4, ls="-", zorder=2)
        ax.plot(vx, vy, color=VEHICLE_COLOUR, lw=1.6, zorder=3)
        _arrows(ax, mx, my, MATE_COLOUR)
        _arrows(ax, vx, vy, VEHICLE_COLOUR)
        ax.plot([mx[0]], [my[0]], "o", color=MATE_COLOUR, ms=6, zorder=5)
        ax.plot([vx[0]], [vy[0]], "o", color=VEHICLE_COLOUR, ms=6, zorder=5)
        ax.plot([mx[-1]], [my[-1]], "s", mfc="white", mec=MATE_COLOUR, mew=1.3, ms=6, zorder=5)
        ax.plot([vx[-1]], [vy[-1]], "s", mfc="white", mec=VEHICLE_COLOUR, mew=1.3, ms=6, zorder=5)
        # time marks: both agents' positions at the same instants, labelled in seconds
        step, marks = time_marks(trajectory, run_samples)
        for t, index in marks:
            at = run_samples[index]  # a row of samples.csv (the plotted paths may be thinned)
            for px, py, colour in ((at.x, at.y, VEHICLE_COLOUR), (at.mate_x, at.mate_y, MATE_COLOUR)):
                ax.plot([px], [py], "o", color=colour, ms=2.8, zorder=5)
                ax.annotate(f"{t:g}", (px, py), xytext=(4, 3), textcoords="offset points", fontsize=6.5,
                            color=colour, zorder=6)
        odd = odd_ticks(trajectory)
        if odd:
            ax.plot([x for x, _ in odd], [y for _, y in odd], "x", color="#e08000", ms=5, mew=1.2,
                    zorder=6)
        handles = [
            Line2D([], [], color=VEHICLE_COLOUR, lw=1.6, label="vehicle"),
            Line2D([], [], color=MATE_COLOUR, lw=1.4, label="mate"),
            Line2D([], [], ls="", marker="o", color="0.35", ms=6, label="start"),
            Line2D([], [], ls="", marker="s", mfc="white", mec="0.35", mew=1.3, ms=6, label="end"),
        ]
        if marks:
            handles.append(Line2D([], [], ls="", marker="o", color="0.35", ms=2.8, label=f"every {step:g} s"))
        if odd:
            handles.append(Line2D([], [], ls="", marker="x", color="#e08000", ms=5, mew=1.2,
                                  label=f"logic ambiguous ({len(odd)} ticks)"))
        # beside the plot, never over a path (and no search for the emptiest corner)
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.03, 1.0), borderaxespad=0.0, frameon=True,
                  framealpha=0.9, edgecolor="0.7", fontsize=8)
        ax.set_aspect("equal", adjustable="datalim")
        ax.margins(0.08)
        ax.grid(True, color="0.88", lw=0.6)
        ax.set_axisbelow(True)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(title or figure_title(trajectory, mate_path))
        for path, fmt, metadata in ((png, "png", {"Software": None}), (svg, "svg", {"Date": None})):
            buffer = io.BytesIO()
            figure.savefig(buffer, format=fmt, dpi=DPI, metadata=metadata)
            write_atomically(path, buffer.getvalue())


def vcd_text(trajectory: Trajectory, sectors: Sequence[str] = ()) -> str:
    """``trajectory.vcd``: the closed loop tick by tick for a waveform viewer (one time unit = one tick):
    per window step the mate's sector (0 out of view, else its index in ``sectors`` -- the stimulus model's
    listing order -- plus 1, every code named in the header comment, whether the run saw it or not) and
    proximity level, each output neuron, each wheel action selected (1 bit), the wheel speeds (real, m/s).
    Without ``sectors``, the sectors the run saw in alphabetical order (and the header says so).  No date:
    the same run gives the same bytes."""
    return "".join(vcd_lines(trajectory, sectors))


def vcd_header(comment: str, top: str, signals: Sequence[tuple[str, str, int]]) -> tuple[list[str], list[str]]:
    """A VCD file's header -- the comment, the time scale, module ``top`` with one scope per run of signals of
    the same scope -- and the signals' identifier codes.  A signal is ``(scope, name, width)``: width 0 is a
    real, 1 a wire, more an integer of that many bits."""
    codes = vcd_codes()
    ids = [next(codes) for _ in signals]
    lines = [f"$comment {comment} $end", "$timescale 1 s $end", f"$scope module {top} $end"]
    current = None
    for (scope, name, width), ident in zip(signals, ids):
        if scope != current:
            if current is not None:
                lines.append("$upscope $end")
            lines.append(f"$scope module {scope} $end")
            current = scope
        kind = "real 64" if width == 0 else ("wire 1" if width == 1 else f"integer {width}")
        lines.append(f"$var {kind} {ident} {name} $end")
    lines += ["$upscope $end", "$upscope $end", "$enddefinitions $end"]
    return lines, ids


def vcd_lines(trajectory: Trajectory, sectors: Sequence[str] = ()) -> Iterator[str]:
    """:func:`vcd_text` in pieces of whole lines (each tick's lines together)."""
    order = "the stimulus model's listing order"
    if not sectors:
        sectors = sorted({s for tick in trajectory.ticks for s, _ in tick.track if s is not None})
        order = "the sectors this run saw, alphabetically"
    code = {name: k for k, name in enumerate(sectors, start=1)}
    actions = sorted({tick.action for tick in trajectory.ticks})
    names = ([("mate", f"sector{k + 1}", 8) for k in range(trajectory.window)]
             + [("mate", f"level{k + 1}", 8) for k in range(trajectory.window)]
             + [("output", o, 1) for o in trajectory.output_names]
             + [("action", a.strip("()").replace(",", ""), 1) for a in actions]
             + [("wheel", "left", 0), ("wheel", "right", 0)])
    legend = ", ".join(f"{k}={name}" for name, k in code.items())
    lines, ids = vcd_header(f"bvverify sim: {trajectory.vehicle} against {trajectory.mate}; one time unit is one tick "
                            f"of {trajectory.dt:g} s; sector codes 0=out of view{', ' + legend if legend else ''} "
                            f"({order})", "vehicle", names)
    yield "\n".join(lines) + "\n"
    for n, tick in enumerate(trajectory.ticks):
        lines = [f"#{n}"]
        values: list[str] = []
        values += [f"b{code.get(s, 0) if s is not None else 0:b}" for s, _ in tick.track]
        values += [f"b{level:b}" for _, level in tick.track]
        values += ["1" if o else "0" for o in tick.outputs]
        values += ["1" if tick.action == a else "0" for a in actions]
        values += [f"r{_f(tick.left)}", f"r{_f(tick.right)}"]
        for value, ident in zip(values, ids):
            lines.append(f"{value}{ident}" if len(value) == 1 else f"{value} {ident}")
        yield "\n".join(lines) + "\n"
    yield f"#{len(trajectory.ticks)}\n"


def write_all(trajectory: Trajectory, mate_path: MatePath, figures: dict[str, object], run_samples: Sequence[Sample],
              directory: Path, sectors: Sequence[str] = ()) -> list[Path]:
    """Write the six files into ``directory``; return their paths."""
    csv = directory / "trajectory.csv"
    sample_csv = directory / "samples.csv"
    png = directory / "trajectory.png"
    svg = directory / "trajectory.svg"
    js = directory / "metrics.json"
    # streamed: at sim's own tick limit the CSV files alone are some 400 MB of text
    write_atomically(csv, csv_lines(trajectory))
    write_atomically(sample_csv, samples_lines(run_samples))
    vcd = directory / "trajectory.vcd"
    write_atomically(vcd, vcd_lines(trajectory, sectors))
    write_atomically(js, metrics_text(figures).encode("utf-8"))
    write_figures(trajectory, mate_path, run_samples, png, svg)
    return [csv, sample_csv, vcd, png, svg, js]
