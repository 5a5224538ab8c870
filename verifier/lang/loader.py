"""Reading a spec and its imports from disk, inside the allowed tree only."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from verifier import limits
from verifier.lang import parser as p
from verifier.errors import Diagnostic, SpecError
from verifier.lang.files import display_path, read_input, read_source
from verifier.model import Source, Span, Vehicle
from verifier.lang.resolve import resolve

MAX_IMPORTS = limits.IMPORTED_FILES


Models = str | Path | None
"""The ``--models DIR`` of a command (or ``models=`` of :mod:`verifier.api`): None for the search rule."""


def models_root(spec_path: Path, models: Models = None) -> Path | None:
    """The ``models/`` directory a spec's ``models/...`` paths resolve against.

    The search rule: ``models`` (``--models DIR``) if given; otherwise the nearest ancestor of the
    spec's directory (itself included) that has a ``models/`` subdirectory.  A spec outside a project
    therefore needs either a ``models/`` beside it or above it (``bvverify init`` writes one) or
    ``--models DIR``.  The loaded :class:`~verifier.model.Vehicle` carries the answer (``models``).
    """
    if models is not None:
        return Path(models).resolve()
    for directory in [spec_path.parent, *spec_path.parent.parents]:
        candidate = directory / "models"
        if candidate.is_dir():
            return candidate.resolve()
    return None


def path_problem(text: str) -> str | None:
    """Why ``text`` (an ``import``, ``simulate`` or synth ``output`` path) cannot name a file, or None."""
    if not text:
        return "the path is empty"
    if len(text) > limits.PATH_CHARS:
        return f"the path has {len(text)} characters; the limit is {limits.PATH_CHARS}"
    bad = next((ch for ch in text if ord(ch) < 32 or ord(ch) == 127), None)
    if bad is not None:
        return f"the path contains the control character {bad!r}"
    for part in text.split("/"):
        if len(part.encode("utf-8", errors="replace")) > limits.PATH_COMPONENT_BYTES:
            return f"a name in the path is longer than {limits.PATH_COMPONENT_BYTES} bytes"
    return None


def _resolved_file(target: Path) -> tuple[Path, bool]:
    """``target`` resolved, and whether it is a file (a FIFO or device counts: reading it says what is
    wrong, at the import); a path the system refuses counts as missing."""
    try:
        resolved = target.resolve()
        return resolved, resolved.exists() and not resolved.is_dir()
    except (OSError, ValueError, RuntimeError):
        return target, False


def load_files(spec_path: str | Path, skip: frozenset[Path] = frozenset(), models: Models = None) -> list[p.ParsedFile]:
    """Parse the spec and, transitively, every file it imports (each once), spec first.

    Imports resolve relative to the importing file, or against the project's
    ``models/`` directory when they start with ``models/``; either way the file
    must lie inside the spec's own directory tree or inside ``models/``.
    Files in ``skip`` (resolved paths) are not read.
    """
    return _read_files(spec_path, skip, models)[0]


def _read_files(spec_path: str | Path, skip: frozenset[Path], models: Models) -> tuple[list[p.ParsedFile], list[Source]]:
    """:func:`load_files`, with each file as read (its hash for provenance)."""
    path = Path(spec_path)
    shown = display_path(path)
    read = [read_input(path, shown)]
    main = p.parse_text(read[0].text, shown)
    tokens = p.count_tokens(main.text)  # at most one a byte: within TOTAL_TOKENS (SOURCE_BYTES <= TOTAL_TOKENS)
    roots = [path.resolve().parent]
    root = models_root(path.resolve(), models)
    if root is not None:
        roots.append(root)
    files = [main]
    seen = {path.resolve()}
    diagnostics: list[Diagnostic] = []
    sources = {main.file: main.text}
    queue: list[tuple[p.ParsedFile, Path]] = [(main, path.resolve())]
    while queue:
        parsed, file_path = queue.pop(0)
        for decl in parsed.declarations:
            if not isinstance(decl, p.ImportDecl):
                continue
            problem = path_problem(decl.path)
            if problem is not None:
                diagnostics.append(Diagnostic(decl.span, f"import: {problem}"))
                continue
            resolved, is_file = _resolved_file(_import_target(decl.path, file_path, root))
            if not any(resolved.is_relative_to(root) for root in roots):
                allowed = " or ".join(display_path(r) + "/" for r in roots)
                diagnostics.append(Diagnostic(decl.span, f"import {decl.path!r} lies outside the allowed tree",
                                              (f"imports must stay inside {allowed}",)))
                continue
            if resolved in skip:
                continue
            if resolved in seen:
                continue
            if not is_file:
                diagnostics.append(Diagnostic(decl.span, f"import {decl.path!r}: no such file",
                                              (f"looked for {display_path(resolved)}", *_models_hint(decl.path, root))))
                continue
            if len(files) >= MAX_IMPORTS:
                diagnostics.append(Diagnostic(decl.span, f"more than {MAX_IMPORTS} imported files"))
                continue
            total = sum(len(text.encode("utf-8", errors="replace")) for text in sources.values())
            try:
                size = resolved.stat().st_size
            except OSError:
                size = 0  # reading it reports what is wrong, at this import
            if total + size > limits.TOTAL_SOURCE_BYTES:
                diagnostics.append(Diagnostic(decl.span, f"import {decl.path!r}: the spec and its imports would exceed "
                                              f"{limits.TOTAL_SOURCE_BYTES:,} bytes together"))
                continue
            seen.add(resolved)
            child_shown = display_path(resolved)
            try:
                read.append(read_input(resolved, child_shown, role="import"))
                more = p.count_tokens(read[-1].text)
                if tokens + more > limits.TOTAL_TOKENS:  # before its parse, whose time the tokens bound
                    read.pop()
                    diagnostics.append(Diagnostic(decl.span, f"import {decl.path!r}: the spec and its imports would "
                                                  f"have more than {limits.TOTAL_TOKENS:,} tokens together"))
                    continue
                tokens += more
                child = p.parse_text(read[-1].text, child_shown)
            except SpecError as error:
                # a file that cannot be read at all is located at the import that names it
                diagnostics.extend(dataclasses.replace(d, span=decl.span) if d.span is None else d
                                   for d in error.diagnostics)
                sources.update(error.sources)
                continue
            sources[child.file] = child.text
            if not child.declarations:
                # what the spec then lacks (thresholds, a stimulus model, ...) would be reported at the spec's
                # lines, which are right: the file that is wrong is this one
                diagnostics.append(Diagnostic(Span(child.file, 1, 1), "this file declares nothing",
                                              (f"it is imported at {decl.span}; give it its declarations, "
                                               "or drop the import",)))
                continue
            files.append(child)
            queue.append((child, resolved))
    if diagnostics:
        raise SpecError(diagnostics, sources)
    return files, read


def _models_hint(text: str, models: Path | None) -> tuple[str, ...]:
    """A note for a missing ``models/...`` file: where models/ was taken from, and how to choose another."""
    if not text.startswith("models/"):
        return ()
    if models is None:
        return ("no models/ directory in the spec's directory or above it; pass --models DIR",)
    return (f"models/ is {display_path(models)}; pass --models DIR to use another",)


def _import_target(text: str, importer: Path, models: Path | None) -> Path:
    if text.startswith("models/") and models is not None:
        return models / text[len("models/"):]  # the models directory need not be called models
    return importer.parent / text


def load_spec(spec_path: str | Path, skip: frozenset[Path] = frozenset(), models: Models = None) -> Vehicle:
    """Load, resolve and validate a spec: the typed model, or :class:`SpecError`."""
    files, read = _read_files(spec_path, skip, models)
    vehicle = resolve(files, simulations=_simulation_files(Path(spec_path), files[0], models))
    return _loaded(vehicle, Path(spec_path), models, read)


def _loaded(vehicle: Vehicle, spec_path: Path, models: Models, read: list[Source]) -> Vehicle:
    """``vehicle`` with what loading found: its models/ root and every input file as read (spec and imports
    in ``read``; the mate motions and the body are read here), so that checking reads no file."""
    root = models_root(spec_path.resolve(), models)
    sources = {source.path: source for source in read}
    for mate, _ in vehicle.simulations:
        if mate not in sources:
            sources[mate] = read_input(Path(mate), mate, kind="a body or mate file", limit=limits.SIM_FILE_BYTES,
                                       role="mate")
    body = body_path(vehicle.name, root) if vehicle.simulations or vehicle.contracts else None
    if body is not None and display_path(body) not in sources:
        try:
            sources[display_path(body)] = read_input(body, display_path(body), kind="a body or mate file",
                                                     limit=limits.SIM_FILE_BYTES, role="body")
        except SpecError:
            pass  # what is wrong with it is said where the body is needed, as when it is given another way
    return dataclasses.replace(vehicle, models=str(root) if root is not None else None, sources=tuple(sources.values()))


def body_path(name: str, models: Path | None) -> Path | None:
    """The body file of a vehicle called ``name`` in the ``models`` directory: ``vehicles/<name>.vehicle``
    (name lower-cased) if there is one, else ``vehicles/opportunist.vehicle``; None without a models/."""
    if models is None:
        return None
    own = models / "vehicles" / f"{name.lower()}.vehicle"
    try:
        found = own.is_file()
    except OSError:  # e.g. a vehicle name longer than a file name may be: no such body file
        found = False
    return own if found else models / "vehicles" / "opportunist.vehicle"


def _simulation_files(spec_path: Path, main: p.ParsedFile, models_option: Models) -> tuple[tuple[str, Span | None], ...]:
    """The mate-motion files of the spec's ``simulate`` lines, under the same rules as imports."""
    resolved_spec = spec_path.resolve()
    models = models_root(resolved_spec, models_option)
    roots = [resolved_spec.parent, *([models] if models is not None else [])]
    found: list[tuple[str, Span | None]] = []
    diagnostics: list[Diagnostic] = []
    for decl in main.declarations:
        if not isinstance(decl, p.BehaviourDecl):
            continue
        for sim in decl.simulations:
            problem = path_problem(sim.path)
            if problem is not None:
                diagnostics.append(Diagnostic(sim.span, f"simulate: {problem}"))
                continue
            target, is_file = _resolved_file(_import_target(sim.path, resolved_spec, models))
            if not any(target.is_relative_to(root) for root in roots):
                diagnostics.append(Diagnostic(sim.span, f"simulate {sim.path!r} lies outside the allowed tree",
                                              ("mate files must stay inside the spec's directory or models/",)))
            elif not is_file:
                diagnostics.append(Diagnostic(sim.span, f"simulate {sim.path!r}: no such file",
                                              (f"looked for {display_path(target)}",)))
            else:
                found.append((display_path(target), sim.span))
    if diagnostics:
        raise SpecError(diagnostics, {main.file: main.text})
    return tuple(found)


def synthesis_output_path(spec_path: str | Path, models_option: Models = None) -> Path | None:
    """Where the spec's ``synth`` block writes its circuit (resolved), if it names a file."""
    path = Path(spec_path)
    main = p.parse_text(read_source(path, display_path(path)), display_path(path))
    models = models_root(path.resolve(), models_option)
    for decl in main.declarations:
        if isinstance(decl, p.SynthDecl) and decl.outputs:
            text, span = decl.outputs[0]
            problem = path_problem(text)
            if problem is not None:
                raise SpecError([Diagnostic(span, f"synth output: {problem}")], {main.file: main.text})
            target, _ = _resolved_file(_import_target(text, path.resolve(), models))
            roots = [path.resolve().parent, *([models] if models is not None else [])]
            if not any(target.is_relative_to(root) for root in roots):
                allowed = " or ".join(display_path(r) + "/" for r in roots)
                raise SpecError([Diagnostic(span, f"synth output {text!r} lies outside the allowed tree",
                                            (f"the circuit file must be written inside {allowed}",))],
                              {main.file: main.text})
            return target
    return None


def load_for_synthesis(spec_path: str | Path, simulations: bool = False, models: Models = None) -> Vehicle:
    """Load the spec without the circuit file its synth block writes, thresholds not required; its
    ``simulate`` lines only with ``simulations`` (synthesis does not read them; ``synth --alternatives``
    checks the closed-loop claims on every reconstruction)."""
    output = synthesis_output_path(spec_path, models)
    skip = frozenset({output}) if output is not None else frozenset()
    files, read = _read_files(spec_path, skip, models)
    found = _simulation_files(Path(spec_path), files[0], models) if simulations else ()
    return _loaded(resolve(files, require_thresholds=False, simulations=found), Path(spec_path), models, read)
