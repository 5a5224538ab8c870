"""The ``behaviour`` obligations: the spec's closed-loop contracts on its simulated motions.

Each ``simulate "FILE"`` line of the behaviour block is one closed-loop run (``dt`` = the body's
``control_tick``, :data:`DEFAULT_DT` unless the body file says otherwise; the script's own duration)
of the spec's circuit and logic on the body of :func:`default_body_path`; every ``contract`` of the
behaviour block is judged on that run by :mod:`verifier.sim.contracts` -- the same code ``bvverify
sim`` and ``bvverify fuzz`` use.  One obligation per contract over all the motions
(:func:`verifier.sim.contracts.combine`): ``behaviour/<contract>``, judged against the contract's
expected finding if it declares one (:mod:`verifier.results`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from verifier.errors import Diagnostic, SpecError
from verifier.results import judge_expectation
from verifier.model import CONTROL_TICK_S, Contract, Vehicle
from verifier.results import Obligation
from verifier.sim.contracts import combine, obligations_on, tag_warnings
from verifier.sim.mate import MatePath, load_mate
from verifier.sim.run import Controller, FleeWitness, Trajectory, simulate_closed_loop
from verifier.sim.vehicle import Body, load_body
from verifier.records import record

__all__ = ["DEFAULT_DT", "BehaviourResult", "check_behaviour", "contract_obligations", "default_body_path"]

DEFAULT_DT = CONTROL_TICK_S
"""The control tick of a body whose file gives no ``control_tick``."""


def default_body_path(vehicle: Vehicle) -> Path:
    """The body file in the models/ directory of the spec's project: ``vehicles/<name>.vehicle``
    (name lower-cased) if there is one, else ``vehicles/opportunist.vehicle``."""
    root = Path(vehicle.models) if vehicle.models is not None else None
    if root is None:
        raise SpecError([Diagnostic(vehicle.span, "no models/ directory above the spec to find a .vehicle file in",
                                    ("pass --vehicle FILE",))])
    own = root / "vehicles" / f"{vehicle.name.lower()}.vehicle"
    try:
        found = own.is_file()
    except OSError:  # e.g. a vehicle name longer than a file name may be: no such body file
        found = False
    return own if found else root / "vehicles" / "opportunist.vehicle"


@record
class BehaviourResult:
    obligations: tuple[Obligation, ...]
    warnings: tuple[Diagnostic, ...]


def contract_obligations(vehicle: Vehicle, body: Body, mate_path: MatePath, trajectory: Trajectory,
                         controller: Controller, contracts: Sequence[Contract] | None = None) -> list[Obligation]:
    """Every contract of ``vehicle`` (or ``contracts``) on one run, failures of the body's kind checked
    against the flee witness."""
    def witness() -> Trajectory:
        return simulate_closed_loop(vehicle, body, mate_path, trajectory.end_time, trajectory.dt,
                                    controller=FleeWitness(controller))
    return obligations_on(vehicle, body, mate_path, trajectory, witness, contracts)


def check_behaviour(vehicle: Vehicle, mates: Sequence[Path], body: Body | None = None,
                    dt: float | None = None, duration: float | None = None,
                    contracts: Sequence[Contract] | None = None) -> BehaviourResult:
    """Simulate ``vehicle`` against each mate script and judge every contract (or ``contracts``: ``check``
    leaves out the statistical ones, which :mod:`verifier.fuzz.statistical` decides) on each run, in ticks
    of ``dt`` seconds (default: the body's ``control_tick``)."""
    body = body or load_body(default_body_path(vehicle))
    tick = body.control_tick if dt is None else dt
    controller = Controller(vehicle)
    chosen = tuple(vehicle.contracts if contracts is None else contracts)
    per_contract: dict[str, list[tuple[str, Obligation]]] = {c.id: [] for c in chosen}
    warnings: list[Diagnostic] = []
    for mate_file in mates:
        mate_path = load_mate(mate_file)
        seconds = duration or mate_path.duration
        trajectory = simulate_closed_loop(vehicle, body, mate_path, seconds, tick, controller=controller)
        for obligation in contract_obligations(vehicle, body, mate_path, trajectory, controller, chosen):
            per_contract[obligation.subject].append((mate_path.name, obligation))
        warnings.extend(tag_warnings(mate_path, body, trajectory.dt))
    obligations = tuple(judge_expectation(combine(c, per_contract[c.id]), c.expectation, "check") for c in chosen)
    return BehaviourResult(obligations, tuple(warnings))
