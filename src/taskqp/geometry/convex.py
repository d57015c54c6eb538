"""Exact Euclidean distance from a segment to a hyperquadric, with a certificate.

Every hyperquadric taskqp accepts is convex: F(x) = sum_i |x_i / h_i|^(2 e_i) with e_i >= 1 is
a convex function, and the obstacle is its sublevel set {F <= 1} (eq. 1, in the obstacle frame).
The distance between a segment and a convex set is therefore a convex problem, and convexity
gives a certificate for any candidate answer:

* upper bound: any surface point x_s lies in the set, so the distance is at most the distance
  from the segment to x_s;
* lower bound: the set lies behind its tangent plane at x_s (F(y) >= F(x_s) + grad F . (y - x_s),
  so F(y) <= 1 implies n . (y - x_s) <= 0 with n the unit normal), so the distance is at least
  the smaller signed height of the segment's two endpoints above that plane.

The two meet at the closest pair. The distance from P(lambda) = A + lambda (B - A) to the set
is convex in lambda, with slope (B - A) . (P - proj(P)) / |P - proj(P)|: a bisection on the sign
of that slope finds the closest point. At every point tried the certificate's two bounds are
formed from x_s = proj(P); the search keeps the best of each and stops when they are within
``tol`` (at the optimum the tangent plane is parallel to the segment, or the optimum is an
endpoint, and they meet). The value returned is the lower bound, so it is conservative by
construction: it can under-state a clearance by at most the returned gap, never over-state it.

proj(P), the nearest point of {F <= 1} to an outside point P, solves x - P + mu grad F(x) = 0
(Lagrange). F is separable, so for a fixed multiplier mu each coordinate solves a scalar
equation h u + k u^q = |P_i| (u = |x_i| / h, k = 2 e mu / h, q = 2e - 1), increasing in u
(Newton on log u); F(x(mu)) decreases with mu, which a safeguarded Newton search on log mu
brings to 1. The point is then scaled onto the surface exactly (F(t x) = 1), so that the
tangent plane of the certificate is a true supporting plane.

When the segment's axis meets the set (min F along it <= 1) the distance is 0; the kernel then
returns minus the depth of the segment's deepest point (in F), measured to the surface along
the ray from the centre. For a sphere that is the exact depth; otherwise it bounds that point's
true depth from above (the radial surface point is one surface point). Where F is flat inside
(large exponents) the point of least F is not unique, and the depth is an indication only; what
is exact is the sign: a capsule whose axis meets the set always gets a value <= -radius.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..kernels import kernel
from .hyperquadric import Hyperquadric

TOLERANCE = 1e-7  # [m] largest gap between the certificate's bounds
MAX_ITERATIONS = 64  # points tried along the segment (bisection on lambda)
MU_STEPS = 100  # safeguarded Newton steps on log mu (bisection alone needs 55)
LAMBDA_STEPS = 60  # bisection steps for the deepest point along the segment


@kernel
def _coordinate(p: float, h: float, k: float, q: float) -> float:
    """u >= 0 with h u + k u^q = p (p >= 0), or 2.0 when that u is 1 or more (then the point
    is outside the set whatever the other coordinates: only that is needed)."""
    if p <= 0.0:
        return 0.0
    if k <= 0.0:
        u = p / h
        return u if u < 1.0 else 2.0
    if h + k <= p:
        return 2.0
    # at the root both terms are <= p: u <= m. In z = log u the left side h e^z + k e^(qz) is
    # increasing and convex, so Newton from the right converges monotonically (and fast: no
    # step is longer than 1, and the bracket [log(m / 2), log m] is ln 2 wide).
    m = min(p / h, (p / k) ** (1.0 / q), 1.0)
    z = math.log(m)
    for _ in range(60):
        e1 = h * math.exp(z)
        e2 = k * math.exp(q * z)
        g = e1 + e2 - p
        if g <= 1e-15 * p:
            break
        z -= g / (e1 + q * e2)
    return math.exp(z)


@kernel
def _surface_scale(w: NDArray[np.float64], e2: NDArray[np.float64]) -> float:
    """t > 0 with sum_i t^(2 e_i) w_i = 1, for w_i = |u_i|^(2 e_i) >= 0 not all zero."""
    total = w[0] + w[1] + w[2]
    if total == 1.0:
        return 1.0
    if total > 1.0:  # t < 1: every term shrinks at least as t^(min 2e)
        lo, hi = total ** (-1.0 / min(e2[0], e2[1], e2[2])), 1.0
    else:
        lo, hi = 1.0, math.inf
        for i in range(3):
            if w[i] > 0.0:
                hi = min(hi, w[i] ** (-1.0 / e2[i]))  # that term alone reaches 1 there
    t = hi
    for _ in range(80):
        f = -1.0
        df = 0.0
        for i in range(3):
            if w[i] > 0.0:
                ti = t ** e2[i] * w[i]
                f += ti
                df += e2[i] * ti / t
        if f > 0.0:
            hi = t
        else:
            lo = t
        if abs(f) <= 1e-16 or hi - lo <= 1e-16 * hi:
            break
        tn = t - f / df if df > 0.0 else 0.5 * (lo + hi)
        t = tn if lo < tn < hi else 0.5 * (lo + hi)
    return t


@kernel
def _project(p: NDArray[np.float64], h: NDArray[np.float64], e2: NDArray[np.float64],
            out: NDArray[np.float64], start: float) -> float:
    """A surface point out (3,) near the projection of the outside point p (3,) onto
    {F <= 1}: the Lagrange point at the inner end of a safeguarded Newton search on
    s = log mu (from ``start`` if it lies in the bracket), scaled onto the surface. Returns
    that s, a warm start for a nearby point."""
    a = np.abs(p)
    mu_hi = 0.0
    for i in range(3):
        mu_hi = max(mu_hi, 3.0 * a[i] * h[i] / e2[i])  # every coordinate's term <= 1/3 there
    hi = math.log(mu_hi)
    lo = hi - 41.5  # 18 decades: below it the point is on the surface to rounding
    s = start if lo < start < hi else hi
    outside = True
    for _ in range(MU_STEPS):
        mu = math.exp(s)
        F, dF, outside = -1.0, 0.0, False
        for i in range(3):
            k, q = e2[i] * mu / h[i], e2[i] - 1.0
            u = _coordinate(a[i], h[i], k, q)
            if u >= 1.0:
                outside = True
                break
            if u > 0.0:
                uq = u ** q
                F += uq * u
                # d u / d log mu from h u + k u^q = |p|: -(k u^q) / (h + k q u^(q - 1))
                dF -= e2[i] * uq * (k * uq) / (h[i] + k * q * uq / u)
        if outside or F > 0.0:
            lo = s
        else:
            hi = s
        # close enough: the point is scaled onto the surface below, and the certificate
        # measures what is left
        if hi - lo <= 1e-12 or (not outside and abs(F) <= 1e-10):
            break
        # Newton on log(F + 1), nearly linear in s where the exponents are large
        sn = s - math.log1p(F) * (F + 1.0) / dF if (not outside and dF < 0.0) \
            else 0.5 * (lo + hi)
        s = sn if lo < sn < hi else 0.5 * (lo + hi)
    if outside:  # the last point tried was clipped: take the bracket's inner end
        s = hi
    mu = math.exp(s)
    w = np.empty(3)
    for i in range(3):
        u = min(_coordinate(a[i], h[i], e2[i] * mu / h[i], e2[i] - 1.0), 1.0)
        out[i] = u
        w[i] = u ** e2[i]
    t = _surface_scale(w, e2)
    for i in range(3):
        out[i] = math.copysign(t * out[i] * h[i], p[i])
    return s


@kernel
def _level(x: NDArray[np.float64], h: NDArray[np.float64], e2: NDArray[np.float64]) -> float:
    """F(x) - 1 at x (3,) in the obstacle frame."""
    F = -1.0
    for i in range(3):
        F += abs(x[i] / h[i]) ** e2[i]
    return F


@kernel
def _segment_distance(A: NDArray[np.float64], B: NDArray[np.float64], h: NDArray[np.float64],
                     e2: NDArray[np.float64], tol: float, max_iter: int
                     ) -> tuple[float, float]:
    """Distance [m] from the segment A -> B (3,) to {F <= 1}, all in the obstacle frame, and
    the certificate's gap [m]: the true distance lies in [value, value + gap]. A negative
    value is minus the radial depth of the segment's deepest point (the segment meets the
    set; gap 0)."""
    U = B - A
    uu = U[0] * U[0] + U[1] * U[1] + U[2] * U[2]
    # the segment's point of least F: F is convex along it, bisect on the sign of dF/dlambda
    lo, hi = 0.0, 1.0
    P = np.empty(3)
    for _ in range(LAMBDA_STEPS if uu > 0.0 else 0):
        mid = 0.5 * (lo + hi)
        g = 0.0
        for i in range(3):
            v = (A[i] + mid * U[i]) / h[i]
            if v != 0.0:
                g += e2[i] * abs(v) ** (e2[i] - 1.0) * math.copysign(1.0, v) * U[i] / h[i]
        if g > 0.0:
            hi = mid
        else:
            lo = mid
    lam = 0.5 * (lo + hi) if uu > 0.0 else 0.0
    for i in range(3):
        P[i] = A[i] + lam * U[i]
    if _level(P, h, e2) <= 0.0:  # the axis meets the set: radial depth of its deepest point
        w = np.empty(3)
        for i in range(3):
            w[i] = abs(P[i] / h[i]) ** e2[i]
        if w[0] + w[1] + w[2] == 0.0:  # the centre: the nearest vertex of the axes
            return -min(h[0], h[1], h[2]), 0.0
        t = _surface_scale(w, e2)
        return -(t - 1.0) * math.sqrt(P[0] ** 2 + P[1] ** 2 + P[2] ** 2), 0.0
    xs = np.empty(3)
    n = np.empty(3)
    best_lo, best_hi = 0.0, math.inf
    s = math.nan
    lo, hi = 0.0, 1.0
    lam = 0.0
    for it in range(max_iter):
        if it == 1:
            lam = 1.0
        elif it > 1:
            lam = 0.5 * (lo + hi)
        for i in range(3):
            P[i] = A[i] + lam * U[i]
        s = _project(P, h, e2, xs, s)
        norm = 0.0
        slope = 0.0  # d/dlambda of the distance from P(lambda) to the set, up to |P - x_s|
        d2 = 0.0
        for i in range(3):
            v = xs[i] / h[i]
            n[i] = e2[i] * abs(v) ** (e2[i] - 1.0) * math.copysign(1.0, v) / h[i] if v != 0.0 \
                else 0.0
            norm += n[i] * n[i]
            slope += U[i] * (P[i] - xs[i])
            d2 += (P[i] - xs[i]) ** 2
        norm = math.sqrt(norm)
        ha, hb = 0.0, 0.0
        for i in range(3):
            ha += n[i] * (A[i] - xs[i])
            hb += n[i] * (B[i] - xs[i])
        best_lo = max(best_lo, min(ha, hb) / norm)
        best_hi = min(best_hi, math.sqrt(d2))
        if best_hi - best_lo <= tol or uu == 0.0:
            break
        if it == 0:
            if slope >= 0.0:  # the distance grows from A on: A is the closest point
                hi = 0.0
        elif it == 1:
            if slope <= 0.0:
                lo = 1.0
        elif slope > 0.0:
            hi = lam
        else:
            lo = lam
        if hi - lo <= 0.0:
            lam = lo
    return best_lo, best_hi - best_lo


@kernel
def _capsule_clearances(a: NDArray[np.float64], b: NDArray[np.float64],
                       radii: NDArray[np.float64], center: NDArray[np.float64],
                       rotation: NDArray[np.float64], h: NDArray[np.float64],
                       e2: NDArray[np.float64], tol: float, max_iter: int,
                       value: NDArray[np.float64], gap: NDArray[np.float64]) -> None:
    """Clearance [m] of capsules a -> b (K, 3) with radii (K,) to one hyperquadric (centre (3,),
    rotation (3, 3) local -> world, semi-axes h (3,), exponents times 2 e2 (3,)): value (K,) is
    the distance minus the radius, gap (K,) its certificate's gap."""
    A = np.empty(3)
    B = np.empty(3)
    for k in range(a.shape[0]):
        for i in range(3):  # R^T (x - c)
            A[i] = 0.0
            B[i] = 0.0
            for j in range(3):
                A[i] += rotation[j, i] * (a[k, j] - center[j])
                B[i] += rotation[j, i] * (b[k, j] - center[j])
        d, g = _segment_distance(A, B, h, e2, tol, max_iter)
        value[k] = d - radii[k]
        gap[k] = g


def capsule_clearance(a: NDArray[np.float64], b: NDArray[np.float64], radii: NDArray[np.float64],
                      obstacle: Hyperquadric, tol: float = TOLERANCE
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Clearance [m] of capsules a -> b (K, 3) with radii (K,) to ``obstacle``, and each
    value's certificate gap (K,) [m]: the true clearance lies in [value, value + gap], gap <=
    ``tol`` unless the search ran out of steps (then the value is still a lower bound)."""
    a = np.ascontiguousarray(a, dtype=float)
    b = np.ascontiguousarray(b, dtype=float)
    value, gap = np.empty(len(a)), np.empty(len(a))
    _capsule_clearances(a, b, np.ascontiguousarray(radii, dtype=float), obstacle.center,
                        np.ascontiguousarray(obstacle.rotation), obstacle.semi_axes,
                        2.0 * obstacle.exponents, tol, MAX_ITERATIONS, value, gap)
    return value, gap
