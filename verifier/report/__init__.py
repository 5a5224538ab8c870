"""Reports a reviewer can read: ``bvverify report`` (HTML, Markdown, JSON) and CI formats (JUnit, SARIF).

Layout: :mod:`.data` computes everything a report shows as JSON-ready values (pure, no
files); :mod:`.diagrams` draws the graphviz figures, :mod:`.svg` the hand-drawn ones;
:mod:`.html` and :mod:`.markdown` render; :mod:`.write` puts the files on disk atomically;
:mod:`.ci` writes JUnit XML and SARIF; :mod:`.cli` is the command.
"""
