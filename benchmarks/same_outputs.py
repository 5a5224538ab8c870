"""Every output of bvverify on every spec of the tree, as one manifest: run it before and after a change
that must not change behaviour (issue 25's move of the modules into folders) and compare the two.

    .venv/bin/python benchmarks/same_outputs.py OUT.json [--quick]
    .venv/bin/python benchmarks/same_outputs.py --compare BEFORE.json AFTER.json

The manifest holds, for every spec in spec/ and tests/specs/: the exit code, standard output and standard
error of ``check`` (text and ``--json``); for the three committed specs also ``report`` (every file's
sha256, the report of a run beside another for the follower), ``sim`` on each figure motion (every file's
sha256) and ``fuzz --examples 20 --seed 1 --json``.  Compared, the one figure that varies between runs,
``sim``'s own compute time, is left out.  ``--quick`` leaves out the follower (16 s a check).
Not here: ``synth --check`` (minutes; the committed circuits are files the move does not touch).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BVVERIFY = str(ROOT / ".venv" / "bin" / "bvverify")
MAIN_SPECS = ("spec/opportunist.spec", "spec/opportunist_repaired.spec", "spec/opportunist_follower.spec")
FIGURES = ("models/mates/suspicious.mate", "models/mates/following.mate", "models/mates/wandering.mate")


def run(*args: str, scratch: str = "") -> dict[str, object]:
    done = subprocess.run([BVVERIFY, *args], cwd=ROOT, capture_output=True, text=True)
    text = {name: value.replace(scratch, "<scratch>") if scratch else value
            for name, value in (("stdout", done.stdout), ("stderr", done.stderr))}
    return {"exit": done.returncode, **text}


def tree_hashes(folder: Path) -> dict[str, str]:
    return {str(path.relative_to(folder)): hashlib.sha256(path.read_bytes()).hexdigest()
            for path in sorted(folder.rglob("*")) if path.is_file()}


def manifest(quick: bool) -> dict[str, object]:
    specs = sorted(str(p.relative_to(ROOT)) for p in [*ROOT.glob("spec/*.spec"), *ROOT.glob("tests/specs/**/*.spec")])
    if quick:
        specs = [s for s in specs if "follower" not in s]
    out: dict[str, object] = {}
    for spec in specs:
        out[f"check {spec}"] = run("check", spec)
        out[f"check --json {spec}"] = run("check", spec, "--json")
    for spec in MAIN_SPECS:
        if quick and "follower" in spec:
            continue
        name = Path(spec).stem
        with tempfile.TemporaryDirectory() as scratch:
            folder = Path(scratch) / "report"
            extra = ["--beside", "spec/opportunist_repaired.spec"] if "follower" in spec else []
            fuzz = ROOT / "reports" / "fuzz" / f"{name}.json"
            if fuzz.is_file():
                extra += ["--fuzz", str(fuzz)]
            result = run("report", spec, "-o", str(folder), *extra, scratch=scratch)
            result["files"] = tree_hashes(folder)
            out[f"report {spec}"] = result
            for mate in FIGURES:
                sim_dir = Path(scratch) / ("sim-" + Path(mate).stem)
                result = run("sim", spec, "--mate", mate, "-o", str(sim_dir), scratch=scratch)
                result["files"] = tree_hashes(sim_dir)
                out[f"sim {spec} {mate}"] = result
        out[f"fuzz {spec}"] = run("fuzz", spec, "--examples", "20", "--seed", "1", "--json")
    return out


ELAPSED = re.compile(r"(ticks of [0-9.]+ s) \([0-9.]+ s\)")  # sim's own compute time, the one varying figure


def _normalised(document: dict[str, dict[str, object]]) -> dict[str, dict[str, object]]:
    return {key: {field: ELAPSED.sub(r"\1 (<elapsed>)", value) if isinstance(value, str) else value
                  for field, value in entry.items()} for key, entry in document.items()}


def compare(before: Path, after: Path) -> int:
    old, new = (_normalised(json.loads(path.read_text("utf-8"))) for path in (before, after))
    differ = sorted(key for key in old.keys() | new.keys() if old.get(key) != new.get(key))
    for key in differ:
        print(f"differs: {key}")
        for field in ("exit", "stdout", "stderr", "files"):
            a, b = (old.get(key) or {}).get(field), (new.get(key) or {}).get(field)
            if a != b:
                print(f"  {field}: {str(a)[:300]!r}\n    now: {str(b)[:300]!r}")
    print(f"{len(old)} outputs before, {len(new)} after, {len(differ)} differ")
    return 1 if differ else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", nargs="?", type=Path)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("BEFORE", "AFTER"))
    args = parser.parse_args()
    if args.compare:
        return compare(*args.compare)
    if args.out is None:
        parser.error("give OUT.json or --compare BEFORE AFTER")
    args.out.write_text(json.dumps(manifest(args.quick), indent=1, sort_keys=True) + "\n", "utf-8")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
