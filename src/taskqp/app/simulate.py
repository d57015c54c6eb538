"""A simulation: the user-owned loop of :class:`taskqp.Controller`, written once.

Each cycle: the plant is measured -> ``Controller.step(q, t, reference)`` -> command -> the
plant holds it for one period (:mod:`taskqp.app.plant`: by default q += q_dot dt, Pinocchio's
integrate; or a MuJoCo model of the robot). Nothing here reaches inside the controller: the
columns of the :class:`~taskqp.app.result.Result` are the fields of each cycle's
:class:`~taskqp.controller.StepResult`, written into preallocated arrays; the recording and the
metrics are made from those arrays, in columns, after (or, for a live viewer, during) the run.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from ..controller import Controller
from ..stack import Stack
from ..state import CycleState
from ..world import World
from . import precompile
from .faults import CommandLine, Faults, Jumped, Sensors
from .plant import KinematicPlant, MujocoOptions, MujocoPlant, make_plant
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
    plant: str | KinematicPlant | MujocoPlant = "kinematic",
    plant_options: MujocoOptions | None = None,
    faults: Faults | None = None,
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
        plant: what the commands drive: "kinematic" (the perfect integrator), "mujoco" (a
            MuJoCo model of the robot, :class:`~taskqp.app.plant.MujocoPlant`, built with
            ``plant_options``), or a plant made for this scenario. The controller reads the
            plant's measured q, and with the MuJoCo plant its measured q̇ too.
        faults: what lies between the plant and the controller (:mod:`taskqp.app.faults`:
            latency, missed cycles, joint noise, obstacles seen through a camera, a reference
            that jumps); the judges see the truth.

    Before the loop the controller warms up (:meth:`Controller.warm_up`), so that no cycle
    compiles a kernel or loads one from the cache: the cycle times are the loop's own.
    """
    faults = faults or Faults()
    if faults.jump is not None:
        import dataclasses

        scenario = dataclasses.replace(scenario, reference=Jumped(
            scenario.reference, faults.jump, faults.jump_time))
    robot = scenario.robot
    T, dt = scenario.steps, scenario.dt
    world = World(scenario.obstacles_at(0.0))
    n_obs = len(world)
    ctrl = Controller(stack, robot, world, dt)
    the_plant = make_plant(plant, scenario, plant_options) if isinstance(plant, str) else plant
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
        unavoidable_seen=np.zeros(T if faults.distorts_sensing else 0, dtype=bool),
        jerk_relaxed=np.zeros(T, dtype=bool),
        obstacle_center=np.repeat(world.center[None], T + 1, axis=0),
        obstacle_rotation=np.repeat(world.rotation[None], T + 1, axis=0),
        plant=the_plant.name,
        plant_info=the_plant.describe(),
        qdot_measured=np.zeros((T + 1, robot.nv)),
        faults=faults.describe() if faults.any else None,
    )
    if isinstance(the_plant, MujocoPlant):
        res.plant_distance = np.full((T + 1, n_obs), np.inf)
        res.torque = np.zeros((T, robot.nv))
    bar = Progress(T, "simulate", enabled=progress)
    done = T
    try:
        line = CommandLine(faults, robot.nv)
        sensors = Sensors(faults, [o.name for o in scenario.obstacles],
                          lambda t: _poses_now(scenario, t))
        done = _loop(res, ctrl, the_plant, scenario, on_chunk, chunk, bar, should_stop,
                     line, sensors)
        if res.faults is not None:
            res.faults |= {"missed_cycles": line.missed_cycles, "camera_frames": sensors.frames}
    except KeyboardInterrupt:  # q[k + 1] is written when cycle k completes
        unfinished = np.flatnonzero(np.isnan(res.q[:, 0]))
        done = int(unfinished[0]) - 1 if len(unfinished) else T
    if done < T:
        res = res.truncated(done)
        res.interrupted = True
        T = done
    # the last sample: positions and distances at q_T, no command (the true poses)
    final = World(scenario.obstacles_at(0.0))
    _move(final, scenario, T * dt, res, T)
    last = CycleState(robot, final, dt)
    last.begin(res.q[T], T * dt, res.qdot[T - 1] if T else np.zeros(robot.nv), res.q[0])
    x_d, _ = scenario.reference(T * dt)
    res.x_ee[T], res.x_d[T] = last.x_ee, x_d
    res.S_min[T] = last.pairs.S_min if n_obs else ()
    if isinstance(the_plant, MujocoPlant) and n_obs:
        res.plant_distance[T] = the_plant.judge(T * dt)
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
    a change of the source) it says so, and starts a second process that compiles the same
    kernels from the other end (:mod:`taskqp.app.precompile`)."""
    def compiling() -> None:
        print("taskqp: compiling the per-cycle kernels (once after an install; later runs "
              "load them from the cache) ...", file=sys.stderr, flush=True)
        precompile.start()

    note = threading.Timer(1.0, compiling)
    if say:
        note.start()
    try:
        return ctrl.warm_up(scenario.q0, scenario.reference)
    finally:
        note.cancel()


def _move(world: World, scenario: Scenario, t: float, res: Result, k: int) -> None:
    """Every moving obstacle to its pose and twist at t; sample k of the result records the
    poses."""
    scenario.move(world, t)
    if scenario.motions:
        res.obstacle_center[k], res.obstacle_rotation[k] = world.center, world.rotation


def _poses_now(scenario: Scenario, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Every obstacle's centre (O, 3) [m] and rotation (O, 3, 3) at time t, as it really is
    (what a camera sees)."""
    centers, rotations = scenario.poses_at(np.array([t]))
    return centers[0], rotations[0]


def _loop(res: Result, ctrl: Controller, plant: KinematicPlant | MujocoPlant, scenario: Scenario,
          on_chunk: Callable[[Result, int, int], None] | None, chunk: int, bar: Progress,
          should_stop: Callable[[], bool] | None, line: CommandLine, sensors: Sensors) -> int:
    """The control cycles; returns how many ran. res.q[k + 1] is written as soon as cycle k
    ends, so an interrupted run keeps a consistent prefix. ``line`` carries the commands to
    the plant, ``sensors`` the plant and the obstacles to the controller (faults.py)."""
    T = len(res.qdot)
    dt = scenario.dt
    reference = scenario.reference
    active = res.active
    world = ctrl.world
    judged = isinstance(plant, MujocoPlant)
    camera = sensors.faults.camera
    truth = World(scenario.obstacles_at(0.0)) if camera else world  # what the judges see
    # where the controller sees through faults, a second one judges its unavoidable cycles
    # on the truth (Result.unavoidable)
    oracle = (Controller(ctrl.stack, ctrl.robot, truth, dt)
              if sensors.faults.distorts_sensing else None)
    q, qdot = plant.measure()
    res.q[0] = q
    for k in range(T):
        if should_stop is not None and should_stop():
            return k
        if scenario.motions:  # the obstacles where they are now, as a user's loop would
            _move(truth, scenario, k * dt, res, k)
        sensors.obstacles(world, k * dt)  # or as a camera saw them
        # a plant that measures its velocities hands them on (the kinematic one's would be
        # the previous command, which the controller already has)
        history = ctrl.history() if oracle is not None else None
        step = ctrl.step(sensors.joints(q), k * dt, reference, qdot=qdot if judged else None)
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
        if oracle is not None and history is not None:
            res.unavoidable_seen[k] = step.unavoidable
            if step.unavoidable:  # the same cycle, from the same history, on the truth
                oracle.resume(history)
                res.unavoidable[k] = oracle.step(q, k * dt, reference,
                                                 qdot=qdot if judged else None).unavoidable
        res.jerk_relaxed[k] = step.jerk_relaxed
        for name in step.active:
            active[name][k] = True
        out = plant.advance(line.send(step.qdot), k * dt, dt)
        if judged:
            res.plant_distance[k] = out.distance
            res.torque[k] = out.torque
        q, qdot = plant.measure()
        res.q[k + 1] = q
        res.qdot_measured[k + 1] = qdot
        if on_chunk is not None and k + 1 - res.sent >= chunk:
            on_chunk(res, res.sent, k + 1)
            res.sent = k + 1
        bar.update(k + 1)
    return T
