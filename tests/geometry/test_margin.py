"""The S bound per pair that keeps a margin in metres, against the exact clearance."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from taskqp import World
from taskqp.geometry import Hyperquadric, PairField, capsule_clearance

seeds = st.integers(0, 2**32 - 1)


def _on_level(o, r, c, d):
    """The point c0 + t d (d a direction) where S(., r) = c, by bisection on t."""
    lo, hi = 0.0, 10.0 * float(np.linalg.norm(o.inflated_axes(r)))
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if o.pseudo_distance(o.center + mid * d, r) < c:
            lo = mid
        else:
            hi = mid
    return o.center + hi * d


@settings(max_examples=80, deadline=None)
@given(seed=seeds, decade=st.integers(0, 4), inflation=st.sampled_from(["scaled", "axes"]),
       sphere=st.booleans())
def test_margin_bounds_keep_the_margin(seed, decade, inflation, sphere):
    """Every point where S equals its pair's bound is at least r + margin from the obstacle
    (exact distance), for every shape and both inflations; for spheres exactly so."""
    rng = np.random.default_rng(seed)
    if sphere:
        o = Hyperquadric("s", rng.normal(size=3), np.full(3, rng.uniform(0.01, 0.3)),
                         inflation=inflation)
    else:
        e = np.full(3, 10.0 ** rng.uniform(decade, decade + 0.99)) if rng.random() < 0.5 \
            else 10.0 ** rng.uniform(0, decade + 0.99, 3)
        o = Hyperquadric("hq", rng.normal(size=3), rng.uniform(0.01, 0.3, 3), np.minimum(e, 1e4),
                         Rotation.random(random_state=rng.integers(2**31)).as_matrix(),
                         inflation=inflation)
    radii = rng.uniform(0.0, 0.08, 3)
    margin = float(rng.uniform(0.0, 0.05))
    bounds = PairField(World([o]), radii).margin_bounds(margin)
    for li, r in enumerate(radii):
        d = rng.normal(size=(20, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        pts = np.array([_on_level(o, r, bounds[li, 0], di) for di in d])
        dist, _ = capsule_clearance(pts, pts, np.zeros(len(pts)), o)
        assert np.all(dist >= r + margin - 1e-7), (dist.min(), r + margin)
        if sphere:
            assert np.allclose(dist, r + margin, atol=1e-7)


@settings(max_examples=40, deadline=None)
@given(seed=seeds, inflation=st.sampled_from(["scaled", "axes"]), sphere=st.booleans())
def test_guaranteed_margins_invert_the_margin_bounds(seed, inflation, sphere):
    """What a bound guarantees (the metrics' and the sweep's margin) is the margin that gave
    that bound."""
    rng = np.random.default_rng(seed)
    axes = np.full(3, rng.uniform(0.01, 0.3)) if sphere else rng.uniform(0.01, 0.3, 3)
    o = Hyperquadric("o", np.zeros(3), axes, np.ones(3) if sphere else np.full(3, 3.0),
                     inflation=inflation)
    field = PairField(World([o]), rng.uniform(0.0, 0.08, 4))
    margin = float(rng.uniform(0.0, 0.05))
    back = field.guaranteed_margins(field.margin_bounds(margin))
    assert np.allclose(back, margin, atol=1e-12)
