"""The shared per-cycle evaluation against finite differences."""

from __future__ import annotations

import numpy as np

from taskqp.frame import Frame

from .conftest import random_q


def _fd(fun, q, h=1e-7):
    cols = []
    for i in range(len(q)):
        e = np.zeros_like(q)
        e[i] = h
        cols.append((fun(q + e) - fun(q - e)) / (2 * h))
    return np.stack(cols, axis=-1)


def test_point_jacobians_match_finite_differences(paper):
    f = Frame(paper.robot, paper.obstacles, paper.reference, paper.dt)
    for q in random_q(paper.robot, np.random.default_rng(2), 5):
        f.update(q, 0.0)
        J = f.J_points.copy()
        num = _fd(lambda x: Frame(paper.robot, paper.obstacles, paper.reference, paper.dt)
                  .update(x, 0.0).points.copy(), q)
        assert np.max(np.abs(J - num)) < 1e-6


def test_closest_point_jacobian_matches_material_point(paper):
    """J of the closest link point, lambda* held fixed, against FD of that material point."""
    robot = paper.robot
    f = Frame(robot, paper.obstacles, paper.reference, paper.dt)
    q = paper.q0 + 0.1
    f.update(q, 0.0)
    li, oi, _ = f.closest_pair()
    lam = f.pairs.lam[li, oi]
    J = f.pair_jacobian(np.array([li]), np.array([oi]))[0]

    def point(x):
        a, b = robot.segments(x)
        return a[li] + lam * (b[li] - a[li])

    assert np.max(np.abs(J - _fd(point, q))) < 1e-6


def test_pair_gradient_rows_match_fd_of_minimum_pseudo_distance(paper):
    """dS_min/dq by the envelope theorem (grad S^T J_p) against FD of S_min(q)."""
    f = Frame(paper.robot, paper.obstacles, paper.reference, paper.dt)
    rng = np.random.default_rng(3)
    for q in random_q(paper.robot, rng, 5):
        f.update(q, 0.0)
        L, O = f.pairs.S.shape
        links, obs = np.divmod(np.arange(L * O), O)
        rows = f.pair_gradient_rows(links, obs)
        g = Frame(paper.robot, paper.obstacles, paper.reference, paper.dt)
        num = _fd(lambda x, g=g: g.update(x, 0.0).pairs.S.ravel().copy(), q, h=1e-6)
        assert np.allclose(rows, num, atol=1e-5 * (1 + np.abs(num).max()))
