"""fuzz's terminal progress line (issue 13): no characters left behind ("examplesss") when a shorter
line overwrites a longer one, and the results start on a line of their own, also when a property
stops early."""

from __future__ import annotations

import io

from verifier.commands.fuzz import _Progress


def screen(written: str) -> list[str]:
    """What a terminal shows: each line's carriage returns overwrite it from column 0."""
    shown = []
    for line in written.split("\n"):
        cells: list[str] = []
        for segment in line.split("\r"):
            cells[: len(segment)] = list(segment)
        shown.append("".join(cells))
    return shown


def test_progress_lines_leave_nothing_behind_and_end_before_the_results() -> None:
    stream = io.StringIO()
    progress = _Progress(stream)
    for done in range(1, 38):  # escape-faster stops early: a failure was found at example 37
        progress("escape-faster", done, 500)
    for done in range(1, 101):
        progress("perception", done, 100)
    for done in range(1, 8):  # the last property stops early too
        progress("no-collision", done, 1000)
    progress.close()
    stream.write("results\n")
    assert screen(stream.getvalue()) == ["fuzzing escape-faster: 37/500 examples", "fuzzing perception: 100/100 examples",
                                         "fuzzing no-collision: 7/1000 examples", "results", ""]


def test_a_shorter_count_is_padded_over_a_longer_one() -> None:
    stream = io.StringIO()
    progress = _Progress(stream)
    progress("p", 1000, 5000)
    progress._show()
    progress.current = ("p", 10, 5000)
    progress._show()
    assert screen(stream.getvalue())[0] == "fuzzing p: 10/5000 examples  "
    progress.close()
    assert stream.getvalue().endswith("\n") and progress.current is None
