"""Study faults: one study per folder, killed writes, unknown settings, orphaned workers."""

from __future__ import annotations

import fcntl
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from lfdassist.errors import InvalidInputError
from lfdassist.study import StudyConfig, run_study
from lfdassist.study._lock import study_lock
from lfdassist.study._runner import completed_keys

CONFIG = StudyConfig(users=1, trials=1, methods=("direct",), populations=("demo-like",))


def _study(out: Path, **kwargs: object) -> pd.DataFrame:
    outcome = run_study(CONFIG, out, progress=False, **kwargs)  # type: ignore[arg-type]
    return outcome.summary


@pytest.mark.slow
def test_temporary_files_of_a_killed_write_are_not_trials_and_go_on_resume(
    tmp_path: Path,
) -> None:
    clean = _study(tmp_path / "clean")
    out = tmp_path / "damaged"
    _study(out)
    keys = completed_keys(out)
    assert len(keys) == 1
    key = next(iter(keys))
    strays = []
    for sub in ("trials", "logs"):
        stray = out / sub / f".{key}.parquet.1a2b3c.tmp.parquet"
        shutil.copy(out / sub / f"{key}.parquet", stray)
        strays.append(stray)
    (out / "trials" / f"{key}.parquet").unlink()  # the kill came before the trial row
    assert completed_keys(out) == set()  # a temporary file is never a finished trial
    outcome = run_study(CONFIG, out, resume=True, progress=False)
    assert outcome.ran == [key]  # exactly the damaged trial ran again
    assert not any(p.exists() for p in strays)
    pd.testing.assert_frame_equal(outcome.summary, clean)


def test_resume_without_the_settings_is_refused(tmp_path: Path) -> None:
    _study(tmp_path)
    (tmp_path / "study.json").unlink()
    before = sorted(p.name for p in tmp_path.rglob("*"))
    with pytest.raises(InvalidInputError, match=r"no study\.json"):
        run_study(CONFIG, tmp_path, resume=True, progress=False)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_out_that_is_a_file_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "results"
    out.write_text("keep me")
    with pytest.raises(InvalidInputError, match="is a file"):
        run_study(CONFIG, out, progress=False)
    assert out.read_text() == "keep me"


@pytest.mark.slow
def test_a_second_study_in_the_same_folder_is_refused_naming_the_holder(
    tmp_path: Path,
) -> None:
    out = tmp_path / "busy"
    with study_lock(out), pytest.raises(InvalidInputError, match=f"process {os.getpid()}"):
        run_study(CONFIG, out, progress=False)
    assert not (out / "study.json").exists()  # the refused run wrote nothing
    holder = subprocess.Popen(
        [sys.executable, "-c", _HOLD, str(out)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        with pytest.raises(InvalidInputError, match=f"process {holder.pid}"):
            run_study(CONFIG, out, progress=False)
    finally:
        holder.kill()
        holder.wait()
    _study(out)  # the lock went with the process that held it
    assert completed_keys(out)


def _held(folder: Path) -> bool:
    """Whether another process holds the study lock (``flock``) on ``folder``."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)
    return False


@pytest.mark.slow
def test_two_studies_started_together_in_one_folder_one_is_refused(tmp_path: Path) -> None:
    """Two real studies in one folder at the same time: the second is refused.

    The second starts once the first holds the folder (two processes started at the same
    instant need not overlap: a small study can end before the other has imported). The
    first runs the `people` users' long trials, so that it holds the folder for several
    times as long as the second takes to start.
    """
    out = tmp_path / "both"
    command = [sys.executable, "-m", "lfdassist", "study", "--out", str(out), "--users", "3"]
    command += ["--trials", "4", "--methods", "direct,dmp", "--population", "people"]
    command += ["--workers", "1", "--no-progress"]
    pipes = {"stdout": subprocess.PIPE, "stderr": subprocess.PIPE, "text": True}
    first = subprocess.Popen(command, **pipes)  # type: ignore[call-overload]
    deadline = time.monotonic() + 120.0
    while not _held(out) and first.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert _held(out), "the first study never held its folder"
    second = subprocess.Popen(command, **pipes)  # type: ignore[call-overload]
    outputs = [p.communicate() for p in (first, second)]
    assert (first.returncode, second.returncode) == (0, 2), outputs
    err = outputs[1][1]
    assert err.count("\n") == 1 and err.startswith(f"lfdassist: error: {out}: a study is")
    assert f"process {first.pid}" in err
    # The study that ran did each trial once; the refused one wrote nothing.
    assert len(completed_keys(out)) == 24
    assert len(list((out / "trials").glob("*.parquet"))) == 24


_HOLD = """
import sys, time
from pathlib import Path
from lfdassist.study._lock import study_lock
with study_lock(Path(sys.argv[1])):
    print("held", flush=True)
    time.sleep(600)
"""

_LONG = """
import sys
from lfdassist.study import StudyConfig, run_study
config = StudyConfig(users=2, trials=3, methods=("direct", "dmp"), populations=("demo-like",))
run_study(config, sys.argv[1], workers=2, progress=False)
"""


def _children(pid: int) -> set[int]:
    """PIDs whose parent is ``pid``, from ``/proc``."""
    found = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.add(int(entry.name))
    return found


def _alive(pid: int) -> bool:
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _descendants(pid: int) -> set[int]:
    """Every process below ``pid`` (children, their children, ...)."""
    found: set[int] = set()
    todo = [pid]
    while todo:
        new = _children(todo.pop()) - found
        found |= new
        todo.extend(new)
    return found


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl is Linux's")
def test_workers_die_with_the_study_process(tmp_path: Path) -> None:
    study = subprocess.Popen([sys.executable, "-c", _LONG, str(tmp_path / "s")])
    try:
        workers: set[int] = set()
        for _ in range(600):  # until both workers run (the first trials take a while)
            workers = _children(study.pid)
            if len(workers) >= 2 and any((tmp_path / "s" / "logs").glob("*")):
                break
            time.sleep(0.1)
        assert len(workers) >= 2
        below = _descendants(study.pid)
    finally:
        os.kill(study.pid, signal.SIGKILL)  # the main PID only
        study.wait()
    # Every process of the study is gone within 2 s (waiting up to a deadline: the kernel
    # delivers the parent-death signal at once; this is not a timing of it).
    deadline = time.monotonic() + 2.0
    while any(_alive(p) for p in below) and time.monotonic() < deadline:
        time.sleep(0.02)
    assert not [p for p in below if _alive(p)]
    # ... so no trial is written after the kill, and a resume would not repeat one.
    trials = tmp_path / "s" / "trials"
    finished = sorted(p.name for p in trials.glob("*.parquet")) if trials.exists() else []
    time.sleep(0.5)
    after = sorted(p.name for p in trials.glob("*.parquet")) if trials.exists() else []
    assert after == finished


@pytest.mark.slow
def test_damaged_finished_trials_are_set_aside_and_run_again(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = StudyConfig(users=1, trials=4, methods=("direct",), populations=("demo-like",))
    clean = run_study(config, tmp_path / "clean", progress=False).summary
    out = tmp_path / "damaged"
    run_study(config, out, progress=False)
    keys = sorted(completed_keys(out))
    assert len(keys) == 4
    junk, other, no_log, wrong_key = keys
    (out / "trials" / f"{junk}.parquet").write_bytes(b"not parquet")
    pd.DataFrame({"x": [1.0]}).to_parquet(out / "trials" / f"{other}.parquet")
    (out / "logs" / f"{no_log}.parquet").unlink()
    renamed = pd.read_parquet(out / "trials" / f"{wrong_key}.parquet")
    renamed["key"] = junk
    renamed.to_parquet(out / "trials" / f"{wrong_key}.parquet")
    outcome = run_study(config, out, resume=True, progress=False)
    assert sorted(outcome.ran) == keys  # exactly the four damaged trials ran again
    said = capsys.readouterr().err
    for key in keys:
        assert f"trial {key}:" in said
    assert "other columns" in said and "step log is missing" in said
    # each damaged trial's files are kept aside (the one without a log: its row)
    assert sorted(p.name for p in (out / "damaged" / "trials").iterdir()) == [
        f"{k}.parquet" for k in keys
    ]
    pd.testing.assert_frame_equal(outcome.summary, clean)


def test_a_finished_study_leaves_no_temporary_file_of_a_killed_write(tmp_path: Path) -> None:
    """A worker killed while it wrote (its trial then ran again) leaves a hidden temporary
    file; the study deletes it once its trials are done, without a second run."""
    from lfdassist.study import LocalExecutor, open_study, run_jobs

    config = StudyConfig(
        users=1, trials=1, methods=("direct",), populations=("demo-like",), max_time=3.0
    )
    out = tmp_path / "s"
    with open_study(config, out) as study:
        jobs = study.jobs()
        ended = run_jobs(jobs, LocalExecutor(1), False, len(jobs))
        left = [out / "logs" / ".x.parquet.0123456789ab.tmp.parquet"]
        left.append(out / "trials" / ".x.parquet.0123456789ab.tmp.parquet")
        for path in left:
            path.write_bytes(b"PAR1 half a file")
        study.finish([job.spec.key for job in ended])
    assert not any(path.exists() for path in left)
    assert len(completed_keys(out)) == 1
