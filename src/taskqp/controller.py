"""The controller a user's loop calls once a cycle.

    ctrl = Controller(stack, robot, world, dt=0.001)      # made once: solvers, buffers
    while running:
        world.set_pose("cup", p)                           # the obstacles as they are now
        res = ctrl.step(q, t, target=(x_d, xd_dot))        # -> a StepResult
        send_velocity(res.qdot)

:meth:`Controller.step` starts the cycle's :class:`~taskqp.state.CycleState`, lets the stack's
mode (projection or QP) solve it, passes the command through the output guard and returns
everything the cycle produced as a :class:`StepResult`: nothing is left to read afterwards.
The controller keeps only what a controller must remember: its previous command and that
command's acceleration (for the acceleration and jerk limits and the guard), the configuration
it started from, and the previous cycle's configuration and pair pseudo-distances (what the
barrier's linear prediction missed).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .checks import numbers
from .constraints.base import Constraint
from .controllers.base import LevelStatus
from .controllers.plan import build as build_plan
from .controllers.qp import QPController
from .errors import ConfigError
from .guard import OutputGuard
from .kernels import kernel
from .robot import RobotModel
from .stack import reach_of
from .state import CycleState
from .tasks.base import Task
from .tasks.repulsion import DynamicRepulsion
from .world import World

if TYPE_CHECKING:
    from .stack import Stack

#: a target: a position (3,) [m] (held still), a pair (position (3,), velocity (3,) [m/s]),
#: or a reference callable t -> (position, velocity) such as :class:`taskqp.Circle`
Target = ArrayLike | tuple[ArrayLike, ArrayLike] | Callable[[float], Any] | None


class StepResult(NamedTuple):
    """Everything one cycle produced.

    Attributes:
        qdot: (nv,) the joint-velocity command to send [rad/s] (after the output guard).
        status: the cycle's worst level status: ``"solved"``, ``"softened"``, ``"braked"``
            or ``"degraded"`` (see :data:`taskqp.controllers.base.LevelStatus`).
        levels: the status of each priority level, highest first.
        active: names of the constraints that bind at the command.
        S_min: (O,) the smallest pseudo-distance of the arm to each obstacle (eq. 9), in the
            world's order: exact below the stack's ``pair_reach()``; beyond it a lower bound
            (the broad phase's; for spheres the same value to rounding).
        x_ee: (3,) end-effector position [m]; x_d: (3,) the target position [m].
        repulsion: (3,) the repulsive adjustment Delta x_adj of this cycle [m/s] (zero when
            the stack has no repulsive field or it did not act).
        guard_correction: how far the output guard moved the command [rad/s] (0: not at all;
            inf: the mode's command was not finite).
        time: the whole step [s]; solve_time: its share after the inputs were set (tasks,
            constraints, kinematics they asked for, solver, guard) [s].
        late: the solve ran past the stack's ``time_limit`` and sent what it had
            (:class:`taskqp.Stack`); always False without one.
        unavoidable: level 1 failed because a barrier asked for a retreat no command within
            the joint limits can give while an obstacle moves (QP mode; docs/
            moving-obstacles.md); the command is the ladder's best retreat.
        jerk_relaxed: the command leaves the jerk limit's box: a barrier or a hard limit
            needed more (QP mode with :class:`taskqp.constraints.JointJerkLimits`;
            docs/smooth-commands.md).
    """

    qdot: NDArray[np.float64]
    status: LevelStatus
    levels: tuple[LevelStatus, ...]
    active: tuple[str, ...]
    S_min: NDArray[np.float64]
    x_ee: NDArray[np.float64]
    x_d: NDArray[np.float64]
    repulsion: NDArray[np.float64]
    guard_correction: float
    time: float
    solve_time: float
    late: bool = False
    unavoidable: bool = False
    jerk_relaxed: bool = False

    @property
    def ok(self) -> bool:
        """Level 1 was solved as posed (not softened, not braked)."""
        return self.status in ("solved", "degraded")

    @property
    def degraded(self) -> bool:
        return self.status == "degraded"


class History(NamedTuple):
    """What a controller carries from one cycle to the next (:meth:`Controller.history`).

    Attributes:
        prev: (nv,) the previous command [rad/s].
        acc: (nv,) (previous command - the one before) / dt [rad/s^2].
        q_start: (nq,) the run's first configuration [rad] (None before the first cycle).
    """

    prev: NDArray[np.float64]
    acc: NDArray[np.float64]
    q_start: NDArray[np.float64] | None


class Controller:
    """A stack running on one robot in one world, called once a cycle.

    Args:
        stack: the tasks, constraints and mode (:class:`taskqp.Stack`).
        robot: the robot model.
        world: the obstacles; the user's loop moves them with :meth:`World.set_pose` between
            cycles (None: a world with no obstacles).
        dt: the control period [s] (barrier rates and acceleration limits depend on it).
        strict: hand tasks read-only arrays (a task that writes into the state fails at once)
            and check every task's rows at the boundary, shipped ones included; for
            developing a task (slower, and it compiles extra kernel specialisations).
        reach: the S below which the link x obstacle pairs are evaluated exactly, the rest
            bounded by the broad phase (:class:`~taskqp.geometry.PairField`); None (default):
            the stack's :meth:`~taskqp.Stack.pair_reach`, read again each cycle so that a zone
            changed in a running loop moves it too; ``math.inf``: every pair searched.
    """

    def __init__(self, stack: Stack, robot: RobotModel, world: World | None = None,
                 dt: float = 1e-3, strict: bool = False, reach: float | None = None) -> None:
        if not (isinstance(dt, (int, float)) and np.isfinite(dt) and dt > 0):
            raise ConfigError("dt", dt, "a positive control period [s]")
        if reach is not None and not (isinstance(reach, (int, float)) and not np.isnan(reach)):
            raise ConfigError("reach", reach, "None (the stack's) or an S, inf for every pair")
        if world is None:
            world = World()
        if not isinstance(world, World):
            raise ConfigError("world", world, "a taskqp.World")
        self.stack, self.robot, self.world, self.dt = stack, robot, world, float(dt)
        sources = stack.reach_sources()
        self._reach_sources = sources if reach is None else None
        self.state = CycleState(robot, world, dt, read_only=strict,
                                reach=reach_of(sources) if reach is None else float(reach))
        self.mode = stack.mode_controller()
        self.guard = stack.guard
        self._fields = [c for c in stack.components() if isinstance(c, DynamicRepulsion)]
        # what depends only on the robot, dt and the obstacles' shapes, made now rather than
        # in the first cycle (a_max="robot" is searched here; a j_max of the wrong length, or
        # a margin beyond the activation, fails here)
        for c in stack.components():
            if isinstance(c, (Task, Constraint, OutputGuard)):
                c.prepare(self.state)
        self.mode.prepare(self.state)
        if isinstance(self.mode, QPController):  # the stack's compiled cycle, if it has one
            self.mode.plan = build_plan(self.mode, self.state)
        #: names of the stack's constraints (what ``StepResult.active`` can hold)
        self.constraint_names: tuple[str, ...] = tuple(dict.fromkeys(
            type(c).__name__ for c in stack.constraints))
        self._q = np.zeros(robot.nq)
        self._qd = np.zeros(robot.nv)
        self._no_S = np.zeros(0)
        self._no_rep = np.zeros(3)
        self._no_rep.flags.writeable = False  # shared by every result without a field
        self.reset()

    def reset(self) -> None:
        """Forget the previous command and the start configuration (a new run)."""
        self._prev = np.zeros(self.robot.nv)
        self._acc = np.zeros(self.robot.nv)  # (previous command - the one before) / dt
        self._q_start: NDArray[np.float64] | None = None
        self.state.forget()

    def history(self) -> History:
        """A copy of what the next cycle takes from the previous ones (the command and its
        change, which bound the next command's acceleration and jerk; the start
        configuration), for :meth:`resume`."""
        return History(self._prev.copy(), self._acc.copy(),
                       None if self._q_start is None else self._q_start.copy())

    def resume(self, history: History) -> None:
        """Continue from ``history`` (another controller's, or this one's earlier): the next
        :meth:`step` bounds its command by that previous command, as if it had sent it. The
        cycle state's memory of the previous cycle is forgotten."""
        self._prev[:] = history.prev
        self._acc[:] = history.acc
        self._q_start = None if history.q_start is None else history.q_start.copy()
        self.state.forget()

    def warm_up(self, q: ArrayLike | None = None, target: Target = None) -> float:
        """Compile (or load from numba's cache) every kernel a cycle of this stack can call,
        before the loop: a few cycles on scratch copies, with an obstacle brought in towards
        the arm from far to inside, still and moving (:mod:`taskqp.rehearsal`). Nothing of
        this controller or its world changes. Call it once before a real-time loop, at the
        configuration q (nq,) [rad] it will start from (default: the robot's neutral one);
        returns the seconds it took (tens of ms once the kernels are loaded, tens of seconds
        when they compile after an install)."""
        from .rehearsal import rehearse

        q0 = (pin.neutral(self.robot.model) if q is None
              else numbers("q", q, self._q.shape, "rad"))
        return rehearse(self, q0, target)

    def _target(self, target: Target, t: float) -> tuple[NDArray[np.float64],
                                                         NDArray[np.float64]]:
        """(x_d (3,), xd_dot (3,)) of this cycle: new arrays, the result keeps them."""
        if target is None:  # hold the end effector where it is
            return self.state.x_ee.copy(), np.zeros(3)
        value = target(t) if callable(target) else target
        if isinstance(value, tuple) and len(value) == 2:
            p, v = value
            if (type(p) is np.ndarray and type(v) is np.ndarray and p.shape == v.shape == (3,)
                    and p.dtype == v.dtype == np.float64):
                return p, v  # a reference's own new arrays (taskqp.Circle): no copy
        else:
            p, v = value, 0.0
        try:
            x_d, xd_dot = np.empty(3), np.empty(3)
            x_d[:] = p
            xd_dot[:] = v
        except (TypeError, ValueError):
            raise ConfigError("target", target, "a position (3,) [m], or (position, velocity "
                              "[m/s]), or a reference t -> (position, velocity)") from None
        return x_d, xd_dot

    def step(self, q: ArrayLike, t: float, target: Target = None, *,
             qdot: ArrayLike | None = None) -> StepResult:
        """One control cycle.

        Args:
            q: (nq,) measured joint positions [rad].
            t: time [s] (the reference is evaluated there).
            target: the end-effector target of this cycle (see :data:`Target`); None holds the
                end effector where it is.
            qdot: (nv,) measured joint velocities [rad/s], if the loop has them (the
                ``"measured"`` repulsion reads them); else the previous command stands in.
        """
        t0 = time.perf_counter()
        if type(q) is not np.ndarray or q.shape != self._q.shape:  # (a NaN takes the ladder)
            q = numbers("q", q, self._q.shape, "rad")
        self._q[:] = q
        qd = None
        if qdot is not None:
            if type(qdot) is not np.ndarray or qdot.shape != self._qd.shape:
                qdot = numbers("qdot", qdot, self._qd.shape, "rad/s")
            self._qd[:] = qdot
            qd = self._qd
        if self._q_start is None:
            self._q_start = self._q.copy()
        state = self.state
        if self._reach_sources is not None:  # a zone changed in the loop moves it too
            state.reach = reach_of(self._reach_sources)
        state.begin(self._q, t, self._prev, self._q_start, qd, self._acc)
        x_d, xd_dot = self._target(target, t)
        state.set_target(x_d, xd_dot)
        t1 = time.perf_counter()
        sol = self.mode.solve(state)
        out, corr = sol.qdot, 0.0
        if self.guard is not None:
            out, corr = self.guard.apply(state, out)
        S_min = state.pairs.S_min if state.n_obstacles else self._no_S
        rep = None
        for f in self._fields:
            rep = state.memoized(f)
            if rep is not None:
                break
        # the command's change, and the controller's own copy of it (the caller may keep or
        # change out); a run starts at rest: prev = 0
        if out.dtype == np.float64 and out.flags.c_contiguous and out.shape == self._prev.shape:
            _advance(out, self._prev, self._acc, self.dt)
        else:  # (a mode's own array of another type: numpy, no new kernel specialisation)
            np.subtract(out, self._prev, out=self._acc)
            self._acc /= self.dt
            self._prev[:] = out
        state.finish()
        t2 = time.perf_counter()
        return StepResult(out, sol.status, sol.levels, sol.active, S_min, state.x_ee, x_d,
                          self._no_rep if rep is None else rep, corr, t2 - t0, t2 - t1,
                          sol.late, sol.unavoidable, sol.jerk_relaxed)


@kernel
def _advance(out, prev, acc, dt):
    """acc = (out - prev) / dt, then prev = out (nv,), in place: the change of the command
    [rad/s^2] and the command kept for the next cycle (one pass, where it was three numpy
    calls)."""
    for j in range(out.shape[0]):
        acc[j] = (out[j] - prev[j]) / dt
        prev[j] = out[j]
