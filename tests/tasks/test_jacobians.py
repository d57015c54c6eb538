"""One finite-difference test for the Jacobian of every task: compute_jacobian = d
compute_error / dq, for every shipped task and for tasks written outside the package (the
example's ElbowHeight, a plain class below). A shipped task with an error that has no case here
fails test_every_shipped_task_has_a_case."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import taskqp
from taskqp.tasks import (
    AdaptiveGain,
    Damping,
    DynamicRepulsion,
    FramePoseTask,
    LinkAvoidance,
    OrientationTask,
    Posture,
    Task,
    Tracking,
    constant_gain,
)

from ..conftest import state_at

ROOT = Path(__file__).resolve().parents[2]


def _example_task():
    name = "taskqp_example_custom_task"
    mod = sys.modules.get(name)
    if mod is None:
        spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / "custom_task.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod  # a dataclass needs its module registered
        spec.loader.exec_module(mod)
    return mod.ElbowHeight(height=0.7)


class PlainTask(Task):
    """Not a dataclass: the distance of the flange from a point, one row."""

    def __init__(self, point):
        self.point, self.weight, self.gain = np.asarray(point, float), 1.0, 2.0

    def compute_error(self, state):
        return np.array([np.linalg.norm(state.x_ee - self.point) - 0.1])

    def compute_jacobian(self, state):
        d = state.x_ee - self.point
        return (d / np.linalg.norm(d))[None] @ state.J_ee


CASES = {
    "Tracking": lambda: Tracking(gain=AdaptiveGain(k=(400, 400, 400), k0=(50, 50, 50))),
    "Tracking+repulsion": lambda: Tracking(gain=constant_gain(5.0),
                                           repulsion=DynamicRepulsion(threshold=1e3)),
    "Posture(center)": lambda: Posture(target="center"),
    "Posture(initial)": lambda: Posture(target="initial"),
    "Posture(explicit)": lambda: Posture(target=[0.1] * 7),
    "ElbowHeight (examples/custom_task.py)": _example_task,
    "FramePoseTask(initial)": lambda: FramePoseTask(position_gain=5.0),
    "FramePoseTask(explicit)": lambda: FramePoseTask(
        frame="iiwa_link_4", target=pin.SE3(pin.exp3(np.array([0.3, -0.2, 0.5])),
                                            np.array([0.1, 0.2, 0.5]))),
    "OrientationTask(initial)": lambda: OrientationTask(),
    "OrientationTask(explicit)": lambda: OrientationTask(target=pin.exp3(np.array([1.0, 0.5,
                                                                                 -0.3]))),
    "PlainTask": lambda: PlainTask((0.1, 0.2, 0.5)),
}
#: tasks with no error of their own (a velocity task): their Jacobian is checked where its
#: meaning is (LinkAvoidance: tests/test_state.py, the closest material point; Damping: I)
VELOCITY_TASKS = {"Damping", "LinkAvoidance"}


def _subclasses(cls):
    for c in cls.__subclasses__():
        yield c
        yield from _subclasses(c)


def test_every_shipped_task_has_a_case():
    shipped = {c.__name__ for c in _subclasses(Task) if c.__module__.startswith("taskqp.")}
    covered = {k.split("(")[0].split("+")[0].strip() for k in CASES} | VELOCITY_TASKS
    assert shipped <= covered, shipped - covered


def test_velocity_tasks_have_no_error(paper):
    s = state_at(paper, paper.q0)
    assert Damping().compute_error(s) is None
    assert np.array_equal(Damping().compute_jacobian(s), np.eye(7))
    assert LinkAvoidance(threshold=1e6).compute_error(s) is None


def _fd_jacobian(paper, task, q, q_start, h=1e-4):
    """The five-point stencil (error O(h^4)): a step large enough that rounding stays small
    where the error is ill-conditioned (a frame task's log6 near a rotation of pi amplifies it:
    a central difference at 1e-6 was off by 2.6e-6 there)."""
    def e(dq):
        return task.compute_error(state_at(paper, q + dq, 0.7, q_start=q_start))

    cols = []
    for i in range(len(q)):
        d = np.zeros_like(q)
        d[i] = h
        cols.append((-e(2 * d) + 8 * e(d) - 8 * e(-d) + e(-2 * d)) / (12 * h))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("name", sorted(CASES))
@settings(max_examples=15, deadline=None)
@given(dq=st.lists(st.floats(-0.5, 0.5), min_size=7, max_size=7))
@example(dq=[0.0, 0.0, 0.171875, 0.1328125, 0.0, 0.0, 0.0])  # a rotation error 7 mrad from pi
def test_jacobian_is_the_derivative_of_the_error(paper, name, dq):
    task = CASES[name]()
    q_start = paper.q0
    q = paper.q0 + np.array(dq)
    s = state_at(paper, q, 0.7, q_start=q_start)
    J = task.compute_jacobian(s)
    num = _fd_jacobian(paper, task, q, q_start)
    assert J.shape == num.shape
    assert np.max(np.abs(J - num)) < 1e-6 * (1.0 + np.abs(num).max()), name


def test_rows_are_built_from_the_three_methods(paper):
    """b = feed-forward + feedback(error) (+ adjustment) for a task written outside."""
    task = PlainTask((0.1, 0.2, 0.5))
    s = state_at(paper, paper.q0 + 0.1)
    term = task.compute(s)
    assert np.allclose(term.A, task.compute_jacobian(s))
    assert np.allclose(term.b, -2.0 * task.compute_error(s))


def test_a_plain_class_task_works_in_a_stack_and_in_both_modes(paper):
    for mode in ("qp", "projection"):
        st_ = taskqp.Stack(mode=mode, levels=[[Tracking()], [PlainTask((0.1, 0.2, 0.5))]],
                           guard=None)
        assert st_.parameters()["PlainTask.gain"] == 2.0
        ctrl = taskqp.Controller(st_, paper.robot, taskqp.World(paper.obstacles), paper.dt)
        res = ctrl.step(paper.q0, 0.1, paper.reference)
        assert res.levels == ("solved", "solved") and np.all(np.isfinite(res.qdot))
