"""The report's figures show their text: every internal reference of index.html resolves inside the page.

Regression for issue 13: the report prefixed every inlined SVG ``id`` but not the references to
them (``xlink:href="#glyph"``, ``url(#clip)``), so matplotlib's text (drawn as ``<use>`` of glyph
paths) vanished from the simulation figures.  The screenshot test renders one figure in headless
Chromium twice, inlined as the report inlines it and as the standalone file, and compares pixels;
it is skipped, saying so, where Debian's ``chromium`` is not installed.  (The trajectory figures are
hand-drawn SVG since issue 16 and define no ids; the graphviz diagrams, the rasters' titles and the
page's own links still do, so the reference test keeps something to resolve.)
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import html5lib
import pytest

from verifier.report import diagrams
from verifier.report.write import figure_markup

ROOT = Path(__file__).resolve().parent.parent
REPORTS = [ROOT / "reports" / "Opportunist" / "index.html", ROOT / "reports" / "OpportunistRepaired" / "index.html"]
URL = re.compile(r"url\(\s*#([^)\s]*)\s*\)")
ARIA = ("aria-labelledby", "aria-describedby")


def dangling_references(page: str) -> tuple[list[str], list[str], int]:
    """(references to ids the page does not define, ids defined twice, number of references)."""
    document = html5lib.parse(page, namespaceHTMLElements=False)
    ids: list[str] = [el.attrib["id"] for el in document.iter() if "id" in el.attrib]
    defined = set(ids)
    duplicates = sorted({i for i in ids if ids.count(i) > 1}) if len(defined) != len(ids) else []
    references: list[str] = []
    for el in document.iter():
        for name, value in el.attrib.items():
            local = name.rsplit("}", 1)[-1]
            if local == "href" and value.startswith("#"):
                references.append(value[1:])
            elif local in ARIA:
                references.extend(value.split())
            references.extend(URL.findall(value))
        if el.tag.rsplit("}", 1)[-1] == "style" and el.text:
            references.extend(URL.findall(el.text))
    return [r for r in references if r not in defined], duplicates, len(references)


@pytest.mark.parametrize("path", REPORTS, ids=lambda p: p.parent.name)
def test_every_internal_reference_of_a_committed_report_resolves(path: Path) -> None:
    page = path.read_text("utf-8")
    dangling, duplicates, count = dangling_references(page)
    assert count > 50  # the table of contents, the obligation links, the rasters' and diagrams' labels
    assert not dangling, f"{len(dangling)} of {count} references dangle, e.g. {sorted(set(dangling))[:5]}"
    assert not duplicates, f"ids defined twice: {duplicates[:5]}"


def test_the_check_catches_a_dangling_reference() -> None:
    page = ('<!DOCTYPE html><html><head><title>t</title></head><body><a href="#here">x</a>'
            '<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink">'
            '<defs><path id="g" d="M0 0"/></defs><use xlink:href="#f"/><rect clip-path="url(#c)"/></svg>'
            '<p id="here">y</p></body></html>')
    assert dangling_references(page)[0] == ["f", "c"]


def test_clean_svg_prefixes_ids_and_the_references_to_them() -> None:
    svg = ('<?xml version="1.0"?>\n<svg xmlns:xlink="http://www.w3.org/1999/xlink"><defs><path id="g1" d="M0 0"/>'
           '<clipPath id="c1"><rect/></clipPath></defs><use xlink:href="#g1"/><use href="#g1"/>'
           '<path clip-path="url(#c1)" style="clip-path: url( #c1 )"/><a xlink:href="#elsewhere"/></svg>')
    cleaned = diagrams.clean_svg(svg, "fig")
    assert 'id="fig-g1"' in cleaned and 'id="fig-c1"' in cleaned
    assert cleaned.count('href="#fig-g1"') == 2 and cleaned.count("url(#fig-c1)") == 2
    assert 'xlink:href="#elsewhere"' in cleaned  # not an id of this SVG: left alone
    assert "<?xml" not in cleaned


def _screenshot(chromium: str, page: Path, png: Path, size: tuple[int, int]) -> None:
    subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                    f"--window-size={size[0]},{size[1]}", f"--screenshot={png}", page.as_uri()],
                   check=True, capture_output=True, timeout=120)


def test_an_inlined_simulation_figure_looks_like_the_standalone_file(tmp_path: Path) -> None:
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("headless Chromium is not installed (Debian: apt-get install chromium); "
                    "the reference test above still guards the figures' text")
    import numpy as np
    from PIL import Image

    figure = ROOT / "reports" / "Opportunist" / "figure-1.svg"
    body = '<body style="margin:0;background:#fff">{}</body>'
    inline = tmp_path / "inline.html"
    inline.write_text("<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>i</title></head>"
                      + body.format(figure_markup(figure, "figure-1")) + "</html>", "utf-8")
    standalone = tmp_path / "standalone.html"
    shutil.copy(figure, tmp_path / "figure.svg")
    standalone.write_text("<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>s</title></head>"
                          + body.format('<img src="figure.svg" style="display:block" alt="f">') + "</html>", "utf-8")
    shots = []
    for page in (inline, standalone):
        png = page.with_suffix(".png")
        _screenshot(chromium, page, png, (640, 640))
        shots.append(np.asarray(Image.open(png).convert("L"), dtype=np.int16))
    inked = [int((shot < 128).sum()) for shot in shots]
    assert inked[1] > 1000, "the standalone figure rendered blank: the comparison would prove nothing"
    differing = int((abs(shots[0] - shots[1]) > 64).sum())
    # without the fix the inlined figure loses every label, tick and legend entry (thousands of pixels)
    assert differing < 0.002 * shots[0].size, (differing, inked)
