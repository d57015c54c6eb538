"""The local process pool: results in item order, from worker processes."""

from __future__ import annotations

import os

import pytest

from taskqp.app.pool import run_all
from taskqp.errors import ConfigError


def square_and_pid(x: int) -> tuple[int, int]:
    return x * x, os.getpid()


def test_results_keep_the_order_of_the_items():
    out = run_all(square_and_pid, list(range(6)), jobs=2, progress=False)
    assert [v for v, _ in out] == [x * x for x in range(6)]
    assert os.getpid() not in {pid for _, pid in out}  # ran in workers


def test_one_job_runs_in_this_process():
    out = run_all(square_and_pid, [3], jobs=1, progress=False)
    assert out == [(9, os.getpid())]


def test_zero_jobs_is_a_config_error():
    with pytest.raises(ConfigError, match="jobs"):
        run_all(square_and_pid, [1, 2], jobs=0)


def nap_and_pid(seconds: float) -> int:
    import time

    time.sleep(seconds)
    return os.getpid()


def test_an_interrupt_stops_the_running_workers_at_once():
    """Ctrl-C while two workers are a minute into their jobs: run_all re-raises within
    seconds, keeps the finished result, and no worker is left running."""
    import signal
    import time

    def interrupt(*_):
        raise KeyboardInterrupt

    done: dict[int, int] = {}
    old = signal.signal(signal.SIGALRM, interrupt)
    signal.alarm(8)  # the workers have started by then (spawn takes a few seconds)
    t0 = time.perf_counter()
    try:
        with pytest.raises(KeyboardInterrupt):
            run_all(nap_and_pid, [0.0, 60.0, 60.0], jobs=2, progress=False, done=done)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert time.perf_counter() - t0 < 30  # not the minute the running jobs would take
    assert list(done) == [0]  # the finished one is kept
    time.sleep(0.5)
    stray = [int(d.name) for d in os.scandir("/proc") if d.name.isdigit()
             and _child_of(int(d.name), os.getpid())]
    assert not stray, stray


def _child_of(pid: int, parent: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            cmd = f.read()
    except OSError:
        return False
    return int(fields[1]) == parent and fields[0] != "Z" and b"spawn_main" in cmd
