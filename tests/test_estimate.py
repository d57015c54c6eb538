"""Obstacle twists estimated from successive poses (taskqp.TwistEstimator): exact for a
constant twist (against the closed-form motion), noise as the least-squares formula says
(against many noisy draws), and a loop that sees the moving sphere only through a 30 Hz camera
keeps its margin."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import taskqp
from taskqp import TwistEstimator
from taskqp.errors import ConfigError
from taskqp.estimate import slope_noise
from taskqp.geometry import capsule_clearance

vec = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).map(np.array)


@settings(max_examples=80, deadline=None)
@given(v=vec, w=vec, rate=st.sampled_from([30.0, 100.0, 1000.0]),
       delay=st.floats(0.0, 0.05), window=st.floats(0.05, 0.3))
def test_a_constant_twist_is_recovered_and_carried_to_now(v, w, rate, delay, window):
    """Poses of p0 + v t, exp(w t) R0 at ``rate`` Hz, seen ``delay`` s late: the twist and
    the pose at the control time are the motion's own (a closed form, not the estimator's)."""
    p0, R0 = np.array([0.3, -0.2, 0.5]), pin.exp3(np.array([0.2, -0.4, 0.1]))
    est = TwistEstimator(window=window)
    t_now = 0.4
    for t in np.arange(0.0, t_now - delay + 1e-12, 1.0 / rate):
        est.observe("ball", float(t), p0 + v * t, pin.exp3(w * t) @ R0)
    lin, ang = est.twist("ball")
    assert np.allclose(lin, v, atol=1e-9) and np.allclose(ang, w, atol=1e-9)
    p, R, _, _ = est.estimate("ball", t_now)
    assert np.allclose(p, p0 + v * t_now, atol=1e-9)
    assert np.allclose(R, pin.exp3(w * t_now) @ R0, atol=1e-9)


def test_velocity_noise_is_the_least_squares_slope_noise():
    """2000 windows of 4 poses at 30 Hz with 1 mm noise on each coordinate: the spread of the
    estimated velocity is the formula's, 13.4 mm/s (within 5 %)."""
    rng = np.random.default_rng(3)
    sigma, h, n = 1e-3, 1.0 / 30.0, 4
    v = np.array([0.0, -0.3, 0.1])
    est_v = []
    for _ in range(2000):
        est = TwistEstimator(window=(n - 1) * h + 1e-9)
        for i in range(n):
            est.observe("b", i * h, v * i * h + rng.normal(scale=sigma, size=3))
        est_v.append(est.twist("b")[0])
    spread = np.std(np.array(est_v) - v, axis=0)
    want = slope_noise(sigma, n, h)
    assert want == pytest.approx(1e-3 * 13.416, rel=1e-3)
    assert np.allclose(spread, want, rtol=0.05)
    assert np.allclose(np.mean(est_v, axis=0), v, atol=3 * want / np.sqrt(2000))


def test_a_single_pose_has_no_twist_and_bad_input_is_named():
    est = TwistEstimator()
    est.observe("b", 0.0, (0.1, 0.2, 0.3))
    assert not np.any(np.concatenate(est.twist("b")))
    with pytest.raises(ConfigError, match="'b'.t"):
        est.observe("b", 0.0, (0.1, 0.2, 0.3))  # not after the last
    with pytest.raises(ConfigError, match="obstacle"):
        est.twist("nobody")
    with pytest.raises(ConfigError, match="rotation"):
        est.observe("b", 1.0, (0, 0, 0), np.ones((3, 3)))
    with pytest.raises(ConfigError, match="TwistEstimator.window"):
        TwistEstimator(window=0.0)


@pytest.mark.parametrize("noise, delay", [(0.0, 0.03), (0.001, 0.03)])
def test_a_loop_that_sees_the_sphere_through_a_camera_keeps_clear(noise, delay):
    """moving_sphere, but the loop gets the ball's pose only at 30 Hz, ``delay`` s old, with
    ``noise`` m on each coordinate, and no velocity: the estimator's pose and twist go into the
    world every cycle. Exact poses keep the 5 mm margin (to 0.1 mm); with 1 mm noise the arm
    stays clear of contact but the margin is not kept: 2.54 mm measured (the certified
    clearance of the capsules at the ball's true pose, at every control sample; the noise's
    pose and velocity errors, carried over up to 63 ms, are what the barrier does not know:
    docs/moving-obstacles.md)."""
    sc = taskqp.load_scenario("moving_sphere")
    stack = taskqp.load_stack("qp", sc)
    world = taskqp.World(sc.obstacles_at(0.0))
    ctrl = taskqp.Controller(stack, sc.robot, world, sc.dt)
    ctrl.warm_up(sc.q0, sc.reference)
    motion = sc.motions["ball"]
    est = TwistEstimator(window=0.1)
    rng = np.random.default_rng(0)
    q, model = sc.q0.copy(), sc.robot.model
    next_frame, period = 0.0, 1.0 / 30.0
    true = taskqp.World(sc.obstacles_at(0.0))
    probe = taskqp.CycleState(sc.robot, true, sc.dt)
    least = np.inf
    for k in range(sc.steps):
        t = k * sc.dt
        while next_frame <= t - delay + 1e-12:  # the frames that have arrived by now
            p, R, _, _ = motion(next_frame)
            est.observe("ball", next_frame, p + rng.normal(scale=noise, size=3), R)
            next_frame += period
        est.apply(world, t)
        res = ctrl.step(q, t, sc.reference)
        q = pin.integrate(model, q, res.qdot * sc.dt)
        true.set_pose("ball", *motion(t + sc.dt)[:2])
        probe.begin(q, t + sc.dt, res.qdot, sc.q0)
        a, b = probe.a, probe.b
        least = min(least, float(np.min(capsule_clearance(a, b, sc.robot.radii,
                                                          true.obstacles[0])[0])))
    print(f"camera noise {1e3 * noise:g} mm: least clearance {1e3 * least:.2f} mm")  # (-s)
    if noise == 0.0:
        assert least >= 0.005 - 1e-4
    else:
        assert least >= 0.002  # clear of contact; 2.54 mm measured
