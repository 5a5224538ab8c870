"""The on-demand hostile-input run of issue 29: 10^4 mutated inputs per format (spec, circuit, stimulus,
body, mate, follower), 30 s of CPU per input, counts of exit codes, exit 4s and hangs.

    python benchmarks/hostile_inputs.py [--per-format 10000] [--timeout 30] [--jobs 1] [--deadline SECONDS]
                                        [--seed S] [--table FILE] [--keep DIR] [--format spec ...]

The same run as benchmarks/fuzz_inputs.py (the mutations and the acceptance rules are in tests/hostile.py;
every option of that script is accepted), with issue 29's defaults; the table's columns are the counts
of exit 0/1/2/3, exit 4, tracebacks, hangs (an input stopped at its CPU limit, or blocked for 6 x that of
wall time) and unlocated or misplaced errors.  Exit 1 if any input was unacceptable.

Each input runs the console script's entry point (:func:`verifier.cli.entry`, as ``bvverify ARGV``
does) in a child forked from a process that has imported every module of bvverify and the libraries
it imports lazily (:func:`hostile.warm`): the command line without the interpreter's start-up and the
imports.  Measured on the committed files (CPU time): ``check spec/opportunist.spec`` 0.21 s in a child,
0.40 s as a process; ``sim ... --mate models/mates/suspicious.mate`` 0.37 s and 1.05 s.  On a quiet
machine one worker runs about 10 inputs a second (5 x 10^4 in about 1.5 h).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import fuzz_inputs  # noqa: E402

if __name__ == "__main__":
    sys.exit(fuzz_inputs.main(per_format=10_000, timeout=30.0))
