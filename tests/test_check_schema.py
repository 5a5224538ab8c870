"""The JSON Schema of `bvverify check --json` (verifier/check.schema.json, shipped in the package).

Every document that tests/checkjson.py's ``check_json`` reads is validated against it too, so the
seeded-mistake specs (tests/test_seeded_mistakes.py) and the situation specs are covered.  The
example in spec/README.md is a real run, kept current here; ``python tests/test_check_schema.py``
rewrites it.
"""

from __future__ import annotations

import copy
import io
import json
import os
import sys
from importlib.resources import files
from pathlib import Path

import jsonschema
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from checkjson import VALIDATOR, check_json  # noqa: E402
from verifier.cli import main  # noqa: E402
from verifier.report.document import schema  # noqa: E402
from verifier.results import KIND_ORDER  # noqa: E402

README = ROOT / "spec" / "README.md"
EXAMPLE_COMMAND = ["check", "spec/opportunist.spec", "--only", "realizability", "--only", "coverage", "--json"]
BEGIN = "<!-- generated: bvverify " + " ".join(EXAMPLE_COMMAND) + " -->\n```json\n"
END = "```\n<!-- end generated -->"


def test_the_schema_is_a_valid_2020_12_schema_shipped_as_package_data() -> None:
    assert files("verifier").joinpath("check.schema.json").is_file()
    jsonschema.Draft202012Validator.check_schema(schema())
    pyproject = (ROOT / "pyproject.toml").read_text("utf-8")
    section = pyproject.split("[tool.setuptools.package-data]", 1)[1]
    assert '"check.schema.json"' in section.split("\n[", 1)[0]  # installed with the package, not only in the tree


def test_the_schema_names_every_obligation_kind() -> None:
    assert tuple(schema()["$defs"]["obligation"]["properties"]["kind"]["enum"]) == KIND_ORDER


@pytest.mark.parametrize("spec", ["spec/opportunist.spec", "spec/opportunist_repaired.spec"])
def test_both_specs_validate(spec: str, in_repo: Path) -> None:
    code, document = check_json(spec)  # validates
    assert code == document["exit_code"] and document["obligations"]
    # neither committed spec declares activity bounds (tests/specs/bounds/ has specs that do) or a statistical
    # guarantee (tests/test_smc.py makes one in a copy); the closed-loop proofs are asked for (--closed-loop,
    # tests/test_closed_loop_evidence.py)
    absent = {"bound", "statistical", "headon", "planar"} | ({"situation"} if "repaired" not in spec else set())
    assert {o["kind"] for o in document["obligations"]} == set(KIND_ORDER) - absent


def test_the_schema_rejects_what_the_contract_forbids(in_repo: Path) -> None:
    _, document = check_json("spec/opportunist.spec", "--only", "table")
    broken = []
    for edit in (lambda d: d["obligations"][0].update(status="passed"),
                 lambda d: d["obligations"][0].pop("location"),
                 lambda d: d["summary"].update(proved=-1),
                 lambda d: next(o for o in d["obligations"] if o["status"] == "violated").update(counterexample=None),
                 lambda d: next(o for o in d["obligations"] if o["status"] == "proved").update(counterexample={}),
                 lambda d: d["provenance"]["spec"].update(sha256="abc"),
                 lambda d: d.update(exit_code=2)):
        mutated = copy.deepcopy(document)
        edit(mutated)
        broken.append(not VALIDATOR.is_valid(mutated))
    assert broken == [True] * len(broken)


def example_text() -> str:
    """The README example: the real output of EXAMPLE_COMMAND from the repository root."""
    out = io.StringIO()
    here = os.getcwd()
    os.chdir(ROOT)
    try:
        main(EXAMPLE_COMMAND, out=out, err=io.StringIO())
    finally:
        os.chdir(here)
    json.loads(out.getvalue())
    return out.getvalue()


def readme_with_example(readme: str, example: str) -> str:
    start = readme.index(BEGIN) + len(BEGIN)
    return readme[:start] + example + readme[readme.index(END, start):]


def test_the_readme_json_example_is_a_current_real_run() -> None:
    readme = README.read_text("utf-8")
    assert BEGIN in readme and END in readme
    assert readme == readme_with_example(readme, example_text()), \
        "spec/README.md's --json example is stale; regenerate it with: python tests/test_check_schema.py"


if __name__ == "__main__":
    README.write_text(readme_with_example(README.read_text("utf-8"), example_text()), "utf-8")
    print(f"rewrote the --json example in {README.relative_to(ROOT)}")
