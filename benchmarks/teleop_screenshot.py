"""Screenshot of the live teleoperation view (``docs/images/teleop.png``) on an X display.

Runs ``lfdassist teleop --method hindsight --input keyboard`` in a pseudo-terminal, holds
the up and right arrows (the arm moves towards the bottle, the belief shifts away from
uniform) and, after ``AT`` s of motion, grabs the MuJoCo viewer's window with
ImageMagick's ``import``, then quits with ``q``. Needs a display, e.g. a virtual one
(Debian/Ubuntu: ``apt-get install xvfb x11-utils imagemagick``)::

    Xvfb :99 -screen 0 1200x900x24 &
    DISPLAY=:99 .venv/bin/python benchmarks/teleop_screenshot.py docs/images/teleop.png

The viewer opens at 2/3 of the screen, so a 1200x900 screen gives an 800x600 image.
"""

from __future__ import annotations

import os
import pty
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

AT = 1.5
"""Seconds of held keys before the grab."""

KEYS = (b"\x1b[A", b"\x1b[C")
"""Up (front-back +) and right (left-right +) arrows, sent alternately every 20 ms."""


def viewer_window() -> str:
    """X id of the MuJoCo viewer's window (``xwininfo -root -tree``)."""
    tree = subprocess.run(["xwininfo", "-root", "-tree"], capture_output=True, text=True).stdout
    found = re.search(r"^\s*(0x[0-9a-f]+) \"MuJoCo", tree, re.MULTILINE)
    if found is None:
        raise RuntimeError("no MuJoCo window on the display")
    return found.group(1)


def main(out: Path) -> None:
    """Run the teleop, grab its window to ``out`` and print the status line at the grab."""
    exe = Path(sys.executable).with_name("lfdassist")
    master, slave = pty.openpty()
    proc = subprocess.Popen(
        [str(exe), "teleop", "--method", "hindsight", "--input", "keyboard", "--duration", "30"],
        stdin=slave,
        stdout=slave,
        stderr=subprocess.PIPE,
    )
    os.close(slave)
    status: list[str] = []

    def read_status() -> None:
        assert proc.stderr is not None
        fd = proc.stderr.fileno()
        for chunk in iter(lambda: os.read(fd, 4096), b""):
            status.extend(s for s in chunk.decode(errors="replace").split("\r") if s)

    threading.Thread(target=read_status, daemon=True).start()
    try:
        while not any(s.startswith("\x1b[2Kt ") for s in status):  # the loop has started
            if proc.poll() is not None:
                raise RuntimeError("lfdassist teleop ended: " + "".join(status))
            time.sleep(0.05)
        start = time.monotonic()
        k = 0
        while time.monotonic() - start < AT:
            os.write(master, KEYS[k % 2])
            k += 1
            time.sleep(0.02)
        window = viewer_window()
        before = status[-1].removeprefix("\x1b[2K")
        subprocess.run(["import", "-window", window, str(out)], check=True)
        print(f"grabbed {out}; status line before the grab:\n{before}")
        os.write(master, b"q")
        proc.wait(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "teleop.png"))
