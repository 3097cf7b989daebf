"""How ``make test`` hands the tests to its two workers (tests/conftest.py).

The files go heaviest first, by the recorded table, so that the two workers end
together; a test marked ``own_cache`` runs while the controller warms the kernel cache,
the others wait for the warm-up, and a failed warm-up stops the run naming its error.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest

from conftest import FILE_SECONDS, schedule_order, start_warm_up, wait_for_warm_up

ROOT = Path(__file__).resolve().parents[1]


def test_the_table_names_test_files_that_exist() -> None:
    missing = [name for name in FILE_SECONDS if not (ROOT / name).is_file()]
    assert missing == []
    assert all(name.startswith("tests/test_") for name in FILE_SECONDS)
    assert all(seconds > 0 for seconds in FILE_SECONDS.values())


def test_the_heaviest_files_go_first_and_own_cache_tests_first_in_their_file() -> None:
    heavy = sorted(FILE_SECONDS, key=FILE_SECONDS.__getitem__, reverse=True)[:2]
    assert FILE_SECONDS[heavy[0]] > FILE_SECONDS[heavy[1]]
    light = "tests/test_not_in_the_table.py"
    ids = [
        f"{light}::test_a",
        f"{heavy[1]}::test_b",
        f"{heavy[0]}::test_c[1]",
        f"{heavy[0]}::test_cold",
        f"{light}::test_d",
        "tests/test_also_not.py::test_e",
        f"{heavy[0]}::test_c[2]",
    ]
    order = [ids[i] for i in schedule_order(ids, own_cache={f"{heavy[0]}::test_cold"})]
    assert order == [
        f"{heavy[0]}::test_cold",
        f"{heavy[0]}::test_c[1]",
        f"{heavy[0]}::test_c[2]",
        f"{heavy[1]}::test_b",
        f"{light}::test_a",
        f"{light}::test_d",
        "tests/test_also_not.py::test_e",
    ]
    assert sorted(schedule_order(ids, own_cache=set())) == list(range(len(ids)))


def test_a_worker_waits_for_the_warm_up_to_end(tmp_path: Path) -> None:
    status = tmp_path / "status"
    ended: list[float] = []

    def wait() -> None:
        wait_for_warm_up(status, poll=0.01)
        ended.append(time.monotonic())

    waiter = threading.Thread(target=wait)
    waiter.start()
    time.sleep(0.3)
    assert ended == [] and waiter.is_alive()  # no status yet: still waiting
    written = time.monotonic()
    status.write_text("0\nwarm\n", encoding="utf-8")
    waiter.join(10.0)
    assert len(ended) == 1 and ended[0] >= written


def test_the_warm_up_process_writes_its_status(tmp_path: Path) -> None:
    status = start_warm_up(tmp_path, "print('loaded')")
    wait_for_warm_up(status, poll=0.01)
    code, _, said = status.read_text(encoding="utf-8").partition("\n")
    assert code == "0" and "loaded" in said
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log", "status"]  # no partial file


def test_a_failed_warm_up_stops_the_run_naming_its_error(tmp_path: Path) -> None:
    status = start_warm_up(tmp_path, "import sys; print('no kernel here'); sys.exit(4)")
    with pytest.raises(pytest.exit.Exception) as stopped:
        wait_for_warm_up(status, poll=0.01)
    assert "exit status 4" in str(stopped.value) and "no kernel here" in str(stopped.value)
    assert stopped.value.returncode == 3
