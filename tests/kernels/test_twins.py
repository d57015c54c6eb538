"""Every compiled kernel against its plain numpy twin (tests/kernels/twins.py) on random
inputs: the kernels are loops written for speed, the twins the same formulas written for
reading; they must agree (to rounding)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from taskqp import controller, dense, guard, state
from taskqp.constraints import joint_acceleration_limit as jal
from taskqp.constraints import joint_jerk_limit as jjl
from taskqp.constraints import joint_position_limit as jpl
from taskqp.constraints import joint_velocity_limit as jvl
from taskqp.constraints import pseudo_distance as pd
from taskqp.constraints import self_collision as sc
from taskqp.controllers import cascade, projection, qp
from taskqp.geometry import capsule_pairs, segment
from taskqp.tasks import repulsion, tracking

from . import twins

seeds = st.integers(0, 2**32 - 1)
EX = settings(max_examples=60, deadline=None)


def close(a, b, tol=1e-9):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, (a.shape, b.shape)
    assert np.allclose(a, b, rtol=tol, atol=tol, equal_nan=True), np.max(np.abs(a - b))


def _obstacles(rng, n_obs, L):
    center = rng.uniform(-0.5, 0.5, (n_obs, 3))
    rotation = Rotation.random(n_obs, random_state=rng.integers(2**31)).as_matrix()
    aligned = rng.random(n_obs) < 0.3
    rotation[aligned] = np.eye(3)
    H = rng.uniform(0.02, 0.3, (L, n_obs, 3))
    quadric = rng.random(n_obs) < 0.5
    expo = np.where(quadric[:, None], 1.0, rng.uniform(1.0, 4.0, (n_obs, 3)))
    return center, np.ascontiguousarray(rotation), aligned, H, expo, quadric


# -- geometry ---------------------------------------------------------------------------------
@EX
@given(seed=seeds)
def test_value_slope_minimiser_local_world(seed):
    rng = np.random.default_rng(seed)
    u, h, e = rng.normal(size=3), rng.uniform(0.05, 1, 3), rng.uniform(1, 4, 3)
    g = np.empty(3)
    S = segment._value(u, h, e, g)
    S2, g2 = twins.value(u, h, e)
    close(S, S2)
    close(g, g2)
    N, U, lam = rng.normal(size=3), rng.normal(size=3), float(rng.random())
    close(segment._slope(N, U, lam, h, e), twins.slope(N, U, lam, h, e))
    got, want = segment._minimiser(N, U, h, e, 20, 5), twins.minimiser(N, U, h, e, 20, 5)
    # the same minimum: S to rounding; lambda to 1e-6 (the kernel's fifth Newton step can stop
    # 2e-7 short on a flat slope where the twin's lands, seed 28329: S differs by 3e-13)
    close(twins.value(N + got * U, h, e)[0], twins.value(N + want * U, h, e)[0])
    close(got, want, 1e-6)
    R = Rotation.random(random_state=seed % 2**31).as_matrix()
    close(segment._local(R[None], 0, *u), R.T @ u)
    close(segment._world(R[None], 0, *u), R @ u)
    d, rho, p = float(rng.uniform(0, 3)), float(rng.uniform(0.01, 1)), float(rng.uniform(0, 2))
    close(segment._ball_bound(d, rho, p), twins.ball_bound(d, rho, p))
    close(segment._ball_bound(d, rho, 2.0), twins.ball_bound(d, rho, 2.0))
    for q in (p, 2.0):  # from the squares, inside and beyond the ball
        for dd in (d, 0.5 * rho, 2.0 * rho):
            close(segment._ball_bound_sq(dd * dd, 1.0 / rho**2, q), twins.ball_bound(dd, rho, q))


def _balls(H, expo, quadric):
    """The broad phase's ball radii (L, O) and powers (O,), as PairField makes them."""
    ball = np.where(quadric[None, :], H.max(axis=2), np.linalg.norm(H, axis=2))
    e = np.where(quadric[:, None], 1.0, expo)
    return ball, 2.0 * e.min(axis=1) / e.max(axis=1)


@EX
@given(seed=seeds, n_obs=st.integers(0, 4), L=st.integers(1, 5),
       reach=st.sampled_from([np.inf, -0.5, 0.0, 0.5, 3.0, 20.0]))
def test_pairs(seed, n_obs, L, reach):
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(-0.6, 0.6, (L, 3)), rng.uniform(-0.6, 0.6, (L, 3))
    center, rotation, aligned, H, expo, quadric = _obstacles(rng, n_obs, L)
    center *= rng.uniform(1, 4)  # some far enough to be skipped
    ball, power = _balls(H, expo, quadric)
    bufs = (np.full((L, n_obs), np.nan), np.full((L, n_obs), np.nan),
            np.full((L, n_obs, 3), np.nan), np.full((L, n_obs, 3), np.nan))
    # exact on entry: True everywhere, or at random; where False, lambda* and the gradient are
    # 0 already (what the kernel leaves at a bounded pair, and does not write again)
    exact = np.ones((L, n_obs), np.bool_) if seed % 2 else rng.uniform(size=(L, n_obs)) < 0.5
    bufs[1][~exact], bufs[3][~exact] = 0.0, 0.0
    far = 1.0 / ball.max(axis=0, initial=0.0) ** 2
    S_min, skipped, S_low = segment._pairs(a, b, center, rotation, aligned, H, 1.0 / H**2, expo,
                                           quadric, 20, 5, reach, ball, far, power, *bufs,
                                           exact)
    assert not any(np.isnan(x).any() for x in bufs)  # every entry written (exact: below)
    got = (*bufs, S_min, exact, skipped, S_low)
    want = twins.pairs(a, b, center, rotation, H, expo, quadric, 20, 5, reach)
    close(got[5], want[5])
    assert got[6] == want[6]
    # S at the minimiser is flat in lambda: tight. lambda carries the Newton iteration's last
    # rounding, and grad S is steep in it for high exponents, so the point and the gradient
    # are held to the twin's formulas at the kernel's own lambda
    close(got[0], want[0], 1e-9)
    close(got[1], want[1], 1e-5)
    close(got[4], want[4], 1e-9)
    assert got[7] == (got[4].min() if n_obs else np.inf)
    for li in range(L):
        for o in range(n_obs):
            if not got[5][li, o]:
                continue  # bounded: S, lambda, point and gradient compared above
            t = got[1][li, o]
            p = a[li] + t * (b[li] - a[li])
            close(got[2][li, o], p, 1e-9)
            u = rotation[o].T @ (p - center[o])
            _, g = twins.value(u, H[li, o], np.ones(3) if quadric[o] else expo[o])
            close(got[3][li, o], rotation[o] @ g, 1e-7)


@EX
@given(seed=seeds, n_obs=st.integers(0, 4), P=st.integers(1, 4),
       reach=st.sampled_from([np.inf, -0.5, 0.0, 0.5, 3.0, 20.0]))
def test_points(seed, n_obs, P, reach):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-0.6, 0.6, (P, 3))
    center, rotation, aligned, H, expo, quadric = _obstacles(rng, n_obs, 1)
    center *= rng.uniform(1, 4)  # some far enough to be bounded
    ball, power = _balls(H, expo, quadric)
    got = segment._points(x, center, rotation, aligned, H[0], 1.0 / H[0] ** 2, expo, quadric,
                          reach, ball[0], power)
    want = twins.points(x, center, rotation, H[0], expo, reach)
    for g, w in zip(got, want, strict=True):
        close(g, w)


# -- state ------------------------------------------------------------------------------------
@EX
@given(seed=seeds, nv=st.integers(1, 8), P=st.integers(1, 9))
def test_points_and_jacobians(seed, nv, P):
    rng = np.random.default_rng(seed)
    nj = 4
    M = np.zeros((nj, 4, 4))
    M[:, :3, :3] = Rotation.random(nj, random_state=seed % 2**31).as_matrix()
    M[:, :3, 3], M[:, 3, 3] = rng.normal(size=(nj, 3)), 1.0
    pj = rng.integers(0, nj, P)
    local, J6 = rng.normal(size=(P, 3)), rng.normal(size=(6, nv))
    moves = rng.random((P, nv)) < 0.7
    got = state._points_and_jacobians(M, pj, local, J6, moves)
    want = twins.points_and_jacobians(M, pj, local, J6, moves)
    close(got[0], want[0])
    close(got[1], want[1])


@EX
@given(seed=seeds, L=st.integers(1, 5), n_obs=st.integers(0, 4))
def test_pair_rates(seed, L, n_obs):
    rng = np.random.default_rng(seed)
    point, grad = rng.normal(size=(L, n_obs, 3)), rng.normal(size=(L, n_obs, 3))
    center, lin, ang = (rng.normal(size=(n_obs, 3)) for _ in range(3))
    close(state._pair_rates(point, grad, center, lin, ang),
          twins.pair_rates(point, grad, center, lin, ang))


@EX
@given(seed=seeds, L=st.integers(0, 5), n_obs=st.integers(0, 4))
def test_remember(seed, L, n_obs):
    rng = np.random.default_rng(seed)
    S, exact = rng.normal(size=(L, n_obs)), rng.uniform(size=(L, n_obs)) < 0.5
    last = np.full((L, n_obs), np.nan)
    state._remember(S, exact, last)
    close(last, np.where(exact, S, np.inf))


@EX
@given(seed=seeds, nv=st.integers(0, 9), dt=st.sampled_from([1e-3, 2e-3, 0.01]))
def test_advance(seed, nv, dt):
    rng = np.random.default_rng(seed)
    out, prev = rng.normal(size=nv), rng.normal(size=nv)
    acc, kept = np.full(nv, np.nan), prev.copy()
    controller._advance(out, kept, acc, dt)
    assert np.array_equal(acc, (out - prev) / dt)  # numpy's two steps, to the bit
    assert np.array_equal(kept, out)


# -- tasks ------------------------------------------------------------------------------------
@EX
@given(seed=seeds, cap=st.sampled_from([np.inf, 0.5, 0.01]))
def test_feedback(seed, cap):
    rng = np.random.default_rng(seed)
    e, k0, k = rng.normal(0, 0.1, 3), rng.uniform(0, 60, 3), rng.uniform(0, 500, 3)
    close(tracking._feedback(e, k0, k, cap), twins.feedback(e, k0, k, cap))


@EX
@given(seed=seeds, n_obs=st.integers(0, 5), smooth=st.booleans(),
       beta=st.sampled_from([1.0, 2.0, 2.5]))
def test_field_and_adjustment(seed, n_obs, smooth, beta):
    rng = np.random.default_rng(seed)
    x, v = rng.normal(size=3), rng.normal(size=3) * (rng.random() > 0.1)
    S, grad, centers = rng.uniform(-0.2, 5.0, n_obs), rng.normal(size=(n_obs, 3)), \
        rng.normal(size=(n_obs, 3))
    linear, angular = rng.normal(size=(n_obs, 3)), rng.normal(size=(n_obs, 3))
    if n_obs and rng.random() < 0.3:  # an obstacle moving with the end effector: no field
        linear[0] = v - np.cross(angular[0], x - centers[0])
    got = repulsion._field(x, v, S, grad, centers, linear, angular, beta, 3.0, 0.05, smooth)
    want = twins.field(x, v, S, grad, centers, linear, angular, beta, 3.0, 0.05, smooth)
    close(got[0], want[0])
    close(got[1], want[1])
    for cap in (10.0, 0.01):
        for lin, ang in ((linear, angular), (np.zeros_like(linear), np.zeros_like(angular))):
            args = (x, v, S, grad, centers, lin, ang, beta, 3.0, 0.05, smooth, 0.05, cap)
            close(repulsion._adjustment(*args), twins.adjustment(*args))


# -- constraints ------------------------------------------------------------------------------
def _last(rng, L, n_obs, nv, kind):
    """(S_last, dq, elapsed, lb, ub, prev) of the curvature and braking terms: none, no box,
    or boxed (a box that allows faster steps than the last, one that does not, an unbounded
    one, and one that does not hold the previous command)."""
    none = np.zeros(0)
    if kind == "none":
        return np.zeros((0, 0)), none, 0.0, none, none, none
    S_last = rng.uniform(-0.5, 6.0, (L, n_obs))
    dq = rng.normal(0, 0.02, nv)
    prev = rng.normal(0, 0.5, nv)
    if kind == "unscaled":
        return S_last, dq, 0.01, none, none, prev
    top = {"fast": 3.0, "slow": 1e-3, "free": 1e20, "outside": 0.2}[kind]
    lb, ub = -top * rng.random(nv), top * rng.random(nv)
    if kind in ("fast", "slow"):  # a box about the previous command, as the limits make it
        lb, ub = prev + lb, prev + ub
    return S_last, dq, 0.01, lb, ub, prev


LAST = st.sampled_from(["none", "unscaled", "fast", "slow", "free", "outside"])


@EX
@given(seed=seeds, L=st.integers(1, 5), n_obs=st.integers(1, 4), max_pairs=st.integers(1, 8),
       nv=st.integers(1, 8), kind=LAST)
def test_barriers_and_rows(seed, L, n_obs, max_pairs, nv, kind):
    rng = np.random.default_rng(seed)
    S = rng.uniform(-0.5, 6.0, (L, n_obs))
    lam, grad = rng.random((L, n_obs)), rng.normal(size=(L, n_obs, 3))
    J_a, J_b = rng.normal(size=(L, 3, nv)), rng.normal(size=(L, 3, nv))
    J_a[0] = J_b[0] = 0.0  # a link no joint moves: no row, unless approached too fast
    rates = rng.normal(size=(L, n_obs))
    rates[0] = -rng.uniform(0.0, 200.0, n_obs) * (rng.random(n_obs) < 0.5)
    bound = rng.uniform(0.0, 0.5, (L, n_obs))
    S_last, dq, elapsed, lb, ub, prev = _last(rng, L, n_obs, nv, kind)
    step = (S, S_last, rates, dq, elapsed, lb, ub, 0.01)
    for li in range(L):
        for oi in range(n_obs):
            row, _ = twins.link_row(grad[li, oi], J_a, J_b, li, lam[li, oi])
            close(pd._missed(row, li, oi, *step), twins.missed(row, li, oi, *step))
    for m in range(L):
        row, h = J_a[m, 0], float(S[m, 0] - bound[m, 0])
        close(pd._braking(row, h, lb, ub, prev, 0.25, 50.0, 0.01),
              twins.braking(row, h, lb, ub, prev, 0.25, 50.0, 0.01))
    last = (S_last, dq, elapsed, lb, ub, prev, 0.25, 50.0, 0.01)
    got = pd._barriers(S, lam, grad, J_a, J_b, rates, 3.0, max_pairs, bound, *last)
    want = twins.barriers(S, lam, grad, J_a, J_b, rates, 3.0, max_pairs, bound, *last)
    for g, w in zip(got, want, strict=True):
        close(g, w)
    got = pd._rows(S, lam, grad, J_a, J_b, rates, 3.0, max_pairs, bound, *last)
    want = twins.rows(S, lam, grad, J_a, J_b, rates, 3.0, max_pairs, bound, *last)
    close(got[0], want[0])
    close(got[1], want[1])


@EX
@given(seed=seeds, nv=st.integers(1, 8))
def test_joint_boxes(seed, nv):
    rng = np.random.default_rng(seed)
    lb0, ub0 = -rng.uniform(0, 3, nv), rng.uniform(0, 3, nv)
    q, q_lo, q_hi = rng.normal(size=nv), -rng.uniform(0, 3, nv), rng.uniform(0, 3, nv)
    q_lo[0], q_hi[-1] = -np.inf, np.inf
    v, prev, a = rng.uniform(0.1, 3, nv), rng.normal(size=nv), rng.uniform(1, 50, nv)
    for kern, twin, args in [
        (jvl._velocity_box, twins.velocity_box, (v, 0.7)),
        (jpl._position_box, twins.position_box,
         (q, q_lo, q_hi, 0.01, 20.0, prev, a, False, 0.0, 0.5, 1e-3)),
        (jpl._position_box, twins.position_box,
         (q, q_lo, q_hi, 0.01, 20.0, prev, a, True, 0.002, 0.7, 1e-3)),
        (jal._acceleration_box, twins.acceleration_box, (prev, a, 1e-3)),
    ]:
        lb, ub = lb0.copy(), ub0.copy()
        kern(*args, lb, ub)
        wl, wu = twin(*args, lb0, ub0)
        close(lb, wl)
        close(ub, wu)


@EX
@given(seed=seeds, nv=st.integers(1, 8), nb=st.integers(0, 3), rated=st.booleans())
def test_jerk_box(seed, nv, nb, rated):
    rng = np.random.default_rng(seed)
    prev, acc = rng.normal(size=nv), rng.normal(scale=30, size=nv)
    j = rng.uniform(100, 6000, nv)
    ubs = prev + rng.uniform(-0.1, 0.5, (nb, nv))
    lbs = prev - rng.uniform(-0.1, 0.5, (nb, nv))
    free = rng.random((nb, nv)) < 0.3
    ubs[free], lbs[free] = 1e20, -1e20
    last = (lbs + rng.normal(scale=0.01, size=(nb, nv)), ubs + rng.normal(scale=0.01,
                                                                          size=(nb, nv)))
    if not rated:
        last = (np.zeros((0, nv)), np.zeros((0, nv)))
    lb0, ub0 = prev - rng.uniform(0, 1, nv), prev + rng.uniform(0, 1, nv)
    lb, ub = lb0.copy(), ub0.copy()
    jjl._jerk_box(prev, acc, j, 0.5, 1e-3, lbs, ubs, *last, lb, ub)
    want = twins.jerk_box(prev, acc, j, 0.5, 1e-3, lbs, ubs, *last, lb0, ub0)
    close(lb, want[0])
    close(ub, want[1])


@EX
@given(seed=seeds, nv=st.integers(1, 8))
def test_toward(seed, nv):
    rng = np.random.default_rng(seed)
    prev, acc, j = rng.normal(size=nv), rng.normal(scale=30, size=nv), rng.uniform(100, 6000, nv)
    target = prev + rng.normal(scale=0.05, size=nv)
    lb0 = prev + (acc - j * 1e-3) * 1e-3
    ub0 = prev + (acc + j * 1e-3) * 1e-3
    lb, ub = lb0.copy(), ub0.copy()
    jjl._toward(prev, acc, j, 1e-3, target, lb, ub)
    want = twins.toward(prev, acc, j, 1e-3, target, lb0, ub0)
    close(lb, want[0])
    close(ub, want[1])
    assert np.all(lb <= ub) and np.all(lb >= lb0) and np.all(ub <= ub0)


# -- qp ---------------------------------------------------------------------------------------
@EX
@given(seed=seeds, nv=st.integers(1, 8))
def test_within(seed, nv):
    rng = np.random.default_rng(seed)
    lb, ub = -rng.uniform(0, 2, nv), rng.uniform(0, 2, nv)
    c, w = rng.normal(scale=2, size=nv), rng.uniform(0, 0.5, nv)
    got = qp._within(lb, ub, c - w, c + w)
    want = twins.within(lb, ub, c - w, c + w)
    close(got[0], want[0])
    close(got[1], want[1])
    assert np.all(got[0] <= got[1]) and np.all(got[0] >= lb) and np.all(got[1] <= ub)


@EX
@given(seed=seeds, nb=st.integers(0, 4), nv=st.integers(1, 8))
def test_combine_boxes_and_binding(seed, nb, nv):
    rng = np.random.default_rng(seed)
    lbs, ubs = -rng.uniform(0, 2, (nb, nv)), rng.uniform(-0.5, 2, (nb, nv))
    got = qp._combine_boxes(lbs, ubs)
    want = twins.combine_boxes(lbs, ubs)
    close(got[0], want[0])
    close(got[1], want[1])
    lb, ub = got
    m = int(rng.integers(0, 5))
    G, x = rng.normal(size=(m, nv)), np.clip(rng.normal(size=nv), lb, ub)
    h = G @ x + rng.choice([0.0, 1.0], m)  # some rows exactly binding
    row_end = np.sort(rng.integers(0, m + 1, int(rng.integers(0, 3))))
    if len(row_end):
        row_end[-1] = m
    got = qp._binding(x, G, h, row_end.astype(np.int64), lbs, ubs, lb, ub, 1e-6)
    assert np.array_equal(got, twins.binding(x, G, h, row_end, lbs, ubs, lb, ub, 1e-6))


@EX
@given(seed=seeds, k=st.integers(0, 9), n=st.integers(1, 8), bad=st.booleans())
def test_normal_equations_finite_rows_inside(seed, k, n, bad):
    rng = np.random.default_rng(seed)
    A, b = rng.normal(size=(k, n)), rng.normal(size=k)
    if bad and k:
        A[rng.integers(k), rng.integers(n)] = rng.choice([np.nan, np.inf])
    got, want = cascade.normal_equations(A, b, 1e-10), twins.normal_equations(A, b, 1e-10)
    if not bad:
        close(got[0], want[0])
        close(got[1], want[1])
    assert got[2] == want[2]
    lb, ub = -rng.uniform(0, 1, n), rng.uniform(0, 1, n)
    assert qp._finite_rows(A, b, lb, ub) == twins.finite_rows(A, b, lb, ub)
    x, G = rng.uniform(-1, 1, n), rng.normal(size=(3, n))
    h = G @ x + rng.normal(0, 0.1, 3)
    for tol in (0.0, 0.2):
        assert cascade.inside(x, G, h, lb, ub, tol) == twins.inside(x, G, h, lb, ub, tol)
    # a row no command in the box can meet: h below the row's least value over the box
    h2 = h.copy()
    h2[rng.integers(3)] = -np.abs(G).sum(axis=1).max() - rng.uniform(0.0, 1.0) * (
        rng.random() < 0.5)
    for hh, big in ((h, False), (h2, False), (h2, True)):
        lo, hi = (np.full(n, -1e20), np.full(n, 1e20)) if big else (lb, ub)
        assert qp._unreachable(G, hh, lo, hi, 1e-6) == twins.unreachable(G, hh, lo, hi, 1e-6)


@EX
@given(seed=seeds, n=st.integers(2, 8), k_up=st.integers(1, 8), k=st.integers(1, 8))
def test_lower_level_and_rows(seed, n, k_up, k):
    rng = np.random.default_rng(seed)
    A_up, A, b = rng.normal(size=(k_up, n)), rng.normal(size=(k, n)), rng.normal(size=k)
    qdot, G, h = rng.normal(size=n), rng.normal(size=(3, n)), rng.uniform(0, 2, 3)
    lb, ub = -rng.uniform(1, 3, n), rng.uniform(1, 3, n)
    got = cascade.lower_level(A_up, A, b, qdot, G, h, lb, ub, 1e-10, 1e-9, 1e-7)
    want = twins.lower_level(A_up, A, b, qdot, G, h, lb, ub, 1e-10, 1e-9, 1e-7)
    assert got[0].shape == want[0].shape
    if got[0].shape[1]:
        # the basis is unique up to a rotation: compare what does not depend on it
        close(got[0] @ got[0].T, want[0] @ want[0].T, 1e-7)
        if np.linalg.cond(want[1]) < 1e6:  # where the level's minimiser is well defined
            close(got[3], want[3], 1e-6)
            assert got[4] == want[4]
        C, u = cascade.lower_rows(G, h, got[0], qdot, lb, ub, 1e-7)
        C2, u2 = twins.lower_rows(G, h, got[0], qdot, lb, ub, 1e-7)
        close(C, C2)
        close(u, u2)


@EX
@given(seed=seeds, m=st.integers(0, 9), k=st.integers(0, 8), n=st.integers(0, 8))
def test_dense_products_and_the_spd_solve(seed, m, k, n):
    rng = np.random.default_rng(seed)
    A, B = rng.normal(size=(m, k)), rng.normal(size=(k, n))
    x, y = rng.normal(size=k), rng.normal(size=m)
    close(dense.matmul(A, B), twins.matmul(A, B))
    close(dense.gram(A), twins.gram(A))
    close(dense.matvec(A, x), twins.matvec(A, x))
    close(dense.tmatvec(A, y), twins.tmatvec(A, y))
    # a level's H: A^T A + eps I, conditioned from well to badly
    M = rng.normal(size=(max(m, 1), k)) * np.logspace(0, -rng.uniform(0, 4), k)
    H = M.T @ M + 1e-10 * np.eye(k)
    r = rng.normal(size=k)
    got, want = dense.spd_solve(H, r), twins.spd_solve(H, r)
    if k and np.linalg.cond(H) < 1e6:
        close(got, want, 1e-9 * np.linalg.cond(H) * max(1.0, float(np.abs(want).max())))
    # not positive definite: NaN, never a wrong number
    if k:
        bad = H.copy()
        bad[k - 1, k - 1] = -1.0
        assert np.all(np.isnan(dense.spd_solve(bad, r)))


@settings(max_examples=200, deadline=None)
@given(seed=seeds, m=st.integers(0, 8), n=st.integers(1, 9), spread=st.floats(0, 12),
       repeat=st.booleans())
def test_the_jacobi_svd_null_space_and_pseudo_inverse(seed, m, n, spread, repeat):
    """dense.svd, .complement and .pinv against LAPACK's (numpy's) SVD: rows scaled from 1 to
    10^-spread (the conditioning a level's rows reach near a singularity), one row repeated
    (a rank-deficient stack)."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(m, n)) * np.logspace(0, -spread, n)
    if repeat and m > 1:
        A[-1] = 2.0 * A[0]
    s, U, V = dense.svd(A)
    want = twins.singular_values(A)
    k = min(m, n)
    top = float(want[0]) if k else 1.0
    close(s[:k], want, 1e-13 * max(top, 1.0))
    assert np.all(s[k:] == 0.0) or np.allclose(s[k:], 0.0, atol=1e-13 * max(top, 1.0))
    close(U @ np.diag(s) @ V.T, A, 1e-12 * max(top, 1.0))  # it is a decomposition of A
    close(U.T @ U, np.eye(m), 1e-12)
    for damping in (0.0, 0.05):
        got = dense.pinv(A, 1e-10, damping)
        ref = twins.pinv(A, 1e-10, damping)
        close(got, ref, 1e-9 * max(1.0, float(np.abs(ref).max()) if ref.size else 1.0))
    # the null space: as many columns as numpy's rank leaves, orthonormal, orthogonal to A's
    # rows (at the ranks where the cut is not a coin toss: no s within 10x of it)
    cut = 1e-9 * max(top, 1.0)
    if not np.any((want > cut / 10) & (want < cut * 10)):
        r = int(np.sum(want > cut))
        Z = dense.complement(V, int(np.sum(s > cut)))
        assert Z.shape == (n, n - r)
        close(Z.T @ Z, np.eye(n - r), 1e-12)
        close(Z @ Z.T, twins.null_projector(A, r), 1e-9)


# -- projection -------------------------------------------------------------------------------
@EX
@given(seed=seeds, k=st.integers(1, 6), n=st.integers(1, 8), damping=st.sampled_from([0.0, 0.05]),
       feedforward=st.booleans())
def test_project(seed, k, n, damping, feedforward):
    rng = np.random.default_rng(seed)
    A, b, b_ff = rng.normal(size=(k, n)), rng.normal(size=k), rng.normal(size=k)
    Q = np.linalg.qr(rng.normal(size=(n, n)))[0][:, : max(1, n - 1)]
    P = Q @ Q.T  # a projector, as the levels above leave it
    qdot, qdot_ff = rng.normal(size=n), rng.normal(size=n)
    got = projection._project(A, b, b_ff, P, qdot, qdot_ff, damping, 1e-10, feedforward)
    want = twins.project(A, b, b_ff, P, qdot, qdot_ff, damping, 1e-10, feedforward)
    for g, w in zip(got, want, strict=True):
        close(g, w, 1e-6)


# -- guard ------------------------------------------------------------------------------------
@EX
@given(seed=seeds, nv=st.integers(1, 8), has_a=st.booleans(), tol=st.sampled_from([0.0, 2e-3]))
def test_guard_bounds_and_apply(seed, nv, has_a, tol):
    rng = np.random.default_rng(seed)
    q_lo, q_hi = -rng.uniform(0.5, 3, nv), rng.uniform(0.5, 3, nv)
    q = rng.uniform(q_lo - 0.1, q_hi + 0.1)
    # some joints within a few mrad of a limit, where the tolerance matters
    near = rng.random(nv) < 0.5
    q[near] = np.where(rng.random(near.sum()) < 0.5, q_hi[near], q_lo[near]) + rng.uniform(
        -0.004, 0.004, near.sum())
    prev, v, a = rng.normal(size=nv), rng.uniform(0.5, 3, nv), rng.uniform(5, 100, nv)
    dt = float(rng.choice([1e-3, 1e-2]))
    lo, hi = np.empty(nv), np.empty(nv)
    guard._bounds(q, prev, q_hi, q_lo, v, a, has_a, dt, tol, lo, hi)
    want = twins.bounds(q, prev, q_hi, q_lo, v, a, has_a, dt, tol)
    close(lo, want[0])
    close(hi, want[1])
    cmd = rng.normal(0, 3, nv)
    if rng.random() < 0.3:
        cmd[0] = rng.choice([np.nan, np.inf])
    out = np.empty(nv)
    corr = guard._apply(q, prev, cmd, q_hi, q_lo, v, a, has_a, dt, tol, out)
    w_out, w_corr = twins.apply(q, prev, cmd, q_hi, q_lo, v, a, has_a, dt, tol)
    close(out, w_out)
    close(corr, w_corr)


@EX
@given(seed=seeds, constant=st.booleans())
def test_circle(seed, constant):
    from taskqp import reference

    rng = np.random.default_rng(seed)
    t, c = float(rng.uniform(-1, 5)), rng.normal(size=3)
    args = (t, c, float(rng.uniform(0.01, 1)), float(rng.uniform(0.5, 4)),
            float(rng.uniform(0, 6)), constant)
    for g, w in zip(reference._circle(*args), twins.circle(*args), strict=True):
        close(g, w)


# -- geometry/convex.py ------------------------------------------------------------------------
def _hyperquadric(rng):
    """Semi-axes and doubled exponents across the range taskqp accepts (log-uniform)."""
    h = rng.uniform(0.02, 0.4, 3)
    e = 10.0 ** rng.uniform(0.0, 2.0, 3)
    if rng.random() < 0.3:
        e[:] = e[0]
    return h, 2.0 * e


@EX
@given(seed=seeds)
def test_convex_scalar_solves(seed):
    from taskqp.geometry import convex

    rng = np.random.default_rng(seed)
    h, k, q = (float(x) for x in (rng.uniform(0.01, 1), 10.0 ** rng.uniform(-6, 3),
                                  rng.uniform(1, 400)))
    p = float(rng.uniform(0, 2) * (h + k))
    close(convex._coordinate(p, h, k, q), twins.convex_coordinate(p, h, k, q), 1e-12)
    _, e2 = _hyperquadric(rng)
    w = rng.uniform(0, 1, 3) ** rng.uniform(1, 20) * rng.uniform(0.1, 3)
    close(convex._surface_scale(w, e2), twins.convex_surface_scale(w, e2), 1e-12)
    x = rng.normal(0, 0.3, 3)
    close(convex._level(x, h * np.ones(3), e2), twins.convex_level(x, h * np.ones(3), e2))


@settings(max_examples=25, deadline=None)
@given(seed=seeds)
def test_convex_projection_and_segments(seed):
    from taskqp.geometry import convex

    rng = np.random.default_rng(seed)
    h, e2 = _hyperquadric(rng)
    p = rng.normal(0, 0.4, 3)
    if convex._level(p, h, e2) > 0:
        got = np.empty(3)
        convex._project(p, h, e2, got, np.nan)
        close(got, twins.convex_project(p, h, e2), 1e-7)
    a = rng.normal(0, 0.3, (6, 3))
    b = a + rng.normal(0, 0.2, (6, 3))
    a[0] = rng.normal(0, 0.2 * h.min(), 3)  # one inside
    b[1] = a[1]  # one of zero length
    radii, center = rng.uniform(0, 0.05, 6), rng.normal(size=3)
    rot = np.ascontiguousarray(Rotation.random(random_state=rng.integers(2**31)).as_matrix())
    a, b = center + a @ rot.T, center + b @ rot.T
    val, gap = np.empty(6), np.empty(6)
    convex._capsule_clearances(a, b, radii, center, rot, h, e2, 1e-9, 64, val, gap)
    want = twins.convex_capsule_clearances(a, b, radii, center, rot, h, e2)
    # where the axis meets the set both say so (<= -r); the depth they then report is the
    # radial depth of the point of least F, which is not unique where F is flat inside
    inside = want < -radii
    assert np.all(val[inside] <= -radii[inside])
    close(val[~inside], want[~inside], 1e-6)
    assert np.all(gap <= 1e-9)


@EX
@given(seed=seeds, L=st.integers(1, 5), n_obs=st.integers(1, 4), max_pairs=st.integers(1, 8),
       nv=st.integers(1, 8), n=st.integers(2, 6), moving=st.booleans(), kind=LAST)
def test_points_along_links_and_their_barriers(seed, L, n_obs, max_pairs, nv, n, moving, kind):
    rng = np.random.default_rng(seed)
    center, rotation, aligned, H, expo, quadric = _obstacles(rng, n_obs, L)
    a = rng.normal(0, 0.3, (L, 3))
    b = a + rng.normal(0, 0.2, (L, 3))
    S0 = rng.uniform(-0.5, 6.0, (L, n_obs))
    close(pd._nearest(S0, 3.0, max_pairs), twins.nearest(S0, 3.0, max_pairs))
    g3, Ja, Jb = rng.normal(size=3), rng.normal(size=(L, 3, nv)), rng.normal(size=(L, 3, nv))
    row = np.empty(nv)
    n2 = pd._link_row(g3, Ja, Jb, L - 1, 0.3, row)
    want_row, want_n2 = twins.link_row(g3, Ja, Jb, L - 1, 0.3)
    close(row, want_row)
    close(n2, want_n2)
    cand = pd._nearest(S0, 3.0, max_pairs)
    lams = np.linspace(0, 1, n)
    got = segment._along(a, b, center, rotation, aligned, H, 1.0 / H**2, expo, quadric, cand,
                         lams)
    want = twins.along(a, b, center, rotation, H, expo, quadric, cand, lams)
    for g, w in zip(got, want, strict=True):
        close(g, w)
    S, point, grad = got
    lam_star = rng.choice([0.0, 0.5, 1.0, 0.3], (L, n_obs))
    J_a, J_b = rng.normal(size=(L, 3, nv)), rng.normal(size=(L, 3, nv))
    J_a[0] = J_b[0] = 0.0
    linear, angular = rng.normal(size=(n_obs, 3)), rng.normal(size=(n_obs, 3))
    bound = rng.uniform(0, 0.5, (L, n_obs))
    S_pair, grad_pair, rates = S0, rng.normal(size=(L, n_obs, 3)), rng.normal(size=(L, n_obs))
    args = (cand, lam_star, lams, S * 0.3, point, grad, J_a, J_b, center, linear, angular,
            moving, 1.0, bound, S_pair, grad_pair, rates, *_last(rng, L, n_obs, nv, kind), 0.5,
            50.0, 0.01)
    for g, w in zip(pd._sample_barriers(*args), twins.sample_barriers(*args), strict=True):
        close(g, w)
    # the rows near an obstacle in one kernel: the pairs' rows, then the points' rows of the
    # nearest pairs under the zone, searched along the links
    last = (*_last(rng, L, n_obs, nv, kind), 0.25, 50.0, 0.01)
    S_pair = S0 * 0.5
    got = pd._rows_near(S_pair, lam_star, grad_pair, J_a, J_b, rates, 3.0, max_pairs, bound,
                        *last, 2.0, a, b, center, rotation, aligned, H, 1.0 / H**2, expo,
                        quadric, linear, angular, lams, moving)
    G1, u1 = twins.rows(S_pair, lam_star, grad_pair, J_a, J_b, rates, 3.0, max_pairs, bound,
                        *last)
    near = twins.nearest(S_pair, 2.0, max_pairs)
    S2, p2, g2 = twins.along(a, b, center, rotation, H, expo, quadric, near, lams)
    h2, J2, t2 = twins.sample_barriers(near, lam_star, lams, S2, p2, g2, J_a, J_b, center,
                                       linear, angular, moving, 2.0, bound, S_pair, grad_pair,
                                       rates, *last)
    close(got[0], np.vstack([G1, -J2]))
    close(got[1], np.concatenate([u1, 50.0 * h2 + t2]))  # 50: the rate in ``last``
    got = pd._barriers_near(S_pair, lam_star, grad_pair, J_a, J_b, rates, 3.0, max_pairs,
                            bound, *last, 2.0, a, b, center, rotation, aligned, H, 1.0 / H**2,
                            expo, quadric, linear, angular, lams, moving)
    h1, J1, t1 = twins.barriers(S_pair, lam_star, grad_pair, J_a, J_b, rates, 3.0, max_pairs,
                                bound, *last)
    for g, w in zip(got, (np.concatenate([h1, h2]), np.vstack([J1, J2]),
                          np.concatenate([t1, t2])), strict=True):
        close(g, w)


@EX
@given(seed=seeds, L=st.integers(2, 9), nv=st.integers(1, 8), max_pairs=st.integers(1, 6),
       kind=st.sampled_from(["none", "fast", "slow", "free", "outside"]))
def test_capsule_pairs_and_self_collision_rows(seed, L, nv, max_pairs, kind):
    rng = np.random.default_rng(seed)
    a = rng.normal(0, 0.3, (L, 3))
    b = a + rng.normal(0, 0.2, (L, 3))
    b[0] = a[0]  # a sphere
    if L > 3:  # parallel and crossing axes
        b[1] = a[1] + 0.5 * (b[2] - a[2])
        a[3] = 0.5 * (a[2] + b[2]) - 0.3 * (b[3] - a[3])
    first, second = np.triu_indices(L, 1)
    first, second = first.astype(np.int64), second.astype(np.int64)
    radius = rng.uniform(0.01, 0.1, L)
    P = first.shape[0]
    bufs = (np.full(P, np.nan), np.full(P, np.nan), np.full(P, np.nan),
            np.full((P, 3), np.nan), np.full((P, 3), np.nan), np.full((P, 3), np.nan))
    got = (*bufs, capsule_pairs._pairs(a, b, first, second, radius, *bufs))
    want = twins.capsule_pairs(a, b, first, second, radius)
    assert not any(np.isnan(x).any() for x in bufs)  # every entry written
    close(got[0], want[0], 1e-7)  # the clearance (the minimiser may differ where not unique)
    close(np.linalg.norm(got[3] - got[4], axis=1), np.linalg.norm(want[3] - want[4], axis=1),
          1e-7)
    assert np.all((got[1] >= 0) & (got[1] <= 1) & (got[2] >= 0) & (got[2] <= 1))
    c, s, t, _, _, n, low = got
    assert low == (c.min() if c.shape[0] else np.inf)
    J_a, J_b = rng.normal(size=(L, 3, nv)), rng.normal(size=(L, 3, nv))
    J_a[0] = J_b[0] = J_a[1] = J_b[1] = 0.0  # capsules no joint moves: pair 0-1 is dropped
    close(sc._active(c, 0.2, max_pairs), twins.self_active(c, 0.2, max_pairs))
    _, _, _, lb, ub, prev = _last(rng, L, 1, nv, kind)
    args = (c, s, t, n, first, second, J_a, J_b, 0.2, max_pairs, 0.01, lb, ub, prev, 0.4,
            50.0, 0.01)
    for g, w in zip(sc._barriers(*args), twins.self_barriers(*args), strict=True):
        close(g, w)
    for g, w in zip(sc._rows(*args), twins.self_rows(*args), strict=True):
        close(g, w)
    h, J, h_t = twins.self_barriers(*args)
    for g, w in zip(pd.as_rows(h.copy(), J.copy(), h_t, 50.0), (-J, 50.0 * h + h_t),
                    strict=True):
        close(g, w)



@given(a=st.floats(0.1, 1e3), room=st.floats(-1.0, 5.0), dt=st.sampled_from([1e-3, 1e-2]))
def test_brake_speed(a, room, dt):
    close(guard.brake_speed(a, room, dt), twins.brake_speed(a, room, dt))
    # the defining property: from that speed, stepping then braking at a stops within room
    v = guard.brake_speed(a, room, dt)
    assert v * dt + v * v / (2 * a) <= max(room, 0.0) + 1e-12


TESTED = {
    "segment._value", "segment._slope", "segment._minimiser", "segment._local",
    "segment._world", "segment._ball_bound", "segment._ball_bound_sq", "segment._pairs",
    "segment._points",
    "state._points_and_jacobians",
    "tracking._feedback", "repulsion._field", "repulsion._adjustment", "pseudo_distance._barriers",
    "pseudo_distance._rows", "joint_velocity_limit._velocity_box",
    "joint_position_limit._position_box", "joint_acceleration_limit._acceleration_box",
    "joint_jerk_limit._jerk_box", "joint_jerk_limit._toward", "qp._within",
    "qp._combine_boxes", "qp._binding", "cascade.normal_equations", "qp._finite_rows",
    "cascade.inside", "qp._unreachable", "cascade.lower_level", "cascade.lower_rows",
    "projection._project", "guard._bounds", "guard._apply",
    "guard.brake_speed",
    "reference._circle", "state._pair_rates", "state._remember", "convex._coordinate",
    "convex._surface_scale",
    "convex._project", "convex._level", "convex._segment_distance",
    "convex._capsule_clearances", "segment._along", "pseudo_distance._nearest",
    "pseudo_distance._sample_barriers", "pseudo_distance._link_row", "pseudo_distance._missed",
    "pseudo_distance._braking", "pseudo_distance._rows_near",
    "pseudo_distance._barriers_near", "dense.matmul", "dense.gram",
    "dense.matvec", "dense.tmatvec",
    "dense.spd_solve", "dense.svd", "dense.complement", "dense.pinv",
    "capsule_pairs._clamp01", "capsule_pairs._pairs", "self_collision._active",
    "self_collision._barriers", "self_collision._rows", "pseudo_distance.as_rows",
    "chain.points_and_jacobians",  # its twin is Pinocchio: tests/test_chain.py
    "daqp_c.quadprog",  # its twin is DAQP's Python binding: tests/test_daqp_c.py
    # the cascade and its parts: the QP controller's Python path, tests/controllers/test_cascade.py
    "cascade.cascade", "cascade._first", "cascade._below", "cascade._finite",
    # Tracking's rows in one kernel: the base's methods, tests/tasks/test_tracking.py
    "tracking._rows", "tracking._rows_field",
    "posture._pull",  # Posture's rows: the base's methods, tests/tasks/test_posture.py
    "link_avoidance._rows",  # LinkAvoidance's: the base's, tests/tasks/test_link_avoidance.py
    "plan._cycle",  # the QP's compiled plan: its Python path, tests/controllers/test_plan.py
    "controller._advance",
}


def test_every_kernel_has_a_twin():
    import importlib
    import pkgutil

    from numba.core.registry import CPUDispatcher

    import taskqp

    found = set()
    for info in pkgutil.walk_packages(taskqp.__path__, "taskqp."):
        if info.name.startswith("taskqp.app"):
            continue
        mod = importlib.import_module(info.name)
        for k, v in vars(mod).items():
            if isinstance(v, CPUDispatcher) and v.py_func.__module__ == info.name:
                found.add(f"{info.name.rsplit('.', 1)[-1]}.{k}")
    assert found == TESTED, (found - TESTED, TESTED - found)
