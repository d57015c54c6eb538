"""A kinematic simulation: the user-owned loop of :class:`taskqp.Controller`, written once.

Each cycle: ``Controller.step(q, t, reference)`` -> command -> q += q_dot dt (Pinocchio's
integrate). Nothing here reaches inside the controller: the columns of the
:class:`~taskqp.app.result.Result` are the fields of each cycle's
:class:`~taskqp.controller.StepResult`, written into preallocated arrays; the recording and the
metrics are made from those arrays, in columns, after (or, for a live viewer, during) the run.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..controller import Controller
from ..stack import Stack
from ..state import CycleState
from ..world import World
from .progress import Progress
from .result import Result
from .scenario import Scenario


def simulate(
    scenario: Scenario,
    stack: Stack,
    *,
    on_chunk: Callable[[Result, int, int], None] | None = None,
    chunk: int = 1000,
    progress: bool = False,
    compute_metrics: bool = True,
    should_stop: Callable[[], bool] | None = None,
    announce: bool = False,
    warm_up: bool = True,
) -> Result:
    """Run ``stack`` in ``scenario`` and return the time series and metrics.

    Args:
        on_chunk: called as on_chunk(partial_result, start, stop) every ``chunk`` cycles with
            the rows [start, stop) filled so far (used to stream to a live viewer).
        progress: show a progress bar on stderr.
        compute_metrics: also fill ``Result.metrics`` (see :mod:`taskqp.app.metrics`).
        should_stop: polled once a cycle; when it returns True the run ends there, as it does
            on KeyboardInterrupt, and the result holds what was run (``interrupted=True``).
        announce: say so on stderr while the warm-up before the loop takes over a second
            (the kernels compile after an install).
        warm_up: False skips the warm-up (for a benchmark that records the loop's own
            solves: the rehearsal's made-up problems would be among them).

    Before the loop the controller warms up (:meth:`Controller.warm_up`), so that no cycle
    compiles a kernel or loads one from the cache: the cycle times are the loop's own.
    """
    robot = scenario.robot
    T, dt = scenario.steps, scenario.dt
    world = World(scenario.obstacles_at(0.0))
    n_obs = len(world)
    ctrl = Controller(stack, robot, world, dt)
    if warm_up:
        warm_up_controller(ctrl, scenario, say=announce)
    res = Result(
        scenario=scenario,
        stack=stack,
        t=np.arange(T + 1, dtype=np.float64) * dt,
        q=np.full((T + 1, robot.nq), np.nan),
        qdot=np.zeros((T, robot.nv)),
        x_ee=np.empty((T + 1, 3)),
        x_d=np.empty((T + 1, 3)),
        S_min=np.empty((T + 1, n_obs)),
        repulsion=np.zeros((T, 3)),
        cycle_time=np.zeros(T),
        solve_time=np.zeros(T),
        ok=np.ones(T, dtype=bool),
        degraded=np.zeros(T, dtype=bool),
        guard_correction=np.zeros(T),
        active={c: np.zeros(T, dtype=bool) for c in ctrl.constraint_names},
        late=np.zeros(T, dtype=bool),
        unavoidable=np.zeros(T, dtype=bool),
        jerk_relaxed=np.zeros(T, dtype=bool),
        obstacle_center=np.repeat(world.center[None], T + 1, axis=0),
        obstacle_rotation=np.repeat(world.rotation[None], T + 1, axis=0),
    )
    bar = Progress(T, "simulate", enabled=progress)
    done = T
    try:
        done = _loop(res, ctrl, scenario, on_chunk, chunk, bar, should_stop)
    except KeyboardInterrupt:  # q[k + 1] is written when cycle k completes
        unfinished = np.flatnonzero(np.isnan(res.q[:, 0]))
        done = int(unfinished[0]) - 1 if len(unfinished) else T
    if done < T:
        res = res.truncated(done)
        res.interrupted = True
        T = done
    # the last sample: positions and distances at q_T, no command
    _move(world, scenario, T * dt, res, T)
    last = CycleState(robot, world, dt)
    last.begin(res.q[T], T * dt, res.qdot[T - 1] if T else np.zeros(robot.nv), res.q[0])
    x_d, _ = scenario.reference(T * dt)
    res.x_ee[T], res.x_d[T] = last.x_ee, x_d
    res.S_min[T] = last.pairs.S_min if n_obs else ()
    if on_chunk is not None and res.sent < T:
        on_chunk(res, res.sent, T)
    bar.close(T)
    if compute_metrics:
        from .metrics import compute_metrics as _metrics

        res.metrics = _metrics(res)
    return res


def warm_up_controller(ctrl: Controller, scenario: Scenario, say: bool = True) -> float:
    """Every kernel ``ctrl`` can call compiled, or loaded from numba's cache, before a run
    starts (:meth:`Controller.warm_up` from the scenario's start); returns the seconds it
    took. While it takes longer than a second (compiling: the first run after an install or
    a change of the source) it says so."""
    note = threading.Timer(1.0, lambda: print(
        "taskqp: compiling the per-cycle kernels (once after an install; later runs load "
        "them from the cache) ...", file=sys.stderr, flush=True))
    if say:
        note.start()
    try:
        return ctrl.warm_up(scenario.q0, scenario.reference)
    finally:
        note.cancel()


def _move(world: World, scenario: Scenario, t: float, res: Result, k: int) -> None:
    """Every moving obstacle to its pose and twist at t; sample k of the result records the
    poses."""
    for name, m in scenario.motions.items():
        p, R, v, w = m(t)
        world.set_pose(name, p, R, linear=v, angular=w)
    if scenario.motions:
        res.obstacle_center[k], res.obstacle_rotation[k] = world.center, world.rotation


def _loop(res: Result, ctrl: Controller, scenario: Scenario,
          on_chunk: Callable[[Result, int, int], None] | None, chunk: int, bar: Progress,
          should_stop: Callable[[], bool] | None) -> int:
    """The control cycles; returns how many ran. res.q[k + 1] is written as soon as cycle k
    ends, so an interrupted run keeps a consistent prefix."""
    T = len(res.qdot)
    dt = scenario.dt
    model = scenario.robot.model
    reference = scenario.reference
    active = res.active
    world = ctrl.world
    q = scenario.q0.copy()
    res.q[0] = q
    for k in range(T):
        if should_stop is not None and should_stop():
            return k
        if scenario.motions:  # the obstacles where they are now, as a user's loop would
            _move(world, scenario, k * dt, res, k)
        step = ctrl.step(q, k * dt, reference)
        res.cycle_time[k] = step.time
        res.solve_time[k] = step.solve_time
        res.qdot[k] = step.qdot
        res.x_ee[k] = step.x_ee
        res.x_d[k] = step.x_d
        res.S_min[k] = step.S_min
        res.repulsion[k] = step.repulsion
        res.ok[k] = step.ok
        res.degraded[k] = step.degraded
        res.guard_correction[k] = step.guard_correction
        res.late[k] = step.late
        res.unavoidable[k] = step.unavoidable
        res.jerk_relaxed[k] = step.jerk_relaxed
        for name in step.active:
            active[name][k] = True
        q = pin.integrate(model, q, step.qdot * dt)
        res.q[k + 1] = q
        if on_chunk is not None and k + 1 - res.sent >= chunk:
            on_chunk(res, res.sent, k + 1)
            res.sent = k + 1
        bar.update(k + 1)
    return T
