"""Moving obstacles in the pseudo-distance barrier: dS/dt from each obstacle's twist against
finite differences of the pair minimum under that motion, and a sphere driven at the arm that
the barrier keeps at its bound only when it knows the sphere's velocity."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import taskqp
from taskqp.constraints import (
    JointAccelerationLimits,
    JointPositionLimits,
    JointVelocityLimits,
    PseudoDistance,
)
from taskqp.tasks import Damping, Posture, Tracking, constant_gain

from .conftest import state_at


def _world(rng, n):
    obs = []
    for i in range(n):
        c = rng.uniform([-0.3, -0.3, 0.2], [0.5, 0.5, 1.0])
        R = Rotation.random(random_state=int(rng.integers(2**31))).as_matrix()
        e = (1.0, 1.0, 1.0) if rng.random() < 0.5 else tuple(rng.uniform(1.0, 3.0, 3))
        obs.append(taskqp.Hyperquadric(f"o{i}", c, rng.uniform(0.03, 0.12, 3), exponents=e,
                                       rotation=R))
    return obs


def _moved(world, obs, t):
    """The world with every obstacle moved for t seconds at its twist (world frame)."""
    w = taskqp.World(obs)
    for i, o in enumerate(obs):
        dR = Rotation.from_rotvec(world.angular[i] * t).as_matrix()
        w.set_pose(o.name, o.center + world.linear[i] * t, dR @ o.rotation)
    return w


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 3))
def test_dS_dt_matches_finite_differences_of_the_moving_minimum(paper, seed, n):
    rng = np.random.default_rng(seed)
    obs = _world(rng, n)
    world = taskqp.World(obs)
    for o in obs:
        world.set_pose(o.name, o.center, linear=rng.normal(0, 0.3, 3),
                       angular=rng.normal(0, 1.0, 3))
    q = paper.q0 + rng.uniform(-0.3, 0.3, 7)
    s = state_at(paper, q, world=world)
    rates = s.pair_rates
    h = 1e-6
    up = state_at(paper, q, world=_moved(world, obs, h)).pairs.S
    down = state_at(paper, q, world=_moved(world, obs, -h)).pairs.S
    num = (up - down) / (2 * h)
    assert np.allclose(rates, num, rtol=1e-4, atol=1e-4 * (1 + np.abs(num).max()))


def test_a_still_world_has_no_rate(paper):
    s = state_at(paper, paper.q0)
    assert not s.world.moving and np.all(s.pair_rates == 0.0)


def _approach(paper, moving: bool, speed=0.3):
    """A sphere driven at the flange, which holds its start: the arm must give way."""
    robot = paper.robot
    stack = taskqp.Stack(
        levels=[[Tracking(gain=constant_gain(20.0)), Damping(weight=1e-3)], [Posture()]],
        constraints=[PseudoDistance(bound=0.2, activation=3.0, moving=moving),
                     JointPositionLimits(), JointVelocityLimits(),
                     JointAccelerationLimits(a_max=50.0)])
    x0 = robot.ee_position(paper.q0)
    start = x0 + np.array([0.0, 0.0, 0.25])  # above the flange, which points up at q0
    v = np.array([0.0, 0.0, -speed])
    world = taskqp.World([taskqp.sphere("ball", start, 0.03)])
    ctrl = taskqp.Controller(stack, robot, world, paper.dt)
    q, worst, hold = paper.q0.copy(), np.inf, (x0, np.zeros(3))
    statuses, gap = set(), np.inf
    for k in range(1200):  # 1.2 s: the ball ends 0.11 m past the flange's start
        t = k * paper.dt
        world.set_pose("ball", start + v * t, linear=v)
        res = ctrl.step(q, t, hold)
        worst = min(worst, float(res.S_min[0]))
        statuses.add(res.status)
        gap = min(gap, _clearance(robot, q, start + v * t, 0.03))
        q = pin.integrate(robot.model, q, res.qdot * paper.dt)
    assert statuses <= {"solved", "degraded"}, statuses  # never softened: an avoidable ball
    return worst, gap


def _clearance(robot, q, c, r):
    """The exact surface distance [m] of a sphere (c, r) to the arm's capsules, written here
    (closed form: the nearest point of each segment), independent of taskqp's pseudo-distance."""
    a, b = robot.segments(q)
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", c - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab),
                                                              1e-18), 0.0, 1.0)
    d = np.linalg.norm(a + t[:, None] * ab - c, axis=1) - robot.radii - r
    return float(d.min())


def test_the_velocity_term_keeps_the_bound_where_the_static_barrier_does_not(paper):
    (S_with, gap_with), (S_without, gap_without) = _approach(paper, True), _approach(paper, False)
    print(f"\nball at 0.3 m/s onto the flange: with dS/dt min S {S_with:.4f}, clearance "
          f"{1e3 * gap_with:.2f} mm; without: min S {S_without:.4f}, clearance "
          f"{1e3 * gap_without:.2f} mm")
    assert S_with >= 0.2 - 0.01, S_with  # the bound, to the linearisation's error
    # S >= 0.2 for two radii of 0.03 m is a clearance of 0.06 (sqrt(1.2) - 1) = 5.7 mm
    assert gap_with >= 0.005, gap_with
    assert S_without < 0.2 - 0.1 and gap_without < 0.002, (S_without, gap_without)


def _sphere_gap(robot, qs, centers, r):
    """min over samples of the exact sphere-to-capsule surface distance [m] (written here)."""
    return min(_clearance(robot, q, c, r) for q, c in zip(qs, centers, strict=True))


def test_the_moving_sphere_scenario_keeps_its_margin_only_with_the_velocity_term():
    sc = taskqp.load_scenario("moving_sphere")
    out = {}
    for moving in (True, False):
        st = taskqp.load_stack("qp", sc)
        st.configure({"PseudoDistance.moving": moving})
        res = taskqp.simulate(sc, st)
        m = res.metrics
        # the metrics judge the obstacle where it was at each instant, on the fine grid ...
        # (the paper's q0 lies 4.9e-6 rad beyond joint 6's limit: that is the excess)
        assert m["infeasible_cycles"] == 0 and m["joint_limits"]["max_position_excess"] < 1e-5
        # ... and so does a closed form written here, at every control sample
        gap = _sphere_gap(sc.robot, res.q, res.obstacle_center[:, 0], 0.03)
        assert abs(gap - m["obstacles"][0]["min_clearance"]) < 2e-4, (gap, m["obstacles"])
        out[moving] = (m["collided"], gap, m["obstacles"][0]["min_pseudo_distance"])
    margin = 0.005  # the default stack's margin in metres
    assert out[True][0] is False and out[True][1] >= margin - 2e-4, out
    assert out[False][1] < margin - 3e-3, out  # without the term: well inside the margin
    print(f"\nmoving_sphere: with dS/dt min clearance {1e3 * out[True][1]:.2f} mm (min S "
          f"{out[True][2]:.3f}); without: {1e3 * out[False][1]:.2f} mm (min S {out[False][2]:.3f})")


def test_a_rotating_paddle_is_met_with_the_margin_only_with_its_rotation_in_the_barrier():
    """scenarios/rotating_paddle.py: a box-like hyperquadric turning about its still centre;
    its surface moves by w x (p - c) alone. The metrics judge it at each instant's rotation
    with the certified convex distance (geometry/convex.py)."""
    sc = taskqp.load_scenario("rotating_paddle")
    out = {}
    for moving in (True, False):
        st = taskqp.load_stack("qp", sc)
        st.configure({"PseudoDistance.moving": moving})
        m = taskqp.simulate(sc, st).metrics
        o = m["obstacles"][0]
        out[moving] = (o["min_clearance"], o["margin_slack"], m["infeasible_cycles"])
    print(f"\nrotating_paddle: with dS/dt min clearance {1e3 * out[True][0]:.2f} mm (slack "
          f"{1e3 * out[True][1]:.3f} mm, {out[True][2]} infeasible cycles); without: "
          f"{1e3 * out[False][0]:.2f} mm (slack {1e3 * out[False][1]:.3f} mm, "
          f"{out[False][2]} infeasible)")
    assert out[True][1] > -2e-5 and out[True][2] == 0
    assert out[False][1] < -1e-3  # the static barrier lets the sweeping tip into the margin


def test_a_motion_for_an_unknown_obstacle_is_one_line():
    base = taskqp.load_scenario("moving_sphere")
    with pytest.raises(taskqp.ConfigError, match="motions.*ghost"):
        taskqp.Scenario(name="x", robot=base.robot, q0=base.q0, reference=base.reference,
                        obstacles=base.obstacles,
                        motions={"ghost": taskqp.constant_velocity((0, 0, 0), (0, 0, 0))})
