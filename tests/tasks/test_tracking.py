from __future__ import annotations

import numpy as np

from taskqp.tasks import AdaptiveGain, Tracking, constant_gain


def test_adaptive_gain_eq26_and_eq28():
    e = np.array([0.01, -0.02, 0.03])
    g26 = AdaptiveGain(k=(400, 300, 200), k0=(0, 0, 0))
    assert np.allclose(g26.diagonal(e) * e, [400 * 0.01 * 0.01, -300 * 0.02 * 0.02,
                                              200 * 0.03 * 0.03])  # eq. 26
    g28 = AdaptiveGain()  # eq. 28: diag(400|e_x|, 400|e_y|, 1)
    assert np.allclose(g28.diagonal(e), [4.0, 8.0, 1.0])
    assert np.allclose(constant_gain(5.0).diagonal(e), 5.0)


def test_tracking_rows_are_ee_jacobian_and_eq22_command(state):
    task = Tracking(gain=constant_gain(10.0))
    state.set_target(state.x_ee + np.array([0.01, 0.0, 0.0]), np.array([0.0, 0.1, 0.0]))
    term = task.compute(state)
    assert np.array_equal(term.A, state.J_ee)
    assert np.allclose(term.b, [0.1, 0.1, 0.0])  # xd_dot + K_e e
    assert np.allclose(term.b_ff, state.xd_dot)
    assert np.allclose(task.compute_error(state), [-0.01, 0.0, 0.0])  # e = x_ee - x_d


def test_feedback_cap(state):
    t = Tracking(gain=constant_gain(100.0), max_feedback=0.5)
    state.set_target(state.x_ee + np.array([1.0, 0, 0]), np.zeros(3))
    assert np.isclose(np.linalg.norm(t.compute(state).b), 0.5)
    assert np.isclose(np.linalg.norm(t.nominal(state)), 0.5)


def test_posture_initial_is_the_controllers_start(paper):
    """The "initial" posture is the first configuration the controller saw: a stack reused for
    a second run (a new controller, or after reset) starts from that run's q0."""
    import taskqp
    from taskqp.tasks import Posture

    task = Posture(target="initial", gain=1.0)
    st = taskqp.Stack(levels=[[task]], guard=None)
    world = taskqp.World(paper.obstacles)
    ctrl = taskqp.Controller(st, paper.robot, world, paper.dt)
    assert np.allclose(ctrl.step(paper.q0, 0.0).qdot, 0.0)
    q_other = paper.q0 + 0.05
    ctrl.reset()
    assert np.allclose(ctrl.step(q_other, 0.0).qdot, 0.0)
    assert not np.allclose(ctrl.step(paper.q0, 0.0).qdot, 0.0)  # pulled back to q_other
