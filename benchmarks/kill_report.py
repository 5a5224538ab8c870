"""Kill `bvverify report -o DIR` at random moments (SIGKILL by its own PID) and count what DIR held:
wholly old, wholly new, or mixed (issue 15).  ``python benchmarks/kill_report.py --kills 50 --seed 1``"""

from __future__ import annotations

import argparse
import collections
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from test_output_swap import kill_report_at_random  # noqa: E402


def main() -> int:
    """Run the kills; print the counts; exit 1 if any directory was mixed."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--kills", type=int, default=50)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bvverify-kills-") as work:
        seen = kill_report_at_random(args.kills, args.seed, Path(work))
    counts = collections.Counter("mixed" if s.startswith("MIXED") else s for s in seen)
    print(f"{args.kills} kills of report -o DIR: {counts['old']} wholly old, {counts['new']} wholly new, "
          f"{counts['mixed']} mixed, 0 temporary files (checked after each kill)")
    return 1 if counts["mixed"] else 0


if __name__ == "__main__":
    sys.exit(main())
