"""Record the reconstructions of a spec (``bvverify synth SPEC --alternatives N``, verifier/synth/alternatives.py) as
JSON, so that a test can decide every ``check`` obligation on each of them without counting them again (the
count takes minutes).

    .venv/bin/python benchmarks/record_alternatives.py spec/opportunist.spec tests/data/alternatives/opportunist.json

Writes the circuits' numbers (thresholds; synapses as source, target, signed weight, delay), the counts and
whether the list is complete.  ``--no-count`` records only the committed circuit; ``--also NAME=FILE`` adds the
circuit of a model file (e.g. an earlier committed circuit, from git) under that name.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path

from verifier import model as m
from verifier.lang.loader import load_for_synthesis, load_spec, synthesis_output_path
from verifier.synth.alternatives import alternatives


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("spec")
    parser.add_argument("output")
    parser.add_argument("--cap", type=int, default=16)
    parser.add_argument("--timeout", type=float, default=600.0)
    parser.add_argument("--no-count", action="store_true")
    parser.add_argument("--also", action="append", default=[], metavar="NAME=FILE")
    args = parser.parse_args()
    committed = load_spec(args.spec).circuit
    listed: list[tuple[str, bool, m.Circuit]] = []
    document: dict[str, object] = {"spec": args.spec}
    if args.no_count:
        listed.append(("committed", True, committed))
        document.update(exact=False, reason="not counted (--no-count)", counts=[])
    else:
        found = alternatives(load_for_synthesis(args.spec), committed, args.cap, args.timeout,
                             lambda text: print(text, file=sys.stderr))
        listed += [(r.name, r.committed, r.circuit) for r in found.reconstructions]
        document.update(exact=found.exact, reason=found.reason,
                        counts=[[c.stage, c.after, c.optima, c.exact] for c in found.counts])
    for item in args.also:
        name, _, file = item.partition("=")
        listed.append((name, False, _circuit_from(args.spec, Path(file))))
    document["reconstructions"] = [
        {"name": name, "committed": is_committed, "thresholds": {n.id: n.threshold for n in circuit.neurons},
         "synapses": [[s.source, s.target, s.weight, s.delay] for s in circuit.synapses]}
        for name, is_committed, circuit in listed]
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    Path(args.output).write_text(json.dumps(document, indent=1) + "\n", "utf-8")
    print(f"{len(listed)} circuits recorded, exact: {document['exact']} ({document['reason']})")
    return 0


def _circuit_from(spec: str, circuit_file: Path) -> m.Circuit:
    """The spec's circuit with ``circuit_file`` in place of the committed circuit file (in a copy of the tree)."""
    target = synthesis_output_path(spec)
    assert target is not None
    root = Path(spec).resolve().parent.parent
    with tempfile.TemporaryDirectory() as tmp:
        shutil.copytree(root / "models", Path(tmp) / "models")
        (Path(tmp) / "spec").mkdir()
        shutil.copy(spec, Path(tmp) / "spec")
        shutil.copy(circuit_file, Path(tmp) / target.resolve().relative_to(root))
        return load_spec(Path(tmp) / "spec" / Path(spec).name).circuit


if __name__ == "__main__":
    raise SystemExit(main())
