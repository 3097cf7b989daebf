"""``lfdassist demo`` says, before its first run, that the first run loads the kernels.

Without the line the demo was silent for 16 s after its introduction the first time on a
machine (the first run compiles the DMP kernels), where the README promises a few seconds.
"""

from __future__ import annotations

import re

import pytest

from lfdassist.cli import main
from lfdassist.demo import LOAD_NOTE


@pytest.mark.slow
def test_demo_announces_the_loading_before_its_first_table(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["demo"]) == 0
    out = " ".join(capsys.readouterr().out.split())  # rich wraps lines at the width
    note = " ".join(LOAD_NOTE.split())
    assert out.count(note) == 1
    done = re.search(r"the first run is done \(\d+\.\d s\)", out)
    assert done is not None
    assert out.index(note) < done.start() < out.index("user heads for the bottle")
