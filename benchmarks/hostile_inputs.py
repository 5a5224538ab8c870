"""The on-demand hostile-input run of issue 29: 10^4 mutated inputs per format (spec, circuit, stimulus,
body, mate), 30 s of CPU per input, counts of exit codes, exit 4s and hangs.

    python benchmarks/hostile_inputs.py [--per-format 10000] [--timeout 30] [--jobs 2] [--deadline SECONDS]
                                        [--table FILE] [--keep DIR] [--format spec ...]

The same run as benchmarks/fuzz_inputs.py (the mutations and the acceptance rules are in tests/hostile.py;
every option of that script is accepted), with issue 29's defaults; the table's columns are the counts
of exit 0/1/2/3, exit 4, tracebacks, hangs (an input stopped at its CPU limit, or blocked for 6 x that of
wall time) and unlocated or misplaced errors.  Exit 1 if any input was unacceptable.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import fuzz_inputs  # noqa: E402

if __name__ == "__main__":
    sys.exit(fuzz_inputs.main(per_format=10_000, timeout=30.0))
