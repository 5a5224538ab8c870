"""Where the cells of a sweep run: in this process (serially), on a Dask ``LocalCluster`` started for the
sweep, or on an existing Dask cluster (a scheduler address).

Each cell is one Dask task, :func:`verifier.sweep.cell.run_cell` of the shared :class:`Plan` (scattered
to every worker once) and the cell; results come back in completion order, and the table is sorted
afterwards, so neither the number of workers nor the order of completion changes it.  Dask is imported
here only, when a sweep runs on it (``pip install 'dask[distributed]'``).

Workers of an existing cluster need bvverify installed, in the same version with the same Hypothesis (each
result says which it was computed with, and the command refuses another: the same cell could give other
figures); they need no access to the spec's files, which travel in the plan.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Generator, Sequence

from verifier.sweep.cell import CellResult, Plan, run_cell
from verifier.sweep.grid import GridCell, SweepError

__all__ = ["DASK_HINT", "cores", "run_on_dask", "run_serially"]

DASK_HINT = "bvverify sweep needs Dask for --workers N >= 1 or --scheduler: pip install 'dask[distributed]' (or --workers 0)"


def cores() -> int:
    """The CPUs this process may use (the default number of local workers)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def run_serially(plan: Plan, cells: Sequence[GridCell]) -> Generator[CellResult, None, None]:
    """Each cell in this process, in grid order (``--workers 0``: no Dask, for debugging)."""
    for cell in cells:
        yield run_cell(plan, cell)


def run_on_dask(plan: Plan, cells: Sequence[GridCell], workers: int | None = None,
                scheduler: str | None = None) -> Generator[CellResult, None, None]:
    """Each cell as a Dask task, results in completion order: on the cluster at ``scheduler``, else on a
    ``LocalCluster`` of ``workers`` single-threaded worker processes (default: :func:`cores`)."""
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise SweepError(f"bvverify sweep: error: {DASK_HINT}") from None
    if not cells:
        return
    cluster = None
    try:
        if scheduler is not None:
            try:
                client = Client(scheduler, timeout="20s")
            except (OSError, TimeoutError, ValueError) as error:
                raise SweepError(f"bvverify sweep: error: cannot reach the Dask scheduler at {scheduler}: {error}") from None
        else:
            cluster = LocalCluster(n_workers=workers or cores(), threads_per_worker=1, processes=True,
                                   dashboard_address="127.0.0.1:0", silence_logs=logging.CRITICAL)
            client = Client(cluster)
        with client:
            shared = client.scatter(plan, broadcast=True, hash=False)
            futures = [client.submit(run_cell, shared, cell, pure=False) for cell in cells]
            try:
                for future in as_completed(futures):
                    result: CellResult = future.result()
                    yield result
            finally:
                client.cancel(futures)
    finally:
        if cluster is not None:
            cluster.close()
