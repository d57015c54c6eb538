from __future__ import annotations

import numpy as np

from taskqp.constraints import JointPositionLimits, JointVelocityLimits, PseudoDistance


def test_rows_only_for_pairs_inside_activation(frame):
    S = frame.pairs.S
    c = PseudoDistance(bound=0.2, activation=float(np.sort(S.ravel())[2]) + 1e-9, max_pairs=8)
    G, h = c.rows(frame)
    assert G.shape == (3, 7)
    gamma = min(1.0, c.gain * frame.dt)
    assert np.allclose(np.sort(h), np.sort(gamma / frame.dt * (np.sort(S.ravel())[:3] - 0.2)))
    c2 = PseudoDistance(activation=1e6, max_pairs=5)
    G2, h2 = c2.rows(frame)
    assert G2.shape == (5, 7)  # the nearest five pairs
    assert np.allclose(np.sort(h2), gamma / frame.dt * (np.sort(S.ravel())[:5] - c2.bound))


def test_barrier_step_keeps_bound(paper):
    """Moving straight at an obstacle at the largest allowed speed keeps S >= bound."""
    from taskqp.frame import Frame

    f = Frame(paper.robot, paper.obstacles, paper.reference, paper.dt)
    c = PseudoDistance(bound=0.2, activation=1e6, gain=50.0, max_pairs=12)
    q = paper.q0.copy()
    for _ in range(400):
        f.update(q, 0.0)
        G, h = c.rows(f)
        li, oi, _ = f.closest_pair()
        row = np.argmin(h)
        d = G[row] / np.linalg.norm(G[row])  # decreases S fastest
        qdot = d * min(h[j] / (G[j] @ d) for j in range(len(h)) if G[j] @ d > 1e-12)
        q = q + qdot * f.dt
    f.update(q, 0.0)
    assert f.pairs.S.min() >= 0.2 - 1e-3


def test_joint_boxes(frame):
    lb, ub = np.full(7, -np.inf), np.full(7, np.inf)
    JointVelocityLimits(scale=0.5).box(frame, lb, ub)
    assert np.allclose(ub, 0.5 * frame.robot.v_max) and np.allclose(lb, -ub)
    lb, ub = np.full(7, -np.inf), np.full(7, np.inf)
    JointPositionLimits(gain=10.0).box(frame, lb, ub)
    k = min(1.0, 10.0 * frame.dt) / frame.dt
    assert np.allclose(ub, k * (frame.robot.q_upper - frame.q))
    assert np.allclose(lb, k * (frame.robot.q_lower - frame.q))


def test_acceleration_box(frame):
    from taskqp.constraints import JointAccelerationLimits

    frame.qdot_prev = np.linspace(-0.3, 0.3, 7)
    lb, ub = np.full(7, -np.inf), np.full(7, np.inf)
    JointAccelerationLimits(a_max=20.0).box(frame, lb, ub)
    assert np.allclose(lb, frame.qdot_prev - 20.0 * frame.dt)
    assert np.allclose(ub, frame.qdot_prev + 20.0 * frame.dt)
