"""The loaded Vehicle is the whole input (issue 25): loading reads every input file once -- the spec, its
imports, the mate motions and the body -- and checking reads none of them again, provenance included."""

from __future__ import annotations

import builtins
import io
import os
from pathlib import Path

import pytest

from verifier.lang.loader import load_spec
from verifier.obligations.runner import run_checks
from verifier.sim.mate import load_mate

REPO = Path(__file__).resolve().parent.parent
INPUTS = (REPO / "spec", REPO / "models")


def _refuse_inputs(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """Every way a file of spec/ or models/ could be opened now raises; the attempts are listed."""
    attempts: list[str] = []

    def guarded(opener):  # type: ignore[no-untyped-def]
        def open_guarded(file, *args, **kwargs):  # type: ignore[no-untyped-def]
            if isinstance(file, str | os.PathLike) and any(Path(os.fspath(file)).resolve().is_relative_to(d) for d in INPUTS):
                attempts.append(os.fspath(file))
                raise AssertionError(f"an input file was opened after loading: {file}")
            return opener(file, *args, **kwargs)
        return open_guarded

    monkeypatch.setattr(os, "open", guarded(os.open))
    monkeypatch.setattr(builtins, "open", guarded(builtins.open))
    monkeypatch.setattr(io, "open", guarded(io.open))
    return attempts


@pytest.mark.parametrize("spec", ["spec/opportunist.spec", "spec/opportunist_repaired.spec"])
def test_checking_opens_no_input_file_after_loading(spec: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(REPO)
    vehicle = load_spec(spec)
    assert {s.role for s in vehicle.sources} == {"spec", "import", "mate", "body"}
    expected = run_checks(vehicle)  # the same check before, with every lazy import done
    attempts = _refuse_inputs(monkeypatch)
    with pytest.raises(AssertionError, match="opened after loading"):  # the guard sees a read
        load_mate("models/mates/following.mate")
    attempts.clear()
    report = run_checks(vehicle)
    assert attempts == []
    assert [(o.id, o.status, o.message) for o in report.obligations] == \
           [(o.id, o.status, o.message) for o in expected.obligations]
    assert any(o.kind == "behaviour" for o in report.obligations)
    assert report.provenance == expected.provenance


def test_provenance_hashes_the_bytes_loading_read(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # a file changed after loading does not change the provenance of the check that used what was loaded
    import shutil

    shutil.copytree(REPO / "models", tmp_path / "models")
    spec = tmp_path / "opportunist.spec"
    spec.write_bytes((REPO / "spec" / "opportunist.spec").read_bytes().replace(b"\n", b"\r\n"))  # CRLF: bytes differ
    monkeypatch.chdir(tmp_path)
    vehicle = load_spec("opportunist.spec")
    import hashlib

    assert vehicle.sources[0].sha256 == hashlib.sha256(spec.read_bytes()).hexdigest()
    spec.write_text("changed after loading\n", "utf-8")
    report = run_checks(vehicle, kinds=frozenset({"trace"}))
    assert report.provenance.spec.sha256 == vehicle.sources[0].sha256
