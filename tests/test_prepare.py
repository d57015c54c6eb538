"""What a Controller makes when it is made (Task/Constraint/OutputGuard.prepare and the mode's):
the per-robot constants its first cycle would otherwise compute, and the same commands."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import taskqp
from taskqp.constraints import (
    JointAccelerationLimits,
    JointJerkLimits,
    JointPositionLimits,
    PseudoDistance,
)
from taskqp.controllers.projection import ProjectionController
from taskqp.controllers.qp import QPController
from taskqp.errors import ConfigError
from taskqp.tasks import Damping, Posture

PREPARED = (Posture, Damping, JointPositionLimits, JointAccelerationLimits, JointJerkLimits,
            PseudoDistance, taskqp.OutputGuard, QPController, ProjectionController)


def _run(sc, stack, steps=40):
    ctrl = taskqp.Controller(stack, sc.robot, taskqp.World(sc.obstacles), sc.dt)
    q, out = sc.q0.copy(), []
    for k in range(steps):
        r = ctrl.step(q, k * sc.dt, sc.reference)
        out.append(r.qdot.copy())
        q = pin.integrate(sc.robot.model, q, r.qdot * sc.dt)
    return np.array(out)


@pytest.mark.parametrize("name", ["qp", "qp_smooth", "paper_eq25"])
def test_prepared_components_give_the_commands_of_lazy_ones(paper, name, monkeypatch):
    """With every prepare() a no-op the first cycle computes the same constants itself: the
    commands are the same, to the bit."""
    prepared = _run(paper, taskqp.load_stack(name, paper))
    with monkeypatch.context() as m:
        for cls in PREPARED:
            m.setattr(cls, "prepare", lambda self, state: None)
        lazy = _run(paper, taskqp.load_stack(name, paper))
    np.testing.assert_array_equal(prepared, lazy)


def test_a_new_controller_has_its_per_robot_constants_before_its_first_cycle(paper):
    stack = taskqp.load_stack("qp_smooth", paper)
    robot = paper.robot
    ctrl = taskqp.Controller(stack, robot, taskqp.World(paper.obstacles), paper.dt)
    comps = list(stack.components())
    posture = next(c for c in comps if isinstance(c, Posture))
    damping = next(c for c in comps if isinstance(c, Damping))
    assert posture._robot is robot and damping._eye is not None
    assert damping._eye.shape == (robot.nv, robot.nv)
    for cls in (JointPositionLimits, JointAccelerationLimits):
        c = next(c for c in comps if isinstance(c, cls))
        assert c._a is not None and c._a[0] == id(robot)
    jerk = next(c for c in comps if isinstance(c, JointJerkLimits))
    assert jerk._j is not None and jerk._j.shape == (robot.nv,)
    assert stack.guard is not None and stack.guard._key == (id(robot), paper.dt)
    assert isinstance(ctrl.mode, QPController) and ctrl.mode._nv == robot.nv
    pd = next(c for c in comps if isinstance(c, PseudoDistance))
    assert pd._checked is ctrl.state.field.margin_bounds(pd.margin)  # made, and checked


def test_a_jerk_limit_of_the_wrong_length_fails_when_the_controller_is_made(paper):
    base = taskqp.load_stack("qp", paper)
    stack = taskqp.Stack(mode="qp", levels=base.levels, guard=base.guard,
                         constraints=[*base.constraints, JointJerkLimits(j_max=(1.0, 2.0))])
    with pytest.raises(ConfigError, match=r"JointJerkLimits\.j_max.*7 \(one per joint\)"):
        taskqp.Controller(stack, paper.robot, taskqp.World(paper.obstacles), paper.dt)


def test_a_margin_beyond_the_activation_fails_when_the_controller_is_made(paper):
    """Not mid-run, at the first cycle with a pair near an obstacle."""
    base = taskqp.load_stack("qp", paper)
    stack = taskqp.Stack(mode="qp", levels=base.levels, guard=base.guard,
                         constraints=[PseudoDistance(margin=0.5, activation=3.0),
                                      *base.constraints[1:]])
    with pytest.raises(ConfigError, match=r"PseudoDistance\.margin.*lower the margin"):
        taskqp.Controller(stack, paper.robot, taskqp.World(paper.obstacles), paper.dt)
