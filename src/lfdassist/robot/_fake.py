"""What both fake drivers share: a held twist integrated at 100 Hz, a record, freeze/thaw.

:class:`~lfdassist.robot.Ros1FakeDriver` and :class:`~lfdassist.robot.Ros2FakeDriver`
differ in their middleware (topics, messages, the finger action); the arm they stand in
for is this one. At 100 Hz (:data:`lfdassist.sim.DT`) it integrates the newest twist into
the pose (a twist older than ``hold`` s counts as zero, so the arm stops when the commands
stop) and publishes the state, unless the state is frozen (:meth:`FakeArm.freeze`), in
which case it keeps integrating the commands but publishes nothing: the robot's state goes
stale while the arm still moves.

The record is a CSV file with one line per received command, ``twist,t,vx,vy,vz,wx,wy,wz``
(and whatever else a driver writes, e.g. ROS 1's ``fingers,t,f1,f2,f3``), ``t`` from
:func:`time.monotonic` in s, and a ``frozen,t`` line when the state freezes, ``t`` the
moment the last state was published before it.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from lfdassist.robot._backend import wait_tick
from lfdassist.sim import DT
from lfdassist.spatial import Pose, integrate_twist

__all__ = ["FakeArm"]


class FakeArm:
    """The arm behind a fake driver: the held twist, the pose, the record, the thread.

    A driver calls :meth:`_take_twist` from its command callback, implements
    :meth:`_publish` (and, for more state than the pose, extends :meth:`_advance`), and
    calls :meth:`_start` when its publishers exist and :meth:`_close_arm` when it closes.

    Parameters
    ----------
    start : Pose
        The pose it starts in.
    hold : float
        How long one command is applied, s.
    record : path, optional
        The CSV record (appended to); None: no record.
    """

    def __init__(self, start: Pose, hold: float, record: str | Path | None) -> None:
        self.pose = start
        self.hold = float(hold)
        self.commands = 0
        """Commands received."""
        self._twist = np.zeros(6)
        self._twist_time = -math.inf
        self._lock = threading.Lock()
        self._record: TextIO | None = open(record, "a") if record is not None else None  # noqa: SIM115
        self._record_lock = threading.Lock()
        self._frozen = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="fake-driver", daemon=True)

    def freeze(self) -> None:
        """Stop publishing the state while still taking commands.

        The first state not published writes ``frozen,t`` into the record, ``t`` the
        moment (monotonic, s) the last one was published.
        """
        self._frozen.set()

    def thaw(self) -> None:
        """Publish the state again (after :meth:`freeze`)."""
        self._frozen.clear()

    def _write(self, kind: str, t: float, values: Sequence[float] | np.ndarray = ()) -> None:
        """Append ``kind,t,values...`` to the record (if any)."""
        if self._record is not None:
            line = ",".join([kind, repr(t), *(repr(float(v)) for v in values)])
            with self._record_lock:
                self._record.write(line + "\n")
                self._record.flush()

    def _take_twist(self, twist: np.ndarray, now: float) -> None:
        """Hold ``twist`` (shape (6,), m/s and rad/s) from ``now`` (monotonic, s) and record it."""
        with self._lock:
            self._twist, self._twist_time = twist, now
            self.commands += 1
        self._write("twist", now, twist)

    def _advance(self, now: float) -> Any:
        """One period (called under the lock): integrate the held twist; the state to publish.

        Parameters
        ----------
        now : float
            Monotonic time, s.

        Returns
        -------
        Any
            What :meth:`_publish` gets: here the pose.
        """
        v = self._twist if now - self._twist_time <= self.hold else np.zeros(6)
        self.pose = integrate_twist(self.pose, v, DT)
        return self.pose

    def _publish(self, state: Any) -> None:
        """Publish the state :meth:`_advance` returned."""
        raise NotImplementedError

    def _running(self) -> bool:
        """Whether the thread goes on (a driver may add its middleware's shutdown)."""
        return not self._stop.is_set()

    def _run(self) -> None:
        next_tick = time.monotonic()
        published = -math.inf  # when the last state went out
        frozen = False
        while self._running():
            now = time.monotonic()
            with self._lock:
                state = self._advance(now)
            if self._frozen.is_set():
                if not frozen:
                    self._write("frozen", published)
                frozen = True
            else:
                frozen = False
                published = time.monotonic()
                self._publish(state)
            next_tick = wait_tick(next_tick, DT)

    def _start(self) -> None:
        self._thread.start()

    def _close_arm(self) -> None:
        """Stop the thread (waiting up to 1 s) and close the record."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=1.0)
        if self._record is not None:
            self._record.close()
            self._record = None
