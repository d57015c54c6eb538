"""Timing proxies and the instrumented control loop shared by the benchmark cases."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

import taskqp
from taskqp.constraints import Constraint
from taskqp.state import CycleState
from taskqp.tasks import DynamicRepulsion, Task, TaskTerm

clock = time.perf_counter


class Clock:
    """Time spent in each stage during one cycle. Kinematics and distances are computed when a
    task or constraint first asks for them, so their time is taken out of the assembly that
    triggered them (``depth`` says whether a task or constraint is running)."""

    def __init__(self) -> None:
        self.kin = self.dis = self.asm = 0.0
        self.depth = 0

    def reset(self) -> None:
        self.kin = self.dis = self.asm = 0.0


def _timed_stage(fn, acc: Clock, stage: str):  # type: ignore[no-untyped-def]
    def wrapped(*a, **kw):  # type: ignore[no-untyped-def]
        t0 = clock()
        out = fn(*a, **kw)
        d = clock() - t0
        setattr(acc, stage, getattr(acc, stage) + d)
        if acc.depth:
            acc.asm -= d
        return out
    return wrapped


class TimedTask(Task):
    """A task's compute() with a clock around it (the rows are the inner task's)."""

    def __init__(self, inner: Task, acc: Clock) -> None:
        self.inner, self.acc = inner, acc
        self.weight, self.regularizer = inner.weight, inner.regularizer
        self.trusted = True

    def compute_error(self, state):  # type: ignore[no-untyped-def]
        return self.inner.compute_error(state)

    def compute_jacobian(self, state):  # type: ignore[no-untyped-def]
        return self.inner.compute_jacobian(state)

    def compute(self, state: CycleState) -> TaskTerm:
        acc = self.acc
        acc.depth += 1
        t0 = clock()
        out = self.inner.compute(state)
        acc.asm += clock() - t0
        acc.depth -= 1
        return out


class TimedConstraint(Constraint):
    """A constraint's box() and rows() with a clock around them; it overrides only what the
    inner constraint overrides (:func:`timed_constraint`), so that the controller calls
    exactly what it calls on the bare constraint."""

    def __init__(self, inner: Constraint, acc: Clock) -> None:
        self.inner, self.acc = inner, acc
        self.trusted = True


def _timed_rows(self: TimedConstraint, state: CycleState):  # type: ignore[no-untyped-def]
    acc = self.acc
    acc.depth += 1
    t0 = clock()
    out = self.inner.rows(state)
    acc.asm += clock() - t0
    acc.depth -= 1
    return out


def _timed_box(self: TimedConstraint, state: CycleState, lb: NDArray[np.float64],
               ub: NDArray[np.float64]) -> None:
    acc = self.acc
    acc.depth += 1
    t0 = clock()
    self.inner.box(state, lb, ub)
    acc.asm += clock() - t0
    acc.depth -= 1


def timed_constraint(inner: Constraint, acc: Clock) -> TimedConstraint:
    ns = {}
    if type(inner).box is not Constraint.box:
        ns["box"] = _timed_box
    if type(inner).rows is not Constraint.rows:
        ns["rows"] = _timed_rows
    cls = type(f"Timed{type(inner).__name__}", (TimedConstraint,), ns)
    return cls(inner, acc)


@dataclass
class Breakdown:
    """Per-cycle times [s] of one closed-loop run, split by stage."""

    kinematics: NDArray[np.float64]
    distances: NDArray[np.float64]
    assembly: NDArray[np.float64]
    solve: NDArray[np.float64]
    states: list[tuple[NDArray[np.float64], float]] = field(default_factory=list)

    @property
    def total(self) -> NDArray[np.float64]:
        return self.kinematics + self.distances + self.assembly + self.solve


def instrumented_controller(sc: taskqp.Scenario, stack: taskqp.Stack, acc: Clock,
                            reach: float | None = None) -> taskqp.Controller:
    """A Controller of the same stack whose tasks, constraints, kinematics and distances
    report their time to ``acc``; ``reach`` overrides the stack's broad phase (inf: off)."""
    levels = [[TimedTask(t, acc) for t in lv] for lv in stack.levels]
    cons = [timed_constraint(c, acc) for c in stack.constraints]
    timed = dataclasses.replace(stack, levels=levels, constraints=cons)
    # the bare stack's broad phase (the wrappers, written outside the stack, would say inf)
    ctrl = taskqp.Controller(timed, sc.robot, taskqp.World(sc.obstacles), sc.dt,
                             reach=stack.pair_reach() if reach is None else reach)
    st = ctrl.state
    st._kinematics = _timed_stage(st._kinematics, acc, "kin")  # type: ignore[method-assign]
    st.field.evaluate = _timed_stage(st.field.evaluate, acc, "dis")  # type: ignore[method-assign]
    st.field.at_points = _timed_stage(st.field.at_points, acc, "dis")  # type: ignore[method-assign]
    # the stack's repulsive fields are those of the inner tasks: the controller reports them
    ctrl._fields = [c for c in stack.components() if isinstance(c, DynamicRepulsion)]
    return ctrl


def run_instrumented(sc: taskqp.Scenario, stack: taskqp.Stack, keep_states: bool = False,
                     reach: float | None = None) -> Breakdown:
    """The simulate() loop (Controller.step, then integrate) with each step split into
    kinematics, distances, task and constraint evaluation (= assembly), and the rest (the
    controller's own work, the solver and the output guard = solve)."""
    T, dt = sc.steps, sc.dt
    acc = Clock()
    ctrl = instrumented_controller(sc, stack, acc, reach)
    kin, dis, asm, sol = (np.zeros(T) for _ in range(4))
    q = sc.q0.copy()
    model = sc.robot.model
    ref = sc.reference
    states = []
    for k in range(T):
        t = k * dt
        if keep_states:
            states.append((q.copy(), t))
        acc.reset()
        res = ctrl.step(q, t, ref)
        kin[k], dis[k], asm[k] = acc.kin, acc.dis, acc.asm
        sol[k] = res.time - acc.kin - acc.dis - acc.asm
        q = pin.integrate(model, q, res.qdot * dt)
    return Breakdown(kin, dis, asm, sol, states)


def run_plain(sc: taskqp.Scenario, stack: taskqp.Stack) -> NDArray[np.float64]:
    """The user's loop with nothing added: ``Controller.step`` then integrate; (T,) step times
    [s] as each StepResult reports them."""
    T, dt = sc.steps, sc.dt
    ctrl = taskqp.Controller(stack, sc.robot, taskqp.World(sc.obstacles), dt)
    q, model, ref = sc.q0.copy(), sc.robot.model, sc.reference
    out = np.zeros(T)
    for k in range(T):
        res = ctrl.step(q, k * dt, ref)
        out[k] = res.time
        q = pin.integrate(model, q, res.qdot * dt)
    return out


def stats_us(x: NDArray[np.float64]) -> dict[str, float]:
    return {"median": float(np.median(x) * 1e6), "p99": float(np.percentile(x, 99) * 1e6),
            "p99_9": float(np.percentile(x, 99.9) * 1e6), "max": float(np.max(x) * 1e6)}
