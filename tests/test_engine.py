"""The compiled loop (lfdassist.engine) against the Python loop, ``run_episode``.

Both loops call the same component kernels; what each adds is the order of the calls,
the subtask and replan bookkeeping and the log. The comparisons are exact, because a
closed loop amplifies any difference: a last-bit change of one pose grows to a different
trial within a few thousand steps, so a tolerance would either fail on harmless changes
late in a trial or hide a real one early.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import lfdassist.loop._compiled as compiled_episode
from lfdassist.assist import DMPAssistConfig, DMPController, make_controller
from lfdassist.command import CommandScale
from lfdassist.engine import compiled_kind, run_compiled_episode
from lfdassist.episode import Episode, run_episode
from lfdassist.errors import InvalidInputError
from lfdassist.loop import _registry as registry
from lfdassist.loop import _trial as k
from lfdassist.sim import make_world
from lfdassist.study import StudyConfig
from lfdassist.study._protocol import trial_plan
from lfdassist.study._trial import compiled_methods, load_skills, run_study_trial
from lfdassist.tasks import paper_layout
from lfdassist.users import SimulatedUser, population

SCALE = CommandScale()


def _trial(
    method: str,
    pop: str,
    user: int,
    seed: int,
    compiled: bool,
    max_time: float = 180.0,
    params: dict[str, object] | None = None,
) -> tuple[Episode, SimulatedUser]:
    skills = load_skills(None)
    person = SimulatedUser(population(pop, 6, seed=0)[user], seed=seed)
    layout = paper_layout()
    world = make_world("kinematic", layout)
    world.reset(layout)

    def controller_for(subtask: str):  # type: ignore[no-untyped-def]
        return make_controller(method, skills[subtask], params, SCALE)

    run = run_compiled_episode if compiled else run_episode
    return run(world, layout, person, controller_for, max_time, SCALE), person  # type: ignore[arg-type]


def _same_episode(a: Episode, b: Episode) -> None:
    pd.testing.assert_frame_equal(a.log, b.log, check_exact=True)
    assert a.subtask_starts == b.subtask_starts
    assert a.outcome == b.outcome
    fa, fb = a.final, b.final
    assert (fa.t, fa.gripper, fa.grasped, fa.done, fa.lost) == (
        fb.t,
        fb.gripper,
        fb.grasped,
        fb.done,
        fb.lost,
    )
    assert fa.subtask == fb.subtask and fa.liquid == fb.liquid
    for name in ("bottle", "cup", "bowl"):
        assert np.array_equal(fa.objects[name].as_array(), fb.objects[name].as_array())
    assert np.array_equal(fa.ee_pose.as_array(), fb.ee_pose.as_array())
    assert np.array_equal(fa.ee_velocity, fb.ee_velocity)
    assert [g.name for g in fa.candidates] == [g.name for g in fb.candidates]
    assert (fa.stream is None) == (fb.stream is None)
    if fa.stream is not None and fb.stream is not None:
        assert fa.stream.target == fb.stream.target
        assert np.array_equal(fa.stream.point, fb.stream.point)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("method", "pop", "user", "seed"),
    [
        ("dmp", "demo-like", 0, 11),  # lifting users
        ("dmp", "direct", 1, 12),  # straight paths
        ("dmp", "axis", 2, 13),  # one axis at a time
        ("direct", "demo-like", 3, 14),
        ("direct", "axis", 0, 15),
        ("hindsight", "demo-like", 4, 16),
        ("hindsight", "axis", 5, 17),
    ],
)
def test_whole_trials_are_the_python_loops_bit_for_bit(
    method: str, pop: str, user: int, seed: int
) -> None:
    python, person_a = _trial(method, pop, user, seed, compiled=False)
    fast, person_b = _trial(method, pop, user, seed, compiled=True)
    # Long enough to see every subtask (and both ends of a trial) in some of them.
    assert len(python.log) > 500
    _same_episode(python, fast)
    # The same random numbers were drawn, in the same number.
    assert person_a._rng.bit_generator.state == person_b._rng.bit_generator.state


def test_the_trials_cover_every_subtask_and_outcome() -> None:
    """The trials above are not all alike: they reach every subtask, and end differently."""
    outcomes: set[str] = set()
    subtasks: set[int] = set()
    states: set[str] = set()
    switches = 0
    for method, pop, user, seed in [
        ("dmp", "demo-like", 0, 11),
        ("dmp", "direct", 1, 12),
        ("dmp", "axis", 2, 13),
        ("direct", "demo-like", 3, 14),
        ("direct", "axis", 0, 15),
    ]:
        episode, _ = _trial(method, pop, user, seed, compiled=True)
        outcomes.add(episode.outcome)
        subtasks |= set(episode.log["subtask"].unique().tolist())
        states |= set(episode.log["state"])
        switches += int(episode.log["switched"].sum())
    assert subtasks == {0, 1, 2}
    assert states == {"moving", "switching", "pausing", "gripping", "done"}
    assert switches > 20
    assert "success" in outcomes


@pytest.mark.slow
@pytest.mark.parametrize(
    "params",
    [
        {"velocity_state": "robot"},
        {"blend_axes": "active"},
        {"handover_at_goal": False},
        {"keep_belief_on_pause": False},
        {"restart_on_pause": False},
        {"belief_floor": None},
        {"blend": "literal", "compare": "full"},
        {"p_min": 0.1, "p_max": 0.5, "pause_limit": 0.5, "goal_tolerance": 0.05},
    ],
)
def test_every_dmp_option_runs_compiled_the_same(params: dict[str, object]) -> None:
    python, _ = _trial("dmp", "demo-like", 1, 21, compiled=False, max_time=45.0, params=params)
    fast, _ = _trial("dmp", "demo-like", 1, 21, compiled=True, max_time=45.0, params=params)
    _same_episode(python, fast)


@pytest.mark.slow
@pytest.mark.parametrize(
    "params",
    [
        {"rotation_weight": 0.0},
        {"preset": "additive"},
        {"policy": "blend"},
        {"targets": "pose"},
        {"targets": "set", "grasp_orientation": True},
    ],
)
def test_every_hindsight_option_runs_compiled_the_same(params: dict[str, object]) -> None:
    python, _ = _trial("hindsight", "direct", 2, 22, compiled=False, max_time=60.0, params=params)
    fast, _ = _trial("hindsight", "direct", 2, 22, compiled=True, max_time=60.0, params=params)
    _same_episode(python, fast)


def test_only_what_the_loop_runs_is_accepted() -> None:
    skills = load_skills(None)
    reach = skills["reach"]
    assert compiled_kind(make_controller("dmp", reach)) == registry.DMP
    assert compiled_kind(make_controller("direct", reach)) == registry.DIRECT
    assert compiled_kind(make_controller("hindsight", reach)) == registry.HINDSIGHT
    assert compiled_kind(make_controller("distance", reach)) is None
    assert compiled_kind(make_controller("dmp", reach, {"arbitration": "sigmoid"})) == registry.DMP
    custom = DMPController(reach, DMPAssistConfig(arbitration=lambda p: min(1.0, 2.0 * p)))
    assert compiled_kind(custom) is None

    layout = paper_layout()
    user = SimulatedUser(population("demo-like", 1, seed=0)[0], seed=0)

    def distance(subtask: str):  # type: ignore[no-untyped-def]
        return make_controller("distance", skills[subtask])

    world = make_world("kinematic", layout)
    with pytest.raises(InvalidInputError, match="DirectController is not supported"):
        run_compiled_episode(world, layout, user, distance, 5.0)
    with pytest.raises(InvalidInputError, match="KinematicWorld or a MujocoWorld"):
        run_compiled_episode(object(), layout, user, distance, 5.0)  # type: ignore[arg-type]
    moved = make_world("kinematic", layout)
    moved.step(np.zeros(6), 0.0)
    with pytest.raises(InvalidInputError, match="freshly reset"):
        run_compiled_episode(moved, layout, user, distance, 5.0)
    with pytest.raises(InvalidInputError, match="layout must be the world's"):
        run_compiled_episode(make_world("kinematic"), paper_layout(), user, distance, 5.0)


def test_a_non_finite_twist_stops_the_world_before_it_moves() -> None:
    """NaN never reaches the arm: the world step refuses it and leaves the state as it was."""
    world = make_world("kinematic", paper_layout())
    loop = compiled_episode._Loop(
        world,
        SimulatedUser(population("demo-like", 1, seed=0)[0], seed=0),
        lambda s: make_controller("direct"),
        10.0,
        SCALE,
        1.5,
        None,
    )
    before = [record.copy() for record in loop.W]
    twist = np.array([0.0, np.nan, 0.0, 0.0, 0.0, 0.0])
    assert k.world_step(loop.loop, loop.W, twist, 0.0) != k.STEP_OK
    for was, now in zip(before, loop.W, strict=True):
        assert was.tobytes() == now.tobytes()
    assert "not finite" in compiled_episode._ERRORS[k.ERR_TWIST]


@pytest.mark.slow
def test_study_trials_run_compiled_where_they_can_and_agree() -> None:
    config = StudyConfig(users=2, trials=1, max_time=40.0)
    assert compiled_methods(config) == {"dmp", "direct", "hindsight"}
    assert compiled_methods(StudyConfig(methods=("distance", "dmp"))) == {"dmp"}
    assert compiled_methods(config, "python") == set()
    assert compiled_methods(StudyConfig(backend="mujoco")) == {"dmp", "direct", "hindsight"}
    with pytest.raises(InvalidInputError, match="--engine"):
        compiled_methods(config, "fast")
    for spec in trial_plan(2, 1, ("dmp", "direct", "hindsight"), population="axis")[:3]:
        fast = run_study_trial(spec, config, "auto")
        python = run_study_trial(spec, config, "python")
        assert fast.metrics.keys() == python.metrics.keys()
        for name, value in fast.metrics.items():
            other = python.metrics[name]
            assert value == other or (value != value and other != other), name
        pd.testing.assert_frame_equal(fast.log, python.log, check_exact=True)


def test_one_compiled_loop_serves_every_method() -> None:
    """Every method passes the loop arrays of the same types: it compiles once."""
    for method in ("direct", "dmp", "hindsight"):
        _trial(method, "demo-like", 0, 1, compiled=True, max_time=2.0)
    assert len(k.advance.signatures) == 1


def test_trials_in_threads_do_not_share_their_logs() -> None:
    """Log buffers are reused, but only by one trial at a time: two threads, two trials."""
    from concurrent.futures import ThreadPoolExecutor

    cases = [("dmp", "direct", 0, 41), ("hindsight", "axis", 1, 42)]
    alone = [_trial(*case, compiled=True, max_time=20.0)[0] for case in cases]
    with ThreadPoolExecutor(max_workers=2) as pool:
        futures = [pool.submit(_trial, *case, True, 20.0) for case in cases]
        together = [f.result()[0] for f in futures]
    for a, b in zip(alone, together, strict=True):
        _same_episode(a, b)


_COLD = """
from lfdassist.engine import warm_up
from lfdassist.assist import make_controller
from lfdassist.study._trial import StudyConfig, run_study_trial
from lfdassist.study._protocol import trial_plan
warm_up()
config = StudyConfig(users=1, trials=1, max_time=3.0)
for spec in trial_plan(1, 1, ("dmp", "hindsight", "direct"), population="demo-like"):
    assert run_study_trial(spec, config, "auto").metrics["duration"] > 2.9
print("ok")
"""


@pytest.mark.slow
@pytest.mark.own_cache
def test_the_loop_compiles_on_a_machine_with_an_empty_cache(tmp_path: Path) -> None:
    """A fresh machine compiles the loop first (``make study`` calls ``warm_up``)."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    out = subprocess.run(
        [sys.executable, "-c", _COLD], env=env, capture_output=True, text=True, check=False
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.strip().endswith("ok")


_PYTHON = """
import sys
import numpy as np
from lfdassist.assist import make_controller
from lfdassist.command import CommandScale
from lfdassist.engine import run_compiled_episode
from lfdassist.sim import make_world
from lfdassist.study._trial import load_skills
from lfdassist.tasks import paper_layout
from lfdassist.users import SimulatedUser, population
skills = load_skills(None)
layout = paper_layout()
world = make_world(sys.argv[3], layout)
world.reset(layout)
user = SimulatedUser(population("demo-like", 2, seed=0)[1], seed=7)
episode = run_compiled_episode(
    world, layout, user, lambda s: make_controller(sys.argv[1], skills[s]), 4.0, CommandScale()
)
numbers = episode.log.select_dtypes("number").to_numpy(dtype=float)
np.save(sys.argv[2], numbers)
"""


@pytest.mark.slow
@pytest.mark.parametrize(
    ("method", "backend"), [("dmp", "kinematic"), ("hindsight", "kinematic"), ("dmp", "mujoco")]
)
def test_the_loop_runs_as_python_with_the_jit_disabled(
    method: str, backend: str, tmp_path: Path
) -> None:
    """``NUMBA_DISABLE_JIT=1`` runs the compiled loop and every kernel it calls as Python."""
    import os
    import subprocess
    import sys

    runs = []
    for disabled in ("0", "1"):
        out = tmp_path / f"{disabled}.npy"
        env = dict(os.environ, NUMBA_DISABLE_JIT=disabled)
        done = subprocess.run(
            [sys.executable, "-c", _PYTHON, method, str(out), backend],
            env=env,
            capture_output=True,
            text=True,
            check=False,
        )
        assert done.returncode == 0, done.stderr[-3000:]
        runs.append(np.load(out))
    compiled, python = runs
    assert compiled.shape == python.shape and compiled.shape[0] >= 399
    np.testing.assert_allclose(python, compiled, rtol=1e-12, atol=1e-12, equal_nan=True)


@pytest.mark.slow
@pytest.mark.parametrize("method", ["dmp", "direct", "hindsight"])
def test_mujoco_trials_run_compiled_the_same(method: str) -> None:
    """Around MuJoCo's step (done in Python between two calls of the loop): the same trial."""
    config = StudyConfig(backend="mujoco", max_time=12.0)
    spec = next(s for s in trial_plan(2, 1, (method,), population="direct") if s.user == 1)
    fast = run_study_trial(spec, config, "auto")
    python = run_study_trial(spec, config, "python")
    pd.testing.assert_frame_equal(fast.log, python.log, check_exact=True)
    assert len(fast.log) >= 1199
    assert fast.metrics.keys() == python.metrics.keys()


def test_a_failing_mujoco_step_stops_the_trial_with_its_error(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The loop calls the MuJoCo step back; an exception there ends the run with it."""
    from lfdassist.sim import MujocoWorld

    steps = []

    def advance(self: MujocoWorld, twist: np.ndarray, gripper: float) -> None:
        steps.append(twist.copy())
        if len(steps) == 50:
            raise RuntimeError("the arm is unplugged")

    monkeypatch.setattr(MujocoWorld, "advance", advance)
    layout = paper_layout()
    world = make_world("mujoco", layout)
    world.reset(layout)
    user = SimulatedUser(population("demo-like", 1, seed=0)[0], seed=0)
    skills = load_skills(None)
    with pytest.raises(RuntimeError, match="unplugged"):
        run_compiled_episode(
            world, layout, user, lambda s: make_controller("dmp", skills[s]), 5.0, SCALE
        )
    assert len(steps) == 50


@pytest.mark.parametrize("compiled", [False, True])
def test_a_grasp_is_input_not_a_pause(compiled: bool) -> None:
    """Holding the finger command (gripper mode) keeps the DMP's movement going.

    A user without spontaneous pauses and with quick mode switches never stops operating
    the joystick for 1 s in the reach, so its movement is never restarted; before finger
    commands counted as input, the grasp (with the switches to and from the gripper mode)
    restarted it.
    """
    params = replace(population("demo-like", 6, seed=0)[0], pause_rate=0.0, switch_dwell=0.5)
    skills = load_skills(None)
    layout = paper_layout()
    world = make_world("kinematic", layout)
    world.reset(layout)
    made: dict[str, DMPController] = {}

    def controller_for(subtask: str):  # type: ignore[no-untyped-def]
        controller = make_controller("dmp", skills[subtask], None, SCALE)
        made.setdefault(subtask, controller)
        return controller

    run = run_compiled_episode if compiled else run_episode
    episode = run(world, layout, SimulatedUser(params, seed=3), controller_for, 60.0, SCALE)  # type: ignore[arg-type]
    gripping = episode.log["state"] == "gripping"
    reach = episode.log["subtask"] == 0
    # The grasp and the switches around it keep the translation and rotation axes at
    # zero for over the 1 s pause limit.
    assert (gripping & reach).sum() * 0.01 > 0.5
    assert made["reach"].restarts == 0


def test_the_default_dmp_neither_steers_when_stalled_nor_turns_rotation_to_translation() -> None:
    """The two defects of Algorithm 1's arbitration, measured on one trial's step log.

    With the paper's form a DMP whose own speed is under a tenth of the user's still
    steers (alpha > 0.5) on a large share of the steps with input, and a rotation command
    is executed partly as translation; the default form does neither.
    """
    shares = {}
    for name, params in (("paper", {"preset": "paper"}), ("default", None)):
        episode, _ = _trial("dmp", "direct", 0, 31, compiled=True, max_time=90.0, params=params)
        log = episode.log
        axes = ("vx", "vy", "vz", "wx", "wy", "wz")
        u = log[[f"cmd_{a}" for a in axes]].to_numpy()
        a = log[[f"assist_{a}" for a in axes]].to_numpy()
        e = log[[f"exec_{a}" for a in axes]].to_numpy()
        norm_u = np.linalg.norm(u, axis=1)
        active = norm_u > 0
        stalled = active & (np.linalg.norm(a, axis=1) < 0.1 * norm_u) & (log["alpha"] > 0.5)
        rotating = active & ~np.any(u[:, :3] != 0, axis=1)
        moved = np.linalg.norm(e[rotating, :3], axis=1).sum()
        total = moved + np.linalg.norm(e[rotating, 3:], axis=1).sum()
        shares[name] = (stalled.sum() / active.sum(), moved / total)
    assert shares["paper"][0] > 0.05 and shares["paper"][1] > 0.1
    assert shares["default"] == (0.0, 0.0)


# --- every predictor, phase mode, preset, arbitration and the people population ------------
# Both loops run the one step body; the compiled loop runs the controllers by the
# registry's kernels, run_episode through their own ``step``: these hold the registry to
# the controllers, and the compiled world and user to their Python classes.


@pytest.mark.slow
@pytest.mark.parametrize(
    ("method", "pop", "params"),
    [
        ("dmp", "people", None),
        ("direct", "people", None),
        ("hindsight", "people", None),
        ("dmp", "demo-like", {"predictor": "cosine", "evidence": "step"}),
        ("dmp", "demo-like", {"predictor": "cosine", "evidence": "deflection"}),
        ("dmp", "demo-like", {"predictor": "cost-to-go"}),
        ("dmp", "demo-like", {"predictor": "promp"}),
        ("dmp", "demo-like", {"predictor": "trajectory", "path_alignment": "phase"}),
        ("dmp", "direct", {"phase": "progress"}),
        ("dmp", "direct", {"phase": "clock"}),
        ("dmp", "direct", {"phase": "leading", "motion": "rollout"}),
        ("dmp", "people", {"preset": "paper"}),
        ("dmp", "people", {"preset": "sound"}),
        ("dmp", "axis", {"arbitration": "sigmoid"}),
        ("dmp", "axis", {"arbitration": "sigmoid", "sigmoid_center": 0.4, "alpha_max": 0.7}),
    ],
)
def test_the_compiled_loop_is_run_episode_for_every_form(
    method: str, pop: str, params: dict[str, object] | None
) -> None:
    python, person_a = _trial(method, pop, 2, 51, compiled=False, max_time=40.0, params=params)
    fast, person_b = _trial(method, pop, 2, 51, compiled=True, max_time=40.0, params=params)
    assert len(python.log) > 1000
    _same_episode(python, fast)
    assert person_a._rng.bit_generator.state == person_b._rng.bit_generator.state
