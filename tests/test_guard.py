"""The output guard: whatever the controller says, what leaves is finite and within the
speed, acceleration and position limits."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import taskqp
from taskqp import OutputGuard

from .conftest import state_at

A_MAX = 50.0


class FakeState:
    """The things the guard reads from a cycle state: robot, dt, q and the previous command."""

    def __init__(self, robot, dt, q, qdot_prev):
        self.robot, self.dt, self.q, self.qdot_prev = robot, dt, q, qdot_prev


def _robot():
    return taskqp.load_scenario("paper_iiwa14").robot


ROBOT = _robot()
finite_or_not = st.one_of(st.floats(-50, 50), st.sampled_from([np.nan, np.inf, -np.inf]))


@settings(max_examples=300, deadline=None)
@given(
    s=st.lists(st.floats(-0.05, 1.05), min_size=7, max_size=7),
    prev=st.lists(st.floats(-1.0, 1.0), min_size=7, max_size=7),
    cmd=st.lists(finite_or_not, min_size=7, max_size=7),
    dt=st.sampled_from([1e-3, 1e-2, 0.1]),
)
def test_every_output_is_within_the_limits(s, prev, cmd, dt):
    lo, hi, v = ROBOT.q_lower, ROBOT.q_upper, ROBOT.v_max
    q = lo + np.array(s) * (hi - lo)  # a little beyond the limits too
    prev = np.array(prev) * v
    g = OutputGuard(a_max=A_MAX)
    out, corr = g.apply(FakeState(ROBOT, dt, q, prev), np.array(cmd))
    assert np.all(np.isfinite(out)) and corr >= 0
    assert np.all(np.abs(out) <= v + 1e-12)
    q1 = q + out * dt
    inside = (q >= lo) & (q <= hi)
    assert np.all(q1[inside] <= hi[inside] + 1e-12) and np.all(q1[inside] >= lo[inside] - 1e-12)
    # beyond a limit: not farther out
    assert np.all(out[q > hi] <= 1e-12) and np.all(out[q < lo] >= -1e-12)
    # the acceleration limit holds wherever it does not conflict with position and speed
    lo_b, hi_b = g.bounds(FakeState(ROBOT, dt, q, prev))
    acc_ok = np.abs(out - prev) <= A_MAX * dt + 1e-9
    assert np.all(acc_ok | (lo_b == hi_b))


def test_a_joint_sent_at_full_speed_into_its_limit_brakes_in_time():
    """Closed loop: commanding +v_max forever, joint 4 never passes its limit and never
    accelerates beyond a_max (the braking bound leaves room to stop)."""
    dt = 1e-3
    g = OutputGuard(a_max=A_MAX)
    q = np.zeros(7)
    q[3] = ROBOT.q_upper[3] - 0.3
    prev = np.zeros(7)
    cmd = ROBOT.v_max.copy()
    for _ in range(3000):
        out, _ = g.apply(FakeState(ROBOT, dt, q, prev), cmd)
        assert np.all(np.abs(out - prev) <= A_MAX * dt + 1e-9)
        q = q + out * dt
        prev = out
        assert q[3] <= ROBOT.q_upper[3] + 1e-12
    assert ROBOT.q_upper[3] - q[3] < 1e-3  # it did get there


def test_guard_keeps_a_projection_stack_within_the_limits(paper):
    """eq. 14 unguarded passes joints 4 and 6 beyond their limits; guarded it may not."""
    st_ = taskqp.load_stack("traditional_eq14", paper)
    assert st_.guard is None
    st_.guard = OutputGuard(a_max=A_MAX)
    sc = taskqp.load_scenario("paper_iiwa14", dt=0.01)
    m = taskqp.simulate(sc, st_).metrics
    jl = m["joint_limits"]
    assert jl["max_position_excess"] <= 1e-4  # q0 itself is 4.9e-6 rad beyond joint 6's
    assert jl["max_velocity_ratio"] <= 1.0 + 1e-9
    assert m["max_joint_acceleration"] <= A_MAX + 1e-6
    assert m["guard"]["corrected_cycles"] > 0


def test_a_non_finite_command_becomes_a_finite_one(paper):
    out, corr = OutputGuard().apply(state_at(paper, paper.q0), np.full(7, np.nan))
    assert np.all(np.isfinite(out)) and corr == np.inf


def test_the_default_qp_needs_the_guard_on_no_cycle(paper):
    st_ = taskqp.load_stack("qp", paper)
    sc = taskqp.load_scenario("paper_iiwa14", dt=0.01)
    m = taskqp.simulate(sc, st_).metrics
    assert m["guard"]["corrected_cycles"] == 0
