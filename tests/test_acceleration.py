"""The robot's own acceleration limits (taskqp.acceleration): the torque bound is judged by
Pinocchio's inverse dynamics (RNEA, not the mass matrix and gravity vector the bound is made
of) at poses the search never saw, and ``a_max="robot"`` reaches the QP, the position limits'
braking and the guard, in a loop the user owns as in a simulated run."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import taskqp
from taskqp.acceleration import DEFAULT, per_joint, robot_limits, torque_bound
from taskqp.constraints import JointAccelerationLimits, JointPositionLimits
from taskqp.errors import ConfigError

ROBOTS = ("iiwa14", "panda", "ur5_robot", "xarm7")


def _poses(robot, n, seed):
    lo = np.where(np.isfinite(robot.q_lower), robot.q_lower, -np.pi)
    hi = np.where(np.isfinite(robot.q_upper), robot.q_upper, np.pi)
    return np.random.default_rng(seed).uniform(lo, hi, (n, robot.nv))


@pytest.mark.parametrize("name", ROBOTS)
def test_the_torque_bound_is_what_each_joint_alone_can_give_in_its_worst_pose(name):
    """At 5000 poses the search never saw, joint i accelerating alone from rest at its bound,
    either way, needs at most its torque limit (to 0.5 %: the bound is a searched minimum);
    and the bound is not loose: 2 % more needs more than the limit at one of them."""
    robot = taskqp.load_robot(name)
    m = robot.model
    d = m.createData()
    bound = robot.torque_acceleration
    assert bound is not None and bound.shape == (robot.nv,) and np.all(bound > 0)
    tau = np.asarray(m.effortLimit)
    zero = np.zeros(robot.nv)
    worst = np.zeros(robot.nv)  # the largest |tau_i| / tau_max_i at the bound
    for q in _poses(robot, 5000, seed=1):
        for sign in (1.0, -1.0):
            for i in range(robot.nv):
                a = np.zeros(robot.nv)
                a[i] = sign * bound[i]
                worst[i] = max(worst[i], abs(pin.rnea(m, d, q, zero, a)[i]) / tau[i])
    assert np.all(worst <= 1.005), worst
    # not loose: joint i at 1.02 x its bound would overrun its torque at its worst pose, or
    # the bound is so far above any need (a wrist joint's hundreds of rad/s^2) that it is
    # never read (robot_limits caps it at 50)
    tight = (worst > 1 / 1.02) | (bound > DEFAULT)
    assert np.all(tight), (bound, worst)


def test_the_bound_is_reproducible_and_absent_without_torque_limits():
    robot = taskqp.load_robot("ur5_robot")
    again = torque_bound(robot.model, robot.q_lower, robot.q_upper)
    np.testing.assert_array_equal(again, robot.torque_acceleration)
    model = robot.model.copy()
    model.effortLimit[:] = 0.0  # a URDF without effort limits
    assert torque_bound(model, robot.q_lower, robot.q_upper) is None


def test_the_robots_own_limits():
    """The maker's where taskqp knows them (the Panda: libfranka's), else the torque bound
    capped at 50 (UR5, xArm7: lower on the shoulders; iiwa14: 50 on every joint, its torques
    give more), else 50."""
    panda, iiwa, ur5 = (taskqp.load_robot(n) for n in ("panda", "iiwa14", "ur5_robot"))
    np.testing.assert_array_equal(robot_limits(panda), panda.a_max)
    np.testing.assert_array_equal(robot_limits(iiwa), np.full(7, DEFAULT))
    assert np.all(iiwa.torque_acceleration > DEFAULT)
    np.testing.assert_array_equal(robot_limits(ur5),
                                  np.minimum(ur5.torque_acceleration, DEFAULT))
    assert robot_limits(ur5)[1] < 30.0  # the UR5's shoulder lift against gravity
    np.testing.assert_array_equal(per_joint("robot", ur5), robot_limits(ur5))
    np.testing.assert_array_equal(per_joint(7.0, ur5), np.full(6, 7.0))

    class NoTorques:
        a_max = None
        torque_acceleration = None
        nv = 3

    np.testing.assert_array_equal(robot_limits(NoTorques()), np.full(3, DEFAULT))


def test_a_robot_whose_torques_cannot_hold_it_is_told_to_give_a_max():
    """A URDF whose shoulder cannot hold the arm against gravity in its worst pose (here the
    UR5 with 5 N m there): a limit of 0 would freeze the joint, so the controller says which
    joints and what to give, at construction."""
    robot = taskqp.load_robot("ur5_robot")
    robot.model.effortLimit[1] = 5.0
    assert robot.torque_acceleration[1] == 0.0
    with pytest.raises(ConfigError, match=r"a_max = 'robot'.*shoulder_lift_joint.*give a_max"):
        taskqp.Controller(taskqp.load_stack("qp"), robot)


@pytest.mark.parametrize("make", [JointAccelerationLimits, JointPositionLimits,
                                  taskqp.OutputGuard])
@pytest.mark.parametrize("value", ["robt", "50", "", ["robot"]])
def test_other_text_is_a_config_error(make, value):
    with pytest.raises(ConfigError, match=r"a_max.*'robot'"):
        make(a_max=value)


def _steps(stack, robot, cycles=300):
    """A live loop (the user's): integrate the command, the target 0.3 m off at once."""
    ctrl = taskqp.Controller(stack, robot, dt=0.001)
    q = (robot.q_lower + robot.q_upper) / 2
    target = (robot.ee_position(q) + np.array([0.3, 0.0, 0.0]), np.zeros(3))
    prev, acc = np.zeros(robot.nv), []
    for k in range(cycles):
        res = ctrl.step(q, k * 0.001, target=target)
        acc.append(np.abs(res.qdot - prev) / 0.001)
        prev = res.qdot
        q = q + res.qdot * 0.001
    return np.max(acc, axis=0)


@pytest.mark.parametrize("name", ["panda", "xarm7"])
def test_a_live_loop_gets_the_robots_limits_from_the_default_stack(name):
    """load_stack("qp") without a scenario (as a live loop loads it) keeps each joint within
    the robot's own limits (the Panda's libfranka limits, the xArm7's torque bound), and a
    target 0.3 m away makes at least one joint use all of its own."""
    robot = taskqp.load_robot(name)
    st = taskqp.load_stack("qp")
    assert st.guard is not None and st.guard.a_max == "robot"
    peak = _steps(st, robot)
    lim = robot_limits(robot)
    assert np.all(peak <= lim + 1e-6), (peak, lim)
    assert np.any(peak >= lim - 1e-6), (peak, lim)
