"""Euclidean clearance, three ways, against brute force."""

from __future__ import annotations

import numpy as np

from taskqp.geometry import Hyperquadric, clearance, surface_pitch


def brute_clearance(a, b, r, surface_pts):
    lam = np.linspace(0, 1, 401)
    seg = a[None] + lam[:, None] * (b - a)[None]
    d = np.linalg.norm(seg[:, None, :] - surface_pts[None], axis=2)
    return d.min() - r


def ellipsoid_surface(o, n=400):
    eta, om = np.meshgrid(np.linspace(-np.pi / 2, np.pi / 2, n), np.linspace(-np.pi, np.pi, 2 * n))
    h = o.semi_axes
    p = np.column_stack([(h[0] * np.cos(eta) * np.cos(om)).ravel(),
                         (h[1] * np.cos(eta) * np.sin(om)).ravel(), (h[2] * np.sin(eta)).ravel()])
    return p @ o.rotation.T + o.center


def test_sphere_clearance_is_exact():
    o = Hyperquadric.sphere("s", (0.1, 0.3, 0.6), 0.03)
    a = np.array([[[0.0, 0.0, 0.6]]])
    b = np.array([[[0.3, 0.0, 0.6]]])
    c = clearance(a, b, np.array([0.03]), [o])
    assert np.isclose(c[0, 0, 0], 0.3 - 0.03 - 0.03)


def test_ellipsoid_clearance_by_coal_matches_sampling():
    rng = np.random.default_rng(4)
    R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    R *= np.sign(np.linalg.det(R))
    o = Hyperquadric.ellipsoid("e", (0.1, 0.2, 0.3), (0.1, 0.05, 0.2), R)
    surf = ellipsoid_surface(o)
    for _ in range(5):
        a, b = rng.uniform(-0.5, 0.8, 3), rng.uniform(-0.5, 0.8, 3)
        c = clearance(a[None, None], b[None, None], np.array([0.02]), [o])[0, 0, 0]
        bf = brute_clearance(a, b, 0.02, surf)
        assert c <= bf + 1e-6 and c > bf - 2e-3


def test_hyperquadric_clearance_within_sampling_pitch():
    o = Hyperquadric("box", np.zeros(3), np.array([0.1, 0.2, 0.1]), np.array([3.0, 3.0, 3.0]))
    a = np.array([[[0.3, -0.5, 0.0]]])
    b = np.array([[[0.3, 0.5, 0.0]]])
    c = clearance(a, b, np.array([0.01]), [o])[0, 0, 0]
    # the face x = 0.1 is almost flat: true clearance 0.3 - 0.1 - 0.01 = 0.19
    assert abs(c - 0.19) <= surface_pitch(o)
    inside = clearance(np.array([[[0.0, -0.5, 0]]]), np.array([[[0.0, 0.5, 0]]]),
                       np.array([0.01]), [o])[0, 0, 0]
    assert inside < 0


def test_hyperquadric_batch_minimum_and_signs_match_brute_force():
    """The coarse-to-fine search keeps the batch minimum and every sign of a dense brute force,
    including a short segment deep inside (far from the surface)."""
    from taskqp.geometry.clearance import _key, _surface_points

    rng = np.random.default_rng(7)
    R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    R *= np.sign(np.linalg.det(R))
    o = Hyperquadric("hq", np.array([0.1, 0.0, 0.2]), np.array([0.12, 0.05, 0.08]),
                     np.array([2.0, 2.0, 2.0]), R)
    K = 300
    a = o.center + rng.uniform(-0.3, 0.3, (K, 3))
    b = a + rng.normal(0.0, 0.05, (K, 3))
    a[0], b[0] = o.center - 0.005, o.center + 0.005  # deep inside
    r = np.full(1, 0.01)
    c = clearance(a[:, None], b[:, None], r, [o])[:, 0, 0]
    pts = _surface_points(_key(o))
    lam = np.linspace(0, 1, 33)
    brute = np.empty(K)
    for i in range(K):
        seg = a[i] + lam[:, None] * (b[i] - a[i])
        d = np.linalg.norm(seg[:, None] - pts[None], axis=2).min()
        inside = bool((o.pseudo_distance(seg) < 0).any())
        brute[i] = (-d if inside else d) - r[0]
    pitch = surface_pitch(o)
    assert abs(c.min() - brute.min()) <= pitch
    clear = np.abs(brute) > pitch
    assert np.all(np.sign(c[clear]) == np.sign(brute[clear]))
    assert c[0] < 0
    # outside, every entry is exact or a lower bound (the brute force's segment is discretised,
    # so it can only be larger)
    bad = np.flatnonzero((brute > 0) & (c > brute + 1e-12))
    assert len(bad) == 0, (bad, c[bad], brute[bad])
