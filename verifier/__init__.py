"""bvverify: formal verification of Braitenberg vehicles driven by spiking neural networks.

The package's folders are its layers (:data:`LAYERS`, bottom to top): a module imports only from its own
layer or a lower one, never in a circle, and only the command line prints or decides exit codes
(tests/test_layering.py reads this tuple; README, *Architecture*, and docs/ARCHITECTURE.md say what each
folder is for).
"""

__version__ = "0.1.0"

LAYERS: tuple[str, ...] = (
    "vocabulary",   # the modules at the top of verifier/ (but api, cli and __main__): the types every layer shares
    "concrete",     # the concrete semantics, no solver: interpreter, batched enumeration, stimulus, logic, patterns
    "smt",          # the same semantics as z3 terms
    "lang",         # spec text and files -> a checked Vehicle: grammar, parser, resolve, loader, scaffold
    "nir",          # a circuit as a NIR graph and a NIR graph back as a circuit (export --nir, import-nir)
    "sim",          # the closed loop: body, mate motions, perception, runs, contracts on simulated motions
    "fuzz",         # mate motions searched (Hypothesis) and sampled (statistical model checking)
    "obligations",  # what a spec claims and how each claim is decided: both engines, trace, bounds, diagnose
    "synth",        # circuits reconstructed from a table, and the alternatives among equal optima
    "report",       # every rendering of results: terminal, JSON, HTML, Markdown, SARIF, JUnit, figures
    "sweep",        # grids of design and motion parameters run as cells (serial or on Dask)
    "api",          # verifier.api: the library behind the command line
    "commands",     # verifier/commands/, verifier.cli and verifier.__main__: parsing, printing, exit codes
)
"""The layers, bottom to top: ``vocabulary`` is the top-level modules, ``api`` the module ``verifier.api``,
``commands`` the folder with ``verifier.cli`` and ``verifier.__main__``; every other name is a folder."""
