"""Timing proxies and the instrumented control loop shared by the benchmark cases."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

import taskqp
from taskqp.constraints import Constraint
from taskqp.controllers import ProjectionController, QPController, make_backend
from taskqp.frame import Frame
from taskqp.tasks import Task, TaskTerm

clock = time.perf_counter


class Clock:
    """Accumulates the time spent in wrapped calls during one cycle."""

    def __init__(self) -> None:
        self.elapsed = 0.0


class TimedTask(Task):
    def __init__(self, inner: Task, acc: Clock) -> None:
        self.inner, self.acc = inner, acc
        self.weight, self.regularizer = inner.weight, inner.regularizer

    def compute(self, frame: Frame) -> TaskTerm:
        t0 = clock()
        out = self.inner.compute(frame)
        self.acc.elapsed += clock() - t0
        return out


class TimedConstraint(Constraint):
    """A constraint's box() and rows() with a clock around them; it overrides only what the
    inner constraint overrides (:func:`timed_constraint`), so that the controller calls
    exactly what it calls on the bare constraint."""

    def __init__(self, inner: Constraint, acc: Clock) -> None:
        self.inner, self.acc = inner, acc

    def max_rows(self, frame: Frame) -> int:
        return self.inner.max_rows(frame)


def _timed_rows(self: TimedConstraint, frame: Frame):  # type: ignore[no-untyped-def]
    t0 = clock()
    out = self.inner.rows(frame)
    self.acc.elapsed += clock() - t0
    return out


def _timed_box(self: TimedConstraint, frame: Frame, lb: NDArray[np.float64],
               ub: NDArray[np.float64]) -> None:
    t0 = clock()
    self.inner.box(frame, lb, ub)
    self.acc.elapsed += clock() - t0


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


def instrumented_controller(stack: taskqp.Stack, acc: Clock):  # type: ignore[no-untyped-def]
    levels = [[TimedTask(t, acc) for t in lv] for lv in stack.levels]
    if stack.mode == "projection":
        return ProjectionController(levels, stack.damping, stack.compensation)
    cons = [timed_constraint(c, acc) for c in stack.constraints]
    return QPController(levels, cons, make_backend(stack.solver, stack.tolerance),
                        stack.regularization)


def run_instrumented(sc: taskqp.Scenario, stack: taskqp.Stack, keep_states: bool = False
                     ) -> Breakdown:
    """The simulate() loop with a clock around each stage (kinematics, distances, task and
    constraint evaluation = assembly, and the rest of the controller and the output guard =
    solve)."""
    T, dt = sc.steps, sc.dt
    frame = Frame(sc.robot, sc.obstacles, sc.reference, dt)
    acc = Clock()
    ctrl = instrumented_controller(stack, acc)
    guard = stack.guard  # part of every cycle, counted in "solve"
    kin, dis, asm, sol = (np.zeros(T) for _ in range(4))
    q = sc.q0.copy()
    model = sc.robot.model
    states = []
    for k in range(T):
        t = k * dt
        if keep_states:
            states.append((q.copy(), t))
        acc.elapsed = 0.0
        t0 = clock()
        frame.update_kinematics(q, t)
        t1 = clock()
        frame.update_distances()
        t2 = clock()
        qdot = ctrl.solve(frame)
        if guard is not None:
            qdot, _ = guard.apply(frame, qdot)
        t3 = clock()
        kin[k], dis[k] = t1 - t0, t2 - t1
        asm[k] = acc.elapsed
        sol[k] = (t3 - t2) - acc.elapsed
        frame.qdot_prev = qdot
        q = pin.integrate(model, q, qdot * dt)
    return Breakdown(kin, dis, asm, sol, states)


def stats_us(x: NDArray[np.float64]) -> dict[str, float]:
    return {"median": float(np.median(x) * 1e6), "p99": float(np.percentile(x, 99) * 1e6)}
