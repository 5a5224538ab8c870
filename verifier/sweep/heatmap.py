"""The sweep's heat map: for each contract, whether it held over two chosen axes of the grid.

One panel per contract, X along the horizontal, Y along the vertical.  A square aggregates the cells
with those two values (over every other axis, e.g. seeds): its colour is the share of them on which the
contract *held* (red 0 to green 1); its text is the verdict of its one cell, or ``held H/N`` with the
failed (for a statistical guarantee: counterexample) and not-exercised counts, and the tightest margin
among them.  A square where no cell exercised the contract is grey, ``not exercised``, never green.
Drawn from the table's rows alone; matplotlib (Agg) is imported only here, and the PNG carries no date
or software version: the same table, the same bytes.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

__all__ = ["HEATMAP_INSTALL_HINT", "heatmap_png"]

HEATMAP_INSTALL_HINT = "bvverify sweep --heatmap needs matplotlib: pip install 'matplotlib>=3.7'"


def _sorted_values(rows: Sequence[dict[str, str]], key: str) -> list[str]:
    return sorted({r[key] for r in rows}, key=float)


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
        colours = matplotlib.colormaps["RdYlGn"].with_extremes(bad="0.8")
        image = None
        for ax, contract in zip(axes, contracts):
            share = [[float("nan")] * len(xs) for _ in ys]
            for j, yv in enumerate(ys):
                for i, xv in enumerate(xs):
                    group = [r for r in rows if r["contract"] == contract and r[x] == xv and r[y] == yv]
                    held = sum(r["verdict"] == "held" for r in group)
                    failed = sum(r["verdict"] in ("failed", "counterexample") for r in group)
                    idle = len(group) - held - failed
                    margins = [float(r["margin"]) for r in group if r["margin"]]
                    tightest = f"\nmargin {min(margins):.2g}" if margins else ""
                    if held + failed:
                        share[j][i] = held / len(group)
                        words = {"counterexample": "counter-\nexample", "not-exercised": "not\nexercised"}
                        text = (words.get(group[0]["verdict"], group[0]["verdict"]) if len(group) == 1 else
                                f"held {held}/{len(group)}" + (f"\n{failed} failed" if failed else "")
                                + (f"\n{idle} not exercised" if idle else "")) + tightest
                    else:
                        text = "not\nexercised" if group else ""
                    ax.text(i, j, text, ha="center", va="center", fontsize=6.5, color="black")
            image = ax.imshow(share, cmap=colours, vmin=0.0, vmax=1.0, origin="lower", aspect="auto")
            ax.set_xticks(range(len(xs)), xs)
            ax.set_yticks(range(len(ys)), ys)
            ax.set_xlabel(x)
            ax.set_ylabel(y)
            statistical = any(r["statistical"] == "true" for r in rows if r["contract"] == contract)
            ax.set_title(contract + (" (statistical: runs show\ncounterexamples, check decides)" if statistical else ""))
        if image is not None:
            bar = figure.colorbar(image, ax=list(axes), fraction=0.03, pad=0.02)
            bar.set_label("share of cells held")
        figure.suptitle(title)
        buffer = io.BytesIO()
        figure.savefig(buffer, format="png", metadata={"Software": None})
        return buffer.getvalue()
