"""The package's layering (README, *Architecture*): every import points to the same layer or below,
there is no import circle, and only the command-line wing prints or decides exit codes.

Imports are read from the source (``ast``), those inside functions included, so a lazy import cannot
hide an upward arrow.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "verifier"

# bottom to top; a module may import from its own layer or any layer below it
LAYERS: tuple[tuple[str, ...], ...] = (
    ("verifier", "verifier.records", "verifier.limits", "verifier.smc", "verifier.model", "verifier.text", "verifier.notation",
     "verifier.counterexamples"),
    ("verifier.errors",),
    ("verifier.files", "verifier.parser", "verifier.stimulus", "verifier.patterns", "verifier.logic", "verifier.semantics",
     "verifier.activity"),
    ("verifier.resolve", "verifier.loader", "verifier.results", "verifier.expectations", "verifier.explain",
     "verifier.enumerate", "verifier.smt.*"),
    ("verifier.checks", "verifier.context_checks", "verifier.bounds", "verifier.trace", "verifier.synth",
     "verifier.enumerate_checks", "verifier.engines",
     "verifier.confirm", "verifier.diagnose", "verifier.sim", "verifier.sim.vehicle", "verifier.sim.mate", "verifier.sim.perception",
     "verifier.sim.run"),
    ("verifier.sim.contracts", "verifier.sim.behaviour", "verifier.sim.output", "verifier.sim.traces", "verifier.sim.headon",
     "verifier.sim.planar", "verifier.sim.planar_paths"),
    ("verifier.check", "verifier.provenance", "verifier.proofs", "verifier.fuzz.*", "verifier.render_text", "verifier.report_json",
     "verifier.report.*", "verifier.scaffold", "verifier.reconstructions"),
    ("verifier.api", "verifier.sweep.*"),
    ("verifier.commands.*", "verifier.cli", "verifier.__main__"),
)
COMMAND_WING = ("verifier.commands", "verifier.cli", "verifier.__main__")


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def layer_of(module: str) -> int:
    for index, members in enumerate(LAYERS):
        for member in members:
            if module == member or (member.endswith(".*") and (module == member[:-2] or module.startswith(member[:-1]))):
                return index
    raise AssertionError(f"{module} is in no layer of tests/test_layering.py: place it")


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
    assert "verifier.model" in imports_of("verifier.semantics")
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
