"""Minimum of S over a segment (eqs. 4-8) against brute-force sampling, all pairs at once."""

from __future__ import annotations

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from taskqp import World
from taskqp.geometry import Hyperquadric, PairField

from .test_hyperquadric import hyperquadrics, rot

pt = st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1))
SAMPLES = np.linspace(0.0, 1.0, 20001)


def brute(o, a, b, r):
    pts = a[None] + SAMPLES[:, None] * (b - a)[None]
    S = o.pseudo_distance(pts, radius=r)
    i = int(np.argmin(S))
    return S[i], SAMPLES[i]


@settings(max_examples=200, deadline=None)
@given(st.lists(hyperquadrics, min_size=1, max_size=3), st.lists(st.tuples(pt, pt), min_size=1,
       max_size=3), st.floats(0.0, 0.05))
@example([Hyperquadric("o", np.zeros(3), np.full(3, 0.5), np.ones(3), np.eye(3)),
          Hyperquadric("o", np.array([0.0, 1e-6, 0.0]), np.full(3, 0.5),
                       np.array([1.0, 2.0, 3.0]), rot((0.0, 1.0, 1.0)))],
         [((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))], 0.0)
@example([Hyperquadric("o", np.zeros(3), np.full(3, 0.5), np.ones(3), np.eye(3)),
          Hyperquadric("o", np.array([0.0, 1e-6, 0.0]), np.full(3, 0.5),
                       np.array([1.0, 1.5, 2.0]), np.eye(3))],
         [((1.0, 1.0, 0.0), (0.0, 0.0, 0.0))], 0.0)
@example([Hyperquadric("o", np.array([0.0, 2.220446049250313e-16, 1.0]), np.full(3, 0.5),
                       np.array([1.0, 1.0, 1.5]), rot((0.0, 0.0, 1.0)))],
         [((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))], 0.0)
def test_segment_minimum_matches_brute_force(obstacles, segs, r):
    obstacles = [Hyperquadric(f"o{i}", o.center, o.semi_axes, o.exponents, o.rotation)
                 for i, o in enumerate(obstacles)]
    a = np.array([s[0] for s in segs])
    b = np.array([s[1] for s in segs])
    field = PairField(World(obstacles), np.full(len(segs), r))
    res = field.evaluate(a, b)
    for li in range(len(segs)):
        for oi, o in enumerate(obstacles):
            S_bf, _ = brute(o, a[li], b[li], r)
            # Deep inside an obstacle (S + 1 < 0.01, a segment through its centre), S + 1 =
            # F^(1/e_max) of a shape with mixed exponents has a V-shaped floor and its gradient
            # cancels: the sampled minimum is then neither a tight upper bound (the grid misses
            # the V's tip by up to 2e-3 in S) nor below the search's (the bracket and the two
            # formulations' rounding give 1e-7 in S), and at the centre itself the gradient is
            # ~1e-5 [1/m], made of the rounding of p - c (three draws of fresh clones, kept as
            # the examples above). There only the returned point's own S and gradient are
            # checked (gradient to 1e-4 [1/m]; it is ~2 on the surface). Nowhere near a bound
            # or a margin; everywhere else, 1e-9 against the sampled minimum.
            deep = S_bf < -0.99
            if not deep:
                # the closed form / bisection is never worse than the sampled minimum ...
                assert res.S[li, oi] <= S_bf + 1e-9 * (1 + abs(S_bf))
                # ... and the sampled minimum is close (grid pitch 5e-5 of the segment)
                assert res.S[li, oi] >= S_bf - 1e-3 * (1 + abs(S_bf))
            # ... and is the value of S at the point it returns, on the segment
            p = res.point[li, oi]
            assert np.isclose(o.pseudo_distance(p, radius=r), res.S[li, oi], rtol=1e-9,
                              atol=1e-9)
            lam = res.lam[li, oi]
            assert 0.0 <= lam <= 1.0
            assert np.allclose(p, a[li] + lam * (b[li] - a[li]), atol=1e-9)
            assert np.allclose(res.grad[li, oi], o.gradient(p, radius=r),
                               rtol=1e-4 if deep else 1e-9, atol=1e-4 if deep else 1e-9)


def test_clamping_cases_of_eqs_7_8():
    """lambda* <= 0 gives A_i, lambda* >= 1 gives B_i (not A_i, as eq. 8 prints)."""
    o = Hyperquadric.sphere("s", (0, 0, 0), 0.1)
    f = PairField(World([o]), np.array([0.0, 0.0, 0.0]))
    a = np.array([[1.0, 0, 0], [-2.0, 0, 0], [-1.0, 0.5, 0]])
    b = np.array([[2.0, 0, 0], [-1.0, 0, 0], [1.0, 0.5, 0]])
    res = f.evaluate(a, b)
    assert np.allclose(res.lam[:, 0], [0.0, 1.0, 0.5])
    assert np.allclose(res.point[:, 0], [[1, 0, 0], [-1, 0, 0], [0, 0.5, 0]])
    assert np.allclose(res.S[:, 0], [99.0, 99.0, 24.0])
