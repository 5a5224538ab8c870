"""The sweep's heat map: for each contract, whether it held over two chosen axes of the grid.

One panel per contract, X along the horizontal, Y along the vertical.  A square aggregates the cells
with those two values (over every other axis, e.g. seeds): its colour is the share of them on which the
contract *held* (red 0 to green 1); its text is the verdict of its one cell, or ``held H/N`` with the
failed (for a statistical guarantee: counterexample) and not-exercised counts, and the tightest margin
among them.  A square where no cell exercised the contract is grey, ``not exercised``, never green.  A
statistical guarantee's panel is drawn in blues, not red to green: a run that breaks it refutes nothing
(``check`` decides it on its sampled motions), so its squares show the share of the runs that exercised it
and kept it (``runs held H/E``, summed over the square's cells), on a scale of its own, and no square of it
looks like a failure.
Drawn from the table's rows alone; matplotlib (Agg) is imported only here, and the PNG carries no date
or software version: the same table, the same bytes.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

__all__ = ["HEATMAP_INSTALL_HINT", "Squares", "heatmap_png", "heatmap_squares"]

HEATMAP_INSTALL_HINT = "bvverify sweep --heatmap needs matplotlib: pip install 'matplotlib>=3.7'"


def _sorted_values(rows: Sequence[dict[str, str]], key: str) -> list[str]:
    return sorted({r[key] for r in rows}, key=float)


Squares = tuple[bool, list[list[float]], list[list[str]]]


def heatmap_squares(rows: Sequence[dict[str, str]], contract: str, x: str, y: str) -> Squares:
    """One contract's panel: whether it is a statistical guarantee, and per square (``[y][x]``, values ascending)
    its share (NaN: grey, nothing exercised it) and its text (module docstring)."""
    xs, ys = _sorted_values(rows, x), _sorted_values(rows, y)
    statistical = any(r["statistical"] == "true" for r in rows if r["contract"] == contract)
    share = [[float("nan")] * len(xs) for _ in ys]
    texts = [[""] * len(xs) for _ in ys]
    for j, yv in enumerate(ys):
        for i, xv in enumerate(xs):
            group = [r for r in rows if r["contract"] == contract and r[x] == xv and r[y] == yv]
            held = sum(r["verdict"] == "held" for r in group)
            failed = sum(r["verdict"] in ("failed", "counterexample") for r in group)
            idle = len(group) - held - failed
            margins = [float(r["margin"]) for r in group if r["margin"]]
            tightest = f"\nmargin {min(margins):.2g}" if margins else ""
            runs = sum(int(r["exercised"]) for r in group)
            if statistical and runs:  # the share of the runs that exercised it and kept it: an estimate
                runs_held = sum(int(r["held"]) for r in group)
                share[j][i] = runs_held / runs
                texts[j][i] = f"runs held\n{runs_held}/{runs}"
            elif held + failed:
                share[j][i] = held / len(group)
                words = {"counterexample": "counter-\nexample", "not-exercised": "not\nexercised"}
                texts[j][i] = (words.get(group[0]["verdict"], group[0]["verdict"]) if len(group) == 1 else
                               f"held {held}/{len(group)}" + (f"\n{failed} failed" if failed else "")
                               + (f"\n{idle} not exercised" if idle else "")) + tightest
            else:
                texts[j][i] = "not\nexercised" if group else ""
    return statistical, share, texts


def heatmap_png(rows: Sequence[dict[str, str]], x: str, y: str, title: str) -> bytes:
    """The PNG bytes of the heat map of ``rows`` (the table's rows) over axes ``x`` and ``y``."""
    try:
        import matplotlib
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as error:
        raise RuntimeError(HEATMAP_INSTALL_HINT) from error

    contracts = list(dict.fromkeys(r["contract"] for r in rows))
    xs, ys = _sorted_values(rows, x), _sorted_values(rows, y)
    style: Any = {"font.family": "DejaVu Sans", "font.size": 8, "path.simplify": False}
    with matplotlib.rc_context(style):
        width = max(3.2, 0.55 * len(xs) + 1.6)
        figure = Figure(figsize=(width * len(contracts) + 0.8, max(2.8, 0.5 * len(ys) + 1.8)), dpi=110, layout="constrained")
        FigureCanvasAgg(figure)
        axes = figure.subplots(1, len(contracts), squeeze=False)[0]
        verdicts = matplotlib.colormaps["RdYlGn"].with_extremes(bad="0.8")
        evidence = matplotlib.colormaps["Blues"].with_extremes(bad="0.8")
        images: dict[bool, tuple[Any, list[Any]]] = {}  # statistical or not: one image and every panel of the kind
        for ax, contract in zip(axes, contracts):
            statistical, share, texts = heatmap_squares(rows, contract, x, y)
            for j, row in enumerate(texts):
                for i, text in enumerate(row):
                    dark = statistical and share[j][i] > 0.6  # white on the darker blues
                    ax.text(i, j, text, ha="center", va="center", fontsize=6.5, color="white" if dark else "black")
            image = ax.imshow(share, cmap=evidence if statistical else verdicts, vmin=0.0, vmax=1.0, origin="lower",
                              aspect="auto")
            images.setdefault(statistical, (image, []))[1].append(ax)
            ax.set_xticks(range(len(xs)), xs)
            ax.set_yticks(range(len(ys)), ys)
            ax.set_xlabel(x)
            ax.set_ylabel(y)
            ax.set_title(contract + (" (statistical: runs show\ncounterexamples, check decides)" if statistical else ""))
        labels = {False: "share of cells held", True: "statistical: share of runs held\n(an estimate, not a verdict)"}
        for statistical, (image, panels) in sorted(images.items()):
            bar = figure.colorbar(image, ax=panels, fraction=0.03 * len(contracts) / len(panels), pad=0.02)
            bar.set_label(labels[statistical])
        figure.suptitle(title)
        buffer = io.BytesIO()
        figure.savefig(buffer, format="png", metadata={"Software": None})
        return buffer.getvalue()
