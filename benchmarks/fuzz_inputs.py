"""The long run of the hostile-input fuzzer (issue 15): mutated spec, circuit, stimulus, body and
mate files through the command line, one table row per format.

    python benchmarks/fuzz_inputs.py --per-format 10000 --seed 1 [--timeout 10] [--format spec ...]

Each input runs in a forked child with a per-input time limit (a hang is counted and stopped)
and an address-space limit; the mutations and the acceptance rules are in tests/hostile.py.
Failing inputs are written to --keep DIR (default: not kept) for reproduction.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import hostile  # noqa: E402

import verifier.cli  # noqa: E402,F401  (imported once, before forking)


def main() -> int:
    """Fuzz each format; print the table; exit 1 if any input was unacceptable."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--per-format", type=int, default=1000, metavar="N")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--timeout", type=float, default=10.0, metavar="SECONDS", help="per input (default 10)")
    parser.add_argument("--sim-every", type=int, default=4, metavar="K",
                        help="every K-th body/mate input runs `sim` instead of `check` (default 4)")
    parser.add_argument("--format", action="append", choices=list(hostile.FORMATS), help="(repeatable; default all)")
    parser.add_argument("--keep", metavar="DIR", help="write each unacceptable input here")
    args = parser.parse_args()
    rows = []
    print(f"hostile-input fuzz: {args.per_format} inputs per format, seed {args.seed}, {args.timeout:g} s per input",
          flush=True)
    header = "| format | tried | exit 0/1/2/3 | tracebacks | hangs | unlocated or misplaced | other | max RSS MB | max s | total s |"
    for fmt in args.format or list(hostile.FORMATS):
        with tempfile.TemporaryDirectory(prefix=f"bvverify-fuzz-{fmt}-") as scratch:
            tree = hostile.scratch_tree(Path(scratch))
            started = time.monotonic()
            results = hostile.fuzz_format(fmt, args.per_format, args.seed, tree, args.timeout, args.sim_every)
            total = time.monotonic() - started
        outcomes = [o for _, _, o in results]
        problems = [o.problem or "" for o in outcomes]
        codes = "/".join(str(sum(1 for o in outcomes if o.code == c)) for c in range(4))
        tracebacks = sum(1 for p in problems if p == "traceback")
        hangs = sum(1 for o in outcomes if o.hung)
        located = sum(1 for p in problems if p.startswith(("unlocated", "location", "exit 2 without")))
        other = sum(1 for p in problems if p) - tracebacks - hangs - located
        rows.append(f"| {fmt} | {len(outcomes)} | {codes} | {tracebacks} | {hangs} | {located} | {other} | "
                    f"{max(o.max_rss_mb for o in outcomes):.0f} | {max(o.seconds for o in outcomes):.1f} | {total:.0f} |")
        print(rows[-1], flush=True)
        if args.keep:
            keep = Path(args.keep)
            keep.mkdir(parents=True, exist_ok=True)
            for k, (data, argv, outcome) in enumerate(results):
                if outcome.problem:
                    (keep / f"{fmt}-{args.seed}-{k}.input").write_bytes(data)
                    (keep / f"{fmt}-{args.seed}-{k}.txt").write_text(f"{argv}\n{outcome.problem}\n{outcome.stderr}")
    print()
    print(header)
    print("|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    return 1 if any(not row.split(" | ")[3:7] == ["0", "0", "0", "0"] for row in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
