"""Where a verdict comes from: tool and solver versions, and the sha256 of every input file.

Every output (text reports, ``check --json``, SARIF ``invocations``/``artifacts``, JUnit
properties) carries the same :class:`Provenance`.  It records no date, host or Python version,
so the same inputs with the same tools give byte-identical outputs; a changed input file or a
new tool version changes it, which is what a reviewer needs to see.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

from verifier import model as m
from verifier.results import InputFile, Provenance

__all__ = ["InputFile", "Provenance", "input_files", "provenance_of", "sha256_of", "tool_version", "z3_version"]


def tool_version() -> str:
    from verifier import __version__

    return __version__


def z3_version() -> str:
    """The installed z3-solver's version.  z3 is not imported here: when a check has loaded it, its own
    four-part version is the distribution's (z3-solver wheels are numbered by it); otherwise the
    package metadata is read (importing :mod:`importlib.metadata` costs about as much as a small check)."""
    loaded = sys.modules.get("z3")
    if loaded is not None and hasattr(loaded, "get_full_version"):
        return str(loaded.get_full_version())
    from importlib import metadata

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
        from verifier.lang.files import display_path
        from verifier.lang.loader import body_path

        # sim.behaviour.default_body_path's file, without importing the simulator (``check --only bound``)
        body = body_path(vehicle.name, Path(vehicle.models) if vehicle.models is not None else None)
        if body is not None:  # else no models/ directory: the behaviour obligations report that themselves
            files.append((display_path(body), "body"))
    seen: set[str] = set()
    unique = []
    for path, role in files:
        if path not in seen:
            seen.add(path)
            unique.append((path, role))
    return unique


def provenance_of(vehicle: m.Vehicle) -> Provenance:
    """The provenance of checking ``vehicle``: versions, and each input file hashed as loading read it
    (:attr:`~verifier.model.Vehicle.sources`), or, for a Vehicle built in code, as it is on disk now."""
    read = {source.path: source.sha256 for source in vehicle.sources}
    return Provenance(tool_version(), z3_version(),
                      tuple(InputFile(path, role, read[path] if path in read else sha256_of(path))
                            for path, role in input_files(vehicle)))
