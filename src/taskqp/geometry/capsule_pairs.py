"""Distances between the robot's own capsules, every checked pair at once (self-collision).

Capsule i is the segment A_i B_i with radius r_i. Between two segments, the closest points are
P = A_i + s (B_i - A_i) and Q = A_j + t (B_j - A_j) with (s, t) the minimiser over [0, 1]^2 of
|P - Q|^2, a convex quadratic; the closed form (Ericson, *Real-Time Collision Detection*,
5.1.9) solves the unconstrained 2 x 2 system, clamps s, recomputes t for it, and clamps t and
then s again. The pair's clearance is

    c = |P - Q| - r_i - r_j   [m],

negative when the capsules overlap. By the envelope theorem its derivative with respect to the
joints is the derivative at (s, t) held fixed:

    dc/dq = n^T (J_P - J_Q),   n = (P - Q) / |P - Q|,
    J_P = (1 - s) J_A_i + s J_B_i,   J_Q = (1 - t) J_A_j + t J_B_j,

(where the minimiser is not unique, parallel segments, any one gives the same distance and a
valid one-sided derivative). Where the segments cross (|P - Q| = 0) n is undefined and is set
to zero: the row is then 0 <= rate * c < 0, infeasible, and the QP's ladder takes over.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..kernels import kernel

EPS = 1e-12  # [m^2] a segment shorter than 1 um is a point


@dataclass
class SelfPairState:
    """Every checked pair of one evaluation (P pairs).

    Attributes:
        clearance: (P,) |P - Q| - r_i - r_j [m].
        s, t: (P,) the closest points' positions along capsule i and capsule j, in [0, 1].
        p, q: (P, 3) the closest points on the two axes [m].
        normal: (P, 3) unit vector from q to p (zero where the axes cross).
        low: the least clearance [m] (inf without pairs; NaN clearances left out).
    """

    clearance: NDArray[np.float64]
    s: NDArray[np.float64]
    t: NDArray[np.float64]
    p: NDArray[np.float64]
    q: NDArray[np.float64]
    normal: NDArray[np.float64]
    low: float = math.inf


def evaluate(a: NDArray[np.float64], b: NDArray[np.float64], first: NDArray[np.int64],
             second: NDArray[np.int64], radius: NDArray[np.float64],
             out: SelfPairState | None = None) -> SelfPairState:
    """The pairs (first[k], second[k]) (P,) of capsules with endpoints a, b (L, 3) [m] and
    radii (L,) [m]: new arrays, or ``out``'s, written over and returned (its arrays writable,
    of P pairs: a cycle's buffers, :class:`taskqp.state.CycleState`)."""
    if out is None:
        P = first.shape[0]
        out = SelfPairState(np.empty(P), np.empty(P), np.empty(P), np.empty((P, 3)),
                            np.empty((P, 3)), np.empty((P, 3)))
    out.low = _pairs(a, b, first, second, radius, out.clearance, out.s, out.t, out.p, out.q,
                     out.normal)
    return out


@kernel
def _clamp01(x):
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


@kernel
def _pairs(a, b, first, second, radius, clear, ss, ts, ps, qs, ns):
    """Every pair's clearance, s, t, p, q and normal, written into clear, ss, ts (P,) and
    ps, qs, ns (P, 3) (every entry): Ericson's closest points of two segments (module
    docstring); returns the least clearance. Arrays handed back from a kernel cost ~0.2 us
    each to box (benchmarks.boundary); these are the cycle's own buffers."""
    P = first.shape[0]
    low = np.inf
    for k in range(P):
        i, j = first[k], second[k]
        d1 = b[i] - a[i]
        d2 = b[j] - a[j]
        r = a[i] - a[j]
        A = d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2]
        E = d2[0] * d2[0] + d2[1] * d2[1] + d2[2] * d2[2]
        F = d2[0] * r[0] + d2[1] * r[1] + d2[2] * r[2]
        if A <= EPS and E <= EPS:
            s, t = 0.0, 0.0
        elif A <= EPS:
            s, t = 0.0, _clamp01(F / E)
        else:
            C = d1[0] * r[0] + d1[1] * r[1] + d1[2] * r[2]
            if E <= EPS:
                s, t = _clamp01(-C / A), 0.0
            else:
                B = d1[0] * d2[0] + d1[1] * d2[1] + d1[2] * d2[2]
                den = A * E - B * B
                s = _clamp01((B * F - C * E) / den) if den > EPS * A * E else 0.0
                t = (B * s + F) / E
                if t < 0.0:
                    t, s = 0.0, _clamp01(-C / A)
                elif t > 1.0:
                    t, s = 1.0, _clamp01((B - C) / A)
        dist2 = 0.0
        for m in range(3):
            ps[k, m] = a[i, m] + s * d1[m]
            qs[k, m] = a[j, m] + t * d2[m]
            dm = ps[k, m] - qs[k, m]
            ns[k, m] = dm
            dist2 += dm * dm
        dist = np.sqrt(dist2)
        if dist > 0.0:
            for m in range(3):
                ns[k, m] /= dist
        clear[k] = dist - radius[i] - radius[j]
        if clear[k] < low:
            low = clear[k]
        ss[k], ts[k] = s, t
    return low
