"""The grid of a sweep: axes from ``--vary KEY=LO:HI:N`` (or ``KEY=V1,V2,...``), their cells, and the
body of each cell.

An axis is a body key of the ``.vehicle`` file (a number: :data:`BODY_KEYS`) or a fuzz setting
(:data:`FUZZ_KEYS`).  Values are written with 12 significant digits and read back, so ``0.1:0.3:3``
is exactly ``0.1, 0.2, 0.3`` and a value prints the same in every process.  The cells are the
product of the axes in the order they are given (the last axis varies fastest); a cell's identity is
its inputs (every axis value and every fuzz setting), not its index, so a grid that grows keeps the
cells it shares with the old one (:mod:`verifier.sweep.table`).

A cell's body is the base ``.vehicle`` text with each varied key's line replaced by ``key = value``,
parsed by :func:`verifier.sim.vehicle.parse_body` like any body file: the same validation, the same
limits.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Mapping, Sequence

from verifier.errors import BvverifyError, SpecError
from verifier.fuzz.families import DEFAULT_MAX_SEGMENT_SECONDS, DEFAULT_MAX_TURN_RATE, DEFAULT_SPEED_FACTOR
from verifier.records import record
from verifier.sim.vehicle import Body, parse_body
from verifier import limits

__all__ = ["BODY_KEYS", "FUZZ_KEYS", "MAX_CELLS", "Axis", "GridCell", "SweepError", "body_of", "cells_of",
           "check_fuzz_settings", "format_value", "parse_vary", "vary_help"]

BODY_KEYS = ("axle_length", "max_speed", "speed_step", "initial_left", "initial_right", "start_x", "start_y",
             "start_heading", "field_of_view", "max_forward", "max_backward", "control_tick", "min_range")
"""The numeric keys of a ``.vehicle`` file (verifier/sim/vehicle.py, KEYS and OPTIONAL_KEYS) a sweep can vary."""
FUZZ_KEYS: dict[str, float] = {"seed": 0, "mate_speed_factor": DEFAULT_SPEED_FACTOR,
                               "max_turn_rate": DEFAULT_MAX_TURN_RATE, "max_segment_seconds": DEFAULT_MAX_SEGMENT_SECONDS}
"""The fuzz settings a sweep can vary, with their defaults (``bvverify fuzz --seed``, ``--mate-speed-factor``,
``--max-turn-rate``, ``--max-segment-seconds``); every cell records all four."""
MAX_CELLS = 1_000_000
MAX_AXIS_VALUES = 10_000


class SweepError(BvverifyError, ValueError):
    """A sweep that cannot run as given (a bad ``--vary``, an invalid body in some cell); the message says
    what to change."""


@record
class Axis:
    key: str
    values: tuple[float, ...]

    @property
    def texts(self) -> tuple[str, ...]:
        return tuple(format_value(self.key, v) for v in self.values)


@record
class GridCell:
    """One point of the grid: ``index`` in the grid's order, and every input that decides its result."""

    index: int
    body: tuple[tuple[str, float], ...]
    """The varied body keys with their values, in axis order."""
    fuzz: tuple[tuple[str, float], ...]
    """Every key of :data:`FUZZ_KEYS` with its value in this cell."""

    def inputs(self) -> dict[str, str]:
        """The cell's inputs as the table writes them (its identity for resuming)."""
        return {key: format_value(key, value) for key, value in (*self.body, *self.fuzz)}

    def setting(self, key: str) -> float:
        return dict(self.fuzz)[key]


def format_value(key: str, value: float) -> str:
    """``value`` as the table writes it: an integer seed as an integer, a number with 12 significant digits."""
    if key == "seed":
        return str(int(value))
    text = f"{value:.12g}"
    return "0" if text == "-0" else text


def vary_help() -> str:
    return f"body keys: {', '.join(BODY_KEYS)}; fuzz settings: {', '.join(FUZZ_KEYS)}"


def _number(key: str, text: str, flag: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise SweepError(f"{flag}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise SweepError(f"{flag}: {text!r} is not a finite number")
    if key == "seed" and (value != int(value) or value < 0):
        raise SweepError(f"{flag}: a seed is an integer >= 0, got {text!r}")
    return value


def parse_vary(text: str) -> Axis:
    """One ``--vary`` argument: ``KEY=LO:HI:N`` (``N`` evenly spaced values from ``LO`` to ``HI``, both included)
    or ``KEY=V1,V2,...`` (these values), or :class:`SweepError` saying what is wrong."""
    flag = f"--vary {text!r}"
    key, equals, spec = text.partition("=")
    key = key.strip()
    if not equals or not key or not spec.strip():
        raise SweepError(f"{flag}: expected KEY=LO:HI:N or KEY=V1,V2,... (e.g. speed_step=0.05:0.1:3)")
    if key not in BODY_KEYS and key not in FUZZ_KEYS:
        raise SweepError(f"{flag}: unknown key {key!r}; {vary_help()}")
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise SweepError(f"{flag}: expected LO:HI:N, three fields, got {len(parts)}")
        low, high = _number(key, parts[0].strip(), flag), _number(key, parts[1].strip(), flag)
        if not re.fullmatch(r"\s*\d+\s*", parts[2]) or int(parts[2]) < 1:
            raise SweepError(f"{flag}: N must be a whole number >= 1, got {parts[2].strip()!r}")
        count = int(parts[2])
        if count > MAX_AXIS_VALUES:
            raise SweepError(f"{flag}: at most {MAX_AXIS_VALUES} values per axis, got {count}")
        if count == 1 and low != high:
            raise SweepError(f"{flag}: N = 1 needs LO == HI (or give one value: {key}={parts[0].strip()})")
        values = [low + (high - low) * k / (count - 1) if count > 1 else low for k in range(count)]
        if key == "seed" and any(abs(v - round(v)) > 1e-9 for v in values):
            raise SweepError(f"{flag}: the seeds {low:g}..{high:g} in {count} steps are not whole numbers")
    else:
        values = [_number(key, part.strip(), flag) for part in spec.split(",")]
    rounded = tuple(float(format_value(key, round(v) if key == "seed" else v)) for v in values)
    if len(set(rounded)) != len(rounded):
        raise SweepError(f"{flag}: the values repeat ({', '.join(format_value(key, v) for v in rounded)})")
    return Axis(key, rounded)


def cells_of(axes: Sequence[Axis], fixed: Mapping[str, float] | None = None) -> tuple[GridCell, ...]:
    """Every cell of the grid, in its order (the product of the axes, the last fastest); ``fixed`` gives
    the fuzz settings no axis varies (default :data:`FUZZ_KEYS`)."""
    keys = [a.key for a in axes]
    repeated = sorted({k for k in keys if keys.count(k) > 1})
    if repeated:
        raise SweepError(f"--vary: {', '.join(repeated)} is varied more than once; give one --vary per key")
    total = math.prod(len(a.values) for a in axes)
    if total > MAX_CELLS:
        raise SweepError(f"--vary: {total} cells is more than the limit of {MAX_CELLS}")
    settings = {**FUZZ_KEYS, **(fixed or {})}
    result = []
    for index, values in enumerate(itertools.product(*(a.values for a in axes))):
        chosen = dict(zip(keys, values))
        body = tuple((k, v) for k, v in chosen.items() if k in BODY_KEYS)
        fuzz = tuple((k, chosen.get(k, settings[k])) for k in FUZZ_KEYS)
        result.append(GridCell(index, body, fuzz))
    return tuple(result)


_LINE_KEY = re.compile(r"\s*([A-Za-z_][A-Za-z0-9_]*)\s*=")


def body_of(base_text: str, shown: str, cell: GridCell) -> Body:
    """The body of ``cell``: the base file's text (shown as ``shown``) with each varied key's line replaced by
    ``key = value``, parsed and validated like a body file, or :class:`SweepError` naming the cell."""
    varied = dict(cell.body)
    lines = [line for line in base_text.split("\n")
             if not ((m := _LINE_KEY.match(line)) and m.group(1) in varied)]
    lines += [f"{key} = {format_value(key, value)}" for key, value in cell.body]
    try:
        return parse_body("\n".join(lines) + "\n", shown)
    except SpecError as error:
        where = ", ".join(f"{k} = {format_value(k, v)}" for k, v in cell.body)
        problems = "; ".join(d.message for d in error.diagnostics)
        raise SweepError(f"bvverify sweep: error: the body of cell {cell.index} ({where}) is not valid: {problems}; "
                         f"narrow the --vary range") from None


def check_fuzz_settings(cell: GridCell) -> None:
    """The fuzz settings of ``cell`` within what ``bvverify fuzz`` accepts, else :class:`SweepError`."""
    for key, value in cell.fuzz:
        if key != "seed" and not value > 0:
            raise SweepError(f"bvverify sweep: error: {key} must be a positive number, got {format_value(key, value)}")
    if cell.setting("max_segment_seconds") < 0.5:
        raise SweepError("bvverify sweep: error: max_segment_seconds must be at least 0.5")
    if cell.setting("seed") > 2 ** 32:
        raise SweepError("bvverify sweep: error: a seed must be at most 2^32")
    if cell.setting("max_turn_rate") > limits.ANGLE_DEG:
        raise SweepError(f"bvverify sweep: error: max_turn_rate must be at most {limits.ANGLE_DEG:g} deg/s")
