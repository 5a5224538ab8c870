"""The sweep's table (CSV, one row per cell and contract) and its journal (what lets a killed sweep resume).

**The table** (schema in spec/README.md, *Sweeps*): the columns of :func:`columns`, rows sorted by cell
index and then the spec's contract order, every value text (a margin as Python's shortest round-trip
``repr``), no wall-clock figure: the same sweep gives the same bytes whatever ran it.

**The journal** ``OUT.journal`` beside the table: one JSON line per finished cell, appended and flushed as
the cell arrives (its inputs, its rows as the table writes them, the sweep's fingerprint, and the worker
and seconds the table leaves out).  A run reads the table it would replace and the journal, keeps every
cell whose inputs and fingerprint match a cell of the grid, and computes only the others; a last line
cut by a kill is ignored.  The table is written whole at the end (atomically), then the journal removed.
Only regular files are read back (a table that is a FIFO or a device is never read from, so nothing
blocks), and a table written through (:func:`verifier.lang.files.writes_through`: a FIFO, a device,
``/dev/stdout``) keeps no journal: there is nowhere beside it to put one that the user owns.

**The fingerprint** is the sha256 of what every cell's result depends on besides its own inputs: the
bvverify and Hypothesis versions, the spec and every file it reads (:func:`verifier.obligations.provenance.input_files`), the base body
file and the number of fuzz examples.  A changed spec or tool invalidates every cell, and never
silently mixes into the table.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import hashlib
import io
import json
import os
import stat
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TextIO

from verifier.lang.files import writes_through
from verifier.obligations.provenance import input_files, sha256_of, tool_version
from verifier.sweep.cell import CellResult, ContractSummary, Plan, versions
from verifier.sweep.grid import FUZZ_KEYS, Axis, GridCell
from verifier.text import file_kind, read_regular

__all__ = ["CONTRACT_COLUMNS", "Journal", "columns", "fingerprint_of", "journal_path", "CsvRow", "pending", "read_done", "rows_of",
           "table_text"]

CONTRACT_COLUMNS = ("contract", "statistical", "expected", "verdict", "exercised", "held", "failed", "beyond_body",
                    "margin", "sim_motions", "sim_exercised", "sim_held", "sim_failed", "fuzz_examples", "fuzz_exercised",
                    "fuzz_held", "fuzz_failed")
TAIL_COLUMNS = ("tool_version", "fingerprint")
CsvRow = dict[str, str]


def columns(axes: Sequence[Axis]) -> tuple[str, ...]:
    """``cell``, the varied body keys (axis order), the four fuzz settings, the contract's columns, the tool and fingerprint."""
    body = tuple(a.key for a in axes if a.key not in FUZZ_KEYS)
    return ("cell", *body, *FUZZ_KEYS, *CONTRACT_COLUMNS, *TAIL_COLUMNS)


def fingerprint_of(plan: Plan) -> str:
    """The sha256 (hex) of every input the cells share (module docstring)."""
    digest = hashlib.sha256()
    parts = [versions(), f"examples {plan.examples}", f"body {plan.body_shown}",
             hashlib.sha256(plan.body_text.encode("utf-8")).hexdigest()]
    parts += [f"{role} {path} {sha256_of(path)}" for path, role in input_files(plan.vehicle) if role != "body"]
    for part in parts:
        digest.update(part.encode("utf-8") + b"\n")
    return digest.hexdigest()


def _flag(value: bool) -> str:
    return "true" if value else "false"


def _summary_row(summary: ContractSummary) -> CsvRow:
    return {"contract": summary.contract, "statistical": _flag(summary.statistical), "expected": _flag(summary.expected),
            "verdict": summary.verdict, "exercised": str(summary.exercised),
            "held": str(summary.sim_held + summary.fuzz_held), "failed": str(summary.failed),
            "beyond_body": str(summary.sim_beyond_body + summary.fuzz_beyond_body),
            "margin": "" if summary.margin is None else repr(summary.margin),
            "sim_motions": str(summary.sim_motions), "sim_exercised": str(summary.sim_exercised),
            "sim_held": str(summary.sim_held), "sim_failed": str(summary.sim_failed),
            "fuzz_examples": str(summary.fuzz_examples), "fuzz_exercised": str(summary.fuzz_exercised),
            "fuzz_held": str(summary.fuzz_held), "fuzz_failed": str(summary.fuzz_failed)}


def rows_of(result: CellResult, fingerprint: str) -> list[CsvRow]:
    """The table's rows of one computed cell (without ``cell``: its index is the grid's, given at writing)."""
    inputs = result.cell.inputs()
    return [{**inputs, **_summary_row(s), "tool_version": tool_version(), "fingerprint": fingerprint}
            for s in result.summaries]


def _identity(inputs: dict[str, str], fingerprint: str) -> str:
    return json.dumps([fingerprint, sorted(inputs.items())])


def table_text(axes: Sequence[Axis], cells: Sequence[GridCell], done: dict[str, list[CsvRow]], fingerprint: str) -> str:
    """The CSV of every cell of ``cells`` (each must be in ``done``), sorted by cell index, then contract order."""
    names = columns(axes)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=names, lineterminator="\n", extrasaction="ignore")
    writer.writeheader()
    for cell in cells:
        for row in done[_identity(cell.inputs(), fingerprint)]:
            writer.writerow({**row, "cell": str(cell.index)})
    return buffer.getvalue()


def journal_path(table: Path) -> Path:
    return table.with_name(table.name + ".journal")


def _read_back(path: Path) -> str | None:
    """The text of the regular file ``path``; None if it is missing, cannot be read or is no regular
    file (a FIFO or a device is not opened for reading: that could block, or never end)."""
    try:  # a table or journal is read whole, as it was before; only a regular file is read at all
        return read_regular(path, os.stat(path).st_size).decode("utf-8")
    except (OSError, UnicodeDecodeError):
        return None


def _rows_from_table(path: Path, fingerprint: str) -> dict[str, list[CsvRow]]:
    """The cells of an earlier table at ``path`` with this fingerprint (nothing if it cannot be read)."""
    text = _read_back(path)
    if text is None:
        return {}
    found: dict[str, list[CsvRow]] = {}
    try:
        reader = csv.DictReader(io.StringIO(text))
        names = reader.fieldnames or []
        if "fingerprint" not in names or any(k not in names for k in FUZZ_KEYS):
            return {}
        inputs_keys = [n for n in names[1:names.index("contract")]]
        for row in reader:
            if row.get("fingerprint") != fingerprint:
                continue
            inputs = {k: row[k] for k in inputs_keys}
            found.setdefault(_identity(inputs, fingerprint), []).append({k: v for k, v in row.items() if k != "cell"})
    except csv.Error:
        return {}
    return found


def _rows_from_journal(path: Path, fingerprint: str) -> dict[str, list[CsvRow]]:
    found: dict[str, list[CsvRow]] = {}
    try:
        data = read_regular(path, os.stat(path).st_size)
    except OSError:
        return {}
    for line in data.decode("utf-8", errors="replace").split("\n"):
        try:
            entry = json.loads(line)
            if entry.get("fingerprint") != fingerprint:
                continue
            inputs, rows = entry["inputs"], entry["rows"]
            if isinstance(inputs, dict) and isinstance(rows, list) and all(isinstance(r, dict) for r in rows):
                found[_identity(inputs, fingerprint)] = rows
        except (ValueError, KeyError, TypeError, AttributeError):
            continue  # an empty line, or one cut by a kill
    return found


def read_done(table: Path, fingerprint: str) -> dict[str, list[CsvRow]]:
    """Every cell already computed for this fingerprint: the earlier table's, then the journal's."""
    return {**_rows_from_table(table, fingerprint), **_rows_from_journal(journal_path(table), fingerprint)}


def pending(cells: Iterable[GridCell], done: dict[str, list[CsvRow]], fingerprint: str) -> list[GridCell]:
    """The cells not yet in ``done``, in grid order."""
    return [c for c in cells if _identity(c.inputs(), fingerprint) not in done]


def _refuse_special(mode: int, path: Path) -> None:
    if not stat.S_ISREG(mode):
        raise OSError(errno.EINVAL, f"is {file_kind(mode)}, not a regular file", str(path))


class Journal:
    """Append one finished cell per line to ``OUT.journal`` (flushed and synced: a kill loses at most the
    line being written, which the next run ignores); none for a table written through (a FIFO, a device).
    A journal that exists and is not a regular file is an :class:`OSError` (a FIFO is not waited on)."""

    def __init__(self, table: Path, fingerprint: str):
        self.path = journal_path(table)
        self.fingerprint = fingerprint
        self._handle: TextIO | None = None
        if writes_through(table):
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with contextlib.suppress(FileNotFoundError):
            _refuse_special(os.stat(self.path).st_mode, self.path)
        fd = os.open(self.path, os.O_RDWR | os.O_APPEND | os.O_CREAT | os.O_NONBLOCK | os.O_NOCTTY, 0o666)
        try:
            _refuse_special(os.fstat(fd).st_mode, self.path)  # swapped since the stat
        except OSError:
            os.close(fd)
            raise
        os.set_blocking(fd, True)
        size = os.fstat(fd).st_size
        cut = size and os.pread(fd, 1, size - 1) != b"\n"
        self._handle = os.fdopen(fd, "a", encoding="utf-8")
        if cut:
            self._handle.write("\n")  # end a line cut by a kill before appending

    def add(self, result: CellResult, rows: list[CsvRow], done: dict[str, list[CsvRow]]) -> None:
        inputs = result.cell.inputs()
        entry = {"fingerprint": self.fingerprint, "inputs": inputs, "rows": rows, "worker": result.worker,
                 "seconds": round(result.seconds, 4)}
        if self._handle is not None:
            self._handle.write(json.dumps(entry, sort_keys=True) + "\n")
            self._handle.flush()
            os.fsync(self._handle.fileno())
        done[_identity(inputs, self.fingerprint)] = rows

    def close(self, remove: bool = False) -> None:
        if self._handle is None:
            return
        self._handle.close()
        if remove:
            self.path.unlink(missing_ok=True)
