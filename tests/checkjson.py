"""Helpers shared by the tests that read `bvverify check --json` documents."""

from __future__ import annotations

import io
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import jsonschema

from verifier.cli import main
from verifier.report.document import schema

VALIDATOR = jsonschema.Draft202012Validator(schema())


def check_json(spec: Path | str, *extra: str) -> tuple[int, dict[str, Any]]:
    """Run `bvverify check SPEC --json [extra]` in-process: its exit code and its document, which must
    validate against the shipped schema (verifier/check.schema.json)."""
    out, err = io.StringIO(), io.StringIO()
    code = main(["check", str(spec), "--json", *extra], out=out, err=err)
    assert err.getvalue() == "", err.getvalue()
    document = json.loads(out.getvalue())
    assert document["exit_code"] == code
    errors = [f"{list(e.absolute_path)}: {e.message}" for e in VALIDATOR.iter_errors(document)]
    assert not errors, errors[:5]
    return code, document


def by_id(document: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    return {o["id"]: o for o in document["obligations"]}


def statuses(document: Mapping[str, Any]) -> dict[str, str]:
    return {o["id"]: o["status"] for o in document["obligations"]}
