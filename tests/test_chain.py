"""taskqp.chain's one-kernel kinematics against Pinocchio (the judge): the points a cycle
reads (capsule ends, end effector) and their Jacobians, on every shipped robot, the
example-robot-data arms (continuous joints among them) and a model with a joint of each kind
the chain takes; a model with another joint keeps Pinocchio's path."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import taskqp
from taskqp.chain import Chain, points_and_jacobians
from taskqp.robot import erd_arms
from taskqp.state import CycleState, _points_and_jacobians

ROBOTS = ["iiwa14", "panda", "xarm7", "ur5_robot", "ur10_robot", "z1", "so100"]


def _pinocchio_points(model, data, q, joints, local, moves):
    """The points and Jacobians the state computed before taskqp.chain: Pinocchio's FK and
    world Jacobian, then the same point formula (itself held to numpy by its twin)."""
    pin.computeJointJacobians(model, data, q)
    uj = sorted(set(joints.tolist()))
    M = np.array([data.oMi[j].homogeneous for j in uj])
    pj = np.array([uj.index(j) for j in joints])
    return _points_and_jacobians(M, pj, local, data.J, moves)


def _check(model, rng, n=20, P=6):
    chain = Chain.of(model)
    assert chain is not None
    data = model.createData()
    joints = rng.integers(0, model.njoints, P).astype(np.int64)
    local = rng.normal(scale=0.2, size=(P, 3))
    support = np.zeros((model.njoints, model.nv), dtype=bool)  # the joints that move joint j
    for j in range(1, model.njoints):
        k = j
        while k > 0:
            jm = model.joints[k]
            support[j, jm.idx_v : jm.idx_v + jm.nv] = True
            k = model.parents[k]
    moves = np.ascontiguousarray(support[joints])
    for _ in range(n):
        q = pin.randomConfiguration(model, -np.pi * np.ones(model.nq), np.pi * np.ones(model.nq))
        got = points_and_jacobians(q, chain.joints, chain.placements, chain.axes, joints,
                                   local, moves)
        want = _pinocchio_points(model, data, q, joints, local, moves)
        assert np.allclose(got[0], want[0], atol=1e-12, rtol=0)
        assert np.allclose(got[1], want[1], atol=1e-12, rtol=0)


@pytest.mark.parametrize("name", ROBOTS)
def test_the_chain_is_pinocchio_on_the_arms(name):
    if name not in ("iiwa14", *erd_arms()):
        pytest.skip(f"{name} is not in this example-robot-data")
    robot = taskqp.load_robot(name)
    _check(robot.model, np.random.default_rng(0))


def test_every_joint_kind_the_chain_takes():
    """A tree with RX, RY, RZ, revolute and prismatic about unaligned axes, PX, PY, PZ and the
    three continuous joints (nq = 2), rotated placements; two branches."""
    model = pin.Model()
    rng = np.random.default_rng(3)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    kinds = [pin.JointModelRX(), pin.JointModelRY(), pin.JointModelRZ(),
             pin.JointModelRevoluteUnaligned(axis), pin.JointModelPX(), pin.JointModelPY(),
             pin.JointModelPZ(), pin.JointModelPrismaticUnaligned(axis[::-1].copy()),
             pin.JointModelRUBX(), pin.JointModelRUBY(), pin.JointModelRUBZ()]
    parent = 0
    for i, jm in enumerate(kinds):
        place = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.3, size=3))
        parent = model.addJoint(3 if i == 7 else parent, jm, place, f"j{i}")  # a branch at 3
    _check(model, rng, n=30, P=12)


def test_a_model_with_another_joint_keeps_pinocchio():
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "a")
    model.addJoint(j, pin.JointModelSpherical(), pin.SE3.Identity(), "b")
    assert Chain.of(model) is None
    unbounded = pin.Model()  # (its axis is not readable from Python)
    unbounded.addJoint(0, pin.JointModelRevoluteUnboundedUnaligned(), pin.SE3.Identity(), "c")
    assert Chain.of(unbounded) is None


def test_the_state_reads_the_same_kinematics_either_way(paper):
    """A cycle's points and Jacobians, and the frame queries that still read Pinocchio's data,
    the same with the chain and without it."""
    sc = paper
    world = taskqp.World(sc.obstacles)
    a = CycleState(sc.robot, world, sc.dt)
    b = CycleState(sc.robot, world, sc.dt)
    b._chain = None
    for q in (sc.q0, sc.q0 + 0.3, sc.q0 - 0.2):
        for s in (a, b):
            s.begin(q.copy(), 0.0, np.zeros(sc.robot.nv), sc.q0)
        assert np.allclose(a.a, b.a, atol=1e-12) and np.allclose(a.J_b, b.J_b, atol=1e-12)
        assert np.allclose(a.J_ee, b.J_ee, atol=1e-12)
        fa = a.frame_jacobian(sc.robot.ee_frame)
        fb = b.frame_jacobian(sc.robot.ee_frame)
        assert np.allclose(fa, fb, atol=1e-12)
        assert np.allclose(a.frame_placement(sc.robot.ee_frame).homogeneous,
                           b.frame_placement(sc.robot.ee_frame).homogeneous, atol=1e-12)
