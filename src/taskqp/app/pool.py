"""Run many independent jobs (report runs, sweep scenes) on a local process pool.

``run_all(fn, items)`` maps a pure, picklable function over picklable items and returns the
results in the order of the items. Nothing here knows what a job is, so a distributed engine
can replace this module without touching the callers.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import TypeVar

from ..errors import ConfigError
from .progress import Progress

T = TypeVar("T")
R = TypeVar("R")


def default_jobs() -> int:
    """One worker per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def run_all(
    fn: Callable[[T], R],
    items: Sequence[T],
    *,
    jobs: int | None = None,
    what: str = "job",
    label: Callable[[T], str] = lambda item: "",
    progress: bool = True,
    done: dict[int, R] | None = None,
) -> list[R]:
    """``[fn(item) for item in items]`` on ``jobs`` worker processes (default: one per core).

    ``fn`` must be a module-level function; workers are started with ``spawn`` (no state is
    inherited, the same as on a remote engine). ``jobs=1`` runs in this process. Ctrl-C
    (or SIGTERM turned into KeyboardInterrupt by the caller) cancels the jobs not yet
    started, stops the workers of those still running (their results are lost) and
    re-raises; ``done`` (item index -> result), when given, holds every result finished by
    then, so that the caller can keep them. Workers ignore SIGINT: only this process decides.
    """
    done = {} if done is None else done
    jobs = default_jobs() if jobs is None else jobs
    if jobs < 1:
        raise ConfigError("jobs", jobs, "at least 1 worker process")
    bar = Progress(len(items), f"{what}s", progress and len(items) > 0, unit=what)
    try:
        return _run(fn, items, jobs, label, done, bar)
    finally:
        bar.close()


def _run(fn: Callable[[T], R], items: Sequence[T], jobs: int, label: Callable[[T], str],
         done: dict[int, R], bar: Progress) -> list[R]:
    if jobs == 1 or len(items) <= 1:
        for i, it in enumerate(items):
            done[i] = fn(it)
            bar.step(label(it))
        return [done[i] for i in range(len(items))]
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(jobs, len(items)), mp_context=ctx,
                             initializer=_ignore_sigint) as ex:
        pending: dict[Future[R], int] = {ex.submit(fn, it): i for i, it in enumerate(items)}
        try:
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for f in finished:
                    i = pending.pop(f)
                    done[i] = f.result()
                    bar.step(label(items[i]))
        except BaseException:
            for f in pending:
                f.cancel()
            # the scenes still running are given up: stop their workers now (leaving the
            # with-block would otherwise wait for each to finish, minutes for a slow scene)
            procs = list(getattr(ex, "_processes", {}).values())
            ex.shutdown(wait=False, cancel_futures=True)
            for proc in procs:
                if proc.is_alive():
                    proc.terminate()
            for proc in procs:
                proc.join(timeout=5)
            raise
    return [done[i] for i in range(len(items))]


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
