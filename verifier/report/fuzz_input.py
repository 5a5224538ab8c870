"""The ``bvverify fuzz --json`` document that ``report --fuzz FILE`` reads back, checked against its shape.

The report shows the document's numbers, texts and failures; every field it reads is checked here
first (:func:`fuzz_document_problem`), along with the nesting depth and size of the whole, so that a
document of the wrong shape is an error naming the field, never a failure while rendering.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["MAX_DEPTH", "MAX_PROPERTIES", "fuzz_document_problem"]

MAX_DEPTH = 32
"""Deepest nesting of arrays and objects accepted (``fuzz --json`` writes 5 levels)."""
MAX_PROPERTIES = 10_000
"""Most properties one document may list."""
MAX_TEXT = 1_000_000
"""Longest string accepted in one field (characters)."""

_COUNTS = ("examples", "exercised", "passed", "failed", "beyond_body")


def _depth_problem(value: object) -> str | None:
    """Whether ``value`` nests deeper than :data:`MAX_DEPTH` (walked without recursion)."""
    stack: list[tuple[object, int]] = [(value, 1)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, (dict, list)):
            if depth > MAX_DEPTH:
                return f"nested more than {MAX_DEPTH} levels deep"
            children = item.values() if isinstance(item, dict) else item
            stack.extend((child, depth + 1) for child in children)
    return None


def _is_count(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and 0 <= value <= 10**12


def _is_text(value: object, optional: bool = False) -> bool:
    if value is None:
        return optional
    return isinstance(value, str) and len(value) <= MAX_TEXT and "\0" not in value


def _failure_problem(failure: object, where: str) -> str | None:
    if failure is None:
        return None
    if not isinstance(failure, dict):
        return f"{where} is not an object or null"
    if not _is_text(failure.get("message"), optional=True):
        return f"{where}.message is not a string or null"
    if not _is_text(failure.get("motion"), optional=True):
        return f"{where}.motion is not a string or null"
    if not _is_text(failure.get("saved"), optional=True):
        return f"{where}.saved is not a string or null"
    figure = failure.get("figure")
    if figure is not None and (isinstance(figure, bool) or not isinstance(figure, (int, float))
                               or not math.isfinite(figure)):
        return f"{where}.figure is not a finite number or null"
    if not isinstance(failure.get("shrunk", True), bool):
        return f"{where}.shrunk is not true or false"
    return None


def fuzz_document_problem(document: Any) -> str | None:
    """What makes ``document`` (parsed JSON) not a ``bvverify fuzz --json`` document the report can show,
    naming the field; None when it is one."""
    deep = _depth_problem(document)
    if deep is not None:
        return deep
    if not isinstance(document, dict):
        return "the document is not a JSON object"
    if not _is_text(document.get("spec")) or not document["spec"] or len(document["spec"]) > 4096:
        return '"spec" is not a path (a non-empty string without NUL)'
    for key in ("seed", "examples_per_property"):
        if document.get(key) is not None and not _is_count(document[key]):
            return f'"{key}" is not a whole number >= 0'
    properties = document.get("properties")
    if not isinstance(properties, list):
        return '"properties" is not a list'
    if len(properties) > MAX_PROPERTIES:
        return f'"properties" lists more than {MAX_PROPERTIES}'
    for k, item in enumerate(properties):
        where = f"properties[{k}]"
        if not isinstance(item, dict):
            return f"{where} is not an object"
        if not _is_text(item.get("property")) or not _is_text(item.get("status")):
            return f"{where} has no string property and status"
        for key in _COUNTS:
            if not _is_count(item.get(key)):
                return f"{where}.{key} is not a whole number >= 0"
        if not isinstance(item.get("weakly_tested", False), bool):
            return f"{where}.weakly_tested is not true or false"
        expectation = item.get("expectation")
        if expectation is not None and not isinstance(expectation, dict):
            return f"{where}.expectation is not an object or null"
        problem = _failure_problem(item.get("failure"), f"{where}.failure")
        if problem is not None:
            return problem
    return None
