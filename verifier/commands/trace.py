"""``bvverify trace SPEC ITEM``: impact analysis over the traceability graph."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, TextIO

from verifier.commands.common import EXIT_OK, UsageError, add_models_option

if TYPE_CHECKING:
    from verifier.commands.common import Subparsers

__all__ = ["add_trace_parser", "run_trace"]


def add_trace_parser(subparsers: Subparsers) -> argparse.ArgumentParser:
    """Add the ``trace`` command to ``subparsers``."""
    trace: argparse.ArgumentParser = subparsers.add_parser(
        "trace", help="impact analysis: what an item depends on and what depends on it")
    trace.add_argument("spec")
    trace.add_argument("item", help="an id (neuron 5, output A, requirement FOLLOW, case '(L-,R+)', ...)")
    add_models_option(trace)
    return trace


def run_trace(args: argparse.Namespace, out: TextIO) -> int:
    """Print what the item depends on and what depends on it."""
    from verifier.lang.loader import load_spec
    from verifier.obligations.trace import find_item, impact, split

    vehicle = load_spec(args.spec, models=args.models)
    keys = find_item(vehicle, args.item)
    if not keys:
        raise UsageError(f"bvverify trace: error: {args.spec} has no item {args.item!r}")
    for key in keys:
        kind, name = split(key)
        result = impact(vehicle, key)
        out.write(f"{kind} {name}\n")
        for title, groups in (("depends on", result.depends_on),
                              ("what depends on it (affected if it changes)", result.dependents)):
            out.write(f"  {title}:\n")
            for group, names in groups.items():
                out.write(f"    {group}s: {', '.join(names)}\n")
            if not groups:
                out.write("    nothing\n")
    return EXIT_OK
