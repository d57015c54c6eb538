"""Euclidean clearance against independent truths: closed forms, coal, tangent planes."""

from __future__ import annotations

import coal
import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from taskqp.geometry import Hyperquadric, capsule_clearance, clearance
from taskqp.geometry.convex import TOLERANCE

seeds = st.integers(0, 2**32 - 1)


def _rotation_from_z(z):
    x = np.cross([1.0, 0, 0] if abs(z[0]) < 0.9 else [0, 1.0, 0], z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _on_shapes(res, a, b, r, o):
    """Whether coal's two witness points lie on the capsule and on the ellipsoid (1e-6 m)."""
    p1, p2 = np.asarray(res.getNearestPoint1()), np.asarray(res.getNearestPoint2())
    u = b - a
    t = np.clip((p1 - a) @ u / (u @ u), 0.0, 1.0)
    on_capsule = abs(np.linalg.norm(p1 - (a + t * u)) - r) < 1e-6
    x = o.rotation.T @ (p2 - o.center) / o.semi_axes
    return bool(on_capsule and abs(np.linalg.norm(x) - 1.0) * o.semi_axes.min() < 1e-6)


def coal_ellipsoid(a, b, r, o):
    """coal's GJK distance between capsules and an ellipsoid, at its tightest tolerance where
    its witness points lie on the two shapes, else at its default one. At 1e-12, GJK sometimes
    ends on points off the shapes: seed 81999 (kept as an example of the test below) gave
    21.3 mm where a brute-force minimisation, the default tolerance and taskqp all give
    195.67 mm. A distance whose points lie on both shapes is an upper bound on the true one."""
    shape, tf_o = coal.Ellipsoid(*o.semi_axes), coal.Transform3s(o.rotation, o.center)
    out = np.empty(len(a))
    for i in range(len(a)):
        u = b[i] - a[i]
        length = float(np.linalg.norm(u))
        tf = coal.Transform3s(_rotation_from_z(u / length), 0.5 * (a[i] + b[i]))
        cap = coal.Capsule(float(r[i]), length)
        for tol, iterations in ((1e-12, 1000), (1e-6, 128)):
            req, res = coal.DistanceRequest(), coal.DistanceResult()
            req.gjk_tolerance, req.gjk_max_iterations = tol, iterations
            out[i] = coal.distance(cap, tf, shape, tf_o, req, res)
            if out[i] <= 0.0 or _on_shapes(res, a[i], b[i], r[i], o):
                break
    return out


def test_sphere_clearance_is_exact():
    o = Hyperquadric.sphere("s", (0.1, 0.3, 0.6), 0.03)
    a = np.array([[[0.0, 0.0, 0.6]]])
    b = np.array([[[0.3, 0.0, 0.6]]])
    c = clearance(a, b, np.array([0.03]), [o])
    assert np.isclose(c[0, 0, 0], 0.3 - 0.03 - 0.03)


@settings(max_examples=20, deadline=None)
@given(seed=seeds)
@example(seed=81999)
def test_ellipsoids_agree_with_coal(seed):
    """Within coal's own accuracy: its GJK is off by up to 3e-7 m even at a tolerance of 1e-12
    (checked against a brute-force minimisation when this test was written)."""
    rng = np.random.default_rng(seed)
    o = Hyperquadric.ellipsoid("e", rng.normal(0, 0.2, 3), rng.uniform(0.02, 0.3, 3),
                               Rotation.random(random_state=rng.integers(2**31)).as_matrix())
    a = rng.uniform(-0.6, 0.6, (30, 3))
    b = a + rng.normal(0, 0.2, (30, 3))
    r = rng.uniform(0.005, 0.05, 30)
    val, gap = capsule_clearance(a, b, r, o)
    ref = coal_ellipsoid(a, b, r, o)
    assert np.all(gap <= TOLERANCE)
    outside = ref > -r + 1e-6  # coal reports 0 distance when the axis meets the ellipsoid
    assert np.all(np.abs(val[outside] - ref[outside]) <= 2e-6)
    assert np.all(val[~outside] <= -r[~outside] + 2e-6)


def _surface_point(rng, h, e, kind):
    """A point on the surface (local frame), on a face, an edge or a corner of a box-like
    shape (or anywhere), and its unit normal."""
    if kind == "corner":
        d = np.sign(rng.normal(size=3)) * h * (1 + rng.normal(0, 0.05, 3))
    elif kind == "edge":
        d = np.sign(rng.normal(size=3)) * h * (1 + rng.normal(0, 0.05, 3))
        d[rng.integers(3)] *= rng.uniform(0, 0.7)
    elif kind == "face":
        d = rng.uniform(-0.7, 0.7, 3) * h
        i = rng.integers(3)
        d[i] = np.sign(rng.normal()) * h[i]
    else:
        d = rng.normal(size=3) * h
    from scipy.special import logsumexp

    lw = 2 * e * np.log(np.maximum(np.abs(d / h), 1e-300))  # log |d/h|^(2e), no overflow
    # scale onto F = 1 by bisection on log t (a plain solve, independent of the kernels)
    lo, hi = -50.0, 50.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if logsumexp(2 * e * mid + lw) < 0 else (lo, mid)
    x = d * np.exp(0.5 * (lo + hi))
    ln = np.log(2 * e) + (2 * e - 1) * np.log(np.maximum(np.abs(x / h), 1e-300)) - np.log(h)
    n = np.exp(ln - ln.max()) * np.sign(x)
    return x, n / np.linalg.norm(n)


@settings(max_examples=150, deadline=None)
@given(seed=seeds, kind=st.sampled_from(["face", "edge", "corner", "any"]),
       decade=st.integers(0, 3), offset=st.floats(-0.05, 0.2))
def test_capsules_on_tangent_planes(seed, kind, decade, offset):
    """A segment in the plane tangent to the surface at x0, moved by ``offset`` along the normal
    and passing over x0 + offset n: the set lies behind the plane, so its distance is exactly
    the offset when it is >= 0; below, the axis is inside and the value must say so."""
    rng = np.random.default_rng(seed)
    h = rng.uniform(0.03, 0.3, 3)
    e = 10.0 ** rng.uniform(decade, decade + 1, 3) if rng.random() < 0.5 else \
        np.full(3, 10.0 ** rng.uniform(decade, decade + 1))
    e = np.maximum(e, 1.0)
    x0, n = _surface_point(rng, h, e, kind)
    t = np.cross(n, rng.normal(size=3))
    t /= np.linalg.norm(t)
    p = x0 + offset * n
    a, b = p - rng.uniform(0, 0.3) * t, p + rng.uniform(0, 0.3) * t
    R = Rotation.random(random_state=rng.integers(2**31)).as_matrix()
    c = rng.normal(0, 0.5, 3)
    o = Hyperquadric("hq", c, h, e, R)
    r = float(rng.uniform(0.0, 0.05))
    val, gap = capsule_clearance((c + R @ a)[None], (c + R @ b)[None], np.array([r]), o)
    if offset >= -1e-9:  # (to rounding: on the plane)
        truth = max(offset, 0.0) - r
        assert abs(val[0] - truth) <= 1e-6, (val[0], truth)  # the issue asks for 0.1 mm
        assert val[0] <= truth + 1e-9  # conservative
        # within TOLERANCE; but the tangent-plane bound runs ~5e-8 m under the truth on steep
        # shapes (seed 1, 'any', decade 1), so a clearance just above TOLERANCE can keep its
        # lower bound at contact: then the value says touching and the gap is the clearance
        assert gap[0] <= TOLERANCE or (val[0] == -r and gap[0] <= 2 * TOLERANCE), (val, gap)
    else:
        assert val[0] <= -r


def test_batch_minimum_equals_pairwise_and_deep_inside():
    """clearance() skips far pairs with a bounding-sphere bound: its minimum and every sign
    are those of the certified value computed for every pair."""
    rng = np.random.default_rng(7)
    R = Rotation.random(random_state=3).as_matrix()
    o = Hyperquadric("hq", np.array([0.1, 0.0, 0.2]), np.array([0.12, 0.05, 0.08]),
                     np.array([2.0, 6.0, 30.0]), R)
    T, L = 200, 3
    a = o.center + rng.uniform(-0.35, 0.35, (T, L, 3))
    b = a + rng.normal(0.0, 0.05, (T, L, 3))
    a[0, 0], b[0, 0] = o.center - 0.005, o.center + 0.005  # deep inside
    r = np.array([0.01, 0.02, 0.03])
    c = clearance(a, b, r, [o])[:, :, 0]
    pair = capsule_clearance(a.reshape(-1, 3), b.reshape(-1, 3), np.tile(r, T), o)[0]
    pair = pair.reshape(T, L)
    assert c.min() == pair.min()
    assert np.all(np.sign(c) == np.sign(pair))
    assert np.all(c <= pair + 1e-15)  # where skipped, a lower bound
    assert c[0, 0] < -r[0]


def test_flat_face_is_exact_where_sampling_was_not():
    """The face x = 0.1 of an exponent-3 box seen by a capsule 0.2 m off it: 0.19 m clearance
    (the surface sampling that preceded this was off by up to its 90 mm pitch)."""
    o = Hyperquadric("box", np.zeros(3), np.array([0.1, 0.2, 0.1]), np.array([3.0, 3.0, 3.0]))
    c = clearance(np.array([[[0.3, -0.05, 0.0]]]), np.array([[[0.3, 0.05, 0.0]]]),
                  np.array([0.01]), [o])[0, 0, 0]
    assert abs(c - 0.19) <= 1e-7
