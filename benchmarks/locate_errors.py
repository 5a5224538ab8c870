"""Are the errors of the hostile inputs at the lines that are wrong?  (issue 15, acceptance: "every
error located at a line in the file that is wrong")

    python benchmarks/locate_errors.py FORMAT COUNT SEED [--every K]

The inputs are those of benchmarks/fuzz_inputs.py (tests/hostile.py, same seed, same order).  Each
is loaded in-process in a scratch tree by the reader of its format -- ``load_body``, ``load_mate``,
or ``load_spec`` of the spec that imports the circuit or stimulus model (parser, imports, resolve;
no solver) -- and every diagnostic is compared with where the input differs from the committed
file (difflib over the lines; a deletion marks the lines either side of it).  A diagnostic is
counted "at a changed line" when it is in the mutated file at such a line; every other is listed,
grouped by its message, with one example input.  Not every listed one is misplaced: an absent key
or ``start`` can only be located where it should have been, and of two duplicate lines the later
is the duplicate.  A load that raises anything but SpecError, or takes over 20 s, is printed too.
A complement to the fuzzer's own judge (which checks that each location lies inside a file), not a
replacement: only the loader runs, not the command.
"""

from __future__ import annotations

import argparse
import collections
import difflib
import os
import signal
import sys
import tempfile
import time
from pathlib import Path
from types import FrameType

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import hostile  # noqa: E402

from verifier.errors import Diagnostic, SpecError  # noqa: E402
from verifier.text import normalise_text  # noqa: E402

MAX_DIFF_LINES = 20_000
"""Inputs with more lines (a line duplicated 50,000 times) are not diffed: every line counts as changed."""


def changed_lines(old: bytes, new: bytes) -> set[int] | None:
    """The 1-based lines of ``new`` that differ from ``old`` (None: too long to compare)."""
    a = normalise_text(old.decode("utf-8", errors="replace")).split("\n")
    b = normalise_text(new.decode("utf-8", errors="replace")).split("\n")
    if len(b) > MAX_DIFF_LINES:
        return None
    changed: set[int] = set()
    for tag, _i1, _i2, j1, j2 in difflib.SequenceMatcher(None, a, b, autojunk=False).get_opcodes():
        if tag in ("replace", "insert"):
            changed.update(range(j1 + 1, j2 + 1))
        elif tag == "delete":
            changed.update((j1, j1 + 1))
    return changed


class _Alarm(Exception):
    pass


def _alarm(_signum: int, _frame: FrameType | None) -> None:
    raise _Alarm


def _load(fmt: str, item: hostile.Input) -> tuple[list[Diagnostic], int | None]:
    """The diagnostics of loading ``item`` (none if it loads) and, for a stimulus model that loads, its window."""
    from verifier.lang.loader import load_spec
    from verifier.sim.mate import load_mate
    from verifier.sim.vehicle import load_body

    try:
        if fmt == "body":
            load_body(item.source)
        elif fmt == "mate":
            load_mate(item.source)
        else:
            stimulus = load_spec(item.argv[1]).stimulus
            return [], stimulus.window if stimulus is not None else None
    except SpecError as error:
        return list(error.diagnostics), None
    return [], None


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("format", choices=list(hostile.FORMATS))
    parser.add_argument("count", type=int)
    parser.add_argument("seed", type=int)
    parser.add_argument("--every", type=int, default=1, metavar="K", help="only every K-th input (default 1)")
    args = parser.parse_args()
    tree = hostile.scratch_tree(Path(tempfile.mkdtemp(prefix="bvverify-locate-")))
    os.chdir(tree)
    signal.signal(signal.SIGALRM, _alarm)
    tally: collections.Counter[str] = collections.Counter()
    elsewhere: collections.Counter[str] = collections.Counter()
    examples: dict[str, str] = {}
    windows: list[tuple[int, int]] = []
    slowest = (0.0, -1)
    for item in hostile.inputs(args.format, args.count, args.seed):
        if item.index % args.every:
            continue
        tally["inputs"] += 1
        original = (hostile.REPO / item.source).read_bytes()
        (tree / item.source).write_bytes(item.data)
        began = time.process_time()
        signal.alarm(20)
        try:
            diagnostics, window = _load(args.format, item)
        except _Alarm:
            print(f"over 20 s: input {item.index}")
            tally["over 20 s"] += 1
            continue
        except Exception as error:  # noqa: BLE001 -- what escapes the reader is what this looks for
            print(f"raised: input {item.index}: {error!r}")
            tally["raised"] += 1
            continue
        finally:
            signal.alarm(0)
            (tree / item.source).write_bytes(original)
            spent = time.process_time() - began
            slowest = max(slowest, (spent, item.index))
        if window is not None and window > 16:
            windows.append((item.index, window))
        tally["rejected" if diagnostics else "loaded"] += 1
        changed = changed_lines(original, item.data) if diagnostics else None
        for d in diagnostics:
            tally["errors"] += 1
            if d.span is None:
                key = "unlocated: " + d.message[:60]
            elif os.path.normpath(d.span.file) != os.path.normpath(item.source):
                key = f"in {d.span.file}: " + " ".join(w for w in d.message.split() if not any(c.isdigit() for c in w))[:60]
            elif changed is None or d.span.line in changed:
                tally["errors at a changed line"] += 1
                continue
            else:
                key = "at an unchanged line: " + " ".join(w for w in d.message.split()
                                                          if not any(c.isdigit() for c in w))[:70]
            elsewhere[key] += 1
            examples.setdefault(key, f"input {item.index}, {d.span}: {d.message[:150]}")
    print(f"{args.format}, seed {args.seed}: " + ", ".join(f"{k} {v}" for k, v in tally.items())
          + f"; slowest load {slowest[0]:.2f} s of CPU (input {slowest[1]})")
    for key, n in elsewhere.most_common():
        print(f"{n:6d}  {key}\n        e.g. {examples[key]}")
    if windows:
        print(f"stimulus models that load with a window over 16 ({len(windows)}): "
              + ", ".join(f"input {k} (window {w})" for k, w in windows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
