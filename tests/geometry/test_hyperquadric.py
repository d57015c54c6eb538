"""Pseudo-distance of hyperquadrics (eqs. 1-2): values, gradients, inflation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from taskqp.errors import ConfigError
from taskqp.geometry import Hyperquadric

coord = st.floats(-1.0, 1.0)
axis = st.floats(0.02, 0.5)
expo = st.sampled_from([1.0, 1.5, 2.0, 3.0])


def rot(angles):
    a, b, c = angles
    Rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    Ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    Rx = np.array([[1, 0, 0], [0, np.cos(c), -np.sin(c)], [0, np.sin(c), np.cos(c)]])
    return Rz @ Ry @ Rx


hyperquadrics = st.builds(
    lambda c, h, e, ang: Hyperquadric("o", np.array(c), np.array(h), np.array(e), rot(ang)),
    st.tuples(coord, coord, coord), st.tuples(axis, axis, axis), st.tuples(expo, expo, expo),
    st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-3, 3)),
)


def test_sphere_is_eq2():
    o = Hyperquadric.sphere("s", (0.1, 0.3, 0.6), 0.03)
    x = np.array([0.2, 0.25, 0.62])
    Rs = 0.03 + 0.03
    expected = np.sum(((x - o.center) / Rs) ** 2) - 1.0  # eq. 2
    assert np.isclose(o.pseudo_distance(x, radius=0.03), expected)
    # S = 3 is a surface clearance of R_s: the paper's "d_pm = 3 <=> 0.06 m"
    x3 = o.center + np.array([2 * Rs, 0, 0])
    assert np.isclose(o.pseudo_distance(x3, radius=0.03), 3.0)


@settings(max_examples=200, deadline=None)
@given(hyperquadrics, st.tuples(coord, coord, coord), st.floats(0.0, 0.1))
def test_gradient_matches_finite_differences(o, x, r):
    x = np.array(x)
    # S = F^(1/e_max) - 1 has a kink at the centre when the exponents differ (like |u| there)
    assume(np.linalg.norm(x - o.center) > 1e-4)
    g = o.gradient(x, r)
    h = 1e-6
    fd = np.array([(o.pseudo_distance(x + h * e, r) - o.pseudo_distance(x - h * e, r)) / (2 * h)
                   for e in np.eye(3)])
    assert np.allclose(g, fd, rtol=1e-4, atol=1e-6 * (1 + np.abs(fd).max()))


@settings(max_examples=200, deadline=None)
@given(hyperquadrics, st.floats(0.005, 0.1), st.floats(0, np.pi), st.floats(-np.pi, np.pi),
       st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)))
def test_scaled_inflation_contains_minkowski_sum(o, r, eta, om, u):
    """Every point within r of the obstacle has S <= 0 after 'scaled' inflation: a safe test."""
    # a surface point of the hyperquadric, pushed out by at most r in any direction
    ce, se, co, so = np.cos(eta - np.pi / 2), np.sin(eta - np.pi / 2), np.cos(om), np.sin(om)

    def f(w, e):
        return np.sign(w) * np.abs(w) ** (1.0 / e)

    h, e = o.semi_axes, o.exponents
    p_local = np.array([h[0] * f(ce, e[0]) * f(co, e[0]), h[1] * f(ce, e[1]) * f(so, e[1]),
                        h[2] * f(se, e[2])])
    p = o.center + o.rotation @ p_local
    assert abs(o.pseudo_distance(p)) < 1e-6
    u = np.array(u)
    n = np.linalg.norm(u)
    q = p + (r * u / n if n > 1 else r * u)
    assert o.pseudo_distance(q, radius=r) <= 1e-9


def test_axes_inflation_misses_part_of_an_elongated_ellipsoid():
    """'axes' (h + r) is exact for spheres but not conservative for an elongated ellipsoid:
    a point 0.1 m from the surface along the diagonal normal still has S > 0."""
    o = Hyperquadric("e", np.zeros(3), np.array([1.0, 0.1, 0.1]), inflation="axes")
    r = 0.1
    # the surface point whose normal is along (1, 1, 0)/sqrt 2 in scaled coordinates
    t = np.linspace(0, np.pi / 2, 200001)
    pts = np.column_stack([np.cos(t), 0.1 * np.sin(t), 0 * t])
    normals = pts / np.array([1.0, 0.01, 0.01])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    outward = pts + r * normals
    assert np.max(o.pseudo_distance(outward, radius=r)) > 0.05
    scaled = Hyperquadric("e", np.zeros(3), np.array([1.0, 0.1, 0.1]))
    assert np.max(scaled.pseudo_distance(outward, radius=r)) <= 1e-9


@pytest.mark.parametrize("bad", [
    dict(semi_axes=(0.1, -0.1, 0.1)), dict(semi_axes=(0.1, 0.0, 0.1)),
    dict(exponents=(1, 0.5, 1)), dict(center=(0, np.nan, 0)), dict(rotation=np.ones((3, 3))),
])
def test_bad_obstacles_raise_named_errors(bad):
    kw = dict(name="o", center=(0, 0, 0), semi_axes=(0.1, 0.1, 0.1)) | bad
    with pytest.raises(ConfigError, match="obstacle 'o'"):
        Hyperquadric(**kw)
