"""The last-resort handler: an unexpected exception is an internal error (exit 4), never a traceback
unless --debug is given; stdout trouble is not a traceback either."""

from __future__ import annotations

import subprocess
import sys
from io import StringIO
from pathlib import Path

import pytest

import verifier.obligations.runner
from conftest import REPO
from verifier import __version__
from verifier.cli import EXIT_INTERNAL, main


def explode(*args: object, **kwargs: object) -> None:
    raise ZeroDivisionError("injected fault")


def run(*argv: str) -> tuple[int, str]:
    err = StringIO()
    return main(list(argv), StringIO(), err), err.getvalue()


def test_an_injected_fault_is_an_internal_error(in_repo: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(verifier.obligations.runner, "run_checks", explode)
    code, err = run("check", "spec/opportunist.spec")
    assert code == EXIT_INTERNAL == 4
    assert "internal error: ZeroDivisionError: injected fault" in err
    assert __version__ in err and "report it" in err
    assert "Traceback" not in err


def test_debug_shows_the_traceback(in_repo: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(verifier.obligations.runner, "run_checks", explode)
    code, err = run("check", "spec/opportunist.spec", "--debug")
    assert code == 4
    assert "Traceback (most recent call last)" in err and "in explode" in err


def test_help_documents_exit_code_4(capsys: pytest.CaptureFixture[str]) -> None:
    main(["--help"], StringIO(), StringIO())  # argparse prints help on sys.stdout
    out = capsys.readouterr().out
    assert "4  internal error" in out and "--debug" in out


def test_unwritable_output_is_a_clean_error(in_repo: Path, tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    code, err = run("sim", "spec/opportunist.spec", "--mate", "models/mates/suspicious.mate", "-o",
                    str(blocker / "out"), "--duration", "2")
    assert code == 2 and "cannot write" in err and "Traceback" not in err


@pytest.mark.parametrize("shell", ["| head -c 1", ">&-", "> /dev/full"])
def test_stdout_trouble_is_not_a_traceback(shell: str) -> None:
    command = f"{sys.executable} -m verifier check spec/opportunist.spec --only table {shell}"
    result = subprocess.run(command, shell=True, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert "Traceback" not in result.stderr and "Exception ignored" not in result.stderr, result.stderr
    if "full" in shell:
        assert "cannot write standard output" in result.stderr
