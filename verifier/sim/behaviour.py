"""The paper's two quantitative claims, checked by simulation on given mate motions.

* ``escape-faster``: while the mate approaches, the vehicle escapes faster than the mate
  approaches (``|f_obj|' < |s_veh|'``).
* ``follow-slower``: while the mate retreats, the vehicle follows more slowly than the
  mate retreats (``|f_obj|' > |s_veh|'``).

Read along the vehicle -> mate line (quantities of :func:`verifier.sim.run.tick_figures`):
the mate's approach speed is ``-mate_radial_speed``, its retreat speed
``mate_radial_speed``; the vehicle's escape speed is ``vehicle_radial_speed`` and its
following speed ``-vehicle_radial_speed``.  Both claims therefore read
``mate_radial_speed + vehicle_radial_speed > 0``: the distance grows.

The phases are the mate script's: ticks tagged ``approach`` are checked for
``escape-faster``, ticks tagged ``retreat`` for ``follow-slower``; each contiguous run of
such ticks (an *episode*) must satisfy the claim on its means.  A claim is ``proved``
when every exercised episode of the simulated motion satisfies it -- evidence on that one motion,
not a proof over all motions, and the message says so -- and ``violated`` otherwise,
with the figures of the first failing episode and the first tick at which the
instantaneous inequality failed in it.  An episode in which the mate does not actually
approach (retreat) along the line on average -- the closed loop can turn a scripted
approach into a relative retreat -- does not exercise the claim; a claim no episode
exercises is ``unknown``.  A mate script without such a phase gives no obligation for
that claim.

Read along the line, ``follow-slower`` also holds for a vehicle that does not follow at all
(a negative following speed is slower than any retreat).  A proved ``follow-slower`` says so
in its message ("met by not following") and in ``details["met_by_not_following"]`` when the
vehicle's mean motion was not toward the mate in any exercised episode.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from verifier.errors import Diagnostic, SpecError
from verifier.loader import models_root
from verifier.model import Vehicle
from verifier.results import Obligation, Status
from verifier.sim.mate import MatePath, load_mate
from verifier.sim.run import AMBIGUOUS, Controller, FleeWitness, Trajectory, simulate_closed_loop, tick_figures
from verifier.sim.vehicle import Body, load_body

__all__ = ["CLAIMS", "DEFAULT_DT", "Claim", "attributed_claims", "check_behaviour", "claims_on", "default_body_path"]

DEFAULT_DT = 1.0
_VERB = {"approach": "approaches", "retreat": "retreats", "escape": "escapes", "follow": "follows"}


@dataclass(frozen=True, slots=True)
class Claim:
    id: str
    phase: str
    text: str
    mate_word: str  # what the mate does in the phase
    vehicle_word: str  # what the vehicle should do
    requirements: tuple[str, ...]


CLAIMS = (
    Claim("escape-faster", "approach", "while the mate approaches, the vehicle escapes faster than the mate "
          "approaches (|f_obj|' < |s_veh|')", "approach", "escape", ("RETREAT",)),
    Claim("follow-slower", "retreat", "while the mate retreats, the vehicle follows more slowly than the mate "
          "retreats (|f_obj|' > |s_veh|')", "retreat", "follow", ("FOLLOW", "CAUTIOUS")),
)


def default_body_path(vehicle: Vehicle) -> Path:
    """The body file in the models/ directory of the spec's project: ``vehicles/<name>.vehicle``
    (name lower-cased) if there is one, else ``vehicles/opportunist.vehicle``."""
    root = models_root(Path(vehicle.file).resolve())
    if root is None:
        raise SpecError([Diagnostic(vehicle.span, "no models/ directory above the spec to find a .vehicle file in",
                                    ("pass --vehicle FILE",))])
    own = root / "vehicles" / f"{vehicle.name.lower()}.vehicle"
    return own if own.is_file() else root / "vehicles" / "opportunist.vehicle"


def _episodes(rows: list[dict[str, Any]], phase: str) -> list[list[dict[str, Any]]]:
    episodes: list[list[dict[str, Any]]] = []
    current: list[dict[str, Any]] = []
    for row in rows:
        if row["phase"] == phase:
            current.append(row)
        elif current:
            episodes.append(current)
            current = []
    if current:
        episodes.append(current)
    return episodes


def _mean(values: list[float]) -> float:
    return math.fsum(values) / len(values)


def _margin(claim: Claim, episode: dict[str, Any]) -> float:
    """How much faster the vehicle escapes (or the mate retreats) than the claim needs."""
    mate = episode[f"mean_mate_{claim.mate_word}_speed"]
    vehicle = episode[f"mean_vehicle_{claim.vehicle_word}_speed"]
    return vehicle - mate if claim.id == "escape-faster" else mate - vehicle


def _vacuous(claim: Claim, episodes: list[dict[str, Any]]) -> str:
    """For ``follow-slower``: say so when the vehicle met it by not following at all (no mean
    motion toward the mate in any exercised episode), which the claim's reading along the line allows."""
    if claim.id != "follow-slower" or any(e["mean_vehicle_follow_speed"] > 0 for e in episodes):
        return ""
    return "; met by not following: on average the vehicle did not move toward the mate in any exercised retreat episode"


def claims_on(vehicle: Vehicle, trajectory: Trajectory, mate_path: MatePath) -> list[Obligation]:
    """The behaviour obligations of one simulated run (one per claim whose phase occurs)."""
    rows = tick_figures(trajectory, mate_path)
    dt = trajectory.dt
    known = {requirement.id for requirement in vehicle.requirements}
    motion = mate_path.file or mate_path.name
    result: list[Obligation] = []
    for claim in CLAIMS:
        episodes = _episodes(rows, claim.phase)
        if not episodes:
            continue
        failure: dict[str, Any] | None = None
        summaries = []
        for episode in episodes:
            mate_speed = _mean([r["mate_radial_speed"] for r in episode])
            vehicle_speed = _mean([r["vehicle_radial_speed"] for r in episode])
            if claim.id == "escape-faster":
                mate_value, vehicle_value = -mate_speed, vehicle_speed  # approach vs escape
            else:
                mate_value, vehicle_value = mate_speed, -vehicle_speed  # retreat vs follow
            # both claims read: mate_radial_speed + vehicle_radial_speed > 0 (the distance grows)
            holds = mate_speed + vehicle_speed > 0
            failing = [r for r in episode if not r["mate_radial_speed"] + r["vehicle_radial_speed"] > 0]
            summary = {
                "from": episode[0]["time"],
                "to": episode[-1]["time"] + dt,
                "ticks": len(episode),
                f"mean_mate_{claim.mate_word}_speed": mate_value,
                f"mean_vehicle_{claim.vehicle_word}_speed": vehicle_value,
                "mean_range_rate": _mean([r["range_rate"] for r in episode]),
                "min_distance": min(r["distance"] for r in episode),
                "ambiguous_ticks": sum(1 for r in episode if r["action"] == AMBIGUOUS),
                "ticks_failing": len(failing),
            }
            summaries.append(summary)
            summary["premise_met"] = mate_value > 0
            if not summary["premise_met"]:
                continue  # the mate did not actually approach (retreat) along the line: not exercised
            if not holds and failure is None:
                failure = dict(summary)
                failure["time"] = failing[0]["time"] if failing else episode[0]["time"]
        ident = f"behaviour/{claim.id}/{mate_path.name}"
        requirements = tuple(r for r in claim.requirements if r in known)
        details = {"episodes": summaries, "dt": dt, "rule": trajectory.rule}
        exercised = [e for e in summaries if e["premise_met"]]
        if not exercised:
            message = (f"not exercised on the simulated motion {motion}: in none of its {len(episodes)} "
                       f"{claim.phase} episode(s) did the mate {claim.mate_word} along the vehicle-mate line "
                       f"(mean mate {claim.mate_word} speed <= 0)")
            result.append(Obligation(ident, "behaviour", claim.id, Status.UNKNOWN, message, None,
                                     requirements=requirements, details=details))
        elif failure is None:
            worst = min(exercised, key=lambda e: _margin(claim, e))
            vacuous = _vacuous(claim, exercised)
            if claim.id == "follow-slower":
                details["met_by_not_following"] = bool(vacuous)
            message = (f"holds on the simulated motion {motion} ({len(exercised)} {claim.phase} episode(s)"
                       f"{'' if len(exercised) == len(episodes) else f' of {len(episodes)}; the others not exercised'}; "
                       f"tightest: mate {claim.mate_word} {worst[f'mean_mate_{claim.mate_word}_speed']:.3f} m/s, "
                       f"vehicle {claim.vehicle_word} {worst[f'mean_vehicle_{claim.vehicle_word}_speed']:.3f} m/s)"
                       f"{vacuous}; simulation is evidence on this motion, not a proof")
            result.append(Obligation(ident, "behaviour", claim.id, Status.PROVED, message, None,
                                     requirements=requirements, details=details))
        else:
            m_value = failure[f"mean_mate_{claim.mate_word}_speed"]
            v_value = failure[f"mean_vehicle_{claim.vehicle_word}_speed"]
            message = (f"fails on the simulated motion {motion}: {claim.phase} {failure['from']:g}-{failure['to']:g} s, "
                       f"the mate {_VERB[claim.mate_word]} at {m_value:.3f} m/s but the vehicle "
                       f"{_VERB[claim.vehicle_word]} at {v_value:.3f} m/s (first failing tick t = {failure['time']:g} s)")
            counterexample = {"motion": motion, "claim": claim.text, **failure}
            result.append(Obligation(ident, "behaviour", claim.id, Status.VIOLATED, message, counterexample,
                                     requirements=requirements, details=details))
    return result


def check_behaviour(vehicle: Vehicle, mates: Sequence[Path], body: Body | None = None,
                    dt: float = DEFAULT_DT, duration: float | None = None) -> list[Obligation]:
    """Simulate ``vehicle`` against each mate script and check the two claims on each run.

    ``body`` defaults to :func:`default_body_path`; ``duration`` to each script's own length.
    """
    body = body or load_body(default_body_path(vehicle))
    controller = Controller(vehicle)
    obligations: list[Obligation] = []
    for mate_file in mates:
        mate_path = load_mate(mate_file)
        seconds = duration or mate_path.duration
        trajectory = simulate_closed_loop(vehicle, body, mate_path, seconds, dt, controller=controller)
        obligations.extend(attributed_claims(vehicle, body, mate_path, trajectory, controller))
    return obligations


def attributed_claims(vehicle: Vehicle, body: Body, mate_path: MatePath, trajectory: Trajectory,
                      controller: Controller) -> list[Obligation]:
    """:func:`claims_on` the design's run, each violation checked against the flee witness on the
    same motion (module docstring): violated if the witness meets the claim, else unknown."""
    found = claims_on(vehicle, trajectory, mate_path)
    if not any(o.status is Status.VIOLATED for o in found):
        return found
    reference = simulate_closed_loop(vehicle, body, mate_path, trajectory.end_time, trajectory.dt,
                                     controller=FleeWitness(controller))
    by_claim = {o.subject: o for o in claims_on(vehicle, reference, mate_path)}
    return [_beyond_the_body(o, by_claim.get(o.subject)) for o in found]


def _beyond_the_body(design: Obligation, witness: Obligation | None) -> Obligation:
    """``design`` itself, unless it is violated and the flee witness violates the same claim."""
    if design.status is not Status.VIOLATED or witness is None or witness.status is not Status.VIOLATED:
        return design
    message = (f"beyond the body: {design.message}; the flee witness (same body, sensors and latency, backing off "
               f"whenever it sees the mate) fails too: {witness.message}")
    details = {**(design.details or {}), "beyond_body": True, "design_counterexample": design.counterexample,
               "witness": witness.counterexample}
    return Obligation(design.id, design.kind, design.subject, Status.UNKNOWN, message, None, design.span,
                      design.requirements, details=details)
