"""sim's memory per tick bounded (issue 29, item 3) without changing a byte of a normal run's output:
the samples in columns, the tick figures slotted, the CSV and VCD files streamed, the mate sampled a
chunk at a time, long figures thinned.  The measurement is benchmarks/bench_sim_memory.py."""

from __future__ import annotations

from pathlib import Path

import pytest

from verifier.lang.loader import load_spec
from verifier.sim import run as sim_run
from verifier.sim.contracts import Sample, Samples, samples
from verifier.sim.mate import load_mate
from verifier.sim.output import (MAX_PLOTTED_POINTS, csv_lines, csv_text, plotted_paths, samples_lines, samples_text,
                                 vcd_lines, vcd_text)
from verifier.sim.run import simulate_closed_loop, tick_figures
from verifier.sim.vehicle import load_body

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def run() -> tuple[object, ...]:
    vehicle = load_spec(str(REPO / "spec" / "opportunist.spec"))
    body = load_body(REPO / "models" / "vehicles" / "opportunist.vehicle")
    mate = load_mate(REPO / "models" / "mates" / "wandering.mate")
    return vehicle, body, mate, simulate_closed_loop(vehicle, body, mate, 60.0, 0.25)


def test_samples_in_columns_are_the_samples_as_objects(run: tuple[object, ...]) -> None:
    _, body, mate, trajectory = run
    held = samples(trajectory, mate, body.axle_length)  # type: ignore[arg-type,attr-defined]
    as_objects = list(held)
    assert len(as_objects) == len(trajectory.ticks) * trajectory.window + 1  # type: ignore[attr-defined]
    assert all(isinstance(s, Sample) for s in as_objects)
    assert [held[k] for k in range(len(held))] == as_objects and held[-1] == as_objects[-1]
    assert (as_objects[5].tick, as_objects[5].step) == divmod(5, trajectory.window)  # type: ignore[attr-defined]
    assert (as_objects[-1].tick, as_objects[-1].step) == (len(trajectory.ticks), 0)  # type: ignore[attr-defined]
    view = held[8:20]
    assert isinstance(view, Samples) and list(view) == as_objects[8:20] and view[-1] == as_objects[19]
    assert list(held[-3:]) == as_objects[-3:] and list(held[10:5]) == []
    assert held == as_objects and min(held, key=lambda s: s.distance) == min(as_objects, key=lambda s: s.distance)
    with pytest.raises(IndexError):
        held[len(held)]


def test_the_streamed_files_are_the_texts(run: tuple[object, ...]) -> None:
    vehicle, body, mate, trajectory = run
    held = samples(trajectory, mate, body.axle_length)  # type: ignore[arg-type,attr-defined]
    assert "".join(csv_lines(trajectory)) == csv_text(trajectory)  # type: ignore[arg-type]
    assert "".join(samples_lines(held)) == samples_text(held)
    assert "".join(vcd_lines(trajectory, ("R", "C", "L"))) == vcd_text(trajectory, ("R", "C", "L"))  # type: ignore[arg-type]
    assert all(line.endswith("\n") for line in csv_lines(trajectory))  # type: ignore[arg-type]


def test_the_mate_sampled_in_chunks_is_the_same_run(run: tuple[object, ...], monkeypatch: pytest.MonkeyPatch) -> None:
    vehicle, body, mate, trajectory = run
    monkeypatch.setattr(sim_run, "_MATE_CHUNK_TICKS", 7)
    assert simulate_closed_loop(vehicle, body, mate, 60.0, 0.25) == trajectory  # type: ignore[arg-type]


def test_tick_rows_read_like_the_dicts_they_replace(run: tuple[object, ...]) -> None:
    _, _, mate, trajectory = run
    row = tick_figures(trajectory, mate)[3]  # type: ignore[arg-type]
    assert row["time"] == row.time and set(row.as_dict()) == set(row.keys())
    with pytest.raises(KeyError):
        row["nothing"]


def test_a_long_run_is_plotted_thinned_with_both_ends(run: tuple[object, ...], monkeypatch: pytest.MonkeyPatch) -> None:
    _, body, mate, trajectory = run
    held = samples(trajectory, mate, body.axle_length)  # type: ignore[arg-type,attr-defined]
    full = plotted_paths(held)
    assert len(full[0]) == len(held) <= MAX_PLOTTED_POINTS  # a normal run: every row of samples.csv
    import verifier.sim.output as output

    monkeypatch.setattr(output, "MAX_PLOTTED_POINTS", 50)
    vx, vy, mx, my = output.plotted_paths(held)
    assert 40 <= len(vx) <= 51 and (vx[0], vy[-1], mx[-1], my[0]) == (full[0][0], full[1][-1], full[2][-1], full[3][0])


def test_the_nearest_sample_by_bisection_is_the_nearest_by_a_pass() -> None:
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from verifier.sim.output import _nearest

    @settings(max_examples=200, derandomize=True, database=None, deadline=None)
    @given(st.lists(st.sampled_from([0.0, 0.25, 0.5, 1.0, 1.5, 2.0, 7.0]), min_size=1, max_size=30),
           st.sampled_from([-1.0, 0.0, 0.1, 0.25, 0.375, 0.75, 1.25, 3.0, 4.5, 8.0]))
    def agree(values: list[float], t: float) -> None:
        times = sorted(values)
        assert _nearest(times, t) == min(range(len(times)), key=lambda i: (abs(times[i] - t), i))

    agree()


def test_tick_rows_in_columns_read_as_rows(run: tuple[object, ...]) -> None:
    _, _, mate, trajectory = run
    rows = tick_figures(trajectory, mate)  # type: ignore[arg-type]
    listed = list(rows)
    assert len(listed) == len(trajectory.ticks) and rows[-1].time == listed[-1].time  # type: ignore[attr-defined]
    assert [r.distance for r in rows[3:9]] == [r.distance for r in listed[3:9]]
    assert list(rows.column("mate_speed")) == [r.mate_speed for r in listed]
    kept = rows.where([k % 2 == 0 for k in range(len(rows))])
    assert [r.as_dict() for r in kept] == [r.as_dict() for r in listed[::2]]
