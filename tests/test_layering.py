"""The package's layering (README, *Architecture*): every import points to the same layer or below,
there is no import circle, and only the command-line wing prints or decides exit codes.

Imports are read from the source (``ast``), those inside functions included, so a lazy import cannot
hide an upward arrow.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from verifier import LAYERS

PACKAGE = Path(__file__).resolve().parent.parent / "verifier"

# bottom to top (verifier/__init__.py): a module may import from its own layer or any layer below it
TOP_LEVEL_LAYER = {"verifier.api": "api", "verifier.cli": "commands", "verifier.__main__": "commands"}
COMMAND_WING = ("verifier.commands", "verifier.cli", "verifier.__main__")
VOCABULARY_FILES = 12  # issue 25: at most this many .py files at the top of verifier/, __init__ included


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def layer_name(module: str) -> str:
    """The layer a module is in, read from the tree: its folder under verifier/, or for a top-level
    module ``vocabulary`` (``api`` and the command line apart)."""
    parts = module.split(".")
    if len(parts) == 1 or (len(parts) == 2 and not (PACKAGE / parts[1]).is_dir()):
        return TOP_LEVEL_LAYER.get(module, "vocabulary")
    return parts[1]


def layer_of(module: str) -> int:
    name = layer_name(module)
    assert name in LAYERS, f"{module} is in folder {name!r}, which verifier.LAYERS does not place"
    return LAYERS.index(name)


def imports_of(module: str) -> set[str]:
    """The verifier modules ``module`` imports (a ``from pkg import name`` of a submodule counts as that submodule)."""
    tree = ast.parse(MODULES[module].read_text("utf-8"))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0 and node.module.startswith("verifier"):
            for alias in node.names:
                child = f"{node.module}.{alias.name}"
                found.add(child if child in MODULES else node.module)
        elif isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names if alias.name.startswith("verifier"))
    return {name for name in found if name in MODULES and name != module}


def test_every_module_has_a_layer() -> None:
    for module in MODULES:
        layer_of(module)


def test_every_layer_is_a_folder_and_every_folder_a_layer() -> None:
    folders = {path.name for path in PACKAGE.iterdir() if (path / "__init__.py").is_file()}
    assert folders == set(LAYERS) - {"vocabulary", "api"}


def test_the_top_of_the_package_is_the_vocabulary() -> None:
    top = sorted(path.name for path in PACKAGE.glob("*.py"))
    assert len(top) <= VOCABULARY_FILES, f"{len(top)} modules at the top of verifier/: {top}"


def test_no_public_name_is_defined_in_two_modules() -> None:
    defined: dict[str, set[str]] = {}
    for module, path in MODULES.items():
        for node in ast.parse(path.read_text("utf-8")).body:
            names: list[str] = []
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                names = [node.name]
            elif isinstance(node, ast.Assign):
                names = [t.id for t in node.targets if isinstance(t, ast.Name)]
            elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                names = [node.target.id]
            for name in names:
                if not name.startswith("_"):
                    defined.setdefault(name, set()).add(module)  # a typing overload defines a name once per signature
    twice = {name: sorted(modules) for name, modules in defined.items() if len(modules) > 1}
    assert not twice, f"public names defined in two modules: {twice}"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_point_down_or_sideways(module: str) -> None:
    upward = sorted(target for target in imports_of(module) if layer_of(target) > layer_of(module))
    assert not upward, f"{module} (layer {layer_of(module)}) imports upward: {upward}"


def test_no_import_circle() -> None:
    graph = {module: imports_of(module) for module in MODULES}
    state: dict[str, int] = {}  # 1 on the stack, 2 done

    def visit(module: str, path: list[str]) -> None:
        state[module] = 1
        for target in sorted(graph[module]):
            if state.get(target) == 1:
                raise AssertionError("import circle: " + " -> ".join([*path[path.index(target):], target]))
            if target not in state:
                visit(target, [*path, target])
        state[module] = 2

    for module in sorted(graph):
        if module not in state:
            visit(module, [module])


def _prints_or_exits(module: str) -> list[str]:
    tree = ast.parse(MODULES[module].read_text("utf-8"))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "print":
            found.append(f"print() at line {node.lineno}")
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "sys" \
                and node.attr in ("exit", "stdout", "stderr"):
            found.append(f"sys.{node.attr} at line {node.lineno}")
    return found


@pytest.mark.parametrize("module", sorted(m for m in MODULES if not m.startswith(COMMAND_WING)))
def test_only_the_command_wing_prints_or_exits(module: str) -> None:
    assert not _prints_or_exits(module), f"{module}: {_prints_or_exits(module)}"


def test_the_checks_would_catch_a_violation(tmp_path: Path) -> None:
    # the judge can fail: an upward import and a print in a low module are seen
    assert layer_of("verifier.model") < layer_of("verifier.commands.check")
    assert layer_name("verifier.lang.loader") == "lang" and layer_name("verifier.results") == "vocabulary"
    assert "verifier.model" in imports_of("verifier.concrete.semantics")
    fake = "import sys\nfrom verifier.commands.common import UsageError\nprint('x')\nsys.exit(1)\n"
    tree = ast.parse(fake)
    assert any(isinstance(n, ast.ImportFrom) and n.module == "verifier.commands.common" for n in ast.walk(tree))
    MODULES["verifier.fake_low"] = tmp_path / "fake.py"
    (tmp_path / "fake.py").write_text(fake, "utf-8")
    try:
        assert _prints_or_exits("verifier.fake_low") == ["print() at line 3", "sys.exit at line 4"]
        assert imports_of("verifier.fake_low") == {"verifier.commands.common"}
    finally:
        del MODULES["verifier.fake_low"]


def _calls_and_fstrings(module: str) -> tuple[list[ast.Call], list[ast.JoinedStr]]:
    tree = ast.parse(MODULES[module].read_text("utf-8"))
    return ([n for n in ast.walk(tree) if isinstance(n, ast.Call)], [n for n in ast.walk(tree) if isinstance(n, ast.JoinedStr)])


def test_obligations_are_built_by_keyword_and_their_ids_made_in_one_function() -> None:
    from verifier.results import Kind

    prefixes = tuple(f"{kind.value}/" for kind in Kind)
    found = []
    for module in MODULES:
        calls, fstrings = _calls_and_fstrings(module)
        found += [f"{module}:{c.lineno}: positional Obligation(...)" for c in calls
                  if isinstance(c.func, ast.Name) and c.func.id == "Obligation" and c.args]
        found += [f"{module}:{c.lineno}: a kind as a string, {c.args[0].value!r}" for c in calls  # type: ignore[attr-defined]
                  if isinstance(c.func, ast.Name) and c.func.id == "want" and c.args and isinstance(c.args[0], ast.Constant)]
        if module != "verifier.results":  # obligation_id and table_row_id
            found += [f"{module}:{s.lineno}: an obligation id made by hand" for s in fstrings
                      if s.values and isinstance(s.values[0], ast.Constant) and str(s.values[0].value).startswith(prefixes)]
    assert not found, "\n".join(found)
