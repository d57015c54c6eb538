"""Euclidean surface clearance between link capsules and obstacles, for metrics and comparison.

The controllers use the pseudo-distance; this module measures what a user would call the gap:
the Euclidean distance between the capsule surface and the obstacle surface (negative when they
overlap). It is an independent check of the pseudo-distance, computed three ways:

* spheres: closed form, vectorised over every sample and pair;
* ellipsoids: coal's GJK distance between a capsule and an ellipsoid (exact to 1e-8 m);
* other hyperquadrics: distance to a dense sampling of the surface, accurate to the sampling
  pitch reported by :func:`surface_pitch`, and signed by the pseudo-distance.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import coal
import numpy as np
from numpy.typing import NDArray

from .hyperquadric import Hyperquadric

_SURFACE_SAMPLES = 80  # per parameter: 80 x 160 points on a hyperquadric surface


def _segment_point_distance(
    a: NDArray[np.float64], b: NDArray[np.float64], p: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Distance from segments a->b (..., 3) to points p (..., 3), broadcast."""
    u = b - a
    uu = np.einsum("...k,...k->...", u, u)
    with np.errstate(invalid="ignore", divide="ignore"):
        lam = np.where(uu > 0, np.einsum("...k,...k->...", p - a, u) / uu, 0.0)
    lam = np.clip(lam, 0.0, 1.0)
    return np.linalg.norm(a + lam[..., None] * u - p, axis=-1)


@lru_cache(maxsize=64)
def _surface_points(obstacle_key: tuple, n: int = _SURFACE_SAMPLES) -> NDArray[np.float64]:
    center, axes, expo, rot = (np.array(v) for v in obstacle_key)
    rot = rot.reshape(3, 3)
    eta = np.linspace(-np.pi / 2, np.pi / 2, n)
    om = np.linspace(-np.pi, np.pi, 2 * n, endpoint=False)
    E, W = np.meshgrid(eta, om, indexing="ij")

    def f(w: NDArray[np.float64], e: float) -> NDArray[np.float64]:
        return np.sign(w) * np.abs(w) ** (1.0 / e)

    # superellipsoid parametrisation: |x/h1|^(2m) + ... = 1 on the surface
    x = axes[0] * f(np.cos(E), expo[0]) * f(np.cos(W), expo[0])
    y = axes[1] * f(np.cos(E), expo[1]) * f(np.sin(W), expo[1])
    z = axes[2] * f(np.sin(E), expo[2])
    pts = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    return pts @ rot.T + center


def _key(o: Hyperquadric) -> tuple:
    return (tuple(o.center), tuple(o.semi_axes), tuple(o.exponents), tuple(o.rotation.ravel()))


@lru_cache(maxsize=64)
def _pitch(obstacle_key: tuple, n: int) -> float:
    pts = _surface_points(obstacle_key, n).reshape(n, 2 * n, 3)
    d1 = np.linalg.norm(np.diff(pts, axis=0), axis=-1).max()
    d2 = np.linalg.norm(np.diff(pts, axis=1), axis=-1).max()
    return float(max(d1, d2))


def surface_pitch(o: Hyperquadric) -> float:
    """Largest gap [m] between neighbouring surface samples of a hyperquadric."""
    return _pitch(_key(o), _SURFACE_SAMPLES)


def clearance(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    radii: NDArray[np.float64],
    obstacles: Sequence[Hyperquadric],
    cutoff: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Surface clearance [m] of capsules a->b (T, L, 3) with radii (L,) to each obstacle.

    Spheres are exact everywhere. For other shapes the exact (coal) or sampled value is computed
    only where it can matter: where the capsule may touch the obstacle, and where it may be the
    closest approach of the whole batch (or come below ``cutoff`` (O,), a minimum already
    known from elsewhere). Elsewhere the entry is a lower bound (distance to the obstacle's
    bounding sphere), so the minimum and the sign of every entry are exact.

    Returns:
        (T, L, O) array; negative values are penetration (for spheres: exact depth).
    """
    T, L, _ = a.shape
    out = np.empty((T, L, len(obstacles)))
    for j, o in enumerate(obstacles):
        d = _segment_point_distance(a, b, o.center[None, None, :]) - radii[None, :]
        if o.is_sphere:
            out[:, :, j] = d - o.semi_axes[0]
            continue
        lower = d - float(np.linalg.norm(o.semi_axes))  # outside the bounding sphere
        upper = d - float(o.semi_axes.min())  # the inscribed ball lies inside the obstacle
        known = float(upper.min()) if cutoff is None else min(float(cutoff[j]), float(upper.min()))
        need = lower <= max(known, 0.0)
        out[:, :, j] = lower
        ts, ls = np.nonzero(need)
        if len(ts):
            fn = _coal_ellipsoid if o.is_quadric else _sampled
            out[ts, ls, j] = fn(a[ts, ls], b[ts, ls], radii[ls], o)
    return out


def _coal_ellipsoid(
    a: NDArray[np.float64], b: NDArray[np.float64], radii: NDArray[np.float64], o: Hyperquadric
) -> NDArray[np.float64]:
    """Exact clearance of capsules a->b (K, 3), radii (K,) to an ellipsoid, by coal's GJK."""
    shape = coal.Ellipsoid(*o.semi_axes)
    tf_o = coal.Transform3s(o.rotation, o.center)
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    out = np.empty(len(a))
    ez = np.array([0.0, 0.0, 1.0])
    for i in range(len(a)):
        u = b[i] - a[i]
        length = float(np.linalg.norm(u))
        cap = coal.Capsule(float(radii[i]), length)
        rot = _rotation_from_z(u / length if length > 0 else ez)
        tf_c = coal.Transform3s(rot, 0.5 * (a[i] + b[i]))
        res.clear()
        out[i] = coal.distance(cap, tf_c, shape, tf_o, req, res)
    return out


def _rotation_from_z(z: NDArray[np.float64]) -> NDArray[np.float64]:
    """A rotation whose third column is the unit vector z."""
    zx, zy, zz = float(z[0]), float(z[1]), float(z[2])
    if abs(zx) < 0.9:  # x = e_x cross z, normalised
        x = np.array([0.0, -zz, zy]) / np.hypot(zz, zy)
    else:  # x = e_y cross z
        x = np.array([zz, 0.0, -zx]) / np.hypot(zz, zx)
    y = np.array([zy * x[2] - zz * x[1], zz * x[0] - zx * x[2], zx * x[1] - zy * x[0]])
    return np.column_stack([x, y, z])


_COARSE_SAMPLES = 12  # first pass: 12 x 24 points
_CHUNK_ELEMENTS = 2_000_000  # segment-point pairs per vectorised block


def _min_distance(a: NDArray[np.float64], b: NDArray[np.float64],
                  pts: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distance (K,) from each segment a->b (K, 3) to the nearest of pts (M, 3), in blocks."""
    out = np.empty(len(a))
    step = max(1, _CHUNK_ELEMENTS // len(pts))
    for i in range(0, len(a), step):
        sl = slice(i, i + step)
        out[sl] = _segment_point_distance(a[sl, None], b[sl, None], pts[None]).min(axis=1)
    return out


def _sampled(
    a: NDArray[np.float64], b: NDArray[np.float64], radii: NDArray[np.float64], o: Hyperquadric
) -> NDArray[np.float64]:
    """Clearance of capsules a->b (K, 3) to a sampled hyperquadric surface (within its pitch).

    A coarse sampling first bounds every entry (true distance within one coarse pitch below
    it); only the entries that may be the smallest, or near contact, are measured on the fine
    sampling. The others get the coarse lower bound, so the minimum and every sign stay exact
    to the fine pitch.
    """
    key = _key(o)
    coarse = _min_distance(a, b, _surface_points(key, _COARSE_SAMPLES))
    low = coarse - _pitch(key, _COARSE_SAMPLES)
    fine = (low <= coarse.min()) | (low - radii <= 0.0)
    dist = low.copy()
    idx = np.flatnonzero(fine)
    if len(idx):
        dist[idx] = _min_distance(a[idx], b[idx], _surface_points(key))
    # sign: inside if the capsule's axis dips below the surface
    lam = np.linspace(0.0, 1.0, 33)
    near = np.flatnonzero(_segment_point_distance(a, b, o.center[None])
                          <= float(np.linalg.norm(o.semi_axes)))  # may reach inside
    inside = np.zeros(len(a), bool)
    if len(near):
        axis = a[near, None] + lam[None, :, None] * (b[near] - a[near])[:, None]
        inside[near] = (o.pseudo_distance(axis.reshape(-1, 3)) < 0).reshape(len(near), -1).any(1)
    return np.where(inside, -dist, dist) - radii
