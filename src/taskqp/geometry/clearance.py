"""Euclidean surface clearance between link capsules and obstacles, for metrics and comparison.

The controllers use the pseudo-distance; this module measures what a user would call the gap:
the Euclidean distance between the capsule surface and the obstacle surface (negative when they
overlap). It is an independent check of the pseudo-distance, computed two ways:

* spheres: closed form, vectorised over every sample and pair;
* every other hyperquadric (ellipsoids included): the convex distance computation of
  :mod:`taskqp.geometry.convex`, certified to :data:`~taskqp.geometry.convex.TOLERANCE`
  (1e-7 m) and conservative (a lower bound: it never reports clear what is not).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from .convex import capsule_clearance
from .hyperquadric import Hyperquadric


def segment_point_distance(
    a: NDArray[np.float64], b: NDArray[np.float64], p: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Distance from segments a->b (..., 3) to points p (..., 3), broadcast."""
    u = b - a
    uu = np.einsum("...k,...k->...", u, u)
    with np.errstate(invalid="ignore", divide="ignore"):
        lam = np.where(uu > 0, np.einsum("...k,...k->...", p - a, u) / uu, 0.0)
    lam = np.clip(lam, 0.0, 1.0)
    return np.linalg.norm(a + lam[..., None] * u - p, axis=-1)


def clearance(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    radii: NDArray[np.float64],
    obstacles: Sequence[Hyperquadric],
    cutoff: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Surface clearance [m] of capsules a->b (T, L, 3) with radii (L,) to each obstacle.

    Spheres are exact everywhere. For other shapes the certified value is computed only where
    it can matter: where the capsule may touch the obstacle, and where it may be the
    closest approach of the whole batch (or come below ``cutoff`` (O,), a minimum already
    known from elsewhere). Elsewhere the entry is a lower bound (distance to the obstacle's
    bounding sphere), so the minimum and the sign of every entry are exact.

    Returns:
        (T, L, O) array; negative values are penetration (for spheres: exact depth).
    """
    T, L, _ = a.shape
    out = np.empty((T, L, len(obstacles)))
    for j, o in enumerate(obstacles):
        d = segment_point_distance(a, b, o.center[None, None, :]) - radii[None, :]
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
            out[ts, ls, j] = capsule_clearance(a[ts, ls], b[ts, ls], radii[ls], o)[0]
    return out
