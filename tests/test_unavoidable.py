"""Escape that is physically impossible (scenarios/thrown_ball.py): a cycle is counted as
unavoidable only when no command within the joint limits meets the barrier, judged here by an
independent LP (scipy's HiGHS) on the cycle's own constraints; the run never crashes, stays
within every limit, and reports its contact as one that followed unavoidable cycles. The same
throw at a tenth of the speed is avoided with no such cycle."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.optimize import linprog

import taskqp
from taskqp.app.config import load_scenario, load_stack
from taskqp.app.simulate import simulate


@pytest.fixture(scope="module")
def thrown():
    sc = load_scenario("thrown_ball")
    return sc, simulate(sc, load_stack("qp", sc))


def test_the_throw_is_counted_as_unavoidable_and_nothing_breaks(thrown):
    sc, res = thrown
    m = res.metrics
    assert m["unavoidable_cycles"] > 10
    assert m["unavoidable_cycles"] == m["infeasible_cycles"]  # every failure was physical
    assert m["collided"] and not m["collided_avoidable"]
    assert all(o["collision_unavoidable"] == [True] * len(o["collision_intervals"])
               for o in m["obstacles"])
    jl = m["joint_limits"]
    # q0 (the paper's) lies 4.9e-6 rad beyond joint 6's limit: no joint goes further
    r = sc.robot
    start = float(np.max(np.maximum(np.maximum(sc.q0 - r.q_upper, r.q_lower - sc.q0), 0.0)))
    assert start > 0 and jl["max_position_excess"] <= start + 1e-12
    assert jl["max_velocity_ratio"] <= 1.0 + 1e-9
    assert m["max_joint_acceleration"] <= 50.0 + 1e-6


def test_an_unavoidable_cycle_is_infeasible_by_an_independent_lp(thrown):
    """Replay the run's first unavoidable cycles on a controller and hand each one's
    constraint rows and box to HiGHS: none has a feasible command."""
    sc, res = thrown
    k0 = int(np.argmax(res.unavoidable))
    stack = load_stack("qp", sc)
    world = taskqp.World(sc.obstacles_at(0.0))
    ctrl = taskqp.Controller(stack, sc.robot, world, sc.dt)
    checked = 0
    for k in range(k0 + 5):
        for o in sc.obstacles:
            p, R, v, w = sc.motions[o.name](k * sc.dt)
            world.set_pose(o.name, p, R, linear=v, angular=w)
        step = ctrl.step(res.q[k], k * sc.dt, sc.reference)
        assert step.unavoidable == bool(res.unavoidable[k])
        if step.unavoidable:
            # the rows of that cycle, rebuilt on the state it left (same q, t, previous command)
            state = ctrl.state
            state.begin(res.q[k], k * sc.dt, res.qdot[k - 1] if k else np.zeros(7),
                        res.q[0])
            G, h, lb, ub = ctrl.mode.constraint_rows(state)
            lp = linprog(np.zeros(7), A_ub=G, b_ub=h, bounds=list(zip(lb, ub, strict=True)),
                         method="highs")
            assert lp.status == 2, lp.message  # infeasible
            checked += 1
    assert checked >= 3


def test_a_slow_throw_is_avoided_without_unavoidable_cycles():
    sc = load_scenario("thrown_ball")
    m = sc.motions["ball"]
    slow = dataclasses.replace(sc, motions={"ball": taskqp.constant_velocity(
        m(0.0)[0], 0.1 * np.asarray(m(0.0)[2]))}, duration=0.8)
    res = simulate(slow, load_stack("qp", slow))
    assert res.metrics["unavoidable_cycles"] == 0
    assert not res.metrics["collided"]


def test_a_ball_into_the_base_that_no_joint_moves_is_unavoidable_not_a_silent_collision():
    """A ball driven at the iiwa14's first link, a column on joint 1's axis that no joint can
    move out of the way: every point of it the ball reaches is still. The barrier's row there
    is zero, and its bound cannot be met (the ball closes in faster than the barrier
    allows), so the cycle is infeasible and counted as unavoidable. Until this row was kept,
    this run collided 42 mm deep with no infeasible cycle at all, so the collision was
    "avoidable" (as sweep scene 18 of `taskqp sweep --scenes 100 --robots iiwa14 panda
    --duration 1.5 --moving 0.3 --fold 0.5 --pose 0.5`, 72 mm)."""
    sc = taskqp.Scenario(
        name="ball_into_base", robot=taskqp.load_robot("iiwa14", link_radius=0.03),
        q0=[-0.1639, 0.7263, 1.2648, 2.0117, -0.8201, -2.0944, -1.4991],
        reference=taskqp.Circle(center=(0.2, 0.3, 0.6), radius=0.1, period=3.0),
        obstacles=[taskqp.sphere("ball", (-0.35, -0.2, 0.15), 0.04)],
        motions={"ball": taskqp.constant_velocity((-0.35, -0.2, 0.15), (0.3, 0.2, 0.0))},
        dt=0.001, duration=1.5)
    m = simulate(sc, load_stack("qp", sc)).metrics
    assert m["collided"] and not m["collided_avoidable"]
    assert m["unavoidable_cycles"] > 0
    assert m["unavoidable_cycles"] == m["infeasible_cycles"]
    assert m["joint_limits"]["max_velocity_ratio"] <= 1.0 + 1e-9
