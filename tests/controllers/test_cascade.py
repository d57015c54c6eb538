"""The cascade in one kernel (taskqp.controllers.cascade) against the controller's Python
path, its twin: two controllers of the same stack stepped in lockstep through whole runs (the
same q, the same obstacle poses), one solving its levels in the kernel, one level by level in
Python with the same DAQP. Every level status and every binding constraint must be the same,
and every command to 1e-12 rad/s: the two run the same formulas on the same numbers (compiled
together, LLVM may round a last bit otherwise)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import taskqp
from taskqp import Stack
from taskqp.constraints import JointVelocityLimits, PseudoDistance
from taskqp.controllers import daqp_c
from taskqp.tasks import Damping, LinkAvoidance, Posture, Tracking, constant_gain

pytestmark = pytest.mark.skipif(not daqp_c.AVAILABLE, reason="DAQP layout not known")


def _three_levels(sc):
    # a middle level with no rows far from the obstacles (SKIPPED), a regulariser that keeps
    # nothing, a lower level under two levels' rows
    return Stack(mode="qp", levels=[
        [Tracking(gain=constant_gain(5.0)), Damping(weight=1e-3)],
        [LinkAvoidance(threshold=0.08, v_max=0.2)],
        [Posture(target="center", gain=2.0)],
    ], constraints=[PseudoDistance(activation=3.0, margin=0.005), JointVelocityLimits()],
        guard=taskqp.OutputGuard(a_max=None))


def _lockstep(sc, stack, steps):
    """Both controllers through ``steps`` cycles; returns (cycles, lower-level solves seen,
    statuses seen)."""
    worlds = [taskqp.World(sc.obstacles_at(0.0)) for _ in range(2)]
    fused, python = (taskqp.Controller(stack, sc.robot, w, sc.dt) for w in worlds)
    assert fused.mode._setting is not None and fused.mode.compiled_cascade
    python.mode.compiled_cascade = False  # the Python path, level by level
    q, model = sc.q0.copy(), sc.robot.model
    statuses = set()
    for k in range(steps):
        t = k * sc.dt
        for w in worlds:
            sc.move(w, t)
        a, b = fused.step(q, t, sc.reference), python.step(q, t, sc.reference)
        np.testing.assert_allclose(a.qdot, b.qdot, rtol=0, atol=1e-12, err_msg=f"cycle {k}")
        assert a.levels == b.levels and a.active == b.active, k
        statuses.update(a.levels)
        q = pin.integrate(model, q, a.qdot * sc.dt)
    return statuses


@pytest.mark.parametrize("scenario, stack, steps", [
    ("paper_iiwa14", "qp", 3000),
    ("paper_iiwa14", "qp_smooth", 1500),
    ("panda_shelf", "qp", 1500),
    ("panda_self_collision", "qp_pose", 1500),
    ("moving_sphere", "qp", 1500),
    ("thrown_ball", "qp", 1500),
    ("paper_iiwa14", _three_levels, 1500),
])
def test_the_kernel_and_the_python_path_give_the_same_commands(scenario, stack, steps):
    sc = taskqp.load_scenario(scenario)
    st = stack(sc) if callable(stack) else taskqp.load_stack(stack, sc)
    statuses = _lockstep(sc, st, min(steps, sc.steps))
    assert "solved" in statuses
    if callable(stack):
        assert "skipped" in statuses  # the middle level with no rows
