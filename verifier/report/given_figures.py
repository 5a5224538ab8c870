"""Figures a user gives ``report --figure FILE``: read safely, and an SVG made safe to inline.

A given file is read only when it is a regular file (never a FIFO or device: :func:`verifier.text.read_regular`)
of at most :data:`FIGURE_BYTES`.  An SVG must be UTF-8 and well-formed XML (else a located error,
``FILE:LINE:COL``); it is then written out again from its parsed tree (:func:`safe_svg`), keeping only
SVG elements and their plain, ``xlink:`` and ``xml:`` attributes, without ``<script>``,
``<foreignObject>`` and other elements that can run or embed a page, without event-handler attributes
(``on*=``) and without ``javascript:`` links, so that nothing in it runs when the report is opened.
Comments, processing instructions and the document type go; CDATA becomes escaped text.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from verifier.errors import Diagnostic, SpecError
from verifier.model import Span

__all__ = ["FIGURE_BYTES", "FIGURE_SUFFIXES", "GivenFigure", "read_given_figure", "safe_svg"]

FIGURE_BYTES = 20_000_000
"""Largest figure file accepted."""
FIGURE_SUFFIXES = (".svg", ".png", ".jpg", ".jpeg", ".gif")

SVG = "http://www.w3.org/2000/svg"
XLINK = "http://www.w3.org/1999/xlink"
XML = "http://www.w3.org/XML/1998/namespace"

DROPPED_ELEMENTS = frozenset({"script", "foreignobject", "iframe", "object", "embed", "handler", "listener"})
"""Elements (local names, any case) that can run code or embed another page: dropped with their content."""
_ANIMATIONS = frozenset({"set", "animate", "animatetransform", "animatemotion", "animatecolor"})
_LINKS = frozenset({"href", "src", "action", "formaction", "to", "from", "values", "by"})
_SAFE_DATA = re.compile(r"data:image/(png|jpeg|gif|webp)[;,]")
_IGNORED = re.compile(r"[\x00-\x20]+")


@dataclass(frozen=True, slots=True)
class GivenFigure:
    """A figure file read into memory: its name (for the report's alt text and caption), the bytes to
    put in the report (an SVG already made safe), and what was dropped from it."""

    name: str
    suffix: str
    content: bytes
    dropped: tuple[str, ...] = ()


def _local(name: str) -> tuple[str, str]:
    """``(namespace, local name)`` of an ElementTree tag or attribute name."""
    if name.startswith("{"):
        namespace, _, local = name[1:].partition("}")
        return namespace, local
    return "", name


def _unsafe_link(value: str) -> bool:
    compact = _IGNORED.sub("", value).lower()
    if compact.startswith(("javascript:", "vbscript:")):
        return True
    return compact.startswith("data:") and not _SAFE_DATA.match(compact)


def _escape(text: str, attribute: bool = False) -> str:
    text = text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    if attribute:
        text = text.replace('"', "&quot;").replace("\n", "&#10;").replace("\r", "&#13;").replace("\t", "&#9;")
    return text


def _serialize(element: ET.Element, out: list[str], dropped: list[str], root: bool) -> None:
    namespace, local = _local(element.tag)
    lower = local.lower()
    if namespace not in ("", SVG) or lower in DROPPED_ELEMENTS:
        dropped.append(f"<{local}> element")
        return
    if lower in _ANIMATIONS:
        target = (element.get("attributeName") or "").strip().lower()
        if target.startswith("on") or target.split(":")[-1] in _LINKS:
            dropped.append(f"<{local}> of {target}")
            return
    attributes: list[tuple[str, str]] = []
    uses_xlink = False
    for name, value in element.attrib.items():
        space, attr = _local(name)
        if space == XLINK:
            shown, uses_xlink = f"xlink:{attr}", True
        elif space == XML:
            shown = f"xml:{attr}"
        elif space == "":
            shown = attr
        else:
            dropped.append(f"attribute {attr} in namespace {space}")
            continue
        if attr.lower().startswith("on"):
            dropped.append(f"event handler {shown}")
            continue
        if attr.lower() in _LINKS and _unsafe_link(value):
            dropped.append(f"link {shown}={value[:40]!r}")
            continue
        attributes.append((shown, value))
    head = [local]
    if root:
        head.append(f'xmlns="{SVG}"')
        if uses_xlink or any(_local(a)[0] == XLINK for e in element.iter() for a in e.attrib):
            head.append(f'xmlns:xlink="{XLINK}"')
    head += [f'{name}="{_escape(value, attribute=True)}"' for name, value in attributes]
    out.append("<" + " ".join(head))
    children = list(element)
    if element.text is None and not children:
        out.append("/>")
        return
    out.append(">")
    if element.text:
        out.append(_escape(element.text))
    for child in children:
        _serialize(child, out, dropped, root=False)
        if child.tail:
            out.append(_escape(child.tail))
    out.append(f"</{local}>")


def _position(text: str, line: int, byte_column: int) -> tuple[int, int]:
    """A 1-based (line, column in characters) from expat's (line, 0-based column in UTF-8 bytes)."""
    lines = text.split("\n")
    if not 1 <= line <= len(lines):
        return max(1, min(line, len(lines))), 1
    prefix = lines[line - 1].encode("utf-8")[:byte_column].decode("utf-8", errors="ignore")
    return line, len(prefix) + 1


def safe_svg(text: str, shown: str) -> tuple[str, tuple[str, ...]]:
    """``text`` (an SVG file named ``shown``) written again from its parsed tree without anything that
    could run (module docstring), and what was dropped; a located :class:`SpecError` when it is not
    well-formed XML, declares entities, or is not an ``<svg>`` document."""
    entity = text.find("<!ENTITY")
    if entity >= 0:
        before = text[:entity]
        line, column = before.count("\n") + 1, entity - (before.rfind("\n") + 1) + 1
        raise SpecError([Diagnostic(Span(shown, line, column), "the figure declares an XML entity",
                                    ("bvverify inlines SVG figures only without a DTD's entity declarations",))],
                        {shown: text})
    parser = ET.XMLParser()
    try:
        parser.feed(text)
        tree = parser.close()
    except ET.ParseError as error:
        line, column = _position(text, *error.position)
        message = str(error).split(":")[0]
        raise SpecError([Diagnostic(Span(shown, line, column), f"the figure is not well-formed XML: {message}")],
                        {shown: text}) from None
    namespace, local = _local(tree.tag)
    if local != "svg" or namespace not in ("", SVG):
        raise SpecError([Diagnostic(Span(shown, 1, 1), f"the figure's root element is <{local}>, not <svg>")],
                        {shown: text})
    out: list[str] = []
    dropped: list[str] = []
    _serialize(tree, out, dropped, root=True)
    return "".join(out), tuple(dropped)


def read_given_figure(path: Path, shown: str) -> GivenFigure:
    """The figure file ``path`` read and checked (module docstring); a :class:`SpecError` (located where
    the file is wrong) or :class:`OSError` when it cannot be used."""
    from verifier.lang.files import read_source
    from verifier.text import read_regular

    suffix = path.suffix.lower()
    if suffix == ".svg":
        cleaned, dropped = safe_svg(read_source(path, shown, "an SVG figure", limit=FIGURE_BYTES), shown)
        return GivenFigure(path.name, suffix, cleaned.encode("utf-8"), dropped)
    data = read_regular(path, FIGURE_BYTES)
    if len(data) > FIGURE_BYTES:
        raise SpecError([Diagnostic(Span(shown, 1, 1), f"file is larger than the limit of {FIGURE_BYTES} bytes")])
    return GivenFigure(path.name, suffix, data)
