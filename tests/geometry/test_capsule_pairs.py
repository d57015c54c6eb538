"""Capsule-capsule clearance (geometry.capsule_pairs) against two independent judges: coal's
capsule distance and a brute-force minimisation over the two segments."""

from __future__ import annotations

import coal
import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from taskqp.geometry.capsule_pairs import evaluate

seeds = st.integers(0, 2**32 - 1)


def _frame(a, b):
    """coal's placement of a capsule a -> b (coal's capsules lie along z, centred)."""
    u = b - a
    length = float(np.linalg.norm(u))
    z = u / length if length > 0 else np.array([0.0, 0.0, 1.0])
    x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    return coal.Transform3s(R, 0.5 * (a + b)), length


def coal_clearance(a1, b1, r1, a2, b2, r2):
    tf1, l1 = _frame(a1, b1)
    tf2, l2 = _frame(a2, b2)
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    return coal.distance(coal.Capsule(r1, l1), tf1, coal.Capsule(r2, l2), tf2, req, res)


def brute_clearance(a1, b1, r1, a2, b2, r2, n=401):
    """The minimum over an n x n grid of (s, t), refined on a finer grid around it."""
    s = np.linspace(0, 1, n)
    P = a1 + s[:, None] * (b1 - a1)
    Q = a2 + s[:, None] * (b2 - a2)
    D = np.linalg.norm(P[:, None] - Q[None], axis=2)
    i, j = np.unravel_index(np.argmin(D), D.shape)
    fine_s = np.clip(s[i] + np.linspace(-2, 2, 201) / (n - 1), 0, 1)
    fine_t = np.clip(s[j] + np.linspace(-2, 2, 201) / (n - 1), 0, 1)
    P = a1 + fine_s[:, None] * (b1 - a1)
    Q = a2 + fine_t[:, None] * (b2 - a2)
    return float(np.linalg.norm(P[:, None] - Q[None], axis=2).min()) - r1 - r2


@settings(max_examples=40, deadline=None)
@given(seed=seeds, shape=st.sampled_from(["general", "parallel", "crossing", "sphere",
                                          "collinear", "touching"]))
@example(seed=0, shape="parallel")
@example(seed=1, shape="collinear")
def test_clearance_agrees_with_coal_and_brute_force(seed, shape):
    rng = np.random.default_rng(seed)
    a1, a2 = rng.normal(0, 0.2, 3), rng.normal(0, 0.2, 3)
    b1, b2 = a1 + rng.normal(0, 0.3, 3), a2 + rng.normal(0, 0.3, 3)
    r1, r2 = rng.uniform(0.005, 0.1, 2)
    if shape == "parallel":
        b2 = a2 + rng.uniform(-2, 2) * (b1 - a1)
    elif shape == "crossing":  # the axes meet: clearance is minus both radii
        a2 = a1 + 0.4 * (b1 - a1) - 0.5 * (b2 - a2)
        b2 = a2 + 2 * (a1 + 0.4 * (b1 - a1) - a2)
    elif shape == "sphere":
        b1 = a1.copy()
    elif shape == "collinear":
        a2 = b1 + 0.05 * (b1 - a1)
        b2 = a2 + 0.7 * (b1 - a1)
    elif shape == "touching":  # surfaces 10 um apart
        d = rng.normal(size=3)
        d -= d @ (b1 - a1) / ((b1 - a1) @ (b1 - a1)) * (b1 - a1)
        d /= np.linalg.norm(d)
        mid = a1 + 0.5 * (b1 - a1)
        a2 = mid + (r1 + r2 + 1e-5) * d
        b2 = a2 + np.cross(d, b1 - a1)
    a = np.array([a1, a2])
    b = np.array([b1, b2])
    got = evaluate(a, b, np.array([0]), np.array([1]), np.array([r1, r2]))
    c = float(got.clearance[0])
    assert c <= brute_clearance(a1, b1, r1, a2, b2, r2) + 1e-12
    assert brute_clearance(a1, b1, r1, a2, b2, r2) - c < 1e-5
    if c > 1e-6:  # coal reports penetration depths differently: compare separated pairs
        assert abs(coal_clearance(a1, b1, r1, a2, b2, r2) - c) < 1e-7
    # the closest points lie on the axes at s, t and are |P - Q| apart
    s, t = float(got.s[0]), float(got.t[0])
    assert np.allclose(got.p[0], a1 + s * (b1 - a1)) and np.allclose(got.q[0], a2 + t * (b2 - a2))
    assert np.isclose(np.linalg.norm(got.p[0] - got.q[0]), c + r1 + r2)
    if shape == "touching":
        assert abs(c - 1e-5) < 1e-9


def test_the_normal_points_from_the_second_capsule_to_the_first():
    a = np.array([[0.0, 0.0, 0.2], [-1.0, 0.0, 0.0]])
    b = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    got = evaluate(a, b, np.array([0]), np.array([1]), np.array([0.05, 0.05]))
    assert np.isclose(got.clearance[0], 0.1) and np.allclose(got.normal[0], [0, 0, 1])
    assert np.isclose(got.s[0], 0.0) and np.isclose(got.t[0], 0.5)
