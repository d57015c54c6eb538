from __future__ import annotations

import numpy as np

from taskqp.tasks import AdaptiveGain, ConstantGain, Tracking


def test_adaptive_gain_eq26_and_eq28():
    e = np.array([0.01, -0.02, 0.03])
    g26 = AdaptiveGain(k=(400, 300, 200), k0=(0, 0, 0))
    assert np.allclose(g26.diagonal(e) * e, [400 * 0.01 * 0.01, -300 * 0.02 * 0.02,
                                              200 * 0.03 * 0.03])  # eq. 26
    g28 = AdaptiveGain()  # eq. 28: diag(400|e_x|, 400|e_y|, 1)
    assert np.allclose(g28.diagonal(e), [4.0, 8.0, 1.0])
    assert np.allclose(ConstantGain(5.0).diagonal(e), 5.0)


def test_tracking_rows_are_ee_jacobian_and_eq22_command(frame):
    task = Tracking(gain=ConstantGain(10.0))
    frame.x_d = frame.x_ee + np.array([0.01, 0.0, 0.0])
    frame.xd_dot = np.array([0.0, 0.1, 0.0])
    term = task.compute(frame)
    assert np.array_equal(term.A, frame.J_ee)
    assert np.allclose(term.b, [0.1, 0.1, 0.0])  # xd_dot + K_e e
    assert np.allclose(term.b_ff, frame.xd_dot)


def test_feedback_cap():
    from taskqp.frame import Frame  # noqa: F401

    t = Tracking(gain=ConstantGain(100.0), max_feedback=0.5)

    class F:
        x_d = np.array([1.0, 0, 0])
        x_ee = np.zeros(3)
        xd_dot = np.zeros(3)

    assert np.isclose(np.linalg.norm(t.command(F)), 0.5)


def test_posture_initial_follows_each_run(paper):
    """A stack reused for a second run starts its posture target from that run's q0."""
    import dataclasses

    from taskqp.frame import Frame
    from taskqp.tasks import Posture

    task = Posture(target="initial", gain=1.0)
    f1 = Frame(paper.robot, paper.obstacles, paper.reference, paper.dt).update(paper.q0, 0.0)
    assert np.allclose(task.compute(f1).b, 0.0)
    q_other = paper.q0 + 0.05
    sc2 = dataclasses.replace(paper, q0=q_other)
    f2 = Frame(sc2.robot, sc2.obstacles, sc2.reference, sc2.dt).update(q_other, 0.0)
    assert np.allclose(task.compute(f2).b, 0.0)
