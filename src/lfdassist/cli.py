"""The ``lfdassist`` command-line tool."""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import signal
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from types import FrameType, ModuleType
from typing import TYPE_CHECKING, Annotated, Any

import typer
import typer.main

from lfdassist.errors import DataFileError, InvalidInputError, LfdassistError

if TYPE_CHECKING:
    import numpy as np

    from lfdassist.command import CommandScale
    from lfdassist.spatial import Pose

# Start-up imports typer and the errors only: `lfdassist --help` and every `--help` stay
# fast (no numpy, pandas, scipy, numba, mujoco or matplotlib); each command imports what
# it runs. The help's lists are spelled here, tests/test_cli.py checks them against the
# library's (CONTROLLERS, MODES, MAX_BASIS, BACKENDS).
METHODS = ("direct", "distance", "dmp", "hindsight")
"""The controllers' names, as :data:`lfdassist.assist.CONTROLLERS` has them."""
MODES = ("ijspeert", "hoffmann", "similarity", "planar")
"""The generalisation modes, as :data:`lfdassist.dmp.MODES`."""
MAX_BASIS = 1000
"""The most basis functions per dimension, as :data:`lfdassist.dmp.MAX_BASIS`."""
BACKENDS = ("mujoco", "kinematic")
"""The simulation backends, as :data:`lfdassist.sim.BACKENDS`."""

__all__ = ["app", "main", "run"]

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Shared autonomy for assistive arms: DMP skills, goal prediction, blended assistance.",
)


def _print_version(value: bool) -> None:
    if value:
        typer.echo(f"lfdassist {_version()}")
        raise typer.Exit()


def _version() -> str:
    """``lfdassist.__version__`` (the package is loaded with this module, before it)."""
    return str(sys.modules["lfdassist"].__version__)


@app.callback()
def _options(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_print_version, is_eager=True, help="Print the version."
        ),
    ] = False,
) -> None:
    """Shared autonomy for assistive arms: DMP skills, goal prediction, blended assistance."""


class _Stopped(BaseException):
    """SIGTERM or SIGINT (Ctrl-C) arrived: the command ends, and its worker processes."""

    def __init__(self, signum: int, resume: str) -> None:
        super().__init__(signum)
        self.signum = signum
        self.resume = resume


@contextlib.contextmanager
def _ends_when_asked(resume: str) -> Iterator[None]:
    """End the command and its worker processes at once on SIGTERM or Ctrl-C.

    Without it a Ctrl-C waits for the running trials (the process pool's shutdown) and
    SIGTERM leaves the workers to find out by themselves. ``resume`` is what the stop
    message tells the user (how to continue).
    """
    stopping: list[int] = []

    def handler(signum: int, frame: FrameType | None) -> None:
        import multiprocessing

        for child in multiprocessing.active_children():
            child.terminate()
        if not stopping:  # a second signal only ends the workers again
            stopping.append(signum)
            raise _Stopped(signum, resume)

    previous = {s: signal.signal(s, handler) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        yield
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old)


def _require_study_extra() -> None:
    """Refuse a study before its trials when the ``study`` extra is missing."""
    if importlib.util.find_spec("scikit_posthocs") is None:
        raise LfdassistError(
            "the study's statistics need scikit-posthocs: pip install 'lfdassist[study]'"
        )


def _say(text: str) -> None:
    """A stage of a long command, on stderr (as the study prints its stages)."""
    typer.echo(text, err=True)


class _Ticks:
    """When a long stage's next progress line is due: every :data:`TICK` s, or at its end.

    Parameters
    ----------
    started : float
        The stage's start, ``time.perf_counter()`` s.
    """

    def __init__(self, started: float) -> None:
        self.started = self.shown = started

    def due(self, last: bool = False) -> float | None:
        """The seconds since the start when a line is due (``last``: always), else None."""
        now = time.perf_counter()
        if not (last or now - self.shown >= TICK):
            return None
        self.shown = now
        return now - self.started


TICK = 4.0
"""Seconds between two progress lines of a long stage, s."""

LOADING_NOTICE = 1.0
"""After how long loading the study's modules is announced, s."""


@contextlib.contextmanager
def _loading_study(verbose: bool) -> Iterator[None]:
    """Announce importing the study's modules when it takes over :data:`LOADING_NOTICE` s.

    In a fresh process the import took 3.7-5.5 s on a loaded 2-core machine, and a study
    or a sweep said nothing before its first stage; where the modules are already loaded
    (or load at once) nothing is printed, and a refused setting stays one line.
    """
    if not verbose:
        yield
        return
    started = time.perf_counter()
    said = threading.Event()

    def announce() -> None:
        said.set()
        _say("loading the study's modules (NumPy, SciPy, pandas, Matplotlib, numba)")

    timer = threading.Timer(LOADING_NOTICE, announce)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
        if said.is_set():
            timer.join()  # its line first
            _say(f"  the study's modules are loaded ({time.perf_counter() - started:.1f} s)")


def _parse_pose(text: str | None, option: str) -> Pose | None:
    from lfdassist.spatial import Pose

    if text is None:
        return None
    try:
        values = [float(v) for v in text.replace(" ", "").split(",") if v]
    except ValueError as exc:
        raise InvalidInputError(
            f"{option}: expected comma-separated numbers 'x,y[,z][,qx,qy,qz,qw]', got {text!r}"
        ) from exc
    try:
        return Pose.from_array(values)
    except InvalidInputError as exc:
        raise InvalidInputError(f"{option}: {exc}") from exc


def _parse_params(items: list[str] | None) -> dict[str, object]:
    from lfdassist.assist import parse_value

    params: dict[str, object] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise InvalidInputError(f"--param: expected NAME=VALUE, got {item!r}")
        params[name.strip()] = parse_value(value)
    return params


def _check_out(out: Path, inputs: list[Path | None], suffixes: tuple[str, ...], what: str) -> None:
    """Refuse an ``--out`` that is one of the inputs or whose extension is not ``what``'s."""
    for path in inputs:
        if path is not None and _same_file(out, path):
            raise InvalidInputError(f"--out {out}: is the input {path}; choose another file")
    if out.suffix.lower() not in suffixes:
        shown = repr(out.suffix) if out.suffix else "none"
        raise InvalidInputError(
            f"--out {out}: {what} is written as {' or '.join(suffixes)}, the extension is {shown}"
        )


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve() or (a.exists() and b.exists() and a.samefile(b))
    except OSError:
        return False


@app.command()
def learn(
    demos: Annotated[list[Path], typer.Argument(help="Demonstration tables (CSV or Parquet).")],
    out: Annotated[Path, typer.Option("--out", help="Skill file to write (JSON).")],
    goals: Annotated[Path | None, typer.Option(help="Goals file (JSON) with the target.")] = None,
    target: Annotated[str | None, typer.Option(help="Name of the target in --goals.")] = None,
    n_basis: Annotated[int, typer.Option("--n-basis", help="Basis functions per dimension.")] = 50,
    mode: Annotated[str, typer.Option(help=f"Generalisation mode: {', '.join(MODES)}.")] = "planar",
    name: Annotated[str | None, typer.Option(help="Skill name (default: file stem).")] = None,
) -> None:
    """Fit a skill from one or more demonstrations.

    With --goals and --target the skill's goal is stored relative to that object; otherwise
    each demonstration's own target_x.. columns are used when present.
    """
    from lfdassist.dmp import fit_skill
    from lfdassist.io import read_goals, read_trajectory

    if (goals is None) != (target is None):
        raise InvalidInputError("--goals and --target must be given together")
    if mode not in MODES:
        raise InvalidInputError(f"--mode: expected one of {', '.join(MODES)}, got {mode!r}")
    if not 2 <= n_basis <= MAX_BASIS:
        raise InvalidInputError(f"--n-basis: expected 2 to {MAX_BASIS}, got {n_basis}")
    _check_out(out, [*demos, goals], (".json",), "a skill")
    trajectories = [read_trajectory(p) for p in demos]
    targets: list[Pose | None] | None = None
    if goals is not None and target is not None:
        found = {g.name: g.pose for g in read_goals(goals)}
        if target not in found:
            raise DataFileError(
                f"{goals}: no goal named {target!r}; goals are {', '.join(sorted(found))}"
            )
        targets = [found[target]] * len(trajectories)
    skill = fit_skill(trajectories, targets, n_basis, mode, name=name or out.stem)
    skill.save(out)
    rel = "relative to its target" if skill.goal_in_object is not None else "absolute"
    typer.echo(
        f"learned skill {skill.name!r} from {len(trajectories)} demonstration(s): "
        f"{skill.dmp.dim}-D{' + orientation' if skill.has_orientation else ''}, "
        f"{n_basis} bases, mode {mode}, T = {skill.duration:.3f} s, goal {rel} -> {out}"
    )


@app.command()
def rollout(
    skill_path: Annotated[Path, typer.Argument(metavar="SKILL", help="Skill file.")],
    out: Annotated[Path, typer.Option("--out", help="Table to write (CSV or Parquet).")],
    start: Annotated[str | None, typer.Option(help="Start pose 'x,y,z[,qx,qy,qz,qw]'.")] = None,
    goal: Annotated[str | None, typer.Option(help="End-effector goal pose.")] = None,
    target: Annotated[
        str | None, typer.Option(help="Object pose; the skill's relative goal is applied.")
    ] = None,
    duration: Annotated[float | None, typer.Option(help="Duration, s.")] = None,
    dt: Annotated[float, typer.Option(help="Sample period, s.")] = 0.01,
) -> None:
    """Write the open-loop trajectory of a skill (defaults: the demonstrations' own)."""
    from lfdassist.dmp import Skill, check_rollout
    from lfdassist.io import TABLE_EXTENSIONS, Trajectory, write_trajectory

    _check_out(out, [skill_path], TABLE_EXTENSIONS, "a trajectory table")
    skill = Skill.load(skill_path)
    if goal is not None and target is not None:
        raise InvalidInputError("--goal and --target are exclusive")
    check_rollout(
        duration, skill.duration, dt, skill.dmp.position.basis.size, ("--duration", "--dt")
    )
    start_pose = _parse_pose(start, "--start") or skill.demo_start
    target_pose = _parse_pose(target, "--target")
    goal_pose = _parse_pose(goal, "--goal") or (
        skill.goal_for(target_pose) if target_pose is not None else skill.demo_goal
    )
    if skill.has_orientation:
        start_pose = _with_orientation(start_pose, skill.demo_start, "--start")
        goal_pose = _with_orientation(goal_pose, skill.demo_goal, "--goal")
    try:
        result = skill.dmp.rollout(start_pose, goal_pose, duration, dt)
    except InvalidInputError as exc:
        given = [o for o, v in (("--start", start), ("--goal", goal), ("--target", target)) if v]
        raise InvalidInputError(f"{', '.join(given) or str(skill_path)}: {exc}") from exc
    write_trajectory(
        Trajectory(result.t, result.position, result.orientation, twist=result.velocity), out
    )
    typer.echo(f"wrote {result.t.size} samples over {result.t[-1]:.3f} s -> {out}")


def _with_orientation(pose: Pose, default: Pose, option: str) -> Pose:
    from lfdassist.spatial import Pose

    if pose.dim != 3 or pose.has_orientation:
        return pose
    if default.orientation is None:
        raise InvalidInputError(f"{option}: this skill needs an orientation")
    return Pose(pose.position, default.orientation)


@app.command()
def predict(
    method: Annotated[str, typer.Option(help=f"Method: {', '.join(METHODS)}.")],
    goals: Annotated[Path, typer.Option(help="Candidate goals (JSON).")],
    log: Annotated[Path, typer.Option(help="Recorded log with poses and user twist vx..wz.")],
    out: Annotated[Path, typer.Option("--out", help="Prediction table (CSV or Parquet).")],
    skill: Annotated[
        Path | None,
        typer.Option(help="Skill file: needed by dmp; gives the other methods its goal poses."),
    ] = None,
    preset: Annotated[
        str | None, typer.Option(help="Hindsight constants: fixed-magnitude or additive.")
    ] = None,
    param: Annotated[
        list[str] | None,
        typer.Option(metavar="NAME=VALUE", help="Override a parameter (repeatable)."),
    ] = None,
    linear_scale: Annotated[float, typer.Option(help="m/s at full deflection.")] = 0.2,
    angular_scale: Annotated[float, typer.Option(help="rad/s at full deflection.")] = 0.4,
) -> None:
    """Run goal prediction over a recorded log and write beliefs, alpha and the top goal."""
    import numpy as np

    from lfdassist.assist import make_controller, replay
    from lfdassist.command import CommandScale
    from lfdassist.dmp import Skill
    from lfdassist.io import TABLE_EXTENSIONS, read_goals, read_trajectory, write_table

    _check_out(out, [log, goals, skill], TABLE_EXTENSIONS, "a prediction table")
    if method == "dmp" and skill is None:
        raise InvalidInputError("--skill: --method dmp needs a skill file")
    params = _parse_params(param)
    if preset is not None:
        if method != "hindsight":
            raise InvalidInputError("--preset applies to --method hindsight only")
        params["preset"] = preset
    scale = CommandScale(linear_scale, angular_scale)
    loaded = Skill.load(skill) if skill is not None else None
    controller = make_controller(method, loaded, params, scale)
    candidates = read_goals(goals)
    data = read_trajectory(log)
    for g in candidates:
        if g.pose.dim != data.position.shape[1]:
            raise DataFileError(
                f"{goals}: goal {g.name!r} is {g.pose.dim}-D, the poses of {log} are "
                f"{data.position.shape[1]}-D"
            )
    if data.twist is not None:
        _check_speed(data.twist, scale, log)
    try:
        table = replay(data, candidates, controller, scale)
    except InvalidInputError as exc:
        raise DataFileError(f"{log}: {exc}") from exc
    beliefs = table[[f"p_{g.name}" for g in candidates]].to_numpy(dtype=float)
    if not np.all(np.isfinite(beliefs)):  # never a NaN belief written or printed
        row = int(np.flatnonzero(~np.all(np.isfinite(beliefs), axis=1))[0])
        raise DataFileError(
            f"{skill if skill is not None else goals}: the {method} belief is not finite "
            f"from step {row} of {log}; the file's parameters are out of range"
        )
    write_table(table, out)
    final = {g.name: round(float(table[f"p_{g.name}"].iloc[-1]), 4) for g in candidates}
    typer.echo(f"predicted {len(table)} steps with {method}; final belief {final} -> {out}")


def _check_speed(twist: np.ndarray, scale: CommandScale, log: Path) -> None:
    """Refuse a log whose twist exceeds full deflection, naming the scale option to raise."""
    import numpy as np

    n = twist.shape[1]
    parts = [("--linear-scale", "m/s", twist[:, : min(n, 3)], scale.linear)]
    if n == 6:
        parts.append(("--angular-scale", "rad/s", twist[:, 3:], scale.angular))
    for option, unit, part, limit in parts:
        speed = np.max(np.abs(part), axis=1)
        rows = np.flatnonzero(speed / limit > 1.0)
        if rows.size:
            peak = float(speed.max())
            enough = float(f"{peak:.3g}")
            enough = enough if enough >= peak else float(f"{peak * 1.001:.3g}")
            raise DataFileError(
                f"{log}: row {rows[0] + 1}: the user's speed reaches {peak:.4g} {unit}, beyond "
                f"full deflection ({limit:g} {unit}); pass {option} {enough:g} or more"
            )


@app.command()
def demo() -> None:
    """Run the built-in demonstration of the DMP controller and print what it did."""
    from lfdassist.demo import print_demo

    print_demo()


demos_app = typer.Typer(no_args_is_help=True, help="Demonstrations recorded in simulation.")
skills_app = typer.Typer(no_args_is_help=True, help="The task's three skills.")
render_app = typer.Typer(no_args_is_help=True, help="Offscreen images of the simulated world.")
app.add_typer(demos_app, name="demos")
app.add_typer(skills_app, name="skills")
app.add_typer(render_app, name="render")

_BACKEND = typer.Option(help="Simulation backend: kinematic or mujoco.")


def _check_backend(backend: str) -> None:
    if backend not in BACKENDS:
        raise InvalidInputError(
            f"--backend: expected one of {', '.join(BACKENDS)}, got {backend!r}"
        )


@demos_app.command("record")
def demos_record(
    out: Annotated[
        Path, typer.Option("--out", help="Folder for SKILL_K.parquet tables (reach_0.parquet ...).")
    ],
    n: Annotated[int, typer.Option(help="Demonstrations per skill.")] = 6,
    backend: Annotated[str, _BACKEND] = "kinematic",
    seed: Annotated[int, typer.Option(help="Seed of layouts and start poses.")] = 0,
) -> None:
    """Let the demonstrator teleoperate the task and record each subtask as a table."""
    from lfdassist.skills import record_demonstrations, write_demonstrations

    _check_backend(backend)
    if n < 1:
        raise InvalidInputError(f"--n: expected at least 1, got {n}")
    started = time.perf_counter()
    _say(f"the demonstrator records {n} demonstration(s) of each skill ({backend})")
    paths = write_demonstrations(record_demonstrations(n, backend, seed), out)
    _say(f"  done ({time.perf_counter() - started:.1f} s)")
    typer.echo(f"recorded {len(paths)} demonstrations ({n} per skill) -> {out}")


@skills_app.command("build")
def skills_build(
    out: Annotated[
        Path | None, typer.Option(help="Folder for demos/ and SKILL.json (required).")
    ] = None,
    n: Annotated[int, typer.Option(help="Demonstrations per skill.")] = 6,
    backend: Annotated[str, _BACKEND] = "kinematic",
    seed: Annotated[int, typer.Option(help="Seed of layouts and start poses.")] = 0,
    shipped: Annotated[
        bool,
        typer.Option(
            help="Instead of --out: rewrite the shipped skills (maintainers; make skills)."
        ),
    ] = False,
) -> None:
    """Record demonstrations and learn the reach, pour and return skills from them."""
    from lfdassist.skills import DATA, build_skills

    if (out is None) == (not shipped):
        raise InvalidInputError(
            "skills build: give --out FOLDER (or --shipped to rewrite the shipped skills)"
            if out is None
            else "--out and --shipped are exclusive"
        )
    _check_backend(backend)
    where = DATA if out is None else out
    skills = build_skills(where, n, backend, seed, say=_say)
    summary = ", ".join(f"{k} (T = {v.duration:.1f} s)" for k, v in skills.items())
    typer.echo(f"learned {summary} from {n} demonstrations each -> {where}")


@skills_app.command("plot")
def skills_plot(
    out: Annotated[Path, typer.Option("--out", help="PNG to write.")],
    skills: Annotated[Path | None, typer.Option(help="Skills folder (default: shipped).")] = None,
) -> None:
    """Plot each skill towards its own object and the other candidates."""
    from lfdassist.skills import DATA, plot_skills, read_demonstrations, shipped_skills

    base = skills or DATA
    source = "Shipped skills" if skills is None else f"Skills of {skills}"
    plot_skills(shipped_skills(base), read_demonstrations(base / "demos"), out, source)
    typer.echo(f"wrote {out} ({source})")


@render_app.command("scene")
def render_scene_command(
    out: Annotated[Path, typer.Option("--out", help="PNG to write.")],
    width: Annotated[int, typer.Option(help="Pixels.")] = 800,
    height: Annotated[int, typer.Option(help="Pixels.")] = 600,
) -> None:
    """Render the default scene offscreen (EGL or OSMesa; no display needed)."""
    from lfdassist.io import check_writable
    from lfdassist.render import MAX_IMAGE_SIZE, render_scene

    for option, value in (("--width", width), ("--height", height)):
        if not 1 <= value <= MAX_IMAGE_SIZE:
            raise InvalidInputError(f"{option}: expected 1 to {MAX_IMAGE_SIZE} pixels, got {value}")
    _check_out(out, [], (".png",), "a scene image")
    check_writable(out)
    typer.echo(f"wrote {render_scene(out, width=width, height=height)}")


@render_app.command("trial")
def render_trial_command(
    out: Annotated[Path, typer.Option("--out", help="GIF to write.")],
    backend: Annotated[str, _BACKEND] = "mujoco",
) -> None:
    """Animate a scripted run of the whole task, with the nearest-goal belief drawn."""
    from lfdassist.io import check_writable
    from lfdassist.render import render_trial
    from lfdassist.sim import run_scripted_trial

    _check_backend(backend)
    _check_out(out, [], (".gif",), "a trial animation")
    check_writable(out)
    run = _Ticks(time.perf_counter())
    _say(
        f"a scripted run of the whole task ({backend}; the first time on a machine: compiling "
        "the world's kernels first, about 15 s)"
    )

    def simulated(t: float) -> None:
        if (elapsed := run.due()) is not None:
            _say(f"  {t:.1f} s of the task simulated ({elapsed:.1f} s)")

    trace = run_scripted_trial(backend, progress=simulated)
    _say(f"  done ({time.perf_counter() - run.started:.1f} s); drawing the frames")
    started = time.perf_counter()
    frames = _Ticks(started)

    def drawn(done: int, total: int) -> None:
        if (elapsed := frames.due(done == total)) is not None:
            _say(f"  frame {done}/{total} ({elapsed:.1f} s)")

    written = render_trial(out, trace, progress=drawn)
    _say(f"  done ({time.perf_counter() - started:.1f} s): frames drawn and the GIF encoded")
    typer.echo(f"wrote {written}")


examples_app = typer.Typer(no_args_is_help=True, help="The example data set.")
app.add_typer(examples_app, name="examples")


@examples_app.command("copy")
def examples_copy(
    folder: Annotated[Path, typer.Argument(help="Folder to copy the examples into.")],
    overwrite: Annotated[bool, typer.Option(help="Replace example files already there.")] = False,
) -> None:
    """Copy the example goals, demonstrations, log and skill into FOLDER (to try the docs)."""
    from lfdassist.examples import copy_examples

    paths = copy_examples(folder, overwrite=overwrite)
    typer.echo(f"copied {', '.join(p.name for p in paths)} -> {folder}")


def _register_teleop() -> None:
    from lfdassist.teleop.command import teleop_command

    app.command("teleop", help="Drive the simulated arm with a gamepad or the keyboard.")(
        teleop_command
    )


_register_teleop()


def _register_robot() -> None:
    from lfdassist.robot.command import robot_app

    app.add_typer(robot_app, name="robot")


_register_robot()


def _split(text: str, option: str) -> tuple[str, ...]:
    items = tuple(v.strip() for v in text.split(",") if v.strip())
    if not items:
        raise InvalidInputError(f"{option}: expected a comma-separated list, got {text!r}")
    return items


def _study_params(items: list[str] | None) -> dict[str, dict[str, object]]:
    from lfdassist.assist import parse_value

    params: dict[str, dict[str, object]] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        method, dot, field = name.strip().partition(".")
        if not sep or not dot or not method or not field:
            raise InvalidInputError(f"--param: expected METHOD.NAME=VALUE, got {item!r}")
        params.setdefault(method, {})[field] = parse_value(value)
    return params


def _user_overrides(items: list[str] | None) -> dict[str, object]:
    """``--user NAME=VALUE`` options as overrides: a number, or a factor ``xF``.

    The names and values are checked with the study's settings (``check_config``).
    """
    overrides: dict[str, object] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise InvalidInputError(f"--user: expected NAME=VALUE or NAME=xFACTOR, got {item!r}")
        text = value.strip()
        try:
            overrides[name.strip()] = float(text)
        except ValueError:
            overrides[name.strip()] = text
    return overrides


@app.command()
def study(
    out: Annotated[Path, typer.Option("--out", help="Study folder.")] = Path("study-results"),
    users: Annotated[int, typer.Option(help="Users per population (the paper: 6).")] = 6,
    trials: Annotated[int, typer.Option(help="Trials per method and user (the paper: 5).")] = 5,
    methods: Annotated[str, typer.Option(help="Methods, comma-separated.")] = (
        "dmp,hindsight,direct"
    ),
    population: Annotated[
        str,
        typer.Option(
            help="User populations, comma-separated: demo-like, direct, axis, novice, expert, "
            "mixed, people"
        ),
    ] = "people",
    backend: Annotated[str, _BACKEND] = "kinematic",
    seed: Annotated[int, typer.Option(help="Study seed (users and trials).")] = 0,
    workers: Annotated[
        int | None, typer.Option(help="Parallel processes (default: all cores).")
    ] = None,
    max_time: Annotated[
        float, typer.Option("--max-time", help="A trial not done by then fails, s.")
    ] = 180.0,
    skills: Annotated[
        Path | None, typer.Option(help="Folder of reach/pour/return.json (default: shipped).")
    ] = None,
    param: Annotated[
        list[str] | None,
        typer.Option(
            metavar="METHOD.NAME=VALUE",
            help="Method parameter, e.g. dmp.p_max=0.95 (repeatable).",
        ),
    ] = None,
    user: Annotated[
        list[str] | None,
        typer.Option(
            metavar="NAME=VALUE",
            help="User parameter for every drawn user, a value or a factor xF "
            "(e.g. speed=x0.8, plan_pause=2; repeatable).",
        ),
    ] = None,
    resume: Annotated[bool, typer.Option(help="Continue a stopped study in --out.")] = False,
    overwrite: Annotated[
        bool, typer.Option(help="Delete an earlier study's outputs in --out first.")
    ] = False,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
    logs: Annotated[
        str,
        typer.Option(help="Step logs kept: full (default), compact (float32) or none."),
    ] = "full",
    engine: Annotated[
        str,
        typer.Option(
            # A debugging switch, not a choice: both loops give the same trials.
            hidden=True,
            help="auto: kinematic trials in the compiled loop; python: all in the Python loop.",
        ),
    ] = "auto",
    layout: Annotated[
        str,
        typer.Option(
            help="Scene: paper (the distractor cup on the carry path) or clear (moved off it); "
            "another task's: one of its layouts."
        ),
    ] = "paper",
    task: Annotated[
        str,
        typer.Option(
            metavar="NAME|FILE",
            help="The task: pour (the paper's) or a task definition file (docs/tasks.md).",
        ),
    ] = "pour",
) -> None:
    """Run the paper's pilot study with simulated users and write its report."""
    with _loading_study(progress):
        from lfdassist.study import StudyConfig, console_table, default_workers, run_study

    _require_study_extra()

    config = StudyConfig(
        users=users,
        trials=trials,
        methods=_split(methods, "--methods"),
        populations=_split(population, "--population"),
        backend=backend,
        seed=seed,
        max_time=max_time,
        skills=None if skills is None else str(skills),
        params=_study_params(param),
        layout=layout,
        user=_user_overrides(user),
        task=task,
    )
    with _ends_when_asked(f"finished trials are kept; --resume continues in {out}"):
        outcome = run_study(
            config,
            out,
            default_workers() if workers is None else workers,
            resume=resume,
            overwrite=overwrite,
            progress=progress,
            engine=engine,
            logs=logs,
        )
    typer.echo(console_table(outcome.summary))
    typer.echo(f"ran {len(outcome.ran)} of {len(outcome.trials)} trials -> {out / 'report.md'}")


@app.command()
def bench(
    json_path: Annotated[
        Path | None, typer.Option("--json", help="Write the figures as JSON.")
    ] = None,
    only: Annotated[
        list[str] | None, typer.Option(help="Run the figures whose name starts so (repeatable).")
    ] = None,
    quick: Annotated[bool, typer.Option(help="A few samples each: checks the suite.")] = False,
) -> None:
    """Time the real-time loop's parts, the worlds and the study (needs a source checkout)."""
    from lfdassist.io import check_writable

    if json_path is not None:
        check_writable(json_path)
    suite = _bench_suite()
    suite.run(json_path, only=only, settings=suite.Settings.quick() if quick else None)


def _bench_suite() -> ModuleType:
    """The benchmark suite, ``benchmarks/suite.py`` of the source checkout this runs from."""
    folder = Path(__file__).resolve().parents[2] / "benchmarks"
    if not (folder / "suite.py").is_file():
        raise LfdassistError(
            f"lfdassist bench runs the suite of a source checkout; there is no {folder}/suite.py"
        )
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))
    return importlib.import_module("suite")


evaluate_app = typer.Typer(
    no_args_is_help=True, help="Offline evaluation of goal predictors on labelled movements."
)
app.add_typer(evaluate_app, name="evaluate")


@evaluate_app.command("run")
def evaluate_run(
    sets: Annotated[
        list[Path] | None,
        typer.Option("--set", help="Set folder (set.json), or a folder of them (repeatable)."),
    ] = None,
    log: Annotated[
        list[Path] | None, typer.Option(help="Labelled log table, used with --goals (repeatable).")
    ] = None,
    goals: Annotated[
        Path | None, typer.Option(help="Candidate goals (JSON) of the --log files.")
    ] = None,
    skill: Annotated[Path | None, typer.Option(help="Skill file of the --log files.")] = None,
    intended: Annotated[
        str | None,
        typer.Option(help="True goal of every --log (default: their intended/goal column)."),
    ] = None,
    name: Annotated[str, typer.Option(help="Name of the set the --log files make.")] = "logs",
    by: Annotated[
        str | None,
        typer.Option(help="Also score each set per value of this movement tag (e.g. subtask)."),
    ] = None,
    predictor: Annotated[
        list[str] | None,
        typer.Option(
            metavar="SPEC",
            help="[LABEL=]METHOD[:NAME=VALUE,...], e.g. traj=dmp:predictor=trajectory "
            "(repeatable; default dmp, hindsight, distance).",
        ),
    ] = None,
    out: Annotated[Path, typer.Option("--out", help="Folder for the report.")] = Path("evaluation"),
    floor: Annotated[float, typer.Option(help="Probability floor of the NLL.")] = 1e-6,
    bins: Annotated[int, typer.Option(help="Calibration bins.")] = 10,
    points: Annotated[int, typer.Option(help="Points of the curves over the movement.")] = 101,
    linear_scale: Annotated[float, typer.Option(help="m/s at full deflection (--log).")] = 0.2,
    angular_scale: Annotated[float, typer.Option(help="rad/s at full deflection (--log).")] = 0.4,
) -> None:
    """Score goal predictors on labelled movements: table, JSON, curves and calibration."""
    import shlex

    from rich.console import Console

    from lfdassist.command import CommandScale
    from lfdassist.evaluate import (
        DEFAULT_PREDICTORS,
        EvalSet,
        evaluate,
        movements_from_log,
        parse_predictor,
        read_sets,
        summary_rich,
        write_evaluation,
    )

    if not sets and not log:
        raise InvalidInputError("evaluate run: expected --set or --log")
    if log and goals is None:
        raise InvalidInputError("--log needs --goals")
    if not log and (goals, skill, intended) != (None, None, None):
        raise InvalidInputError("--goals, --skill and --intended apply to --log only")
    specs = tuple(parse_predictor(p) for p in predictor) if predictor else DEFAULT_PREDICTORS
    loaded = read_sets(sets or [])
    if log:
        assert goals is not None
        found = [m for path in log for m in movements_from_log(path, goals, skill, intended)]
        scale = CommandScale(linear_scale, angular_scale)
        loaded.append(EvalSet(name, tuple(found), scale, f"{len(log)} log file(s)"))
    words = ["lfdassist", "evaluate", "run"]
    words += [w for s in sets or [] for w in ("--set", str(s))]
    words += [w for p in log or [] for w in ("--log", str(p))]
    for option, value in (("--goals", goals), ("--skill", skill), ("--intended", intended)):
        words += [option, str(value)] if value is not None else []
    words += ["--by", by] if by is not None else []
    words += [w for p in specs for w in ("--predictor", p.text)] + ["--out", str(out)]
    command = shlex.join(words)
    total = sum(len(s.movements) for s in loaded) * len(specs)
    count = 0
    started = time.perf_counter()
    ticks = _Ticks(started)
    _say(
        f"scoring {len(specs)} predictor(s) on {total // max(len(specs), 1)} movements of "
        f"{len(loaded)} set(s)"
    )

    def progress(set_name: str, label: str, done: int, of: int) -> None:
        # A line when a set is done, and one every 4 s within a long set.
        nonlocal count
        count += 1
        if ticks.due(done == of) is not None:
            _say(f"  {set_name} / {label}: {done} of {of} movements ({count}/{total})")

    evaluation = evaluate(loaded, specs, floor, bins, points, progress, by)
    _say(f"  done ({time.perf_counter() - started:.1f} s); writing the report and its figures")
    started = time.perf_counter()
    paths = write_evaluation(evaluation, out, specs, loaded, command, say=_say)
    _say(f"  report written ({time.perf_counter() - started:.1f} s)")
    Console(width=160).print(summary_rich(evaluation))
    typer.echo(f"wrote {', '.join(p.name for p in paths)} -> {out}")


@evaluate_app.command("sets")
def evaluate_sets(
    out: Annotated[Path, typer.Option("--out", help="Folder for the set folders.")],
    kinds: Annotated[str, typer.Option(help="Sets to make: sim, demos, lasa.")] = "sim,demos,lasa",
    users: Annotated[int, typer.Option(help="Simulated users per population.")] = 3,
    trials: Annotated[int, typer.Option(help="Trials per simulated user.")] = 1,
    population: Annotated[
        str | None, typer.Option(help="Populations, comma-separated (default: all).")
    ] = None,
    lasa: Annotated[
        str | None, typer.Option(help="LASA shapes, comma-separated (default: all 26).")
    ] = None,
    lasa_rate: Annotated[
        float, typer.Option("--lasa-rate", help="Rate LASA is resampled to, Hz.")
    ] = 100.0,
    backend: Annotated[str, _BACKEND] = "kinematic",
    seed: Annotated[int, typer.Option(help="Seed of users, trials and goal order.")] = 0,
    overwrite: Annotated[bool, typer.Option(help="Replace sets already in --out.")] = False,
) -> None:
    """Make the labelled sets: simulated users, the demonstrations, LASA handwriting."""
    from lfdassist.evaluate import build_sets

    _check_backend(backend)
    made = build_sets(
        out,
        _split(kinds, "--kinds"),
        users,
        trials,
        seed,
        backend,
        None if population is None else _split(population, "--population"),
        None if lasa is None else _split(lasa, "--lasa"),
        overwrite,
        lasa_rate,
        say=_say,
    )
    for s in made:
        rows = sum(len(m.log) for m in s.movements)
        typer.echo(f"{s.name}: {len(s.movements)} movements, {rows} rows")
    typer.echo(f"wrote {len(made)} sets -> {out}")


@app.command()
def sweep(
    grid: Annotated[Path, typer.Argument(help="Grid file (YAML or TOML): base study + overrides.")],
    out: Annotated[Path, typer.Option("--out", help="Sweep folder.")],
    executor: Annotated[
        str, typer.Option(help="Where the trials run: local (this machine's cores) or ray.")
    ] = "local",
    address: Annotated[
        str | None,
        typer.Option(help="Ray cluster address (ray start --head prints it; default: a new one)."),
    ] = None,
    workers: Annotated[
        int | None, typer.Option(help="Trials at once (default: all cores / the cluster's CPUs).")
    ] = None,
    resume: Annotated[bool, typer.Option(help="Continue a stopped sweep in --out.")] = False,
    store: Annotated[
        str | None,
        typer.Option(
            help="Ray: shared (workers write into --out, every node must see it; default) or "
            "head (trials come back and this process writes them)."
        ),
    ] = None,
    retries: Annotated[
        int | None, typer.Option(help="Ray: times a trial whose worker died runs again (3).")
    ] = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
) -> None:
    """Run a grid of studies (one study folder per cell) and plot the measures per parameter."""
    with _loading_study(progress):
        from lfdassist.study import Executor, LocalExecutor, RayExecutor, default_workers
        from lfdassist.sweep import check_ray_address, read_grid, run_sweep

    _require_study_extra()

    cells = read_grid(grid)
    chosen: Executor
    if executor == "local":
        for option, value in (("--address", address), ("--store", store), ("--retries", retries)):
            if value is not None:
                raise InvalidInputError(f"{option}: only with --executor ray")
        chosen = LocalExecutor(default_workers() if workers is None else workers)
    elif executor == "ray":
        if importlib.util.find_spec("ray") is None:  # before the sweep starts, not in it
            raise InvalidInputError(
                "--executor ray: Ray is not installed; pip install 'lfdassist[ray]'"
            )
        chosen = RayExecutor(address, workers, store or "shared", 3 if retries is None else retries)
        check_ray_address(address)
    else:
        raise InvalidInputError(f"--executor: expected local or ray, got {executor!r}")
    with _ends_when_asked(f"finished trials are kept; --resume continues in {out}"):
        outcome = run_sweep(cells, out, chosen, resume=resume, progress=progress)
    total = sum(len(s.trials) for s in outcome.studies.values())
    typer.echo(
        f"{len(cells.cells)} cells, ran {outcome.ran} of {total} trials -> {out / 'sweep.md'}"
    )


# Running the study with people (docs/session.md).
from lfdassist.session.command import session_app  # noqa: E402

app.add_typer(session_app, name="session")

users_app = typer.Typer(no_args_is_help=True, help="The simulated users.")
app.add_typer(users_app, name="users")


@users_app.command("calibrate")
def users_calibrate(
    population: Annotated[
        str, typer.Option(help="The population (default: the people-calibrated one).")
    ] = "people",
    users: Annotated[int, typer.Option(help="Users drawn.")] = 24,
    trials: Annotated[int, typer.Option(help="Direct-control trials per user.")] = 1,
    seed: Annotated[int, typer.Option(help="Seed (users and trials), as the study's.")] = 0,
    backend: Annotated[str, _BACKEND] = "kinematic",
    max_time: Annotated[
        float, typer.Option("--max-time", help="A trial not done by then fails, s.")
    ] = 180.0,
    user: Annotated[
        list[str] | None,
        typer.Option(
            metavar="NAME=VALUE",
            help="User parameter for every drawn user, a value or a factor xF (repeatable).",
        ),
    ] = None,
) -> None:
    """Run direct-control trials of a population and print its fit to people's measures."""
    with _loading_study(True):
        from lfdassist.study import calibrate_users, format_calibration

    _say(f"running {users * trials} direct-control trial(s) of the population {population}")
    ticks = _Ticks(time.perf_counter())

    def ran(done: int, total: int) -> None:
        if (elapsed := ticks.due(done == total)) is not None:
            _say(f"  {done} of {total} trials ({elapsed:.1f} s)")

    result = calibrate_users(
        population, users, trials, seed, backend, max_time, _user_overrides(user), ran
    )
    typer.echo(format_calibration(result))


def main(argv: list[str] | None = None) -> int:
    """Run the tool; lfdassist errors become one line on stderr and exit code 2.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit code: 0, or 2 for bad input (an lfdassist error or a usage error: an
        unknown option, a missing argument, a value of the wrong type), each one line
        ``lfdassist: error: ...`` on stderr.
    """
    # Plain help, click's: rich's help formatter imports rich.markdown and markdown_it,
    # which alone cost about as much as the rest of the start-up.
    for typer_app in _typers(app):
        typer_app.rich_markup_mode = None
    try:
        command = typer.main.get_command(app)
        _placeholders(command)
        args = sys.argv[1:] if argv is None else argv
        quick = _quick_answer(command, args)
        if quick is not None:
            typer.echo(quick)
            return 0
        command(args=argv, prog_name="lfdassist", standalone_mode=False)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except LfdassistError as exc:
        typer.echo(f"lfdassist: error: {' '.join(str(exc).splitlines())}", err=True)
        return 2
    except _Stopped as stopped:
        name = signal.Signals(stopped.signum).name
        typer.echo(f"lfdassist: stopped by {name}: {stopped.resume}", err=True)
        return 128 + stopped.signum
    except Exception as exc:
        code = _click_exit(exc)
        if code is None:
            raise
        return code
    return 0


def _quick_answer(command: Any, args: list[str]) -> str | None:
    """The text of ``--version``, or of ``[COMMAND ...] --help``, without parsing; else None.

    Parsing checks every option of each group on the way with typer's pydantic-based
    coercion, whose import alone takes about 0.2 s; the help needs none of it.
    """
    if args == ["--version"]:
        return f"lfdassist {_version()}"
    if not args or args[-1] != "--help":
        return None
    ctx = command.context_class(command, info_name="lfdassist")
    for name in args[:-1]:
        sub = getattr(command, "commands", {}).get(name)
        if sub is None:
            return None  # an option or a wrong name: the parser says what is wrong
        command = sub
        ctx = command.context_class(command, info_name=name, parent=ctx)
    return str(command.get_help(ctx))


def _typers(top: typer.Typer) -> Iterator[typer.Typer]:
    """``top`` and the command groups under it."""
    yield top
    for group in top.registered_groups:
        if group.typer_instance is not None:
            yield from _typers(group.typer_instance)


def _placeholders(command: Any) -> None:
    """Give every option of ``command`` (and its subcommands) the one placeholder style.

    A flag (``--resume/--no-resume``) shows none; an option without its own metavar shows
    its type in capitals (``PATH``, ``INT``, ``FLOAT``, ``TEXT``; a repeatable option its
    item's, its help says it repeats), as an explicit metavar (``NAME=VALUE``) does.
    """
    for sub in getattr(command, "commands", {}).values():
        _placeholders(sub)
    # --help is made on first use and kept (click's get_help_option): made here, it is seen.
    shown_help = command.get_help_option(command.context_class(command))
    for param in [*getattr(command, "params", []), *([shown_help] if shown_help else [])]:
        kind = getattr(param, "param_type_name", "")
        if kind not in ("option", "argument") or (kind == "option" and param.metavar is not None):
            continue
        if getattr(param, "is_flag", False) or getattr(param, "is_bool_flag", False):
            param.metavar = ""
            continue
        shown = str(param.display_type(None)).strip("<>")
        if shown.startswith("list[") and shown.endswith("]"):
            shown = shown[5:-1]
        placeholder = _TYPE_NAMES.get(shown.lower(), shown.upper())
        if kind == "option":
            param.metavar = placeholder
        else:  # an argument is shown by its name, and its type beside it
            param.display_type_rich = lambda ctx, shown=placeholder: shown


_TYPE_NAMES = {"str": "TEXT", "path": "PATH", "int": "INT", "float": "FLOAT"}
"""Placeholders of the option types."""


def _click_exit(exc: Exception) -> int | None:
    """Report an exception of the command-line parser (click, as typer ships it) in one line.

    Returns
    -------
    int or None
        The exit code, or None when ``exc`` is not the parser's.
    """
    if not type(exc).__module__.endswith("click.exceptions"):
        return None
    name = type(exc).__name__
    if name == "NoArgsIsHelpError":  # the help was printed
        return 2
    if name == "Abort":
        typer.echo("lfdassist: aborted", err=True)
        return 1
    if name == "Exit":
        return int(getattr(exc, "exit_code", 0))
    ctx = getattr(exc, "ctx", None)
    where = ctx.command_path if ctx is not None else "lfdassist"
    format_message = getattr(exc, "format_message", None)
    message = format_message() if callable(format_message) else str(exc)
    message = " ".join(str(message).split())
    typer.echo(f"lfdassist: error: {where}: {message} (see {where} --help)", err=True)
    return 2


def run() -> None:
    """Console-script entry point."""
    code = main()
    if code > 128:
        # Stopped by a signal: skip the interpreter's last collection of everything loaded
        # (a second or more after a study's compiled code), so that the process ends now.
        import gc

        gc.freeze()
    sys.exit(code)


if __name__ == "__main__":
    sys.exit(main())
