"""Getting started (issue 13): --version, bare bvverify, init, --models and the models/ search rule,
the Python API and its example script."""

from __future__ import annotations

import io
import re
import shutil
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

from verifier import __version__, api
from verifier.cli import main
from verifier.errors import SpecError
from verifier.results import CheckReport, Obligation, Status
from verifier.lang.scaffold import skeleton_files

REPO = Path(__file__).resolve().parent.parent


def run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def test_version_names_bvverify_and_z3() -> None:
    assert run("--version") == (0, f"bvverify {__version__} (z3 {metadata.version('z3-solver')})\n", "")


def test_bare_bvverify_prints_the_usage_and_exits_2() -> None:
    code, out, err = run()
    assert code == 2 and out == ""
    assert err.startswith("usage: bvverify") and "init" in err and "check" in err and "exit codes:" in err


def test_init_then_check_works_in_an_empty_directory_outside_the_repository(tmp_path: Path) -> None:
    assert not tmp_path.resolve().is_relative_to(REPO)
    assert not any(parent.joinpath("models").is_dir() for parent in tmp_path.resolve().parents)
    command = [sys.executable, "-m", "verifier"]
    made = subprocess.run([*command, "init", "Demo"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert made.returncode == 0, made.stderr
    assert "bvverify check Demo/demo.spec" in made.stdout
    assert sorted(p.relative_to(tmp_path / "Demo").as_posix() for p in (tmp_path / "Demo").rglob("*") if p.is_file()) == \
        sorted(skeleton_files("Demo"))
    checked = subprocess.run([*command, "check", "Demo/demo.spec"], cwd=tmp_path, capture_output=True, text=True,
                             timeout=300)
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert "0 violated, 0 unknown" in checked.stdout
    kinds = {line.strip().rstrip(":") for line in checked.stdout.splitlines() if line.endswith(":")}
    assert {"trace", "table", "action", "perception", "behaviour"} <= kinds  # the skeleton exercises every phase


def test_init_refuses_a_bad_name_and_a_directory_in_use(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    code, _, err = run("init", "9lives")
    assert code == 2 and "not a vehicle name" in err
    (tmp_path / "Taken").mkdir()
    (tmp_path / "Taken" / "keep.txt").write_text("mine", "utf-8")
    code, _, err = run("init", "Taken")
    assert code == 2 and "not an empty directory" in err
    assert [p.name for p in (tmp_path / "Taken").iterdir()] == ["keep.txt"]
    (tmp_path / "Empty").mkdir()
    assert run("init", "Empty")[0] == 0


def _spec_apart_from_its_models(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """specs/opportunist.spec with no models/ above it, and the models in shared-models/ (the working directory)."""
    (tmp_path / "specs").mkdir()
    shutil.copy(REPO / "spec" / "opportunist.spec", tmp_path / "specs" / "opportunist.spec")
    shutil.copytree(REPO / "models", tmp_path / "shared-models")
    monkeypatch.chdir(tmp_path)


def test_a_spec_outside_the_repository_finds_models_with_the_models_option(tmp_path: Path,
                                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    _spec_apart_from_its_models(tmp_path, monkeypatch)
    code, _, err = run("check", "specs/opportunist.spec", "--only", "trace")
    assert code == 2 and "import 'models/stimulus/crossing.bvm': no such file" in err
    assert "no models/ directory in the spec's directory or above it; pass --models DIR" in err
    code, out, _ = run("check", "specs/opportunist.spec", "--only", "trace", "--models", "shared-models")
    assert code == 0 and "12 proved, 0 violated" in out
    code, _, err = run("check", "specs/opportunist.spec", "--models", "no-such-dir")
    assert code == 2 and "'no-such-dir' is not a directory" in err


def test_a_vehicle_loaded_with_models_is_checked_and_simulated_with_them(tmp_path: Path,
                                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    # issue 25: the models/ root travels in the loaded Vehicle, not in a context the caller must keep open
    _spec_apart_from_its_models(tmp_path, monkeypatch)
    vehicle = api.load("specs/opportunist.spec", models="shared-models")
    assert vehicle.models == str((tmp_path / "shared-models").resolve())
    report = api.check(vehicle)  # the body file and the mates are found under shared-models/
    behaviour = [o for o in report.obligations if o.kind == "behaviour"]
    assert len(behaviour) == 3 and all(o.status is Status.VIOLATED for o in behaviour)
    assert report.exit_code == 1
    run = api.simulate(vehicle, "shared-models/mates/suspicious.mate")
    assert len(run.trajectory.ticks) > 0
    with pytest.raises(ValueError, match="loaded with models/"):
        api.check(vehicle, models=tmp_path)
    with pytest.raises(SpecError):
        api.load("specs/opportunist.spec")  # no models/ above it, and none given


def test_the_api_returns_typed_values(in_repo: Path) -> None:
    vehicle = api.load("spec/opportunist.spec")
    report = api.check(vehicle, kinds=["table", "action"])
    assert isinstance(report.results, CheckReport) and report.exit_code == 1
    assert all(isinstance(o, Obligation) and isinstance(o.status, Status) for o in report.obligations)
    assert {o.kind for o in report.obligations} == {"table", "action"}
    assert report.get("action/RLD").status is Status.VIOLATED
    assert [o.id for o in report.failing()] == ["table/RLA", "table/LRA", "action/RLD", "action/LRD"]
    assert report.to_json()["summary"] == {"proved": 8, "holds": 0, "violated": 4, "unknown": 0, "expected": 0}
    with pytest.raises(KeyError):
        report.get("action/nothing")
    with pytest.raises(SpecError):
        api.load("spec/no-such.spec")
    run = api.simulate(vehicle, "models/mates/suspicious.mate")
    assert len(run.trajectory.ticks) > 0 and run.metrics["min_distance"] > 0
    assert {c.id for c in run.claims} == {"behaviour/escape-faster", "behaviour/follow-slower", "behaviour/no-collision"}


def test_the_example_script_runs(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, str(REPO / "examples" / "api_tour.py")], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert re.search(r"^Opportunist: \d+ proved, \d+ held on simulated motions, \d+ violated, \d+ unknown", done.stdout, re.M)
    assert "Demo: exit code 0" in done.stdout
