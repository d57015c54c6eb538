"""The per-cycle state against finite differences, and its caching and read-only arrays."""

from __future__ import annotations

import numpy as np
import pytest

import taskqp

from .conftest import closest_jacobian, random_q, state_at


def _fd(fun, q, h=1e-7):
    cols = []
    for i in range(len(q)):
        e = np.zeros_like(q)
        e[i] = h
        cols.append((fun(q + e) - fun(q - e)) / (2 * h))
    return np.stack(cols, axis=-1)


def test_point_jacobians_match_finite_differences(paper):
    for q in random_q(paper.robot, np.random.default_rng(2), 5):
        s = state_at(paper, q)
        J = np.concatenate([s.J_a, s.J_b, s.J_ee[None]])

        def points(x):
            o = state_at(paper, x)
            return np.concatenate([o.a, o.b, o.x_ee[None]])

        assert np.max(np.abs(J - _fd(points, q))) < 1e-6


def test_closest_point_jacobian_matches_material_point(paper):
    """J of the closest link point, lambda* held fixed, against FD of that material point."""
    robot = paper.robot
    q = paper.q0 + 0.1
    s = state_at(paper, q)
    li, oi, _ = s.closest_pair()
    lam = s.pairs.lam[li, oi]

    def point(x):
        a, b = robot.segments(x)
        return a[li] + lam * (b[li] - a[li])

    assert np.max(np.abs(closest_jacobian(s) - _fd(point, q))) < 1e-6


def test_pair_gradient_rows_match_fd_of_minimum_pseudo_distance(paper):
    """dS_min/dq by the envelope theorem (grad S^T J_p) against FD of S_min(q)."""
    rng = np.random.default_rng(3)
    for q in random_q(paper.robot, rng, 5):
        s = state_at(paper, q)
        p = s.pairs
        Jp = (1 - p.lam[..., None, None]) * s.J_a[:, None] + p.lam[..., None, None] * s.J_b[:, None]
        rows = np.einsum("loc,locn->lon", p.grad, Jp).reshape(-1, paper.robot.nv)
        num = _fd(lambda x: state_at(paper, x).pairs.S.ravel().copy(), q, h=1e-6)
        assert np.allclose(rows, num, atol=1e-5 * (1 + np.abs(num).max()))


def test_frame_jacobian_matches_finite_differences(paper):
    robot = paper.robot
    q = paper.q0 + 0.05
    J = state_at(paper, q).frame_jacobian(robot.ee_frame)
    num = _fd(lambda x: state_at(paper, x).frame_placement(robot.ee_frame).translation.copy(), q)
    assert np.max(np.abs(J[:3] - num)) < 1e-6


def test_queries_are_cached_for_the_cycle_and_dropped_at_the_next(paper):
    s = state_at(paper, paper.q0)
    assert s.pairs is s.pairs and s.J_ee is s.J_ee
    first = s.pairs
    S0, S_min0, clear0 = first.S.copy(), first.S_min, s.self_pairs.clearance.copy()
    s.begin(paper.q0 + 0.01, 0.1, np.zeros(7), paper.q0)
    assert s.pairs is not first and not np.allclose(s.pairs.S, S0)
    assert not np.allclose(s.self_pairs.clearance, clear0)
    # S_min is the cycle's own (a StepResult keeps it); the rest is the state's, written over
    assert s.pairs.S_min is not S_min0 and np.array_equal(S_min0, S0.min(axis=0))
    assert first.S is s.pairs.S


def test_a_strict_state_hands_out_read_only_arrays(paper):
    s = state_at(paper, paper.q0, read_only=True)
    for a in (s.x_ee, s.J_ee, s.a, s.J_b, s.pairs.S, s.pairs.grad, s.ee_pseudo_distance()[0],
              s.frame_jacobian(paper.robot.ee_frame)):
        with pytest.raises(ValueError):
            a[...] = 0.0


def test_no_shipped_task_or_constraint_writes_into_the_state(paper):
    """Every shipped stack runs a few cycles in a strict controller: a write into any array
    of the state would raise there."""
    from taskqp.app.config import available, load_stack

    for name in available("tasks"):
        st = load_stack(name, paper)
        ctrl = taskqp.Controller(st, paper.robot, taskqp.World(paper.obstacles), paper.dt,
                                 strict=True)
        q = paper.q0.copy()
        for k in range(30):
            res = ctrl.step(q, 1.0 + k * paper.dt, paper.reference)
            q = q + res.qdot * paper.dt


def test_memo_computes_once_per_cycle(paper):
    s = state_at(paper, paper.q0)
    calls = []
    owner = object()
    for _ in range(3):
        assert s.memo(owner, lambda st: calls.append(1) or 7) == 7
    assert len(calls) == 1 and s.memoized(owner) == 7
    s.begin(paper.q0, 0.1, np.zeros(7), paper.q0)
    assert s.memoized(owner) is None


def test_moving_an_obstacle_is_seen_at_the_next_cycle_without_a_rebuild(paper):
    world = taskqp.World(paper.obstacles)
    s = state_at(paper, paper.q0, world=world)
    field = s.field
    S0 = s.pairs.S[:, 2].min()
    p, _ = world.pose("obstacle_3")
    world.set_pose("obstacle_3", p + [0.0, 0.0, 0.2])
    s.begin(paper.q0, 0.0, np.zeros(7), paper.q0)
    assert s.field is field and s.pairs.S[:, 2].min() > S0 + 1.0


def test_unknown_frame_is_one_line(paper):
    with pytest.raises(taskqp.FrameNotFound, match="no_such_frame"):
        state_at(paper, paper.q0).frame_jacobian("no_such_frame")
