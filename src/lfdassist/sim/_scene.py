"""The MuJoCo scene of a layout: the Mico model plus the table, the bottle, cup and bowl.

The arm comes from ``assets/m1n6s200.xml``; the rest is generated here from a
:class:`~lfdassist.tasks.SceneLayout`, so that any layout (sizes included) gives its own
model. The cup and the bowl are static (their walls are 24 thin boxes, so the stream and
the bottle can go inside); the bottle is a free body with a weld to the hand that the
world switches on when the fingers close on it.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from importlib import resources

import numpy as np

from lfdassist.tasks import Container, SceneLayout

__all__ = ["ARM_MODEL", "scene_xml"]

ARM_MODEL = "m1n6s200.xml"
"""File name of the arm model in ``lfdassist/sim/assets``."""

ORANGE = "0.95 0.45 0.08 1"
BLUE = "0.12 0.30 0.80 1"
WHITE = "0.93 0.93 0.90 1"
_SCENE_BITS = {"contype": "1", "conaffinity": "0"}
_WALLS = 24


def _sub(parent: ET.Element, tag: str, **attrs: str) -> ET.Element:
    return ET.SubElement(parent, tag, attrs)


def _fmt(values: np.ndarray | list[float] | tuple[float, ...]) -> str:
    return " ".join(f"{float(v):.6g}" for v in values)


def _container(parent: ET.Element, name: str, box: Container, rgba: str) -> None:
    body = _sub(parent, "body", name=name, pos=_fmt([box.xy[0], box.xy[1], 0.0]))
    wall = 0.004
    _sub(
        body,
        "geom",
        name=f"{name}_bottom",
        type="cylinder",
        size=_fmt([box.radius + wall, wall / 2]),
        pos=_fmt([0, 0, wall / 2]),
        rgba=rgba,
        **_SCENE_BITS,
    )
    half_len = (box.radius + wall) * np.tan(np.pi / _WALLS) + 1e-4
    for k in range(_WALLS):
        a = 2.0 * np.pi * k / _WALLS
        r = box.radius + wall / 2
        _sub(
            body,
            "geom",
            name=f"{name}_wall_{k}",
            type="box",
            size=_fmt([wall / 2, half_len, box.height / 2]),
            pos=_fmt([r * np.cos(a), r * np.sin(a), box.height / 2]),
            euler=_fmt([0, 0, a]),
            rgba=rgba,
            **_SCENE_BITS,
        )


def scene_xml(layout: SceneLayout) -> str:
    """MJCF text of the whole scene for ``layout``.

    Parameters
    ----------
    layout : SceneLayout

    Returns
    -------
    str
        A complete MJCF model: the arm (bodies ``link_base`` ... ``link_6``, fingers, site
        ``end_effector``), ``table``, ``bottle`` (free), ``cup``, ``bowl``, spot markers
        ``spot_<name>``, the weld ``grasp`` and the cameras ``overview`` and ``side``.
    """
    arm = resources.files("lfdassist.sim").joinpath("assets").joinpath(ARM_MODEL).read_text()
    root = ET.fromstring(arm)
    root.set("model", "lfdassist_mico_table")
    visual = ET.Element("visual")
    _sub(visual, "headlight", ambient="0.35 0.35 0.35", diffuse="0.5 0.5 0.5")
    _sub(visual, "quality", shadowsize="2048")
    _sub(visual, "global", offwidth="1280", offheight="960")
    root.insert(1, visual)
    asset = ET.Element("asset")
    _sub(
        asset, "texture", name="floor", type="2d", builtin="checker", width="256",
        height="256", rgb1="0.55 0.57 0.60", rgb2="0.48 0.50 0.53",
    )  # fmt: skip
    _sub(asset, "material", name="floor", texture="floor", texrepeat="6 6")
    _sub(
        asset, "texture", name="wood", type="2d", builtin="flat", width="64", height="64",
        rgb1="0.62 0.48 0.34", rgb2="0.62 0.48 0.34",
    )  # fmt: skip
    _sub(asset, "material", name="wood", texture="wood", specular="0.1")
    root.insert(2, asset)

    world = root.find("worldbody")
    assert world is not None
    _sub(world, "light", pos="0.4 -0.6 1.8", dir="-0.1 0.3 -1", diffuse="0.6 0.6 0.6")
    _sub(
        world, "geom", name="floor", type="plane", size="3 3 0.1", pos="0 0 -0.75",
        material="floor", **_SCENE_BITS,
    )  # fmt: skip
    _sub(
        world, "geom", name="table", type="box", size="0.45 0.6 0.02", pos="0.33 0 -0.02",
        material="wood", **_SCENE_BITS,
    )  # fmt: skip
    for sx in (-0.08, 0.74):
        for sy in (-0.55, 0.55):
            _sub(
                world, "geom", type="box", size="0.025 0.025 0.365",
                pos=_fmt([sx, sy, -0.405]), material="wood", contype="0", conaffinity="0",
            )  # fmt: skip
    _sub(
        world, "camera", name="overview", mode="targetbody", target="link_base",
        pos="1.35 -0.95 0.95",
    )  # fmt: skip
    _sub(world, "camera", name="side", pos="0.45 -1.25 0.45", xyaxes="1 0 0 0 0.35 1")

    bottle = layout.bottle
    body = _sub(
        world, "body", name="bottle", pos=_fmt([bottle.xy[0], bottle.xy[1], 0.0]),
        euler=_fmt([0, 0, bottle.yaw]),
    )  # fmt: skip
    _sub(body, "freejoint", name="bottle")
    neck = 0.035
    shoulder = bottle.height - neck
    bits = {"contype": "4", "conaffinity": "3", "friction": "1 0.01 0.001"}
    _sub(
        body, "geom", name="bottle_body", type="cylinder",
        size=_fmt([bottle.radius, shoulder / 2]), pos=_fmt([0, 0, shoulder / 2]), rgba=ORANGE,
        mass="0.3", **bits,
    )  # fmt: skip
    _sub(
        body, "geom", name="bottle_neck", type="cylinder",
        size=_fmt([0.45 * bottle.radius, neck / 2]), pos=_fmt([0, 0, shoulder + neck / 2]),
        rgba="0.95 0.95 0.95 1", mass="0.005", **bits,
    )  # fmt: skip
    _container(world, "cup", layout.cup, BLUE)
    _container(world, "bowl", layout.bowl, WHITE)
    for name, pose in layout.spot_poses().items():
        _sub(
            world, "geom", name=f"spot_{name}", type="cylinder",
            size=_fmt([bottle.radius + 0.01, 0.0005]),
            pos=_fmt([pose.position[0], pose.position[1], 0.0006]),
            rgba="0.2 0.7 0.3 0.5" if name == "bottle_spot" else "0.5 0.5 0.5 0.4",
            contype="0", conaffinity="0", group="1",
        )  # fmt: skip

    equality = _sub(root, "equality")
    _sub(
        equality, "weld", name="grasp", body1="link_6", body2="bottle", active="false",
        solref="0.005 1",
    )  # fmt: skip
    return ET.tostring(root, encoding="unicode")
