"""``bvverify sweep`` (issue 32): the grid, the same table serially, on a LocalCluster and on a real Dask
scheduler with two worker processes, resuming a killed sweep, the heat map, and bad command lines.

Every sweep runs on the skeleton ``bvverify init`` writes (one simulated motion, two contracts) with a
few fuzz examples per cell, so a cell takes a fraction of a second.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from verifier.cli import main
from verifier.sweep import execute
from verifier.sweep.cell import ContractSummary
from verifier.sweep.grid import BODY_KEYS, SweepError, cells_of, parse_vary
from verifier.sweep.table import journal_path

REPO = Path(__file__).resolve().parent.parent
GRID = ["--vary", "speed_step=0.1:0.2:3", "--vary", "axle_length=0.2:0.3:3", "--vary", "seed=0,1"]  # 3 x 3 x 2


def run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def project(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A directory holding ``Demo/demo.spec`` and its models (``bvverify init Demo``)."""
    where = tmp_path_factory.mktemp("sweep")
    before = Path.cwd()
    os.chdir(where)
    try:
        assert run("init", "Demo")[0] == 0
    finally:
        os.chdir(before)
    return where


@pytest.fixture
def in_project(project: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Work in ``project`` (the spec is ``Demo/demo.spec``); outputs go to ``tmp_path``."""
    monkeypatch.chdir(project)
    return tmp_path


def sweep(out: Path, *extra: str) -> tuple[int, str, str]:
    return run("sweep", "Demo/demo.spec", "-o", str(out), *GRID, "--examples", "2", *extra)


# The grid -------------------------------------------------------------------------------------------

def test_an_axis_is_evenly_spaced_and_exact() -> None:
    assert parse_vary("speed_step=0.1:0.3:3").values == (0.1, 0.2, 0.3)
    assert parse_vary("axle_length=0.2,0.25").values == (0.2, 0.25)
    assert parse_vary("seed=0:4:3").values == (0, 2, 4)
    assert parse_vary("field_of_view=90:90:1").values == (90,)


@pytest.mark.parametrize("text, words", [
    ("speed_step", "expected KEY=LO:HI:N"), ("wheels=1:2:3", "unknown key 'wheels'"),
    ("speed_step=0.1:0.2", "three fields"), ("speed_step=0.1:0.2:0", "N must be a whole number >= 1"),
    ("speed_step=a:0.2:3", "'a' is not a number"), ("speed_step=0.1:nan:3", "not a finite number"),
    ("seed=0:1:3", "not whole numbers"), ("seed=-1", "integer >= 0"), ("speed_step=0.1,0.1", "repeat"),
    ("speed_step=0.1:0.2:1", "N = 1 needs LO == HI"),
])
def test_a_bad_vary_says_what_is_wrong(text: str, words: str) -> None:
    with pytest.raises(SweepError, match=words.replace("(", r"\(").replace(")", r"\)")):
        parse_vary(text)


def test_the_cells_are_the_product_last_axis_fastest() -> None:
    cells = cells_of([parse_vary("speed_step=0.1,0.2"), parse_vary("seed=0,1")])
    assert [(c.index, dict(c.body)["speed_step"], c.setting("seed")) for c in cells] == [
        (0, 0.1, 0), (1, 0.1, 1), (2, 0.2, 0), (3, 0.2, 1)]
    assert cells[3].inputs() == {"speed_step": "0.2", "seed": "1", "mate_speed_factor": "1", "max_turn_rate": "60",
                                 "max_segment_seconds": "8"}


def test_every_body_key_is_a_numeric_key_of_the_vehicle_format() -> None:
    from verifier.sim.vehicle import KEYS, OPTIONAL_KEYS

    numeric = {k for k in {**KEYS, **OPTIONAL_KEYS} if k not in ("proximity_radii", "rate_edges", "window_steps")}
    assert set(BODY_KEYS) == numeric


def test_a_contract_no_run_exercised_is_not_held() -> None:
    summary = ContractSummary("c", False, False, 1, 0, 0, 0, 1, 5, 0, 0, 0, 2, None)
    assert summary.verdict == "not-exercised"


# The command line -------------------------------------------------------------------------------------

def test_a_bad_vary_is_exit_2_without_a_traceback(in_project: Path) -> None:
    code, out, err = run("sweep", "Demo/demo.spec", "-o", str(in_project / "t.csv"), "--vary", "speed_step=0.1:0.2:x")
    assert code == 2 and "bvverify sweep: error: --vary 'speed_step=0.1:0.2:x': N must be a whole number" in err
    assert "Traceback" not in err and not (in_project / "t.csv").exists()


def test_a_cell_with_an_invalid_body_is_refused_before_running(in_project: Path) -> None:
    code, _, err = run("sweep", "Demo/demo.spec", "-o", str(in_project / "t.csv"), "--vary", "axle_length=0.2,-1")
    assert code == 2 and "the body of cell 1 (axle_length = -1) is not valid" in err and "Traceback" not in err
    assert not (in_project / "t.csv").exists() and not journal_path(in_project / "t.csv").exists()


@pytest.mark.parametrize("heatmap, words", [("speed_step", "two different axes"),
                                            ("speed_step,field_of_view", "field_of_view is not an axis")])
def test_a_bad_heatmap_is_exit_2(in_project: Path, heatmap: str, words: str) -> None:
    code, _, err = sweep(in_project / "t.csv", "--heatmap", heatmap)
    assert code == 2 and words in err


def test_a_directory_as_the_table_is_refused_before_running(in_project: Path) -> None:
    (in_project / "t.csv").mkdir()
    code, _, err = sweep(in_project / "t.csv", "--workers", "0")
    assert code == 2 and "cannot write" in err and "is a directory" in err


def test_a_contract_never_exercised_says_so(in_project: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # facing away from the approaching mate: the start pose never sees it, so escape-faster's start-in-view fails
    table = in_project / "t.csv"
    code, out, _ = run("sweep", "Demo/demo.spec", "-o", str(table), "--vary", "start_heading=90,270", "--examples", "0",
                       "--workers", "0")
    rows = table.read_text("utf-8").splitlines()
    assert code == 3 and "escape-faster    held in 1, failed in 0, not exercised in 1" in out
    assert any(r.startswith("1,270,") and ",escape-faster,false,false,not-exercised,0,0,0,0,," in r for r in rows)
    progress = capsys.readouterr().err  # cells done, failures so far, the time left
    assert "sweep: 2/2 cells, 0 with a failed contract" in progress and "ETA 0 s" in progress


# Same table whatever executes it ------------------------------------------------------------------------

@pytest.fixture
def dask_cluster(tmp_path: Path) -> Iterator[str]:
    """A real Dask scheduler and two single-threaded worker processes on free localhost ports (``--port 0``,
    the address read from the scheduler file); every process is stopped, its process group killed, at the end."""
    pytest.importorskip("dask.distributed")
    from dask.distributed import Client

    dask = Path(sys.executable).parent / "dask"
    address = ""
    started: list[subprocess.Popen[bytes]] = []
    log = (tmp_path / "dask.log").open("wb")

    def start(*argv: str) -> None:
        started.append(subprocess.Popen([str(dask), *argv], cwd=tmp_path, stdout=log, stderr=log, start_new_session=True))

    try:
        address_file = tmp_path / "scheduler.json"
        start("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--dashboard-address", "127.0.0.1:0",
              "--scheduler-file", str(address_file))
        deadline = time.monotonic() + 60
        while not address_file.is_file() or not address_file.read_text():
            assert time.monotonic() < deadline and started[0].poll() is None, (tmp_path / "dask.log").read_text()
            time.sleep(0.1)
        address = json.loads(address_file.read_text())["address"]
        for k in range(2):
            start("worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard", "--name", f"w{k}",
                  "--local-directory", str(tmp_path / f"w{k}"))
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        if address:  # ask the scheduler to close itself and its workers, then make sure of it
            with contextlib.suppress(Exception), Client(address, timeout="10s") as client:
                client.shutdown()
        for process in started:
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait(timeout=10)
        log.close()


def test_the_table_is_the_same_serially_on_a_local_cluster_and_on_a_scheduler(in_project: Path, dask_cluster: str) -> None:
    tables = {}
    for name, options in (("serial", ["--workers", "0"]), ("local", ["--workers", "2"]),
                          ("scheduler", ["--scheduler", dask_cluster])):
        table = in_project / f"{name}.csv"
        code, out, err = sweep(table, *options)
        assert code in (0, 1, 3), err
        assert "18 cell(s), 18 computed" in out and "Traceback" not in err
        assert not journal_path(table).exists()
        tables[name] = table.read_bytes()
    assert tables["serial"] == tables["local"] == tables["scheduler"]
    lines = tables["serial"].decode().splitlines()
    assert lines[0].startswith("cell,speed_step,axle_length,seed,mate_speed_factor,max_turn_rate,max_segment_seconds,"
                               "contract,statistical,expected,verdict,exercised,held,failed,beyond_body,margin,")
    assert len(lines) == 1 + 18 * 2
    assert [int(line.split(",")[0]) for line in lines[1:]] == [k // 2 for k in range(36)]


# Resuming ------------------------------------------------------------------------------------------------

def test_a_killed_sweep_resumes_computing_only_the_missing_cells(in_project: Path, project: Path,
                                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    table = in_project / "t.csv"
    journal = journal_path(table)
    command = [sys.executable, "-m", "verifier", "sweep", "Demo/demo.spec", "-o", str(table), *GRID,
               "--examples", "2", "--workers", "0"]
    killed = subprocess.Popen(command, cwd=project, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while not journal.exists() or journal.read_text("utf-8").count("\n") < 4:
            assert killed.poll() is None and time.monotonic() < deadline, "the sweep ended before it could be killed"
            time.sleep(0.02)
    finally:
        killed.kill()
        killed.wait(timeout=30)
    assert not table.exists()  # the table is written whole at the end, never in part
    entries = []
    for line in journal.read_text("utf-8").splitlines():
        with contextlib.suppress(ValueError):  # a line the kill cut short
            entries.append(json.loads(line))
    assert 4 <= len(entries) < 18 and {e["worker"].rsplit(":", 1)[1] for e in entries} == {str(killed.pid)}
    with journal.open("a", encoding="utf-8") as handle:
        handle.write('{"fingerprint": "cut by a kill')  # a last line cut in the middle is ignored

    computed: list[dict[str, str]] = []
    real = execute.run_cell

    def counting(plan: object, cell: object) -> object:
        computed.append(cell.inputs())  # type: ignore[attr-defined]
        return real(plan, cell)  # type: ignore[arg-type]

    monkeypatch.setattr(execute, "run_cell", counting)
    code, out, err = sweep(table, "--workers", "0")
    assert code in (0, 1, 3), err
    done_before = [e["inputs"] for e in entries]
    assert len(computed) == 18 - len(entries) and not any(c in done_before for c in computed)
    assert f"18 cell(s), {18 - len(entries)} computed serially" in out and f"{len(entries)} resumed" in out
    assert not journal.exists()
    resumed = table.read_bytes()

    computed.clear()  # a complete table: a rerun computes nothing and writes the same bytes
    assert sweep(table, "--workers", "0")[0] == code and computed == [] and table.read_bytes() == resumed
    monkeypatch.setattr(execute, "run_cell", real)
    fresh = in_project / "fresh.csv"
    sweep(fresh, "--workers", "0")
    assert fresh.read_bytes() == resumed


def test_cells_of_another_spec_version_are_not_reused(in_project: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    table = in_project / "t.csv"
    args = ["sweep", "Demo/demo.spec", "-o", str(table), "--vary", "seed=0,1", "--workers", "0"]
    assert run(*args, "--examples", "1")[0] in (0, 1, 3)
    computed: list[object] = []
    real = execute.run_cell
    monkeypatch.setattr(execute, "run_cell", lambda plan, cell: computed.append(cell) or real(plan, cell))
    assert run(*args, "--examples", "1")[0] in (0, 1, 3) and computed == []
    assert run(*args, "--examples", "2")[0] in (0, 1, 3)  # another fuzz budget: another fingerprint
    assert len(computed) == 2


# The heat map ----------------------------------------------------------------------------------------------

def test_the_heat_map_is_a_png_and_the_same_bytes_from_the_same_table(in_project: Path) -> None:
    pytest.importorskip("matplotlib")
    table, picture = in_project / "t.csv", in_project / "map.png"
    code, out, _ = run("sweep", "Demo/demo.spec", "-o", str(table), "--vary", "speed_step=0.1,0.2",
                       "--vary", "axle_length=0.2,0.3", "--examples", "1", "--workers", "0",
                       "--heatmap", "speed_step,axle_length", "--heatmap-output", str(picture))
    first = picture.read_bytes()
    assert first.startswith(b"\x89PNG") and f"wrote {os.path.relpath(table)}, {os.path.relpath(picture)}" in out
    run("sweep", "Demo/demo.spec", "-o", str(table), "--vary", "speed_step=0.1,0.2", "--vary", "axle_length=0.2,0.3",
        "--examples", "1", "--workers", "0", "--heatmap", "speed_step,axle_length", "--heatmap-output", str(picture))
    assert picture.read_bytes() == first


def test_a_result_from_another_bvverify_or_hypothesis_version_is_refused(in_project: Path,
                                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    import dataclasses

    real = execute.run_cell
    monkeypatch.setattr(execute, "run_cell",
                        lambda plan, cell: dataclasses.replace(real(plan, cell), versions="bvverify 0.0.9, hypothesis 1.0"))
    table = in_project / "t.csv"
    code, _, err = run("sweep", "Demo/demo.spec", "-o", str(table), "--vary", "seed=0,1", "--examples", "1", "--workers", "0")
    assert code == 2 and "runs bvverify 0.0.9, hypothesis 1.0, this client bvverify" in err and not table.exists()


def test_a_sweep_file_gives_the_arguments(in_project: Path) -> None:
    table = in_project / "t.csv"
    grid = in_project / "grid.sweep"
    grid.write_text("# two cells\n--vary seed=0,1   # the fuzz seeds\n--examples 1\n\n--workers 0\n", "utf-8")
    code, out, err = run("sweep", "Demo/demo.spec", "-o", str(table), f"@{grid}")
    assert code in (0, 1, 3), err
    assert "2 cell(s), 2 computed serially" in out and table.read_text("utf-8").count("\n") == 1 + 2 * 2
    code, _, err = run("sweep", "Demo/demo.spec", "-o", str(table), f"@{in_project / 'missing.sweep'}")
    assert code == 2 and "bvverify sweep: error:" in err and "missing.sweep" in err


def _row(contract: str, statistical: bool, x: str, verdict: str, exercised: int, held: int) -> dict[str, str]:
    return {"contract": contract, "statistical": "true" if statistical else "false", "speed_step": x, "axle_length": "0.2",
            "verdict": verdict, "exercised": str(exercised), "held": str(held), "margin": "-0.1" if held < exercised else "0.1"}


def test_a_statistical_panel_shows_the_share_of_runs_held_and_no_failure() -> None:
    from verifier.sweep.heatmap import heatmap_squares

    rows = [_row("soft", True, "0.1", "counterexample", 21, 20), _row("soft", True, "0.2", "counterexample", 3, 0),
            _row("soft", True, "0.3", "not-exercised", 0, 0),
            _row("hard", False, "0.1", "failed", 21, 20), _row("hard", False, "0.2", "held", 3, 3)]
    statistical, share, texts = heatmap_squares(rows, "soft", "speed_step", "axle_length")
    assert statistical and share[0][:2] == [20 / 21, 0.0] and texts[0][:2] == ["runs held\n20/21", "runs held\n0/3"]
    assert share[0][2] != share[0][2] and texts[0][2] == "not\nexercised"  # grey (NaN): nothing exercised it
    statistical, share, texts = heatmap_squares(rows, "hard", "speed_step", "axle_length")
    assert not statistical and share[0][:2] == [0.0, 1.0] and texts[0][0].startswith("failed")
