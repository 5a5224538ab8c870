"""Benchmark: loading the costliest specs the input limits admit (issue 30: the limits' promise that anything within
them finishes in bounded time and memory, after NEURONS and TOTAL_SOURCE_BYTES were raised and TOTAL_TOKENS added).

Run:  .venv/bin/python benchmarks/bench_limits.py [--old]

Parsing costs per token, not per byte (about 8 us a token for synapse lines, 13 for ``output`` lists and one-cell
table rows, 21 for many-cell table rows, on a quiet machine), so the costliest specs are files of the dearest
statements filling the token budget: a spec of ``output`` lines importing one more file of them, and a spec of
many-cell table rows importing another, each file within SOURCE_BYTES and both together at TOTAL_TOKENS.  Each is
loaded in a child process (``verifier.lang.loader.load_spec``: read, parse, resolve; it then fails on what the spec
lacks, after the whole cost); printed: CPU seconds and the child's peak resident memory.  ``--old`` loads the
costliest spec of the limits before issue 30 too (1,000,000 bytes together, no token limit: two 500 KB files of
``output`` lines), with those limits set in the child.  Nothing here is a test.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from verifier import limits  # noqa: E402
from verifier.lang.parser import count_tokens  # noqa: E402

OUTPUTS = "output a,b,c,d,e,f,g,h,i,j,k\n"
ROWS = "row R: 1 2 3 4 5 6 7 8 9 1 2 3 4 5 | 1 2 3\n"
CHILD = """
import resource, sys, time
from verifier import limits
if sys.argv[2] == "old":
    limits.TOTAL_SOURCE_BYTES, limits.TOTAL_TOKENS = 1_000_000, 10**9
from verifier.errors import SpecError
from verifier.lang.loader import load_spec
started = time.process_time()
try:
    load_spec(sys.argv[1])
    outcome = "loaded"
except SpecError as error:
    outcome = str(error).splitlines()[0][:90]
print(f"{time.process_time() - started:.2f} {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} {outcome}")
"""


def filled(head: str, line: str, tail: str, tokens: int, size: int = limits.SOURCE_BYTES) -> str:
    """``head``, as many ``line``s as keep it within ``tokens`` tokens and ``size`` bytes, ``tail``."""
    count, per = count_tokens(head + tail), count_tokens(line)
    lines = max(0, min((tokens - count) // per, (size - len(head) - len(tail)) // len(line)))
    return head + line * lines + tail


def two_files(directory: Path, line: str, block: str, tokens: int) -> Path:
    """A spec of ``line``s in a ``block`` importing ``part.bvm`` (the same), ``tokens`` tokens together."""
    directory.mkdir(parents=True)
    head = f'vehicle Worst\nimport "part.bvm"\n{block}'
    spec = filled(head, line, "}\n", tokens)
    part = filled(block, line, "}\n", tokens - count_tokens(spec))
    (directory / "worst.spec").write_text(spec, "utf-8")
    (directory / "part.bvm").write_text(part, "utf-8")
    return directory / "worst.spec"


def load(spec: Path, which: str) -> str:
    done = subprocess.run([sys.executable, "-c", CHILD, str(spec), which], cwd=ROOT, capture_output=True, text=True,
                          check=True)
    cpu, peak, outcome = done.stdout.strip().split(" ", 2)
    size = sum(p.stat().st_size for p in spec.parent.iterdir())
    tokens = sum(count_tokens(p.read_text("utf-8")) for p in spec.parent.iterdir())
    return f"{size:>10,} {tokens:>9,} {float(cpu):>7.2f} {int(peak):>9}  {outcome}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--old", action="store_true", help="also the costliest spec of the limits before issue 30")
    args = parser.parse_args()
    print(f"limits: SOURCE_BYTES {limits.SOURCE_BYTES:,}, TOTAL_SOURCE_BYTES {limits.TOTAL_SOURCE_BYTES:,}, "
          f"TOTAL_TOKENS {limits.TOTAL_TOKENS:,}")
    print(f"{'spec (two files)':<44} {'bytes':>10} {'tokens':>9} {'CPU s':>7} {'peak MiB':>9}  outcome")
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp)
        cases = [("output lines at TOTAL_TOKENS", two_files(base / "outputs", OUTPUTS, "circuit {\n", limits.TOTAL_TOKENS),
                  "new"),
                 ("many-cell table rows at TOTAL_TOKENS", two_files(base / "rows", ROWS, "table T {\n  columns a\n",
                                                                    limits.TOTAL_TOKENS), "new")]
        if args.old:
            cases.append(("output lines, old limits (1 MB, no tokens)",
                          two_files(base / "old", OUTPUTS, "circuit {\n", 10**9), "old"))
        for name, spec, which in cases:
            print(f"{name:<44} {load(spec, which)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
