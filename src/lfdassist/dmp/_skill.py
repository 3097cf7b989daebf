"""Skills: a pose DMP whose goal is stored relative to the target object's frame.

The final end-effector pose of each demonstration, expressed in the frame of the object it
was demonstrated on, is the skill's goal. Applying the skill to any candidate object gives
that object's goal pose, so a reach demonstrated on the bottle also yields goals at the cup
and at the bowl. Skills are saved as versioned JSON files.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from lfdassist._atomic import write_text_atomic
from lfdassist.dmp._basis import MAX_BASIS, BasisFunctions
from lfdassist.dmp._gains import DMPGains
from lfdassist.dmp._generalisation import MODES, check_mode
from lfdassist.dmp._orientation import QuaternionDMP
from lfdassist.dmp._pose_dmp import PoseDMP
from lfdassist.dmp._position import PositionDMP
from lfdassist.dmp._promp import DEFAULT_PROMP_BASIS, ProMP
from lfdassist.errors import InvalidInputError, SkillFileError
from lfdassist.spatial import Pose, mean_quaternion

__all__ = ["SKILL_FORMAT", "SKILL_VERSION", "Demonstration", "Skill", "fit_skill"]

SKILL_FORMAT = "lfdassist-skill"
SKILL_VERSION = 1


class Demonstration(Protocol):
    """What :func:`fit_skill` reads of a demonstration (``lfdassist.io.Trajectory`` fits).

    Attributes
    ----------
    t : numpy.ndarray, shape (N,)
        s.
    position : numpy.ndarray, shape (N, n)
        m.
    orientation : numpy.ndarray, shape (N, 4) or None
    target : Pose or None
        Pose of the object the demonstration was made towards.
    """

    @property
    def t(self) -> np.ndarray: ...
    @property
    def position(self) -> np.ndarray: ...
    @property
    def orientation(self) -> np.ndarray | None: ...
    @property
    def target(self) -> Pose | None: ...


@dataclass(frozen=True, eq=False)
class Skill:
    """A learned motion skill.

    Parameters
    ----------
    dmp : PoseDMP
        The motion model.
    goal_in_object : Pose or None
        Goal of the movement in the target object's frame; ``None`` when the skill was
        learned without a target, in which case a candidate's own pose is the goal.
    demo_start, demo_goal : Pose
        Mean start and goal of the demonstrations (base frame).
    name : str, optional
    promp : ProMP or None, optional
        The distribution of the demonstrations' positions (:class:`ProMP`), learned from
        the same demonstrations; the goal predictor ``promp`` needs it.
    """

    dmp: PoseDMP
    goal_in_object: Pose | None
    demo_start: Pose
    demo_goal: Pose
    name: str = "skill"
    promp: ProMP | None = None

    @property
    def duration(self) -> float:
        """``T``: mean demonstration duration, s."""
        return self.dmp.tau

    @property
    def has_orientation(self) -> bool:
        """Whether the skill moves orientation as well as position."""
        return self.dmp.orientation is not None

    def goal_for(self, target: Pose) -> Pose:
        """End-effector goal pose when the skill is applied to an object at ``target``.

        Parameters
        ----------
        target : Pose
            The object's pose; a position-only object counts as unrotated.

        Returns
        -------
        Pose
            With an orientation exactly when the skill has one.
        """
        if target.dim != self.dmp.dim:
            raise InvalidInputError(
                f"skill {self.name!r}: target is {target.dim}-D, the skill is {self.dmp.dim}-D"
            )
        goal = target if self.goal_in_object is None else target.compose(self.goal_in_object)
        if not self.has_orientation:
            return Pose(goal.position)
        orientation = (
            goal.orientation if goal.orientation is not None else self.demo_goal.quaternion
        )
        return Pose(goal.position, orientation)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description of the skill (the file format)."""
        pos = self.dmp.position
        ori = self.dmp.orientation
        gains = pos.gains
        return {
            "format": SKILL_FORMAT,
            "version": SKILL_VERSION,
            "name": self.name,
            "mode": pos.mode,
            "duration": pos.tau,
            "gains": {"alpha_z": gains.alpha_z, "beta_z": gains.beta_z, "alpha_x": gains.alpha_x},
            "basis": {"centers": pos.basis.centers.tolist(), "widths": pos.basis.widths.tolist()},
            "position": _dmp_dict(pos.weights, pos.ref_start, pos.ref_goal),
            "orientation": None
            if ori is None
            else _dmp_dict(ori.weights, ori.ref_start, ori.ref_goal),
            "goal_in_object": None
            if self.goal_in_object is None
            else _pose_dict(self.goal_in_object),
            "demo_start": _pose_dict(self.demo_start),
            "demo_goal": _pose_dict(self.demo_goal),
        } | ({} if self.promp is None else {"promp": self.promp.to_dict()})

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the skill as JSON, atomically (a crash leaves any old file intact)."""
        write_text_atomic(path, json.dumps(self.to_dict(), indent=1) + "\n")

    @classmethod
    def from_dict(cls, data: Any, source: str = "<skill>") -> Skill:
        """Rebuild a skill from :meth:`to_dict` output; errors name ``source`` and the key.

        Every array's shape and every scalar's range is checked: the gains and the
        ``duration`` are positive, the basis has 2 to :data:`~lfdassist.dmp.MAX_BASIS`
        centres in ``(0, 1]`` with positive widths, the weights have one row per basis
        function, and every start, goal and pose has the skill's dimension (3 and a
        non-zero quaternion for skills with orientation).

        Raises
        ------
        SkillFileError
            One line naming ``source`` and the key that is wrong.
        """
        reader = _Reader(data, source)
        fmt = reader.get("format", str)
        if fmt != SKILL_FORMAT:
            raise SkillFileError(f"{source}: key 'format': expected {SKILL_FORMAT!r}, got {fmt!r}")
        version = reader.get("version", int)
        if version != SKILL_VERSION:
            raise SkillFileError(
                f"{source}: key 'version': this lfdassist reads version {SKILL_VERSION}, "
                f"got {version}"
            )
        mode_text = reader.get("mode", str)
        if mode_text not in MODES:
            raise SkillFileError(
                f"{source}: key 'mode': expected one of {', '.join(MODES)}, got {mode_text!r}"
            )
        mode = check_mode(mode_text)
        name = reader.get("name", str) if "name" in data else "skill"
        g = reader.get("gains", dict)
        alpha_z, beta_z, alpha_x = (
            reader.positive(g, f"gains.{k}", k) for k in ("alpha_z", "beta_z", "alpha_x")
        )
        gains = DMPGains(alpha_z, beta_z, alpha_x)
        tau = reader.positive(data, "duration", "duration")
        b = reader.get("basis", dict)
        centers = reader.array(b, "basis.centers", "centers", (None,))
        if not 2 <= centers.size <= MAX_BASIS:
            raise SkillFileError(
                f"{source}: key 'basis.centers': expected 2 to {MAX_BASIS} centres, "
                f"got {centers.size}"
            )
        if not np.all((centers > 0) & (centers <= 1)):
            raise SkillFileError(
                f"{source}: key 'basis.centers': expected phases in (0, 1], got values from "
                f"{centers.min():g} to {centers.max():g}"
            )
        widths = reader.array(b, "basis.widths", "widths", (centers.size,))
        if not np.all(widths > 0):
            raise SkillFileError(f"{source}: key 'basis.widths': expected positive widths")
        basis = BasisFunctions(centers, widths)
        p = reader.get("position", dict)
        weights = reader.array(p, "position.weights", "weights", (basis.size, None))
        dim = weights.shape[1]
        if dim < 1:
            raise SkillFileError(f"{source}: key 'position.weights': expected at least 1 column")
        position = PositionDMP(
            weights,
            basis,
            tau,
            reader.array(p, "position.ref_start", "ref_start", (dim,)),
            reader.array(p, "position.ref_goal", "ref_goal", (dim,)),
            mode,
            gains,
        )
        o = data.get("orientation")
        orientation = None
        if o is not None:
            if dim != 3:
                raise SkillFileError(
                    f"{source}: key 'orientation': an orientation needs a 3-D position, the "
                    f"position weights have {dim} columns"
                )
            if not isinstance(o, dict):
                raise SkillFileError(f"{source}: key 'orientation': expected an object or null")
            orientation = QuaternionDMP(
                reader.array(o, "orientation.weights", "weights", (basis.size, 3)),
                basis,
                tau,
                reader.quaternion(o, "orientation.ref_start", "ref_start"),
                reader.quaternion(o, "orientation.ref_goal", "ref_goal"),
                mode,
                gains,
            )
        has_q = orientation is not None
        goal_obj = data.get("goal_in_object")
        return cls(
            PoseDMP(position, orientation),
            None
            if goal_obj is None
            else reader.pose(goal_obj, "goal_in_object", dim, needs_orientation=False),
            reader.pose(reader.get("demo_start", dict), "demo_start", dim, has_q),
            reader.pose(reader.get("demo_goal", dict), "demo_goal", dim, has_q),
            name,
            _promp(data, source, dim),
        )

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Skill:
        """Read a skill file written by :meth:`save`."""
        p = Path(path)
        try:
            data = json.loads(p.read_text(encoding="utf-8"))
        except FileNotFoundError as exc:
            raise SkillFileError(f"{p}: no such skill file") from exc
        except json.JSONDecodeError as exc:
            raise SkillFileError(
                f"{p}: line {exc.lineno} column {exc.colno}: invalid JSON ({exc.msg})"
            ) from exc
        except (OSError, UnicodeDecodeError) as exc:
            raise SkillFileError(f"{p}: cannot read skill file ({exc})") from exc
        return cls.from_dict(data, str(p))


def _promp(data: dict[str, Any], source: str, dim: int) -> ProMP | None:
    """The skill file's optional ``promp`` key, checked against the DMP's dimension."""
    if data.get("promp") is None:
        return None
    try:
        promp = ProMP.from_dict(data["promp"], source)
    except InvalidInputError as exc:
        raise SkillFileError(str(exc)) from exc
    if promp.dim != dim:
        raise SkillFileError(f"{source}: key 'promp': a {promp.dim}-D ProMP in a {dim}-D skill")
    return promp


def _dmp_dict(weights: np.ndarray, start: np.ndarray, goal: np.ndarray) -> dict[str, Any]:
    return {"weights": weights.tolist(), "ref_start": start.tolist(), "ref_goal": goal.tolist()}


def _pose_dict(pose: Pose) -> dict[str, Any]:
    ori = None if pose.orientation is None else pose.orientation.tolist()
    return {"position": pose.position.tolist(), "orientation": ori}


class _Reader:
    """Typed access to a decoded skill file with error messages naming the key."""

    def __init__(self, data: Any, source: str) -> None:
        if not isinstance(data, dict):
            raise SkillFileError(f"{source}: expected a JSON object at the top level")
        self.data = data
        self.source = source

    def get(self, key: str, kind: type) -> Any:
        if key not in self.data:
            raise SkillFileError(f"{self.source}: missing key {key!r}")
        value = self.data[key]
        ok = isinstance(value, kind) or (kind is float and isinstance(value, int))
        if not ok or (kind is int and isinstance(value, bool)):
            raise SkillFileError(
                f"{self.source}: key {key!r}: expected {kind.__name__}, got {value!r:.60}"
            )
        return value

    def positive(self, obj: Any, where: str, key: str) -> float:
        """A finite number > 0 at ``obj[key]``."""
        if not isinstance(obj, dict) or key not in obj:
            raise SkillFileError(f"{self.source}: missing key {where!r}")
        value = obj[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SkillFileError(
                f"{self.source}: key {where!r}: expected a number, got {value!r:.60}"
            )
        if not (math.isfinite(value) and value > 0):
            raise SkillFileError(
                f"{self.source}: key {where!r}: expected a positive number, got {value!r}"
            )
        return float(value)

    def array(self, obj: Any, where: str, key: str, shape: tuple[int | None, ...]) -> np.ndarray:
        """A finite float array of ``shape`` (``None`` matches any size) at ``obj[key]``."""
        if not isinstance(obj, dict) or key not in obj:
            raise SkillFileError(f"{self.source}: missing key {where!r}")
        try:
            arr = np.array(obj[key], dtype=float)
        except (TypeError, ValueError) as exc:
            raise SkillFileError(f"{self.source}: key {where!r}: expected numbers") from exc
        ok = arr.ndim == len(shape) and all(
            s is None or s == a for s, a in zip(shape, arr.shape, strict=True)
        )
        if not ok:
            want = "(" + ", ".join("N" if s is None else str(s) for s in shape)
            want += ",)" if len(shape) == 1 else ")"
            raise SkillFileError(
                f"{self.source}: key {where!r}: expected shape {want}, got {arr.shape}"
            )
        if not np.all(np.isfinite(arr)):
            raise SkillFileError(f"{self.source}: key {where!r}: contains NaN or Inf")
        return arr

    def quaternion(self, obj: Any, where: str, key: str) -> np.ndarray:
        """A finite non-zero quaternion, shape (4,), at ``obj[key]``."""
        q = self.array(obj, where, key, (4,))
        if not np.max(np.abs(q)) > 1e-9:
            raise SkillFileError(f"{self.source}: key {where!r}: zero quaternion")
        return q

    def pose(self, obj: Any, where: str, dim: int, needs_orientation: bool) -> Pose:
        """A pose of position dimension ``dim`` (with an orientation if needed)."""
        if not isinstance(obj, dict):
            raise SkillFileError(f"{self.source}: key {where!r}: expected an object")
        position = self.array(obj, f"{where}.position", "position", (dim,))
        if obj.get("orientation") is None:
            if needs_orientation:
                raise SkillFileError(
                    f"{self.source}: key {where + '.orientation'!r}: this skill has an "
                    "orientation, so its poses need one"
                )
            return Pose(position)
        if dim != 3:
            raise SkillFileError(
                f"{self.source}: key {where + '.orientation'!r}: an orientation needs a 3-D "
                f"position, got {dim}-D"
            )
        return Pose(position, self.quaternion(obj, f"{where}.orientation", "orientation"))


def fit_skill(
    demos: Sequence[Demonstration],
    targets: Sequence[Pose | None] | None = None,
    n_basis: int = 50,
    mode: str = "planar",
    gains: DMPGains | None = None,
    name: str = "skill",
    promp_basis: int = DEFAULT_PROMP_BASIS,
) -> Skill:
    """Learn a skill from demonstrations.

    Parameters
    ----------
    demos : sequence of Demonstration
        One or more demonstrations (e.g. :class:`lfdassist.io.Trajectory`).
    targets : sequence of Pose or None, optional
        Pose of the object each demonstration went to; defaults to each demonstration's
        own ``target``. Either every demonstration has a target or none has.
    n_basis : int, optional
        Basis functions per dimension.
    mode : {"ijspeert", "hoffmann", "similarity", "planar"}, optional
        Generalisation mode; ``planar`` is the default, chosen by measurement
        (see ``docs/dmp.md``).
    gains : DMPGains, optional
    name : str, optional
    promp_basis : int, optional
        Basis functions per dimension of the skill's :class:`ProMP` (0: none).

    Returns
    -------
    Skill
    """
    if not demos:
        raise InvalidInputError("fit_skill: expected at least one demonstration")
    tgts = [d.target for d in demos] if targets is None else list(targets)
    if len(tgts) != len(demos):
        raise InvalidInputError(f"fit_skill: {len(demos)} demonstrations but {len(tgts)} targets")
    names = [_demo_name(d, k) for k, d in enumerate(demos)]
    if len({t is None for t in tgts}) > 1:
        with_t = [n for n, t in zip(names, tgts, strict=True) if t is not None]
        without = [n for n, t in zip(names, tgts, strict=True) if t is None]
        raise InvalidInputError(
            f"fit_skill: either every demonstration has a target or none has; "
            f"{_listed(with_t)} {'has' if len(with_t) == 1 else 'have'} one, "
            f"{_listed(without)} {'has' if len(without) == 1 else 'have'} none"
        )
    dmp = _fit_finite(demos, names, n_basis, mode, gains)
    finals = [_pose_at(d, -1) for d in demos]
    starts = [_pose_at(d, 0) for d in demos]
    goal_in_object = None
    if tgts[0] is not None:
        goal_in_object = _mean_pose(
            [f.relative_to(t) for f, t in zip(finals, tgts, strict=True) if t]
        )
    promp = None
    if promp_basis:
        pos = dmp.position
        promp = ProMP.fit(
            [(d.t, d.position) for d in demos], pos.ref_start, pos.ref_goal, promp_basis
        )
    return Skill(dmp, goal_in_object, _mean_pose(starts), _mean_pose(finals), name, promp)


def _demo_name(demo: Demonstration, k: int) -> str:
    """How messages name demonstration ``k``: its ``source`` (a file) or its number."""
    source = getattr(demo, "source", None)
    return str(source) if source and source != "<memory>" else f"demonstration {k + 1}"


def _listed(names: Sequence[str]) -> str:
    shown = ", ".join(names[:3])
    return shown + (f" and {len(names) - 3} more" if len(names) > 3 else "")


def _fit_finite(
    demos: Sequence[Demonstration],
    names: Sequence[str],
    n_basis: int,
    mode: str,
    gains: DMPGains | None,
) -> PoseDMP:
    """:meth:`PoseDMP.fit`, refusing any fit that overflows or whose result is not finite.

    Times or positions scaled far out of range (``t`` in 1e300 s or 1e-300 s, positions in
    1e300 m) overflow or divide by zero in the derivatives and the regression; such a fit
    is refused with one error naming the demonstrations instead of a warning and a skill
    of NaN or Inf weights.
    """
    try:
        with np.errstate(over="raise", divide="raise", invalid="raise"):
            dmp = PoseDMP.fit(
                [(d.t, d.position, d.orientation) for d in demos], n_basis, mode, gains
            )
    except (FloatingPointError, OverflowError, ZeroDivisionError, np.linalg.LinAlgError) as exc:
        raise InvalidInputError(
            f"{_listed(names)}: the fit overflows ({exc}); expected times in s and positions "
            "in m of a real movement"
        ) from exc
    parts = [dmp.position.weights, dmp.position.ref_start, dmp.position.ref_goal]
    if dmp.orientation is not None:
        parts += [dmp.orientation.weights]
    if not (math.isfinite(dmp.tau) and dmp.tau > 0 and all(np.isfinite(a).all() for a in parts)):
        raise InvalidInputError(
            f"{_listed(names)}: the fit is not finite (duration {dmp.tau:g} s); expected times "
            "in s and positions in m of a real movement"
        )
    return dmp


def _pose_at(demo: Demonstration, index: int) -> Pose:
    q = demo.orientation
    return Pose(demo.position[index], None if q is None else q[index])


def _mean_pose(poses: Sequence[Pose]) -> Pose:
    position = np.mean([p.position for p in poses], axis=0)
    if poses[0].orientation is None:
        return Pose(position)
    return Pose(position, mean_quaternion(np.array([p.quaternion for p in poses])))
