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
