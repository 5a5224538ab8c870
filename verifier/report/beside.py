"""Two designs side by side on the same mate motions (``bvverify report SPEC --beside OTHER``).

For each ``simulate`` motion of the report's spec, both vehicles run on their own bodies and control
ticks (:func:`verifier.sim.behaviour.closed_loop`; the report's own spec on the runs its check made).
The figure puts the two trajectories next to each other (vehicle red, mate black, as in the paper), and
the caption gives, per episode of the mate's motion (approach or retreat, read on the mate's motion as
the contracts read it, :func:`verifier.sim.contracts.episodes_of`), the mate's speed along the line and
what each vehicle did: its speed toward or away from the mate and the share of ticks with the mate in view.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from verifier.model import Vehicle
from verifier.records import record

if TYPE_CHECKING:
    from verifier.sim.behaviour import ClosedLoopRun

__all__ = ["EpisodeRow", "beside_figures", "episode_rows", "side_by_side_svg"]


@record
class EpisodeRow:
    """One episode of one vehicle's run, in the figures a roboticist reads."""

    kind: str
    start: float
    end: float
    mate_speed: float
    """The mate's mean speed along the line: positive away (retreat), negative toward (approach)."""
    vehicle_speed: float
    """The vehicle's mean speed along the line: positive away from the mate, negative toward it."""
    in_view: float
    """The share of the episode's ticks with the mate in view."""

    def text(self, name: str) -> str:
        moving = (f"follows at {-self.vehicle_speed:.3f} m/s" if self.vehicle_speed < 0
                  else f"moves away at {self.vehicle_speed:.3f} m/s")
        return f"{name} {moving}, mate in view {self.in_view:.0%}"


def episode_rows(vehicle: Vehicle, run: ClosedLoopRun) -> tuple[list[EpisodeRow], str]:
    """The approach and retreat episodes of ``vehicle``'s closed-loop ``run``, in time order, and the
    trajectory figure (SVG)."""
    from verifier.report.trajectory import trajectory_svg
    from verifier.sim.contracts import episodes_of, samples
    from verifier.sim.run import tick_figures

    body, mate, trajectory = run.body, run.mate, run.trajectory
    run_samples = samples(trajectory, mate, body.axle_length)
    rows = tick_figures(trajectory, mate)
    episodes = [e for kind in ("approach", "retreat") for e in episodes_of(kind, trajectory, rows, body, run_samples)]
    episodes.sort(key=lambda e: e.start)
    result = [EpisodeRow(e.kind, e.start, e.end, e.mean_mate_radial_speed, e.mean_vehicle_radial_speed, e.in_view_share)
              for e in episodes]
    title = f"{vehicle.name} (dt = {body.control_tick:g} s)"
    return result, trajectory_svg(trajectory, mate, run_samples, title=title)


_SIZE = re.compile(r'^<svg [^>]*?width="([0-9.]+)" height="([0-9.]+)"')


def side_by_side_svg(left: str, right: str) -> str:
    """Two SVG documents next to each other in one (each keeps its own coordinates)."""
    sizes = []
    for svg in (left, right):
        match = _SIZE.match(svg)
        if match is None:
            raise ValueError("not an SVG document with a width and a height")
        sizes.append((float(match.group(1)), float(match.group(2))))
    width, height = sizes[0][0] + sizes[1][0], max(sizes[0][1], sizes[1][1])
    inner = [svg.replace("<svg ", f'<svg x="{x:g}" y="0" ', 1)
             for svg, x in ((left, 0.0), (right, sizes[0][0]))]
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:g}" height="{height:g}" '
            f'viewBox="0 0 {width:g} {height:g}" role="img">\n' + "".join(inner) + "</svg>\n")


def _caption(mate_file: str, names: Sequence[str], rows: Sequence[Sequence[EpisodeRow]]) -> str:
    parts = [f"Both designs against the mate motion {mate_file}: {names[0]} left, {names[1]} right (vehicle red, "
             "mate black). Per episode of the mate's motion (read on the mate's own motion, as the contracts read it):"]
    # the episodes of the first design's run; the other's are matched by overlapping time
    for row in rows[0]:
        others = [o for o in rows[1] if o.kind == row.kind and o.start < row.end and row.start < o.end]
        mate = f"mate {'retreats' if row.mate_speed > 0 else 'approaches'} at {abs(row.mate_speed):.3f} m/s"
        other = others[0].text(names[1]) if others else f"{names[1]}: no such episode"
        parts.append(f"{row.kind} {row.start:g}-{row.end:g} s: {mate}; {row.text(names[0])}; {other}.")
    if not rows[0]:
        parts.append("no approach or retreat episode.")
    return " ".join(parts)


def beside_figures(vehicle: Vehicle, other: Vehicle, scratch: Path,
                   runs: Sequence[ClosedLoopRun] = ()) -> list[tuple[str, str]]:
    """The side-by-side figure of every ``simulate`` motion of ``vehicle``, with its caption: ``vehicle``'s own
    run from ``runs`` (check's) where there is one, ``other`` simulated on the same motion."""
    from verifier.sim.behaviour import closed_loop, loaded_body, loaded_mate

    checked = {run.mate.file: run for run in runs}
    other_body = loaded_body(other)
    figures = []
    for mate_file, _ in vehicle.simulations:
        mate = loaded_mate(vehicle, mate_file)
        mine, left = episode_rows(vehicle, checked.get(mate_file) or closed_loop(vehicle, loaded_body(vehicle), mate,
                                                                                 contracts=()))
        theirs, right = episode_rows(other, closed_loop(other, other_body, mate, contracts=()))
        path = scratch / f"beside-{Path(mate_file).stem}.svg"
        path.write_text(side_by_side_svg(left, right), "utf-8")
        figures.append((str(path), _caption(mate_file, (vehicle.name, other.name), (mine, theirs))))
    return figures
