"""The projection presets against eqs. 14 and 25 written out by hand."""

from __future__ import annotations

import numpy as np

from taskqp import load_stack
from taskqp.controllers import ProjectionController
from taskqp.tasks import LinkAvoidance, Tracking, constant_gain

from ..conftest import state_at, well_conditioned_states


def _frame_near_obstacle(paper, t=1.3):
    return well_conditioned_states(paper, 1)[0]


def test_two_levels_equal_eq14(paper):
    f = _frame_near_obstacle(paper)
    track = Tracking(gain=constant_gain(0.0))
    avoid = LinkAvoidance(threshold=1e6, v_max=0.1)
    ctrl = ProjectionController([[track], [avoid]], damping=0.0)
    qdot = ctrl.solve(f).qdot
    J, xd = f.J_ee, f.xd_dot
    t = avoid.compute(f)
    J0, x0 = t.A, t.b
    Jp = np.linalg.pinv(J)
    N = np.eye(7) - Jp @ J
    expected = Jp @ xd + np.linalg.pinv(J0 @ N) @ (x0 - J0 @ Jp @ xd)  # eq. 14
    assert np.allclose(qdot, expected, atol=1e-10)


def test_paper_eq25_preset_is_eq25_as_printed(paper):
    f = _frame_near_obstacle(paper)
    st = load_stack("paper_eq25", paper, damping=0.0)
    qdot = st.mode_controller().solve(f).qdot
    track, avoid = st.levels[0][0], st.levels[1][0]
    f2 = state_at(paper, f.q, f.t)
    tt = track.compute(f2)
    at = avoid.compute(f2)
    J, J0, xd = f2.J_ee, at.A, f2.xd_dot
    Jp = np.linalg.pinv(J)
    N = np.eye(7) - Jp @ J
    expected = Jp @ tt.b + np.linalg.pinv(J0 @ N) @ (at.b - J0 @ Jp @ xd)  # eq. 25 as printed
    assert np.allclose(qdot, expected, atol=1e-10)
    assert np.allclose(tt.b - xd, track.gain.diagonal(f2.x_d - f2.x_ee) * (f2.x_d - f2.x_ee))


def test_end_effector_as_closest_point_has_no_null_space_effect(paper):
    """At q0 the flange points up: if it is the closest point, J0 = J and J0 N = 0."""
    f = state_at(paper, paper.q0, 0.0)
    J0 = f.J_b[-1]  # the flange end of the last link
    Jp = np.linalg.pinv(f.J_ee)
    assert np.allclose(J0, f.J_ee)
    assert np.abs(J0 @ (np.eye(7) - Jp @ f.J_ee)).max() < 1e-12
