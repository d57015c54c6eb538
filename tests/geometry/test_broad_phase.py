"""The broad phase of PairField.evaluate against the full evaluation and brute force.

A pair the broad phase skips must be one that the full evaluation puts at or beyond the reach
(it never skips a pair that would have acted), and the S it reports for it must be a lower
bound of the true minimum; every other pair is the full evaluation's, to the bit. Shapes are
the ones users bring: spheres, ellipsoids, box-like and steep hyperquadrics (exponents up to
100), mixed exponents, rotated, both inflations, links of radius 0 to 0.1 m."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from taskqp import World
from taskqp.geometry import Hyperquadric, PairField

from .test_segment import brute

coord = st.floats(-2.0, 2.0)
point = st.tuples(coord, coord, coord)
exponent = st.sampled_from([1.0, 1.5, 2.0, 3.0, 5.0, 10.0, 100.0])
shapes = st.builds(
    lambda c, h, e, rot, infl: Hyperquadric(
        "o", np.array(c), np.array(h), np.array(e),
        Rotation.from_rotvec(np.array(rot)).as_matrix(), inflation=infl),
    point, st.tuples(*[st.floats(0.01, 0.4)] * 3), st.tuples(exponent, exponent, exponent),
    st.tuples(*[st.floats(-3.0, 3.0)] * 3), st.sampled_from(["scaled", "axes"]))
segments = st.lists(st.tuples(st.tuples(*[st.floats(-1.0, 1.0)] * 3),
                              st.tuples(*[st.floats(-1.0, 1.0)] * 3)), min_size=1, max_size=6)
reaches = st.sampled_from([-0.5, 0.0, 0.2, 1.0, 3.0, 10.0, 100.0])


def _field(obstacles, segs, radii):
    obstacles = [Hyperquadric(f"o{i}", o.center, o.semi_axes, o.exponents, o.rotation,
                              inflation=o.inflation) for i, o in enumerate(obstacles)]
    a = np.array([s[0] for s in segs], dtype=float)
    b = np.array([s[1] for s in segs], dtype=float)
    return obstacles, PairField(World(obstacles), np.resize(radii, len(segs))), a, b


@settings(max_examples=300, deadline=None)
@given(st.lists(shapes, min_size=1, max_size=8), segments,
       st.lists(st.floats(0.0, 0.1), min_size=1, max_size=6), reaches)
def test_broad_phase_skips_only_pairs_beyond_the_reach(obstacles, segs, radii, reach):
    obstacles, field, a, b = _field(obstacles, segs, radii)
    full = field.evaluate(a, b)
    got = field.evaluate(a, b, reach)
    assert full.exact.all() and full.skipped == 0
    skip = ~got.exact
    assert got.skipped == int(skip.sum())
    # never skipped: a pair the full evaluation puts below the reach (it would have acted)
    assert np.all(full.S[skip] >= reach)
    # what a skipped pair reports is a lower bound, at or beyond the reach
    assert np.all(got.S[skip] <= full.S[skip] + 1e-9 * (1.0 + np.abs(full.S[skip])))
    assert np.all(got.S[skip] >= reach)
    assert np.all(got.grad[skip] == 0.0) and np.all(got.lam[skip] == 0.0)
    assert np.array_equal(got.point[skip], np.broadcast_to(a[:, None], got.point.shape)[skip])
    # the rest is the full evaluation's, to the bit
    keep = got.exact
    for name in ("S", "lam", "point", "grad"):
        assert np.array_equal(getattr(got, name)[keep], getattr(full, name)[keep]), name
    # every minimum below the reach is exact; the rest are bounds of it
    near = full.S_min < reach
    assert np.array_equal(got.S_min[near], full.S_min[near])
    assert np.all(got.S_min <= full.S_min + 1e-9 * (1.0 + np.abs(full.S_min)))


@settings(max_examples=60, deadline=None)
@given(st.lists(shapes, min_size=1, max_size=3), segments,
       st.lists(st.floats(0.0, 0.1), min_size=1, max_size=6))
def test_skipped_bounds_are_below_the_sampled_minimum(obstacles, segs, radii):
    """The judge independent of the kernel: S sampled along the segment (20 001 points) by
    Hyperquadric.pseudo_distance is never below what the broad phase reported."""
    obstacles, field, a, b = _field(obstacles, segs, radii)
    got = field.evaluate(a, b, 0.5)
    for li, oi in zip(*np.nonzero(~got.exact), strict=True):
        S_bf, _ = brute(obstacles[oi], a[li], b[li], float(field.radii[li]))
        assert got.S[li, oi] <= S_bf + 1e-9 * (1.0 + abs(S_bf))


def test_far_obstacles_are_skipped_near_ones_searched():
    """A sphere 2 m from the links is skipped at S = 3, one touching them is searched; with
    no reach (inf, the default) nothing is skipped."""
    far = Hyperquadric.sphere("far", (2.0, 0.0, 0.0), 0.1)
    near = Hyperquadric.sphere("near", (0.0, 0.0, 0.55), 0.1)
    field = PairField(World([far, near]), np.array([0.05, 0.05]))
    a = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.4]])
    b = np.array([[0.0, 0.0, 0.4], [0.3, 0.0, 0.6]])
    got = field.evaluate(a, b, 3.0)
    assert got.exact[:, 1].all() and not got.exact[:, 0].any() and got.skipped == 2
    # the bound at 2 m - 0.3 of a 0.15 m inflated sphere: well beyond 3, below the truth
    full = field.evaluate(a, b)
    assert 3.0 <= got.S_min[0] <= full.S_min[0]
    assert field.evaluate(a, b).skipped == 0


@settings(max_examples=200, deadline=None)
@given(st.lists(shapes, min_size=1, max_size=8),
       st.lists(st.tuples(*[st.floats(-1.0, 1.0)] * 3), min_size=1, max_size=4),
       st.floats(0.0, 0.1), reaches)
def test_points_bounded_only_beyond_the_reach(obstacles, xs, radius, reach):
    """The end effector's pseudo-distances (PairField.at_points): a bounded value is one the
    full evaluation puts at or beyond the reach, and at most that value; the rest exact."""
    obstacles, field, _, _ = _field(obstacles, [((0, 0, 0), (0, 0, 1))], [radius])
    x = np.array(xs, dtype=float)
    S_full, g_full = field.at_points(x, 0)
    S, g = field.at_points(x, 0, reach)
    bounded = np.all(g == 0.0, axis=2) & (S >= reach) & ~np.all(g_full == 0.0, axis=2)
    exact = ~bounded
    assert np.array_equal(S[exact], S_full[exact]) and np.array_equal(g[exact], g_full[exact])
    assert np.all(S_full[bounded] >= reach)
    assert np.all(S[bounded] <= S_full[bounded] + 1e-9 * (1.0 + np.abs(S_full[bounded])))
