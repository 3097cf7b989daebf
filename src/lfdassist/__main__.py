"""``python -m lfdassist``."""

import sys

from lfdassist.cli import main

sys.exit(main())
