"""benchmarks/generate.py: the synthetic vehicles of the benchmarks are specs that `check` accepts."""

from __future__ import annotations

import importlib.util
import io
import sys
from pathlib import Path
from types import ModuleType

import pytest

from verifier.cli import main

REPO = Path(__file__).resolve().parent.parent


def load_generate() -> ModuleType:
    spec = importlib.util.spec_from_file_location("bench_generate", REPO / "benchmarks" / "generate.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up while the class is built
    spec.loader.exec_module(module)
    return module


generate = load_generate()
SHAPES = [
    generate.Shape(neurons=11, window=4, sectors=3, levels=3, seed=1),
    generate.Shape(neurons=12, window=5, sectors=5, levels=3, recurrent=True, seed=2),
    generate.Shape(neurons=14, window=8, sectors=8, levels=2, recurrent=True, seed=3, exact=True),
]


@pytest.mark.parametrize("shape", SHAPES, ids=lambda s: s.label())
def test_check_accepts_a_generated_spec_directory(shape: object, tmp_path: Path) -> None:
    spec = generate.generate(tmp_path / "vehicle", shape)
    assert (tmp_path / "vehicle" / "models" / "synthetic" / "circuit.bvm").is_file()
    out, err = io.StringIO(), io.StringIO()
    code = main(["check", str(spec), "--engine", "auto", "--only", "table", "--only", "action",
                 "--only", "determinism", "--only", "realizability"], out, err)
    assert code in (0, 1, 3), err.getvalue()
    assert "error" not in err.getvalue()


def test_an_exact_table_is_reproduced_and_a_perturbed_one_is_not(tmp_path: Path) -> None:
    exact = generate.Shape(neurons=11, seed=4, exact=True)
    perturbed = generate.Shape(neurons=11, seed=4)
    for shape, name in ((exact, "exact"), (perturbed, "perturbed")):
        spec = generate.generate(tmp_path / name, shape)
        out = io.StringIO()
        main(["check", str(spec), "--only", "table"], out, io.StringIO())
        violated = "VIOLATED" in out.getvalue()
        assert violated == (name == "perturbed"), out.getvalue()


def test_the_same_shape_gives_the_same_files() -> None:
    shape = generate.Shape(neurons=20, window=6, sectors=5, recurrent=True, seed=7)
    assert generate.vehicle_files(shape) == generate.vehicle_files(shape)
    assert generate.vehicle_files(shape) != generate.vehicle_files(generate.Shape(neurons=20, window=6, sectors=5,
                                                                                     recurrent=True, seed=8))


@pytest.mark.parametrize(("shape", "problem"), [
    (dict(neurons=11, window=4, sectors=5), "sectors 5 must be 1..window"),
    (dict(neurons=11, window=8, sectors=8, levels=3), "levels ** sectors"),
    (dict(neurons=5000, window=32), "window * neurons"),
])
def test_shapes_outside_the_limits_are_refused_before_writing(shape: dict[str, int], problem: str) -> None:
    with pytest.raises(ValueError, match=problem.replace("*", r"\*")):
        generate.vehicle_files(generate.Shape(**shape))
    assert generate.default_levels(8) == 2 and generate.default_levels(5) == 3


def test_the_symbolic_unrolling_over_the_outputs_cone_gives_the_same_report(tmp_path: Path,
                                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    """The solver's unrolling and the enumeration engine's run of the domain cover only the neurons the outputs read
    (issue 30: 484 of 10,000 at the grid's largest cell): on a synthetic circuit with neurons no output reads, the
    reports of both engines are those of the whole circuit."""
    from verifier.concrete.semantics import compile_circuit
    from verifier.lang.loader import load_spec
    from verifier.obligations import solver
    from verifier.obligations.runner import run_checks
    from verifier.report.document import dumps, report_json

    from verifier.concrete import batched

    vehicle = load_spec(generate.generate(tmp_path, generate.Shape(neurons=100, window=4)))
    compiled = compile_circuit(vehicle.circuit)
    assert 4 < len(solver._output_cone(compiled).order) < len(compiled.order)
    coned = {engine: dumps(report_json(run_checks(vehicle, engine=engine))) for engine in ("smt", "enumerate")}
    monkeypatch.setattr(solver, "_output_cone", lambda whole: whole)
    monkeypatch.setattr(batched, "output_cone", lambda whole: whole)  # the enumeration engine's domain run too
    assert {engine: dumps(report_json(run_checks(vehicle, engine=engine))) for engine in coned} == coned
