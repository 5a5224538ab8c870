"""Activity bounds (spec/SEMANTICS.md, *Activity bounds*): ``bvverify check --only bound`` on copies of both
committed specs with a ``bounds`` block appended, beside the import floor (``python -c "import z3, lark,
networkx"``), medians of interleaved runs; and the one-window maxima with their witnesses.

    .venv/bin/python benchmarks/bench_bounds.py [--repeats 5] [--windows 2] [--before CHECKOUT]

Each copy gets the limits at the one-window maxima (proved) and, as the seeded mistake, one copy with the
``potential`` limit one below its maximum (violated, with the exact maximum and its witness).  ``--windows K``
also times ``check --only bound --activity K`` (the opt-in runaway analysis by z3) once per spec.  Prints
figures; no test times anything.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from verifier.concrete import batched as en
from verifier.lang.loader import load_spec
from verifier.model import Quantity
from verifier.concrete.stimulus import situation_text

ROOT = Path(__file__).resolve().parent.parent
SPECS = ("spec/opportunist.spec", "spec/opportunist_repaired.spec")


def timed(argv: list[str], root: Path = ROOT) -> tuple[float, int, str]:
    started = time.perf_counter()
    done = subprocess.run(argv, cwd=root, capture_output=True, text=True, check=False)
    return time.perf_counter() - started, done.returncode, done.stdout


def copy_with_bounds(spec: str, directory: Path, limits: dict[Quantity, int]) -> Path:
    shutil.copytree(ROOT / "models", directory / "models")
    (directory / "spec").mkdir()
    target = directory / "spec" / Path(spec).name
    block = "".join(f"  {q.value} <= {limit}\n" for q, limit in limits.items())
    target.write_text((ROOT / spec).read_text("utf-8") + f"\nbounds {{\n{block}}}\n", "utf-8")
    return target


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--windows", type=int, default=0, help="also time --activity K once per spec")
    parser.add_argument("--before", type=Path, metavar="CHECKOUT",
                        help="also time each command with this checkout's verifier package, interleaved")
    args = parser.parse_args()
    floor: list[float] = []
    rows: list[str] = []
    with tempfile.TemporaryDirectory() as tmp:
        cases = []
        for spec in SPECS:
            vehicle = load_spec(ROOT / spec)
            assert vehicle.stimulus is not None
            found = en.activity_maxima(en.compile_batch(vehicle.circuit), vehicle.stimulus)
            for q in Quantity:
                rows.append(f"  {spec}: one-window maximum of {q.value} = {found.maxima[q]} on "
                            f"{situation_text(en.track_of_codes(vehicle.stimulus, found.witnesses[q]))}")
            exact = dict(found.maxima)
            low = {**exact, Quantity.POTENTIAL: exact[Quantity.POTENTIAL] - 1}
            cases.append((f"{spec} (limits at the maxima)", copy_with_bounds(spec, Path(tmp) / f"{len(cases)}", exact)))
            cases.append((f"{spec} (potential one too low)", copy_with_bounds(spec, Path(tmp) / f"{len(cases)}", low)))
        runs = [(name, path, ROOT) for name, path in cases]
        if args.before is not None:
            runs += [(f"  before: {name}", path, args.before.resolve()) for name, path in cases]
        times: dict[str, list[float]] = {name: [] for name, _, _ in runs}
        codes: dict[str, int] = {}
        for _ in range(args.repeats):
            floor.append(timed([sys.executable, "-c", "import z3, lark, networkx"])[0])
            for name, path, root in runs:
                seconds, code, _ = timed([sys.executable, "-m", "verifier", "check", str(path), "--only", "bound"], root)
                times[name].append(seconds)
                codes[name] = code
        base = statistics.median(floor)
        print(f"{'command':<66} {'median s':>9} {'x floor':>8}  exit")
        print(f"{'import floor (z3, lark, networkx)':<66} {base:>9.3f} {1.0:>8.2f}")
        for name in times:
            median = statistics.median(times[name])
            print(f"{'check --only bound ' + name:<66} {median:>9.3f} {median / base:>8.2f}  {codes[name]}")
        if args.windows:
            for name, path in cases[::2]:
                seconds, code, _ = timed([sys.executable, "-m", "verifier", "check", str(path), "--only", "bound",
                                          "--activity", str(args.windows)])
                print(f"{'check --only bound --activity ' + str(args.windows) + ' ' + name:<66} {seconds:>9.3f} "
                      f"{seconds / base:>8.2f}  {code}  (one run)")
    print(f"({args.repeats} runs each, interleaved)")
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
