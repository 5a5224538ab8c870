"""``bvverify sweep``: a spec's contracts over a grid of bodies and fuzz settings.

:mod:`.grid` parses the axes and makes the cells and their bodies; :mod:`.cell` runs one cell (the
closed loop on the spec's simulated motions and a seeded fuzz run, through the library ``sim`` and
``fuzz`` use); :mod:`.execute` runs the cells serially or on Dask; :mod:`.table` writes the CSV and the
journal a killed sweep resumes from; :mod:`.heatmap` draws the PNG.  The command line is
:mod:`verifier.commands.sweep`.
"""
