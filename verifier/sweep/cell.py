"""One cell of a sweep: the spec's closed loop on its simulated motions and a seeded fuzz run, on the
cell's body, summarised per contract.

Nothing here is a new recipe for the closed loop: each simulated motion is judged by
:func:`verifier.fuzz.properties.check_motion` (the run ``bvverify fuzz`` makes for one motion: the spec's circuit
and logic on the body, ``dt`` the body's ``control_tick``, the motion's own length, the contract judged
by :mod:`verifier.sim.contracts` as ``check`` and ``sim`` judge it, a failure of ``escape-faster`` or
``clearance`` held against the flee witness), and the fuzzing is :func:`verifier.fuzz.runner.run_property`
with the cell's seed and mate limits, exactly ``bvverify fuzz --seed S --examples N --property ID``.

:func:`run_cell` is a pure function of its :class:`Plan` and :class:`GridCell` (Hypothesis is seeded and has no
database), so a cell gives the same summary in any process; it is what each Dask task runs.
"""

from __future__ import annotations

import os
import threading
import time
import warnings

from verifier.errors import SpecError
from verifier.fuzz.families import limits_for
from verifier.fuzz.properties import Context, check_motion
from verifier.fuzz.runner import run_property
from verifier.model import Vehicle
from verifier.records import record
from verifier.sim.mate import MatePath, parse_mate
from verifier.sim.run import Controller, simulate_closed_loop
from verifier.sweep.grid import GridCell, SweepError, body_of, format_value

__all__ = ["CellResult", "ContractSummary", "Plan", "check_cell", "run_cell", "versions"]


@record
class Plan:
    """What every cell of one sweep shares: sent once to each worker."""

    vehicle: Vehicle
    body_text: str
    """The base ``.vehicle`` file's text; each cell replaces the lines of the keys it varies."""
    body_shown: str
    mates: tuple[tuple[str, MatePath], ...]
    """The spec's ``simulate`` motions: (the path as the spec writes it, the parsed script)."""
    examples: int
    """Fuzz examples per contract (0: no fuzzing, the simulated motions only)."""


@record
class ContractSummary:
    """One contract in one cell: counts of runs (simulated motions, fuzz examples) by outcome."""

    contract: str
    statistical: bool
    expected: bool
    """The spec declares the contract ``expect violated`` (the counts are raw: a failure is counted as one)."""
    sim_motions: int
    sim_exercised: int
    sim_held: int
    sim_failed: int
    sim_beyond_body: int
    fuzz_examples: int
    fuzz_exercised: int
    fuzz_held: int
    fuzz_failed: int
    """0 or 1: fuzzing stops counting at the first failure (then shrinks it)."""
    fuzz_beyond_body: int
    margin: float | None
    """The smallest guarantee margin over every exercised run (<= 0: broken); None when nothing exercised it."""

    @property
    def exercised(self) -> int:
        return self.sim_exercised + self.fuzz_exercised

    @property
    def failed(self) -> int:
        return self.sim_failed + self.fuzz_failed

    @property
    def verdict(self) -> str:
        """``failed`` (some run broke it; for a statistical guarantee ``counterexample``: a run that breaks it refutes
        nothing alone, ``bvverify check`` decides it on its sampled distribution), ``held`` (some run exercised it
        and none broke it) or ``not-exercised`` (no run met its assumptions, or every failure was beyond the body):
        never a pass."""
        if self.failed:
            return "counterexample" if self.statistical else "failed"
        return "held" if self.exercised else "not-exercised"


@record
class CellResult:
    cell: GridCell
    summaries: tuple[ContractSummary, ...]
    seconds: float
    """Wall-clock time of the cell (the journal keeps it; the table does not)."""
    worker: str
    """``host:pid`` of the process that computed it (the journal keeps it; the table does not)."""
    versions: str
    """What the figures depend on in the worker (:func:`versions`); the client refuses a result from other versions."""


def versions() -> str:
    """The bvverify and Hypothesis versions of this process: the same cell gives the same figures only with both the same."""
    import hypothesis

    from verifier.obligations.provenance import tool_version

    return f"bvverify {tool_version()}, hypothesis {hypothesis.__version__}"


_ONE_AT_A_TIME = threading.Lock()
"""Hypothesis and :func:`verifier.fuzz.runner.without_local_constants` patch process-wide state: cells of one
process (a Dask worker with several threads) run one after the other."""


def _minimum(values: list[float]) -> float | None:
    return min(values) if values else None


_STILL_MATE = "start 0 1 270\npause 1\n"
"""A one-tick probe: what the closed loop refuses of a body (e.g. wheel levels beyond what a circuit that reads
them covers) it refuses on the first tick."""


def check_cell(plan: Plan, cell: GridCell, controller: Controller) -> None:
    """:class:`SweepError` naming the cell if its body is invalid or the spec's closed loop refuses it (a
    one-tick run with ``controller``, the spec's); run on every cell before the sweep starts."""
    body = body_of(plan.body_text, plan.body_shown, cell)
    try:
        simulate_closed_loop(plan.vehicle, body, parse_mate(_STILL_MATE, "<probe>"), body.control_tick,
                             body.control_tick, controller=controller)
    except SpecError as error:
        where = ", ".join(f"{k} = {format_value(k, v)}" for k, v in cell.body)
        problems = "; ".join(d.message for d in error.diagnostics)
        raise SweepError(f"bvverify sweep: error: the spec cannot run on the body of cell {cell.index} ({where}): "
                         f"{problems}; narrow the --vary range") from None


def run_cell(plan: Plan, cell: GridCell) -> CellResult:
    """Simulate and fuzz ``cell`` (module docstring): one :class:`ContractSummary` per contract, in the spec's order."""
    with _ONE_AT_A_TIME, warnings.catch_warnings():
        # In a Dask worker its own threads draw from the global `random` while Hypothesis generates, which
        # Hypothesis reports as a strategy using `random`; no bvverify strategy does (they draw through Hypothesis).
        warnings.filterwarnings("ignore", message="Do not use the `random` module inside strategies")
        started = time.perf_counter()
        body = body_of(plan.body_text, plan.body_shown, cell)
        context = Context(plan.vehicle, body)
        limits = limits_for(body, cell.setting("mate_speed_factor"), cell.setting("max_turn_rate"),
                            cell.setting("max_segment_seconds"))
        summaries = []
        for contract in plan.vehicle.contracts:
            margins: list[float] = []
            exercised = held = failed = beyond = 0
            for index, (shown, mate_path) in enumerate(plan.mates):
                outcome = check_motion(contract.id, context, mate_path, key=f"{index}:{shown}")
                if outcome.exercised:
                    exercised += 1
                    failed += outcome.failed
                    held += not outcome.failed
                    if outcome.figure is not None:
                        margins.append(outcome.figure)
                elif outcome.details.get("beyond_body"):
                    beyond += 1
            fuzz = (run_property(contract.id, context, limits, plan.examples, int(cell.setting("seed")))
                    if plan.examples else None)
            if fuzz is not None and fuzz.failure is not None and fuzz.failure[1].figure is not None:
                margins.append(fuzz.failure[1].figure)
            elif fuzz is not None and fuzz.closest is not None:
                margins.append(fuzz.closest[0])
            summaries.append(ContractSummary(
                contract.id, contract.statistical is not None, contract.expectation is not None,
                len(plan.mates), exercised, held, failed, beyond,
                fuzz.examples if fuzz else 0, fuzz.exercised if fuzz else 0, fuzz.passed if fuzz else 0,
                1 if fuzz and fuzz.failure is not None else 0, fuzz.beyond_body if fuzz else 0, _minimum(margins)))
        return CellResult(cell, tuple(summaries), time.perf_counter() - started, f"{os.uname().nodename}:{os.getpid()}",
                          versions())
