"""The frame tasks drive their error to zero in a closed loop, at their gains."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import taskqp
from taskqp.tasks import Damping, FramePoseTask, OrientationTask


def _loop(paper, task, seconds=1.5):
    st = taskqp.Stack(levels=[[task, Damping(weight=1e-4)]], guard=None)
    ctrl = taskqp.Controller(st, paper.robot, taskqp.World(), paper.dt)
    q = paper.q0 + np.array([0.2, -0.3, 0.1, -0.4, 0.2, 0.6, 0.1])  # away from the limits
    errs = []
    for k in range(int(seconds / paper.dt)):
        res = ctrl.step(q, k * paper.dt)
        errs.append(np.linalg.norm(task.compute_error(ctrl.state)))
        q = pin.integrate(paper.robot.model, q, res.qdot * paper.dt)
    return np.array(errs)


def test_an_orientation_target_is_reached_and_the_error_decays_at_its_gain(paper):
    R = pin.exp3(np.array([0.0, 0.3, 0.2]))
    flange = paper.robot
    data = flange.model.createData()
    pin.framesForwardKinematics(flange.model, data, paper.q0)
    target = data.oMf[flange.frame_id(flange.ee_frame)].rotation @ R
    errs = _loop(paper, OrientationTask(target=target, gain=5.0))
    assert errs[-1] < 1e-3 * errs[0] + 1e-6
    # e' = -gain e: after 0.2 s the error is exp(-1) of where it was (to the damping's share)
    assert errs[200] == pytest.approx(errs[0] * np.exp(-1.0), rel=0.1)


def test_a_pose_target_is_reached(paper):
    robot = paper.robot
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, paper.q0)
    target = data.oMf[robot.frame_id(robot.ee_frame)] * pin.SE3(pin.exp3(np.array([0.1, -0.2,
                                                                                 0.0])),
                                                                np.array([0.03, -0.02, 0.04]))
    errs = _loop(paper, FramePoseTask(target=target, position_gain=5.0, orientation_gain=5.0))
    assert errs[-1] < 1e-3 * errs[0] + 1e-6


def test_bad_targets_are_one_line():
    with pytest.raises(taskqp.ConfigError, match="OrientationTask.target"):
        OrientationTask(target=np.ones((3, 3)))
    with pytest.raises(taskqp.ConfigError, match="FramePoseTask.target"):
        FramePoseTask(target="somewhere")
