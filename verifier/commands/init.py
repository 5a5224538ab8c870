"""``bvverify init NAME``: write a new, checkable vehicle project."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from verifier.commands.common import EXIT_OK, UsageError

if TYPE_CHECKING:
    from verifier.commands.common import Subparsers

__all__ = ["add_init_parser", "run_init"]


def add_init_parser(subparsers: Subparsers) -> argparse.ArgumentParser:
    """Add the ``init`` command to ``subparsers``."""
    init: argparse.ArgumentParser = subparsers.add_parser(
        "init", help="write a new vehicle project NAME/ that `check` accepts as written",
        description="Write NAME/<name>.spec and NAME/models/ (stimulus model, circuit numbers, simulation body, one "
                    "mate motion): the smallest vehicle for which every obligation holds. Then: bvverify check "
                    "NAME/<name>.spec")
    init.add_argument("name", help="the vehicle's name (a letter, then letters, digits or _); also the directory")
    return init


def run_init(args: argparse.Namespace, out: TextIO) -> int:
    """Write the skeleton project; return 0."""
    from verifier.lang.loader import display_path
    from verifier.lang.scaffold import check_name, skeleton_files, write_skeleton

    problem = check_name(args.name)
    if problem is not None:
        raise UsageError(f"bvverify init: error: {problem}")
    target = Path(args.name)
    if target.exists() and (not target.is_dir() or any(target.iterdir())):
        raise UsageError(f"bvverify init: error: {display_path(target)} exists and is not an empty directory")
    try:
        write_skeleton(target, args.name)
    except OSError as error:
        raise UsageError(f"bvverify init: error: cannot write {display_path(target)}: {error.strerror or error}") from None
    spec = target / next(iter(skeleton_files(args.name)))
    out.write(f"wrote {display_path(target)}/ ({len(skeleton_files(args.name))} files)\n"
              f"next: bvverify check {display_path(spec)}\n")
    return EXIT_OK
