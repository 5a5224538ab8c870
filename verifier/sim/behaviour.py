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

from collections.abc import Callable, Sequence
from dataclasses import field
from pathlib import Path

from verifier.errors import Diagnostic, SpecError
from verifier.lang.loader import body_path
from verifier.model import CONTROL_TICK_S, Contract, Vehicle
from verifier.records import record
from verifier.results import Obligation, judge_expectation
from verifier.sim.contracts import combine, obligations_on, tag_warnings
from verifier.sim.mate import MatePath, load_mate, parse_mate
from verifier.sim.run import Controller, FleeWitness, Trajectory, simulate_closed_loop
from verifier.sim.vehicle import Body, load_body, parse_body

__all__ = ["DEFAULT_DT", "BehaviourResult", "ClosedLoopRun", "check_behaviour", "closed_loop", "contract_obligations",
           "default_body_path", "loaded_body", "loaded_mate"]

DEFAULT_DT = CONTROL_TICK_S
"""The control tick of a body whose file gives no ``control_tick``."""


def default_body_path(vehicle: Vehicle) -> Path:
    """The body file in the models/ directory of the spec's project: ``vehicles/<name>.vehicle``
    (name lower-cased) if there is one, else ``vehicles/opportunist.vehicle``."""
    found = body_path(vehicle.name, Path(vehicle.models) if vehicle.models is not None else None)
    if found is None:
        raise SpecError([Diagnostic(vehicle.span, "no models/ directory above the spec to find a .vehicle file in",
                                    ("pass --vehicle FILE",))])
    return found


def loaded_body(vehicle: Vehicle) -> Body:
    """The body the vehicle was loaded with (:attr:`~verifier.model.Vehicle.sources`), read from its file only
    when loading did not read it (a Vehicle built in code, or a body file that cannot be read: its error)."""
    source = next((s for s in vehicle.sources if s.role == "body"), None)
    return parse_body(source.text, source.path) if source is not None else load_body(default_body_path(vehicle))


def loaded_mate(vehicle: Vehicle, path: str) -> MatePath:
    """The mate motion of the ``simulate`` line naming ``path``, as loading read it (else read now)."""
    source = next((s for s in vehicle.sources if s.role == "mate" and s.path == path), None)
    return parse_mate(source.text, source.path) if source is not None else load_mate(path)


@record
class ClosedLoopRun:
    """One closed-loop run of the vehicle against a mate motion, as :func:`closed_loop` makes it for ``check``,
    ``sim``, ``report`` and :func:`verifier.api.simulate`, with every contract judged on it."""

    mate: MatePath
    body: Body
    trajectory: Trajectory
    claims: tuple[Obligation, ...]
    """Each contract (of those asked for) on this run alone, before the runs of a spec are combined."""


def closed_loop(vehicle: Vehicle, body: Body, mate: MatePath, duration: float | None = None, dt: float | None = None,
                controller: Controller | None = None, contracts: Sequence[Contract] | None = None,
                progress: Callable[[int, int], None] | None = None) -> ClosedLoopRun:
    """The closed-loop recipe, the one place it is written: ``mate``'s own duration and the body's
    ``control_tick`` unless given, the spec's circuit and logic as the controller, every contract (or
    ``contracts``) judged on the run, failures of the body's kind against the flee witness."""
    controller = controller or Controller(vehicle)
    tick = body.control_tick if dt is None else dt
    seconds = mate.duration if duration is None else duration
    trajectory = simulate_closed_loop(vehicle, body, mate, seconds, tick, progress=progress, controller=controller)
    if contracts is not None and not contracts:  # a run for its figures only
        return ClosedLoopRun(mate, body, trajectory, ())
    return ClosedLoopRun(mate, body, trajectory,
                         tuple(contract_obligations(vehicle, body, mate, trajectory, controller, contracts)))


@record
class BehaviourResult:
    obligations: tuple[Obligation, ...]
    warnings: tuple[Diagnostic, ...]
    runs: tuple[ClosedLoopRun, ...] = field(default=(), compare=False)
    """The runs the obligations were decided on, in the order of the spec's ``simulate`` lines (evidence,
    not part of what two results must agree on)."""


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
    body = body or loaded_body(vehicle)
    controller = Controller(vehicle)
    chosen = tuple(vehicle.contracts if contracts is None else contracts)
    per_contract: dict[str, list[tuple[str, Obligation]]] = {c.id: [] for c in chosen}
    warnings: list[Diagnostic] = []
    runs = []
    for mate_file in mates:
        run = closed_loop(vehicle, body, loaded_mate(vehicle, str(mate_file)), duration or None, dt, controller, chosen)
        for obligation in run.claims:
            per_contract[obligation.subject].append((run.mate.name, obligation))
        warnings.extend(tag_warnings(run.mate, body, run.trajectory.dt))
        runs.append(run)
    obligations = tuple(judge_expectation(combine(c, per_contract[c.id]), c.expectation, "check") for c in chosen)
    return BehaviourResult(obligations, tuple(warnings), tuple(runs))
