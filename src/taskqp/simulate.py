"""The control loop: a kinematic simulation of one stack in one scenario.

Each cycle: Frame.update(q, t) -> controller.solve(frame) -> q_dot -> q += q_dot dt (Pinocchio's
integrate). Every signal is written into preallocated arrays; the recording and the metrics are
made from those arrays, in columns, after (or, for a live viewer, during) the run.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .frame import Frame
from .scenario import Scenario
from .stack import Stack


@dataclass
class Result:
    """Time series of one run (T control cycles, T + 1 samples) and its metrics.

    Attributes:
        t: (T + 1,) sample times [s].
        q: (T + 1, nq) configurations [rad]; qdot: (T, nv) commands [rad/s].
        x_ee, x_d: (T + 1, 3) actual and desired end-effector positions [m].
        S_min: (T + 1, O) minimum pseudo-distance of the arm to each obstacle (eq. 9).
        force: (T, 3) repulsive velocity adjustment Delta x_adj [m/s].
        cycle_time: (T,) controller time per cycle (frame update + solve) [s].
        solve_time: (T,) the controller's share of it (tasks, constraints, solver) [s].
        ok: (T,) False where the first level failed (no valid command this cycle).
        degraded: (T,) True where a lower level failed and the levels above stood.
        guard_correction: (T,) how far the output guard moved each command [rad/s] (0: not
            at all; inf: the controller's command was not finite).
        metrics: the metrics.json dictionary.
        interrupted: the run was stopped early (Ctrl-C, SIGTERM, ``should_stop``); the arrays
            then hold the cycles that were run.
        sent: cycles already passed to ``on_chunk`` (the live stream's progress).
    """

    scenario: Scenario
    stack: Stack
    t: NDArray[np.float64]
    q: NDArray[np.float64]
    qdot: NDArray[np.float64]
    x_ee: NDArray[np.float64]
    x_d: NDArray[np.float64]
    S_min: NDArray[np.float64]
    force: NDArray[np.float64]
    cycle_time: NDArray[np.float64]
    solve_time: NDArray[np.float64]
    ok: NDArray[np.bool_]
    degraded: NDArray[np.bool_]
    guard_correction: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    metrics: dict[str, Any] = field(default_factory=dict)
    interrupted: bool = False
    sent: int = 0

    @property
    def error(self) -> NDArray[np.float64]:
        """(T + 1,) tracking error |x_d - x_ee| [m]."""
        return np.linalg.norm(self.x_d - self.x_ee, axis=1)


def _progress(done: int, total: int) -> None:
    width = 30
    n = int(width * done / total)
    sys.stderr.write(f"\r  [{'#' * n}{'.' * (width - n)}] {100 * done // total:3d}%")
    if done == total:
        sys.stderr.write("\n")
    sys.stderr.flush()


def simulate(
    scenario: Scenario,
    stack: Stack,
    *,
    on_chunk: Callable[[Result, int, int], None] | None = None,
    chunk: int = 1000,
    progress: bool = False,
    compute_metrics: bool = True,
    should_stop: Callable[[], bool] | None = None,
) -> Result:
    """Run ``stack`` in ``scenario`` and return the time series and metrics.

    Args:
        on_chunk: called as on_chunk(partial_result, start, stop) every ``chunk`` cycles with
            the rows [start, stop) filled so far (used to stream to a live viewer).
        progress: draw a progress bar on stderr.
        compute_metrics: also fill ``Result.metrics`` (see :mod:`taskqp.metrics`).
        should_stop: polled once a cycle; when it returns True the run ends there, as it does
            on KeyboardInterrupt, and the result holds what was run (``interrupted=True``).
    """
    robot = scenario.robot
    T, dt = scenario.steps, scenario.dt
    O = len(scenario.obstacles)
    frame = Frame(robot, scenario.obstacles, scenario.reference, dt)
    controller = stack.controller()
    res = Result(
        scenario=scenario,
        stack=stack,
        t=np.arange(T + 1) * dt,
        q=np.full((T + 1, robot.nq), np.nan),
        qdot=np.zeros((T, robot.nv)),
        x_ee=np.empty((T + 1, 3)),
        x_d=np.empty((T + 1, 3)),
        S_min=np.empty((T + 1, O)),
        force=np.zeros((T, 3)),
        cycle_time=np.zeros(T),
        solve_time=np.zeros(T),
        ok=np.ones(T, dtype=bool),
        degraded=np.zeros(T, dtype=bool),
        guard_correction=np.zeros(T),
    )
    q = scenario.q0.copy()
    model = robot.model
    clock = time.perf_counter
    tick = max(T // 50, 1)
    done = T
    try:
        done = _loop(res, frame, controller, stack.guard, q, model, clock, on_chunk, chunk,
                     progress, tick, should_stop)
    except KeyboardInterrupt:  # q[k + 1] is written when cycle k completes
        unfinished = np.flatnonzero(np.isnan(res.q[:, 0]))
        done = int(unfinished[0]) - 1 if len(unfinished) else T
    if done < T:
        res = _truncate(res, done)
        res.interrupted = True
        T = done
    q = res.q[T]
    frame.update(q, T * dt)
    res.x_ee[T], res.x_d[T] = frame.x_ee, frame.x_d
    res.S_min[T] = frame.pairs.S.min(axis=0) if O else ()
    if on_chunk is not None and res.sent < T:
        on_chunk(res, res.sent, T)
    if progress:
        _progress(T, T)
    if compute_metrics:
        from .metrics import compute_metrics as _metrics

        res.metrics = _metrics(res)
    return res


def _loop(res, frame, controller, guard, q, model, clock, on_chunk, chunk, progress, tick,
          should_stop) -> int:  # type: ignore[no-untyped-def]
    """The control cycles; returns how many ran. res.q[k + 1] is written as soon as cycle k
    ends, so an interrupted run keeps a consistent prefix."""
    T = len(res.qdot)
    dt = frame.dt
    O = frame.n_obstacles
    res.q[0] = q
    for k in range(T):
        if should_stop is not None and should_stop():
            return k
        t0 = clock()
        frame.update(q, k * dt)
        t1 = clock()
        qdot = controller.solve(frame)
        if guard is not None:
            qdot, res.guard_correction[k] = guard.apply(frame, qdot)
        t2 = clock()
        res.cycle_time[k] = t2 - t0
        res.solve_time[k] = t2 - t1
        res.qdot[k] = qdot
        res.x_ee[k] = frame.x_ee
        res.x_d[k] = frame.x_d
        res.S_min[k] = frame.pairs.S.min(axis=0) if O else ()
        res.force[k] = frame.force
        res.ok[k] = controller.last_ok
        res.degraded[k] = controller.last_degraded
        frame.qdot_prev = qdot
        q = pin.integrate(model, q, qdot * dt)
        res.q[k + 1] = q
        if on_chunk is not None and k + 1 - res.sent >= chunk:
            on_chunk(res, res.sent, k + 1)
            res.sent = k + 1
        if progress and (k % tick == 0):
            _progress(k, T)
    return T


def _truncate(res: Result, n: int) -> Result:
    """The first n cycles (n + 1 samples) of a result."""
    import dataclasses

    cut = dataclasses.replace(
        res, t=res.t[: n + 1], q=res.q[: n + 1], qdot=res.qdot[:n], x_ee=res.x_ee[: n + 1],
        x_d=res.x_d[: n + 1], S_min=res.S_min[: n + 1], force=res.force[:n],
        cycle_time=res.cycle_time[:n], solve_time=res.solve_time[:n], ok=res.ok[:n],
        degraded=res.degraded[:n], guard_correction=res.guard_correction[:n],
        sent=min(res.sent, n))
    return cut
