"""Capsules fitted to a link's mesh: each contains every vertex given to it.

A capsule containing a mesh's vertices contains the mesh (the capsule is convex, the mesh lies
in its vertices' convex hull). The fit, for a set of points:

1. the points are reduced to their convex hull's vertices (coal's qhull): a capsule is convex,
   so holding those it holds them all; candidate axes: their three principal directions and
   the three axes of the link's frame;
2. for each axis, the smallest circle containing the points projected on the plane normal to
   it (Welzl's algorithm, exact) gives the axis line and the radius r;
3. the segment along that line is as short as the radius allows: a point at height t along the
   axis and distance d from it lies in the capsule iff t - sqrt(r^2 - d^2) <= t_b and
   t + sqrt(r^2 - d^2) >= t_a, so t_a = min(t + sqrt(r^2 - d^2)), t_b = max(t - sqrt(...));
4. the axis of least capsule volume wins.

A link whose one capsule is loose (an L-shaped housing, a gripper across a wrist) is split: the
points are cut across the axis at a quantile, each side fitted on its own (every point lies on
one side or both), and the split is kept if it saves at least a quarter of the volume; each side
may be split once more, so a link gets at most ``MAX_CAPSULES`` capsules.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import coal
import numpy as np
from numpy.typing import NDArray

from .clearance import segment_point_distance

MAX_CAPSULES = 3
SPLIT_GAIN = 0.75  # keep a split when the parts' volume is at most this share of one capsule's
QUANTILES = (0.25, 0.5, 0.75)
Point = Sequence[float] | NDArray[np.float64]  # a 2-D point
ROUNDING = 1e-9  # [m] added to every radius, so that rounding never leaves a vertex outside


@dataclass(frozen=True)
class FittedCapsule:
    """A capsule a -> b (3,) [m] with a radius [m], in the frame of the points it was fitted to."""

    a: NDArray[np.float64]
    b: NDArray[np.float64]
    radius: float

    @property
    def volume(self) -> float:
        """[m^3]"""
        length = float(np.linalg.norm(self.b - self.a))
        return math.pi * self.radius**2 * length + 4.0 / 3.0 * math.pi * self.radius**3

    def distance(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """Distance (N,) [m] of points (N, 3) from the segment a -> b (not the surface)."""
        return segment_point_distance(self.a, self.b, points)


def fit_capsules(points: NDArray[np.float64], max_capsules: int = MAX_CAPSULES
                 ) -> list[FittedCapsule]:
    """Capsules whose union contains every point (N, 3): one, or up to ``max_capsules`` where
    splitting saves volume."""
    pts = np.unique(np.asarray(points, dtype=float).reshape(-1, 3), axis=0)
    if len(pts) == 0:
        return []
    return _fit(pts, max_capsules)


def _fit(pts: NDArray[np.float64], budget: int) -> list[FittedCapsule]:
    one, axis = _one(pts)
    if budget < 2 or len(pts) < 8:
        return [one]
    t = (pts - pts.mean(axis=0)) @ axis
    best: list[FittedCapsule] = [one]
    best_volume = one.volume
    for qn in QUANTILES:
        cut = float(np.quantile(t, qn))
        lo, hi = pts[t <= cut], pts[t >= cut]
        if len(lo) < 4 or len(hi) < 4:
            continue
        left, right = _one(lo)[0], _one(hi)[0]
        v = left.volume + right.volume
        if v < SPLIT_GAIN * best_volume:
            best, best_volume = [left, right], v
            best_lo, best_hi = lo, hi
    if len(best) == 2 and budget >= 3:  # one side may be split once more
        parts = [_fit(best_lo, 2), [best[1]]], [[best[0]], _fit(best_hi, 2)]
        for p in parts:
            caps = p[0] + p[1]
            v = sum(c.volume for c in caps)
            if len(caps) <= budget and v < SPLIT_GAIN * best_volume:
                best, best_volume = caps, v
    return best


def _one(pts: NDArray[np.float64]) -> tuple[FittedCapsule, NDArray[np.float64]]:
    """The least-volume single capsule over the principal axes, and its axis."""
    pts = _hull3(pts)  # a convex capsule holding the hull's vertices holds every point
    c = pts.mean(axis=0)
    x = pts - c
    _, _, vt = np.linalg.svd(x, full_matrices=False) if len(pts) > 1 else (None, None, np.eye(3))
    best: FittedCapsule | None = None
    best_axis = vt[0]
    for axis in np.vstack([vt, np.eye(3)]):  # the principal axes, and the link frame's
        cap = _along(pts, c, axis / np.linalg.norm(axis))
        if best is None or cap.volume < best.volume:
            best, best_axis = cap, axis
    assert best is not None
    return best, best_axis


def _along(pts: NDArray[np.float64], c: NDArray[np.float64], axis: NDArray[np.float64]
           ) -> FittedCapsule:
    e1 = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    x = pts - c
    t = x @ axis
    uv = np.column_stack([x @ e1, x @ e2])
    (cu, cv), r = enclosing_circle(uv)
    d2 = (uv[:, 0] - cu) ** 2 + (uv[:, 1] - cv) ** 2
    slack = np.sqrt(np.maximum(r * r - d2, 0.0))
    t_a, t_b = float(np.min(t + slack)), float(np.max(t - slack))
    base = c + cu * e1 + cv * e2
    if t_a > t_b:  # a ball is enough: centre it, and cover every point
        tm = 0.5 * (t_a + t_b)
        p = base + tm * axis
        return FittedCapsule(p, p.copy(), float(np.linalg.norm(pts - p, axis=1).max()) + ROUNDING)
    return FittedCapsule(base + t_a * axis, base + t_b * axis, float(r) + ROUNDING)


def _hull3(pts: NDArray[np.float64]) -> NDArray[np.float64]:
    """The vertices of the points' 3-D convex hull (coal's qhull); the points themselves where
    qhull declines (fewer than 4 points, or all in a plane)."""
    if len(pts) < 16:
        return pts
    try:
        v = coal.StdVec_Vec3s()
        v.extend(list(pts))
        hull = coal.Convex.convexHull(v, False, "Qt")
        out = np.asarray(hull.points(), dtype=float)
    except Exception:  # qhull's errors for degenerate input come as RuntimeError/ValueError
        return pts
    return out if len(out) >= 4 else pts


# -- the smallest enclosing circle ---------------------------------------------------------------
def enclosing_circle(p: NDArray[np.float64]) -> tuple[tuple[float, float], float]:
    """Centre and radius of the smallest circle containing the 2-D points p (N, 2): Welzl's
    algorithm in its incremental form (random order, expected linear time), each level's scan
    for the next point outside the circle vectorised."""
    q = np.unique(p, axis=0)
    q = q[np.random.default_rng(0).permutation(len(q))]
    c = (float(q[0, 0]), float(q[0, 1]), 0.0)
    i = _outside(q, c, 1)
    while i >= 0:
        c = _with_one(q[:i], q[i])
        i = _outside(q, c, i + 1)
    return (c[0], c[1]), c[2]


def _outside(q: NDArray[np.float64], c: tuple[float, float, float], start: int) -> int:
    """Index of the first point of q[start:] outside circle c, or -1."""
    if start >= len(q):
        return -1
    d = np.hypot(q[start:, 0] - c[0], q[start:, 1] - c[1])
    out = d > c[2] + 1e-10  # within 0.1 nm counts as on it (the fit adds ROUNDING = 1 nm)
    k = int(np.argmax(out))
    return start + k if out[k] else -1


def _with_one(q: NDArray[np.float64], a: NDArray[np.float64]) -> tuple[float, float, float]:
    """The smallest circle holding q with a on its boundary."""
    c = (float(a[0]), float(a[1]), 0.0)
    j = _outside(q, c, 0)
    while j >= 0:
        c = _with_two(q[:j], a, q[j])
        j = _outside(q, c, j + 1)
    return c


def _with_two(q: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64]
              ) -> tuple[float, float, float]:
    """The smallest circle holding q with a and b on its boundary."""
    c = _two(a, b)
    k = _outside(q, c, 0)
    while k >= 0:
        c = _three(a, b, q[k])
        k = _outside(q, c, k + 1)
    return c


def _two(a: Point, b: Point) -> tuple[float, float, float]:
    cx, cy = 0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])
    return cx, cy, math.hypot(a[0] - cx, a[1] - cy)


def _three(a: Point, b: Point, c: Point) -> tuple[float, float, float]:
    ax, ay, bx, by, cx, cy = a[0], a[1], b[0], b[1], c[0], c[1]
    d = 2.0 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    if abs(d) < 1e-18:  # collinear: the two farthest apart
        pairs = [_two(a, b), _two(a, c), _two(b, c)]
        return max(pairs, key=lambda k: k[2])
    a2, b2, c2 = ax * ax + ay * ay, bx * bx + by * by, cx * cx + cy * cy
    ux = (a2 * (by - cy) + b2 * (cy - ay) + c2 * (ay - by)) / d
    uy = (a2 * (cx - bx) + b2 * (ax - cx) + c2 * (bx - ax)) / d
    r = max(math.hypot(ax - ux, ay - uy), math.hypot(bx - ux, by - uy),
            math.hypot(cx - ux, cy - uy))
    return ux, uy, r
