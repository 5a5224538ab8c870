"""Assembling the report's files (pure: name -> text) and putting them on disk whole.

:func:`build_files` renders everything in memory; :func:`write_report` writes the files into a
temporary sibling of the target directory and swaps it in at the end
(:func:`verifier.lang.files.replaced_directory`): a failure or a kill at any moment leaves either the
complete old report or the complete new one.  Files of the previous report that the new one no
longer has (listed in the old ``report.json``) are not carried over; other files are.
"""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from verifier import model as m
from verifier.report import diagrams
from verifier.report.data import build_data, skipped
from verifier.report.given_figures import GivenFigure
from verifier.report.svg import raster_svg
from verifier.results import CheckReport

MAIN_FILES = ("index.html", "report.md", "report.json")


def slug(text: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in text)


def figure_markup(path: Path, prefix: str) -> str:
    """A figure file as inline HTML: SVG inlined (cleaned), raster images as data URIs.  The file is
    inlined as it is: a figure a user gives goes through :mod:`verifier.report.given_figures` first."""
    suffix = path.suffix.lower()
    return _markup(path.name, suffix, path.read_bytes(), prefix)


def _markup(name: str, suffix: str, content: bytes, prefix: str) -> str:
    if suffix == ".svg":
        return diagrams.clean_svg(content.decode("utf-8"), prefix)
    mime = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".gif": "image/gif"}.get(suffix)
    if mime is None:
        raise ValueError(f"{name}: unsupported figure type (use .svg, .png, .jpg or .gif)")
    data = base64.b64encode(content).decode("ascii")
    return f'<img src="data:{mime};base64,{data}" alt="{html.escape(name)}">'


def build_files(vehicle: m.Vehicle, report: CheckReport,
                figures: Sequence[str | Path | tuple[str | Path, str] | GivenFigure] | None = None,
                fuzz: dict[str, object] | None = None) -> tuple[dict[str, str | bytes], int]:
    """Every file of the report as name -> content, and the check's exit code.

    ``figures`` (the simulation-figure hook): image files copied into the report and shown in
    the "Simulation figures" section, in the order given; a ``(file, caption)`` pair gives the
    caption, otherwise it is the file's name; a :class:`GivenFigure` (a user's file, already read
    and made safe) is used as it was read.
    """
    from verifier.report.html import render_html
    from verifier.report.markdown import render_markdown
    from verifier.report.document import dumps, report_json

    data = build_data(vehicle, report, fuzz)
    inline: dict[str, str | None] = {}
    errors: dict[str, str] = {}
    files: dict[str, str | bytes] = {}
    svg_names: dict[str, str] = {}

    wanted = [("process", "process.svg", diagrams.process_dot(data["process"])),
              ("circuit", "circuit.svg", None if skipped(data, "circuit diagram") else diagrams.circuit_dot(vehicle)),
              ("trace", "trace.svg", None if skipped(data, "traceability graph") else diagrams.trace_dot(vehicle))]
    # dot lays the diagrams out in processes of their own: started together, taken in this order
    with ThreadPoolExecutor(max_workers=len(wanted)) as pool:
        laid_out = [(key, name, pool.submit(diagrams.render_svg, dot)) for key, name, dot in wanted if dot is not None]
        for key, name, future in laid_out:
            try:
                svg = diagrams.clean_svg(future.result(), slug(key))
            except diagrams.DiagramUnavailable as error:
                errors[key] = str(error)
                data["skipped"].append({"part": key, "reason": str(error)})
                continue
            inline[key] = svg
            files[name] = diagrams.standalone_svg(svg)
            svg_names[key] = name
    if not skipped(data, "spike rasters"):
        for sc in data["scenarios"]:
            key = f"raster:{sc['scenario']}"
            svg = raster_svg(sc, list(vehicle.circuit.outputs), vehicle.circuit.readout, slug("raster-" + sc["scenario"]))
            inline[key] = svg
            name = f"raster-{slug(sc['scenario'])}.svg"
            files[name] = diagrams.standalone_svg(svg)
            svg_names[key] = name

    html_figures: list[tuple[str, str]] = []
    md_figures: list[tuple[str, str]] = []
    for k, figure in enumerate(figures or (), start=1):
        if isinstance(figure, GivenFigure):
            shown, suffix, content, caption = figure.name, figure.suffix, figure.content, figure.name
        else:
            path, caption = (Path(figure[0]), figure[1]) if isinstance(figure, tuple) else (Path(figure), Path(figure).name)
            shown, suffix, content = path.name, path.suffix.lower(), path.read_bytes()
        name = f"figure-{k}{suffix}"
        html_figures.append((_markup(shown, suffix, content, f"figure-{k}"), caption))
        md_figures.append((name, caption))
        files[name] = content

    names = sorted(set(files) | set(MAIN_FILES))
    document: dict[str, object] = report_json(report)
    document["report"] = {**data, "files": names,
                          "figures": {"process": svg_names.get("process"), "circuit": svg_names.get("circuit"),
                                      "trace": svg_names.get("trace"),
                                      "rasters": {k.split(":", 1)[1]: v for k, v in svg_names.items() if k.startswith("raster:")},
                                      "simulation": [n for n, _ in md_figures]}}
    files["index.html"] = render_html(report, data, inline, errors, html_figures)
    files["report.md"] = render_markdown(report, data, svg_names, errors, md_figures)
    files["report.json"] = dumps(document)
    return dict(sorted(files.items())), report.exit_code


PREVIOUS_REPORT_BYTES = 50_000_000
"""An old ``report.json`` larger than this is not read back (its list of files is then unknown)."""


def _previous_files(target: Path) -> list[str]:
    """The files the previous report in ``target`` listed, from its ``report.json``; nothing when that
    is missing, not a regular file (a FIFO, a link to a device: never opened for reading in blocking
    mode), too large, not JSON, nested too deeply or not of the report's shape."""
    from verifier.text import read_regular

    try:
        data = read_regular(target / "report.json", PREVIOUS_REPORT_BYTES)
        if len(data) > PREVIOUS_REPORT_BYTES:
            return []
        old = json.loads(data.decode("utf-8"))
    except (OSError, ValueError, RecursionError):  # RecursionError: nested deeper than the parser goes
        return []
    report = old.get("report") if isinstance(old, dict) else None
    names = report.get("files") if isinstance(report, dict) else None
    if not isinstance(names, list):
        return []
    return [n for n in names if isinstance(n, str) and n and "/" not in n and "\\" not in n and not n.startswith(".")
            and "\0" not in n]


def write_report(files: dict[str, str | bytes], target: Path) -> list[Path]:
    """Write ``files`` as the report in ``target``, whole: a failure or a kill at any moment leaves
    the previous report (:func:`verifier.lang.files.replaced_directory`).  Other files in ``target``
    stay; files of the previous report that the new one no longer has go."""
    from verifier.lang.files import replaced_directory, write_atomically

    previous = set(_previous_files(target)) | set(MAIN_FILES)
    with replaced_directory(target, keep=lambda name: name not in previous and name not in files) as staging:
        for name, content in files.items():
            write_atomically(staging / name, content)  # text or bytes; keeps the umask's permissions
    return [target / name for name in files]
