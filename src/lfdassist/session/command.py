"""The ``lfdassist session`` commands: serve, simulate, analyse.

Only typer and the errors are imported at start-up; the web framework, the teleop loop
and the study's analysis load when a command runs.
"""

from __future__ import annotations

import errno
from pathlib import Path
from typing import Annotated

import typer

from lfdassist.errors import InvalidInputError, LfdassistError
from lfdassist.teleop.command import (
    JOY_AXES,
    JOY_BUTTONS,
    DryRunOption,
    GoalsOption,
    HomeOption,
    JoyAxesOption,
    JoyButtonsOption,
    PoseTopicOption,
    RobotOption,
    TfFramesOption,
    TfGoalsOption,
)

__all__ = ["session_app"]

session_app = typer.Typer(
    no_args_is_help=True, help="Run the study with people: sessions, questionnaires, analysis."
)


def _require_session_extra() -> None:
    """One line naming the ``session`` extra when the web framework is not installed."""
    import importlib.util

    for module in ("starlette", "uvicorn", "multipart"):
        if importlib.util.find_spec(module) is None:
            raise LfdassistError(
                f"the session app needs {module}: pip install 'lfdassist[session]'"
            )


@session_app.command("serve")
def serve(
    db: Annotated[Path, typer.Option("--db", help="The study's SQLite database (created).")],
    host: Annotated[str, typer.Option(help="Address to bind (default: this machine only).")] = (
        "127.0.0.1"
    ),
    port: Annotated[int, typer.Option(help="TCP port.")] = 8000,
    input: Annotated[
        str,
        typer.Option(
            "--input", help="The participant's device: keyboard, gamepad, or joy (with --robot)."
        ),
    ] = "keyboard",
    simulated: Annotated[
        str | None,
        typer.Option(help="A simulated participant of this population runs the trials."),
    ] = None,
    seed: Annotated[int, typer.Option(help="Seed of the simulated participants.")] = 0,
    robot: RobotOption = None,
    goals: GoalsOption = None,
    tf_goals: TfGoalsOption = False,
    dry_run: DryRunOption = False,
    home: HomeOption = False,
    joy_axes: JoyAxesOption = JOY_AXES,
    joy_buttons: JoyButtonsOption = JOY_BUTTONS,
    pose_topic: PoseTopicOption = None,
    tf_frames: TfFramesOption = None,
    bags: Annotated[
        bool,
        typer.Option(
            "--bags",
            help="With --robot: each trial's MCAP bag (teleop's --bag) beside its step log.",
        ),
    ] = False,
) -> None:
    """Serve the experimenter's page (/) and the participants' pages (/p/ID) locally.

    With --robot the trials drive a real arm through the same bridge as lfdassist teleop
    --robot (its safety limits, watchdogs and --dry-run; docs/robot.md, docs/session.md).
    """
    _require_session_extra()
    import uvicorn

    from lfdassist.session._app import make_app
    from lfdassist.session._store import SessionStore
    from lfdassist.session._trials import (
        DeviceRunner,
        RobotRunner,
        SimulatedRunner,
        TrialRunner,
    )

    if not 0 < port < 65536:
        raise InvalidInputError(f"--port: expected 1-65535, got {port}")
    if robot is not None and simulated is not None:
        raise InvalidInputError("--robot and --simulated: choose one (who runs the trials)")
    _check_bind(host, port)
    runner: TrialRunner  # checked before the database is created
    if simulated is not None:
        runner = SimulatedRunner(simulated, seed)
    elif robot is not None:
        from lfdassist.teleop import RobotOptions

        options = RobotOptions(
            robot=robot,
            input=input,
            goals=goals,
            tf_goals=tf_goals,
            bag=None,
            dry_run=dry_run,
            home=home,
            joy_axes=joy_axes,
            joy_buttons=joy_buttons,
            pose_topic=pose_topic,
            frames=tf_frames,
        )
        runner = RobotRunner(options, bags=bags)
    else:
        _robot_only(goals=goals, tf_goals=tf_goals, dry_run=dry_run, home=home, bags=bags)
        _robot_only(pose_topic=pose_topic, tf_frames=tf_frames)
        _robot_only(joy_axes=joy_axes != JOY_AXES, joy_buttons=joy_buttons != JOY_BUTTONS)
        runner = DeviceRunner(input)
    _log_to_stderr()
    store = SessionStore(db)
    app = make_app(store, runner, hosts=[None] if host in ("0.0.0.0", "::", "") else [host])
    typer.echo(f"session: experimenter page http://{host}:{port}/ ({db})", err=True)
    try:
        uvicorn.run(app, host=host, port=port, log_level="warning")
    finally:
        store.close()


def _robot_only(**given: object) -> None:
    """Refuse a robot option given without ``--robot``, naming it."""
    for name, value in given.items():
        if value not in (None, False):
            raise InvalidInputError(f"--{name.replace('_', '-')}: only with --robot")


def _log_to_stderr() -> None:
    """The server's log: lfdassist's records (a failed trial's line, a stopped arm) on stderr."""
    import logging
    import sys

    logger = logging.getLogger("lfdassist")
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)


def _check_bind(host: str, port: int) -> None:
    """Refuse, before anything is created, an address the server could not listen on."""
    import socket

    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror:
        raise InvalidInputError(
            f"--host: cannot resolve {host!r} to an address of this machine"
        ) from None
    family, kind, proto, _, address = infos[0]
    with socket.socket(family, kind, proto) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as uvicorn binds
        try:
            probe.bind(address)
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise InvalidInputError(
                    f"--port: {port} is in use on {host} (another server?); choose another --port"
                ) from None
            raise InvalidInputError(
                f"--host: cannot listen on {host}:{port} ({exc.strerror}); --host must be an "
                "address of this machine"
            ) from None


@session_app.command("simulate")
def simulate(
    db: Annotated[Path, typer.Argument(help="The study's SQLite database (created).")],
    population: Annotated[
        str, typer.Option("--population", help="Population of the simulated participants.")
    ] = "demo-like",
    simulated: Annotated[
        str | None, typer.Option("--simulated", hidden=True, help="Old name of --population.")
    ] = None,
    participants: Annotated[int, typer.Option(help="How many to run.")] = 6,
    methods: Annotated[str, typer.Option(help="Methods, comma-separated.")] = (
        "dmp,hindsight,direct"
    ),
    trials: Annotated[int, typer.Option(help="Trials per method.")] = 5,
    practice_time: Annotated[float, typer.Option(help="Practice per method, s.")] = 120.0,
    max_time: Annotated[float, typer.Option(help="Time limit per trial, s.")] = 180.0,
    backend: Annotated[str, typer.Option(help="kinematic or mujoco.")] = "kinematic",
    seed: Annotated[int, typer.Option(help="Seed.")] = 0,
) -> None:
    """Simulated participants run whole sessions (trials and scripted questionnaires)."""
    _require_session_extra()
    from lfdassist.session._app import _settings_from_form
    from lfdassist.session._simulate import simulate_session

    population = population if simulated is None else simulated
    if participants < 1:
        raise InvalidInputError(f"--participants: expected >= 1, got {participants}")
    settings = _settings_from_form(
        {
            "name": "simulated",
            "methods": methods,
            "trials": str(trials),
            "practice_time": str(practice_time),
            "max_time": str(max_time),
            "participants": str(participants),
            "backend": backend,
        }
    )
    codes = simulate_session(
        db, population, participants, settings, seed, say=lambda t: typer.echo(t, err=True)
    )
    typer.echo(f"ran {len(codes)} simulated sessions ({', '.join(codes)}) -> {db}")


@session_app.command("analyse")
def analyse(
    db: Annotated[Path, typer.Argument(help="The study's SQLite database (read only).")],
    out: Annotated[Path, typer.Option("--out", help="Output folder.")],
) -> None:
    """The study's report of the sessions, with Table II, its statistics and H3."""
    from lfdassist.session._analyse import analyse_sessions

    result = analyse_sessions(db, out, say=lambda t: typer.echo(t, err=True))
    for note in result.warnings:
        typer.echo(f"lfdassist: warning: {note}", err=True)
    word = {True: "holds", False: "does not hold", None: "not tested"}[result.h3[0]]
    typer.echo(f"{len(result.trials)} trials, {len(result.ratings)} questionnaires -> {out}")
    typer.echo(f"H3 {word}: {result.h3[1]}")


@session_app.command("export")
def export(
    db: Annotated[Path, typer.Argument(help="The study's SQLite database (read only).")],
    out: Annotated[Path, typer.Option("--out", help="Output folder.")],
) -> None:
    """Every table of the database as CSV (participants, blinding key, trials, answers)."""
    from lfdassist.session._analyse import export_tables

    paths = export_tables(db, out)
    typer.echo(f"wrote {', '.join(p.name for p in paths)} -> {out}")
