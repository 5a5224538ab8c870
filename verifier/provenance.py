"""Where a verdict comes from: tool and solver versions, and the sha256 of every input file.

Every output (text reports, ``check --json``, SARIF ``invocations``/``artifacts``, JUnit
properties) carries the same :class:`Provenance`.  It records no date, host or Python version,
so the same inputs with the same tools give byte-identical outputs; a changed input file or a
new tool version changes it, which is what a reviewer needs to see.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from verifier import model as m


@dataclass(frozen=True, slots=True)
class InputFile:
    """One file a verdict depends on: ``role`` is ``spec``, ``import`` (a model the spec imports),
    ``mate`` (a mate motion of a ``simulate`` line) or ``body`` (the simulated vehicle body)."""

    path: str
    role: str
    sha256: str


@dataclass(frozen=True, slots=True)
class Provenance:
    """The tool's version, the z3 version it links, and every input file with its hash (spec first)."""

    tool_version: str
    z3_version: str
    files: tuple[InputFile, ...]

    @property
    def spec(self) -> InputFile:
        return self.files[0]

    def to_json(self) -> dict[str, Any]:
        """The ``provenance`` object of ``check --json`` and ``report.json``."""
        return {"tool": "bvverify", "version": self.tool_version, "z3": self.z3_version,
                "spec": {"path": self.spec.path, "sha256": self.spec.sha256},
                "models": [{"path": f.path, "role": f.role, "sha256": f.sha256} for f in self.files[1:]]}


def tool_version() -> str:
    from verifier import __version__

    return __version__


def z3_version() -> str:
    """The installed z3-solver's version, read from package metadata (z3 itself is not imported here)."""
    try:
        return metadata.version("z3-solver")
    except metadata.PackageNotFoundError:
        return "not installed"


def sha256_of(path: str | Path) -> str:
    """The file's sha256 in hex, or ``unreadable`` (a file gone since loading is not an error here)."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return "unreadable"


def input_files(vehicle: m.Vehicle) -> list[tuple[str, str]]:
    """``(path as shown, role)`` of every file the vehicle's verdicts depend on, spec first, each once."""
    files = [(vehicle.file, "spec"), *((path, "import") for path in vehicle.imports),
             *((path, "mate") for path, _ in vehicle.simulations)]
    if vehicle.simulations:
        from verifier.errors import SpecError
        from verifier.loader import display_path
        from verifier.sim.behaviour import default_body_path

        try:
            files.append((display_path(default_body_path(vehicle)), "body"))
        except SpecError:  # no models/ directory: the behaviour obligations report that themselves
            pass
    seen: set[str] = set()
    unique = []
    for path, role in files:
        if path not in seen:
            seen.add(path)
            unique.append((path, role))
    return unique


def provenance_of(vehicle: m.Vehicle) -> Provenance:
    """The provenance of checking ``vehicle`` now: versions, and each input file hashed as it is on disk."""
    return Provenance(tool_version(), z3_version(),
                      tuple(InputFile(path, role, sha256_of(path)) for path, role in input_files(vehicle)))
