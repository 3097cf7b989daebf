"""``python -m lfdassist``."""

from lfdassist.cli import run

run()
