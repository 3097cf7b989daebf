"""Reaching ROS 1 from a virtual environment, and kinova_msgs generated at run time.

Debian 12 ships ROS 1 (Noetic's Python client, ``rospy``, ``genpy``, ``actionlib`` and
the common message packages) as ``python3-*`` packages in ``/usr/lib/python3/dist-packages``,
which a virtual environment does not see. :func:`ros1` appends that folder (or the one in
``LFDASSIST_ROS1_PATH``) to the *end* of ``sys.path`` on first use, so the environment's
own packages keep priority, and imports the client. A sourced ROS installation
(``PYTHONPATH`` set by ``setup.bash``) is found first and used as it is.

:func:`kinova_msgs` builds the ``kinova_msgs`` types the Gen2 driver (kinova-ros) speaks
from their definitions in ``lfdassist/robot/msg`` with genpy, so no catkin workspace is
needed; the md5 sums are computed by genmsg exactly as catkin computes them, so the
driver accepts the connections.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import os
import sys
from collections.abc import Sequence
from functools import cache
from pathlib import Path
from types import ModuleType, SimpleNamespace
from typing import Any

from lfdassist.errors import LfdassistError

__all__ = ["MSG_DIR", "RosUnavailableError", "kinova_msgs", "ros1"]

MSG_DIR = Path(__file__).with_name("msg")
"""The folder of the kinova_msgs definitions (``.msg``, ``.srv``, ``.action``)."""

_DEFAULT_PATH = "/usr/lib/python3/dist-packages"
_SEPARATOR = "=" * 80


class RosUnavailableError(LfdassistError):
    """The ROS client library (rospy or rclpy) cannot be imported."""


@cache
def ros1() -> SimpleNamespace:
    """The ROS 1 client modules: ``rospy``, ``actionlib``, ``genpy``, the message packages.

    Returns
    -------
    types.SimpleNamespace
        ``rospy``, ``actionlib``, ``genpy``, ``genmsg``, ``geometry_msgs`` (its ``msg``),
        ``sensor_msgs`` (``msg``), ``std_msgs`` (``msg``), ``actionlib_msgs`` (``msg``).

    Raises
    ------
    RosUnavailableError
        If rospy cannot be imported, naming the folder that was tried.
    """
    try:
        import rospy
    except ImportError:
        extra = os.environ.get("LFDASSIST_ROS1_PATH", _DEFAULT_PATH)
        if Path(extra).is_dir():
            _use_ros1_messages(extra)
            if extra not in sys.path:
                sys.path.append(extra)
    try:
        import actionlib
        import actionlib_msgs.msg
        import genmsg
        import genmsg.gentools
        import genmsg.msg_loader
        import genpy
        import genpy.dynamic
        import geometry_msgs.msg
        import rospy
        import sensor_msgs.msg
        import std_msgs.msg
    except ImportError as exc:
        raise RosUnavailableError(
            f"ROS 1 is not available ({exc}); on Debian 12: apt-get install ros-core "
            "python3-rospy python3-genpy python3-actionlib python3-geometry-msgs "
            "python3-sensor-msgs (searched sys.path and "
            f"{os.environ.get('LFDASSIST_ROS1_PATH', _DEFAULT_PATH)})"
        ) from exc
    return SimpleNamespace(
        rospy=rospy,
        actionlib=actionlib,
        genpy=genpy,
        genmsg=genmsg,
        geometry_msgs=geometry_msgs.msg,
        sensor_msgs=sensor_msgs.msg,
        std_msgs=std_msgs.msg,
        actionlib_msgs=actionlib_msgs.msg,
    )


class _Ros1Messages(importlib.abc.MetaPathFinder):
    """Finds the ROS 1 message packages (``*_msgs``) of one folder before any other.

    ROS 2's Python message packages (the ``ros-jazzy-*`` wheels) have the same names
    (``std_msgs``, ``geometry_msgs``, ...) but other contents; in a process that speaks ROS
    1 the folder's packages must win.
    """

    def __init__(self, folder: str) -> None:
        self.folder = folder
        self.names = {
            entry.name
            for entry in Path(folder).iterdir()
            if entry.name.endswith("_msgs") and (entry / "__init__.py").is_file()
        }

    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        if path is None and fullname in self.names:
            return importlib.machinery.PathFinder.find_spec(fullname, [self.folder])
        return None


def _use_ros1_messages(folder: str) -> None:
    """Let ``folder``'s message packages shadow ROS 2's in this process.

    Raises
    ------
    RosUnavailableError
        If a ROS 2 message package of the same name is imported already: one process
        speaks ROS 1 or ROS 2, not both.
    """
    finder = _Ros1Messages(folder)
    clash = sorted(
        n
        for n in finder.names
        if n in sys.modules and not str(getattr(sys.modules[n], "__file__", "")).startswith(folder)
    )
    if clash:
        raise RosUnavailableError(
            f"ROS 1 cannot be used in this process: the ROS 2 message packages "
            f"{', '.join(clash)} are imported already (one process speaks ROS 1 or ROS 2)"
        )
    if not any(isinstance(f, _Ros1Messages) for f in sys.meta_path):
        sys.meta_path.insert(0, finder)


def _own_text(cls: Any) -> str:
    """A generated message class's own definition (its ``_full_text`` before the deps)."""
    return str(cls._full_text).split(_SEPARATOR)[0].rstrip() + "\n"


def _action_texts(name: str, text: str) -> dict[str, str]:
    """The seven message definitions of ``kinova_msgs/<name>`` from its ``.action`` text.

    The expansion is actionlib's: Goal, Result and Feedback are the three parts; the
    ActionGoal, ActionResult and ActionFeedback wrap them with a header and the goal id or
    status; the Action holds the three.
    """
    parts = [p.strip("\n") + "\n" for p in text.split("\n---\n")]
    if len(parts) != 3:
        raise LfdassistError(f"{name}.action: expected 3 parts separated by ---")
    pkg = f"kinova_msgs/{name}"
    return {
        f"{pkg}Goal": parts[0],
        f"{pkg}Result": parts[1],
        f"{pkg}Feedback": parts[2],
        f"{pkg}ActionGoal": (f"Header header\nactionlib_msgs/GoalID goal_id\n{pkg}Goal goal\n"),
        f"{pkg}ActionResult": (
            f"Header header\nactionlib_msgs/GoalStatus status\n{pkg}Result result\n"
        ),
        f"{pkg}ActionFeedback": (
            f"Header header\nactionlib_msgs/GoalStatus status\n{pkg}Feedback feedback\n"
        ),
        f"{pkg}Action": (
            f"{pkg}ActionGoal action_goal\n{pkg}ActionResult action_result\n"
            f"{pkg}ActionFeedback action_feedback\n"
        ),
    }


def _service_class(r: SimpleNamespace, full_name: str, text: str) -> type:
    """A rospy service class (``_type``, ``_md5sum``, request and response classes)."""
    ctx = r.genmsg.MsgContext.create_default()
    spec = r.genmsg.msg_loader.load_srv_from_string(ctx, text, full_name)
    md5 = r.genmsg.gentools.compute_md5(ctx, spec)
    request_text, response_text = text.split("---", 1)
    request = r.genpy.dynamic.generate_dynamic(f"{full_name}Request", request_text.strip())[
        f"{full_name}Request"
    ]
    response = r.genpy.dynamic.generate_dynamic(f"{full_name}Response", response_text.strip())[
        f"{full_name}Response"
    ]
    for cls in (request, response):
        cls._md5sum = md5
    return type(
        full_name.split("/")[1],
        (),
        {
            "_type": full_name,
            "_md5sum": md5,
            "_request_class": request,
            "_response_class": response,
        },
    )


@cache
def kinova_msgs() -> SimpleNamespace:
    """The kinova_msgs types lfdassist uses, generated from ``lfdassist/robot/msg``.

    Returns
    -------
    types.SimpleNamespace
        ``PoseVelocity``, ``FingerPosition``, ``SetFingersPositionAction`` (and its Goal,
        Result, Feedback, ActionGoal, ActionResult, ActionFeedback) and the ``HomeArm``
        service (with ``HomeArmRequest``, ``HomeArmResponse``).

    Raises
    ------
    RosUnavailableError
        If ROS 1 is not available.
    """
    r = ros1()
    texts: dict[str, str] = {
        "std_msgs/Header": _own_text(r.std_msgs.Header),
        "actionlib_msgs/GoalID": _own_text(r.actionlib_msgs.GoalID),
        "actionlib_msgs/GoalStatus": _own_text(r.actionlib_msgs.GoalStatus),
    }
    for path in sorted(MSG_DIR.glob("*.msg")):
        texts[f"kinova_msgs/{path.stem}"] = path.read_text()
    for path in sorted(MSG_DIR.glob("*.action")):
        texts.update(_action_texts(path.stem, path.read_text()))
    classes: dict[str, Any] = {}
    for name, text in texts.items():
        if not name.startswith("kinova_msgs/"):
            continue
        deps = "".join(f"\n{_SEPARATOR}\nMSG: {n}\n{t}" for n, t in texts.items() if n != name)
        classes[name] = r.genpy.dynamic.generate_dynamic(name, text + deps)[name]
    out = SimpleNamespace(**{n.split("/")[1]: c for n, c in classes.items()})
    home = _service_class(r, "kinova_msgs/HomeArm", (MSG_DIR / "HomeArm.srv").read_text())
    out.HomeArm = home
    out.HomeArmRequest = home._request_class  # type: ignore[attr-defined]
    out.HomeArmResponse = home._response_class  # type: ignore[attr-defined]
    return out
