"""``python -m verifier`` is ``bvverify``."""

from verifier.cli import entry

entry()
