"""The worked-example reports under reports/ are what `bvverify report` gives today.

Regenerate them with (the fuzz documents are inputs, made once with `bvverify fuzz spec/NAME.spec --examples 200
--seed 1 --json --save reports/fuzz/failures/NAME > reports/fuzz/NAME.json`, so the failures the reports show
replay from committed files):

    bvverify report spec/opportunist.spec --fuzz reports/fuzz/opportunist.json
    bvverify report spec/opportunist_repaired.spec --fuzz reports/fuzz/opportunist_repaired.json
    bvverify report spec/opportunist_follower.spec --fuzz reports/fuzz/opportunist_follower.json \
        --beside spec/opportunist_repaired.spec
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import pytest

from verifier.cli import main

ROOT = Path(__file__).resolve().parent.parent
CASES = [("spec/opportunist.spec", "Opportunist", 1, ()), ("spec/opportunist_repaired.spec", "OpportunistRepaired", 0, ()),
         ("spec/opportunist_follower.spec", "Follower", 0, ("--beside", "spec/opportunist_repaired.spec"))]


@pytest.mark.parametrize(("spec", "folder", "code", "extra"), CASES)
def test_committed_report_is_current(spec: str, folder: str, code: int, extra: tuple[str, ...], tmp_path: Path,
                                     monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    out_dir = tmp_path / folder
    fuzz = f"reports/fuzz/{Path(spec).stem}.json"
    assert main(["report", spec, "-o", str(out_dir), "--fuzz", fuzz, *extra], out=io.StringIO(),
                err=io.StringIO()) == code
    committed = ROOT / "reports" / folder
    fresh = sorted(p.name for p in out_dir.iterdir())
    assert fresh == sorted(p.name for p in committed.iterdir()), "the set of report files changed"
    stale = [name for name in fresh if (out_dir / name).read_bytes() != (committed / name).read_bytes()]
    assert not stale, f"reports/{folder} is stale in {stale}; regenerate it (see this file's docstring)"
    assert os.path.getsize(committed / "index.html") > 10_000
