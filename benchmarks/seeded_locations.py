"""Where are seeded circuit mistakes located?  (issue 27, item 6: "a circuit number at its .bvm line")

    python benchmarks/seeded_locations.py [--file published|repaired|caution ...] [--list]

For every ``set threshold`` line of a circuit file, the threshold one up and one down (at least 1), and for
every ``synapse`` line, the line deleted, each on a scratch copy of ``spec/`` and ``models/``; then
``bvverify check SPEC --json`` in-process.  A mistake counts as *located* when some obligation that it newly
violated or moved (against the unmutated copy) is located at the cause: a changed threshold at its line, a
deleted synapse where its target neuron's threshold is set (the deleted line has no place of its own);
*blamed elsewhere* when a cause moved them to another line; *left at the claims* when no cause moved them.
Mistakes that break nothing, or that the loader refuses (a threshold out of range), are counted apart.
Prints one line per mistake with ``--list``, and a table of counts per file.
"""

from __future__ import annotations

import argparse
import io
import json
import re
import shutil
import tempfile
from pathlib import Path

from verifier.cli import main as bvverify

ROOT = Path(__file__).resolve().parent.parent
FILES = {"published": ("spec/opportunist.spec", "models/opportunist/circuit.bvm"),
         "repaired": ("spec/opportunist_repaired.spec", "models/opportunist_repaired/circuit.bvm"),
         "caution": ("spec/opportunist_repaired.spec", "models/opportunist_repaired/caution.bvm")}
THRESHOLD = re.compile(r"\s*set threshold (\S+) (\d+)\s*$")
SYNAPSE = re.compile(r"\s*synapse (\S+)\s+-> (\S+) ")


def locations(spec: str, circuit: str, old: str | None, new: str) -> dict[str, str] | str:
    """Each violated obligation's location as ``FILE:LINE`` (FILE the base name), or the error a refused copy gives."""
    with tempfile.TemporaryDirectory() as scratch:
        where = Path(scratch)
        shutil.copytree(ROOT / "spec", where / "spec")
        shutil.copytree(ROOT / "models", where / "models")
        if old is not None:
            path = where / circuit
            text = path.read_text("utf-8")
            assert text.count(old) == 1, old
            path.write_text(text.replace(old, new), "utf-8")
        out, err = io.StringIO(), io.StringIO()
        bvverify(["check", str(where / spec), "--json"], out=out, err=err)
        if not out.getvalue():
            return err.getvalue().strip().splitlines()[0].split(": error: ")[-1]
        document = json.loads(out.getvalue())
    return {o["id"]: (":".join(o["location"].rsplit("/", 1)[-1].split(":")[:2]) if o["location"] else "-")
            + (" (caused)" if any(note.startswith("caused by") for note in o["notes"]) else "")
            for o in document["obligations"] if o["status"] == "violated"}


def mistakes(text: str) -> list[tuple[str, str, int]]:
    """(old line, new line, the line that is the cause) of every seeded mistake of a circuit file."""
    lines = text.splitlines(keepends=True)
    threshold_at = {m.group(1): n for n, line in enumerate(lines, 1) if (m := THRESHOLD.match(line))}
    found = []
    for n, line in enumerate(lines, 1):
        if (m := THRESHOLD.match(line)) is not None:
            value = int(m.group(2))
            for other in (value + 1, value - 1):
                if other >= 1:
                    found.append((line, line[:m.start(2)] + str(other) + line[m.end(2):], n))
        elif (s := SYNAPSE.match(line)) is not None and s.group(2) in threshold_at:
            found.append((line, "", threshold_at[s.group(2)]))
    return found


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--file", action="append", choices=list(FILES))
    parser.add_argument("--list", action="store_true", help="one line per mistake")
    args = parser.parse_args()
    rows = []
    for name in args.file or list(FILES):
        spec, circuit = FILES[name]
        base = locations(spec, circuit, None, "")
        assert isinstance(base, dict)
        counts = {"threshold": [0, 0, 0, 0, 0], "deleted synapse": [0, 0, 0, 0, 0]}
        # located, blamed elsewhere, left at the claims, breaks nothing, refused
        for old, new, cause in mistakes((ROOT / circuit).read_text("utf-8")):
            kind = "threshold" if new else "deleted synapse"
            got = locations(spec, circuit, old, new)
            if isinstance(got, str):
                counts[kind][4] += 1
                verdict = f"refused: {got}"
            else:
                moved = sorted({at for oid, at in got.items() if base.get(oid) != at})
                target = f"{Path(circuit).name}:{cause} (caused)"
                blamed = [at for at in moved if at.endswith("(caused)") and at != target]
                index = 3 if not moved else 0 if target in moved else 1 if blamed else 2
                counts[kind][index] += 1
                verdict = {0: f"located at {target}", 1: f"blamed elsewhere: {', '.join(blamed)}",
                           2: f"left at the claims: {', '.join(moved)}", 3: "breaks nothing"}[index]
            if args.list:
                print(f"{name:9} {old.strip():48} -> {new.strip() or '(deleted)':28} {verdict}", flush=True)
        for kind, (located, blamed, left, harmless, refused) in counts.items():
            rows.append(f"| {name} | {kind} | {located} | {blamed} | {left} | {harmless} | {refused} |")
    print("| file | mistake | located at the cause | blamed elsewhere | left at the claims | breaks nothing | refused |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
