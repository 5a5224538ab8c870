"""Helpers shared by the tests that read `bvverify check --json` documents."""

from __future__ import annotations

import io
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from verifier.cli import main


def check_json(spec: Path | str, *extra: str) -> tuple[int, dict[str, Any]]:
    """Run `bvverify check SPEC --json [extra]` in-process: its exit code and its document."""
    out, err = io.StringIO(), io.StringIO()
    code = main(["check", str(spec), "--json", *extra], out=out, err=err)
    assert err.getvalue() == "", err.getvalue()
    document = json.loads(out.getvalue())
    assert document["exit_code"] == code
    return code, document


def by_id(document: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    return {o["id"]: o for o in document["obligations"]}


def statuses(document: Mapping[str, Any]) -> dict[str, str]:
    return {o["id"]: o["status"] for o in document["obligations"]}
