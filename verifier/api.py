"""bvverify from Python (a notebook, a script): load a spec, check it, simulate it; results are typed values.

Example (``examples/api_tour.py`` is the runnable version)::

    from verifier import api
    vehicle = api.load("spec/opportunist.spec")
    report = api.check(vehicle)                       # a Report
    for o in report.failing():                        # Obligation values
        print(o.status.value, o.id, o.message)
    run = api.simulate(vehicle, "models/mates/suspicious.mate")
    print(run.metrics["min_distance"], [c.status.value for c in run.claims])

Every function is the library behind the command line, without printing or exit codes:

* :func:`load` -- the resolved, immutable :class:`verifier.model.Vehicle`, or
  :class:`verifier.errors.SpecError` (``render_error(error)`` gives the located messages the
  command line prints).
* :func:`check` -- a :class:`Report`: every :class:`verifier.results.Obligation` with its
  :class:`verifier.results.Status` (``proved``, ``violated`` with a typed counterexample of
  :mod:`verifier.counterexamples` whose ``to_json()`` is the one ``check --json`` prints,
  ``unknown`` with the reason; never a pass; ``expected``: a violation the spec declares with
  ``expect violated``, still found), the exit code ``check`` would give, and the
  :class:`verifier.obligations.provenance.Provenance`.  ``report.to_json()`` is the ``check --json`` document.
* :func:`simulate` -- a :class:`Simulation`: the closed-loop :class:`verifier.sim.run.Trajectory`
  (one :class:`verifier.sim.run.Tick` per control tick: poses, wheel speeds, outputs, action),
  its metrics, and the paper's two speed claims on this run as obligations.

``models`` (every function) is ``--models DIR``: where the spec's ``models/...`` paths resolve;
by default the nearest ``models/`` directory in the spec's directory or above it.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from verifier.model import Vehicle
from verifier.results import CheckReport, Obligation, Status
from verifier.records import record

if TYPE_CHECKING:
    from verifier.sim.run import Trajectory

__all__ = ["Report", "Simulation", "Status", "Obligation", "load", "check", "simulate"]


@record
class Report:
    """The verdicts of one check: ``results`` (a :class:`CheckReport`) with conveniences."""

    results: CheckReport

    @property
    def obligations(self) -> tuple[Obligation, ...]:
        return self.results.obligations

    @property
    def exit_code(self) -> int:
        """What ``bvverify check`` would exit with: 0 all proved (or expected), 1 some violated, 3 some unknown."""
        return self.results.exit_code

    def count(self, status: Status) -> int:
        return self.results.count(status)

    def failing(self) -> tuple[Obligation, ...]:
        """Every obligation that is violated or unknown, in the catalogue's order (an ``expected`` finding the
        spec declares, still found, is not failing; a stale expectation is violated)."""
        return tuple(o for o in self.results.obligations if o.status in (Status.VIOLATED, Status.UNKNOWN))

    def get(self, obligation_id: str) -> Obligation:
        """The obligation with this id (``action/RLD``); KeyError if there is none."""
        for o in self.results.obligations:
            if o.id == obligation_id:
                return o
        raise KeyError(obligation_id)

    def to_json(self) -> dict[str, object]:
        """The document ``bvverify check --json`` prints (verifier/check.schema.json)."""
        from verifier.report.document import report_json

        return report_json(self.results)


@record
class Simulation:
    """One closed-loop run: the trajectory, its metrics (as ``sim -o DIR`` writes to metrics.json),
    and the speed claims checked on it (``behaviour`` obligations)."""

    trajectory: Trajectory  # imported for type checking only: the simulator is loaded lazily
    metrics: dict[str, object]
    claims: tuple[Obligation, ...]


def load(spec: str | Path, models: str | Path | None = None) -> Vehicle:
    """Load, resolve and validate the spec (and its imports): the typed model, or SpecError."""
    from verifier.lang.loader import load_spec

    return load_spec(spec, models=models)


def check(spec: str | Path | Vehicle, kinds: Iterable[str] | None = None, timeout: float = 10.0,
          models: str | Path | None = None) -> Report:
    """Check every obligation of ``spec`` (a path or a loaded :class:`Vehicle`); ``kinds`` as ``--only``."""
    from verifier.obligations.runner import run_checks

    if not timeout > 0:
        raise ValueError(f"timeout must be a positive number of seconds, not {timeout!r}")
    vehicle = _loaded(spec, models)
    return Report(run_checks(vehicle, timeout_s=timeout, kinds=frozenset(kinds) if kinds is not None else None))


def _loaded(spec: str | Path | Vehicle, models: str | Path | None) -> Vehicle:
    """``spec`` loaded with ``models``; a loaded Vehicle as it is (it carries the models/ it was loaded with)."""
    if not isinstance(spec, Vehicle):
        return load(spec, models)
    if models is not None and spec.models != str(Path(models).resolve()):
        raise ValueError(f"models={str(models)!r}: the vehicle was loaded with models/ = {spec.models!r}; "
                         "give models= to load() instead")
    return spec


def simulate(spec: str | Path | Vehicle, mate: str | Path, dt: float | None = None, duration: float | None = None,
             body: str | Path | None = None, models: str | Path | None = None) -> Simulation:
    """Simulate the vehicle against a mate script (``bvverify sim`` without the files).

    ``dt`` defaults to the body's ``control_tick`` (the behaviour checks' tick), ``duration`` to the script's length, ``body``
    to the project's ``models/vehicles/<name>.vehicle`` (else ``opportunist.vehicle``).
    """
    from verifier.sim.behaviour import closed_loop, loaded_body
    from verifier.sim.contracts import run_metrics
    from verifier.sim.mate import load_mate
    from verifier.sim.vehicle import load_body

    if dt is not None and not dt > 0:
        raise ValueError(f"dt must be a positive number of seconds, not {dt!r}")
    vehicle = _loaded(spec, models)
    the_body = load_body(Path(body)) if body is not None else loaded_body(vehicle)
    run = closed_loop(vehicle, the_body, load_mate(str(mate)), duration, dt)
    return Simulation(run.trajectory, run_metrics(run.trajectory, run.mate, the_body.axle_length)[0], run.claims)
