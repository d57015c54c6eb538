"""The compiled plan (taskqp.controllers.plan) against the QP controller's Python path, its
twin: two controllers of the same stack stepped in lockstep through whole runs (the same q,
the same obstacle poses), one with its plan on. The plan calls the Python path's own kernels
on the same numbers, so every command, level status, binding constraint and repulsion must be
the same to the last bit; and the plan must have run the cycles (a plan that always fell back
would pass the comparison)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import taskqp
from taskqp import Stack
from taskqp.constraints import JointJerkLimits, JointVelocityLimits, PseudoDistance
from taskqp.controllers import daqp_c, plan
from taskqp.tasks import Damping, Posture, Tracking, constant_gain

pytestmark = pytest.mark.skipif(not daqp_c.AVAILABLE, reason="DAQP layout not known")


def _lockstep(sc, stack, steps, monkeypatch):
    """Both controllers through ``steps`` cycles; returns (cycles the plan solved, the
    constraints seen binding in them)."""
    worlds = [taskqp.World(sc.obstacles_at(0.0)) for _ in range(2)]
    planned, python = (taskqp.Controller(stack, sc.robot, w, sc.dt) for w in worlds)
    assert planned.mode.plan is not None, "the stack should have a plan"
    planned.mode.compiled_plan = True
    assert not python.mode.compiled_plan  # (off by default)
    planned.warm_up(sc.q0, sc.reference)  # (the plan runs from its warm-up on)
    solved = [0]
    real = plan.QPPlan.solve

    def counted(self, state):  # type: ignore[no-untyped-def]
        sol = real(self, state)
        solved[0] += sol is not None
        return sol

    monkeypatch.setattr(plan.QPPlan, "solve", counted)
    q, model = sc.q0.copy(), sc.robot.model
    binding = set()
    for k in range(steps):
        t = k * sc.dt
        for w in worlds:
            sc.move(w, t)
        before = solved[0]
        a, b = planned.step(q, t, sc.reference), python.step(q, t, sc.reference)
        assert np.array_equal(a.qdot, b.qdot), f"cycle {k}: {a.qdot - b.qdot}"
        assert (a.levels, a.active, a.status) == (b.levels, b.active, b.status), k
        assert np.array_equal(a.repulsion, b.repulsion), k
        assert a.guard_correction == b.guard_correction, k
        if solved[0] > before:
            binding.update(a.active)
        q = pin.integrate(model, q, a.qdot * sc.dt)
    return solved[0], binding


def _no_field(sc):
    """The default stack with Tracking's field off (a world with no obstacle, where the field
    takes the Python path)."""
    st = taskqp.load_stack("qp", sc)
    st.levels[0][0].repulsion = None
    return st


@pytest.mark.parametrize("scenario, stack, steps, binds", [
    ("paper_iiwa14", "qp", 3000, {"PseudoDistance"}),
    ("panda_shelf", "qp", 2000, {"PseudoDistance"}),
    ("panda_self_collision", "no_field", 2000, {"SelfCollision"}),
    ("moving_sphere", "qp", 2000, {"PseudoDistance"}),
    ("thrown_ball", "qp", 2000, set()),
    ("approaching_elbow", "qp_a50", 2000, set()),
])
def test_the_plan_and_the_python_path_give_the_same_commands(scenario, stack, steps, binds,
                                                              monkeypatch):
    sc = taskqp.load_scenario(scenario)
    n = min(steps, sc.steps)
    st = _no_field(sc) if stack == "no_field" else taskqp.load_stack(stack, sc)
    solved, binding = _lockstep(sc, st, n, monkeypatch)
    assert solved >= 0.8 * n  # the plan ran most cycles (the rest: the ladder, a thrown ball)
    assert binds <= binding, binding  # its rows bound the command in some of them


def test_a_stack_the_plan_does_not_know_has_none():
    sc = taskqp.load_scenario("paper_iiwa14")
    robot, world = sc.robot, taskqp.World(sc.obstacles)

    class MyPosture(Posture):  # a subclass may differ from the class: the Python path
        pass

    def ctrl(levels, constraints):  # type: ignore[no-untyped-def]
        return taskqp.Controller(Stack(mode="qp", levels=levels, constraints=constraints,
                                       guard=None), robot, world, sc.dt)

    track = [Tracking(gain=constant_gain(5.0)), Damping(weight=1e-3)]
    known = [PseudoDistance(activation=3.0, margin=0.005), JointVelocityLimits()]
    assert ctrl([track, [Posture()]], known).mode.plan is not None
    assert ctrl([track, [MyPosture()]], known).mode.plan is None
    assert ctrl([track], [*known, JointJerkLimits(j_max=1e4)]).mode.plan is None  # yields
    assert ctrl([track], [*known, JointVelocityLimits(scale=0.5)]).mode.plan is None  # twice
    strict = taskqp.Controller(Stack(mode="qp", levels=[track], constraints=known, guard=None),
                               robot, world, sc.dt, strict=True)
    assert strict.mode.plan is None


def test_the_plan_runs_from_the_warm_up_on(monkeypatch):
    """A plan turned on for one controller (its mode's flag, not the class's) runs only once
    that controller's warm-up has loaded the Python path's kernels; the warm-up's scratch
    controller runs it too, after its Python path."""
    sc = taskqp.load_scenario("paper_iiwa14")
    ctrl = taskqp.Controller(taskqp.load_stack("qp", sc), sc.robot, taskqp.World(sc.obstacles),
                             sc.dt)
    calls = []
    real = plan.QPPlan.solve
    monkeypatch.setattr(plan.QPPlan, "solve", lambda self, state: calls.append(1) or real(
        self, state))
    ctrl.warm_up(sc.q0, sc.reference)
    assert not calls and not ctrl.mode.plan.ready  # off by default: the warm-up leaves it out
    ctrl.mode.compiled_plan = True
    ctrl.step(sc.q0, 0.0, sc.reference)
    assert not calls  # not warmed up with the plan on: the Python path
    ctrl.warm_up(sc.q0, sc.reference)
    assert calls and ctrl.mode.plan.ready
    calls.clear()
    ctrl.step(sc.q0, 0.0, sc.reference)
    assert calls


# A fresh process, every kernel in numba's cache: a controller with the plan on, warmed up,
# through the thrown ball (whose ladder cycles run the Python path); how many cycles the
# plan solved and how many it left to the Python path.
_FROM_CACHE = r"""
import pinocchio as pin, taskqp
from taskqp.controllers import plan
from taskqp.controllers.qp import QPController
QPController.compiled_plan = True
counts = [0, 0]
real = plan.QPPlan.solve
def counted(self, state):
    sol = real(self, state)
    counts[sol is None] += 1
    return sol
plan.QPPlan.solve = counted
sc = taskqp.load_scenario("thrown_ball")
world = taskqp.World(sc.obstacles_at(0.0))
ctrl = taskqp.Controller(taskqp.load_stack("qp", sc), sc.robot, world, sc.dt)
ctrl.warm_up(sc.q0, sc.reference)
counts[:] = [0, 0]
q = sc.q0.copy()
for k in range(sc.steps):
    sc.move(world, k * sc.dt)
    r = ctrl.step(q, k * sc.dt, sc.reference)
    q = pin.integrate(sc.robot.model, q, r.qdot * sc.dt)
print(*counts)
"""


def test_a_plan_loaded_from_the_cache_leaves_the_python_path_working():
    """numba's cache, filled with the plan's kernel (this process's warm-up), then a fresh
    process that loads it after the Python path's (its warm-up's order): the cycles the plan
    leaves to the Python path (the thrown ball's ladder) run beside the plan's. (The order
    is a precaution: taskqp.rehearsal says what was seen once the other way round.)"""
    import subprocess
    import sys

    sc = taskqp.load_scenario("paper_iiwa14")
    ctrl = taskqp.Controller(taskqp.load_stack("qp", sc), sc.robot, taskqp.World(sc.obstacles),
                             sc.dt)
    ctrl.mode.compiled_plan = True
    ctrl.warm_up(sc.q0, sc.reference)  # (compiled and cached, or loaded)
    out = subprocess.run([sys.executable, "-c", _FROM_CACHE], capture_output=True, text=True,
                         timeout=900)
    assert out.returncode == 0, out.stderr[-2000:]
    solved, left = (int(x) for x in out.stdout.split()[-2:])
    assert solved > 0 and left > 0, (solved, left)  # both paths ran
