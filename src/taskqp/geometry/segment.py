"""Minimum pseudo-distance over link segments, all link x obstacle pairs at once (eqs. 3-9).

A link is the segment A_i B_i with radius r_i. Along it, M(lambda) = N + lambda U with N = A_i - c
and U = B_i - A_i in the obstacle frame (eq. 4, with U read as B_i - A_i). For a quadric
(m = n = p = 1) S(lambda) is a parabola and its minimiser has the closed form (eqs. 5-6)

    lambda* = -(U^T W N) / (U^T W U),   W = diag(1/h^2),

clamped to [0, 1] (eqs. 7-8: lambda* <= 0 gives A_i, lambda* >= 1 gives B_i). For higher
exponents S(lambda) is still convex (a sum of |affine|^(2k), 2k >= 2), so dS/dlambda is monotone
and a vectorised bisection on its sign, finished by Newton steps, finds the minimiser.

The closest point's gradient ``grad`` is dS/dx there; by the envelope theorem the derivative of
the segment minimum with respect to the joints is grad^T J_p, with J_p the Jacobian of the
material point at lambda* (lambda* held fixed).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from .hyperquadric import Hyperquadric

BISECTION_STEPS = 20  # bracket the minimiser of a non-quadric obstacle to 1e-6 ...
NEWTON_STEPS = 5  # ... then converge quadratically (safeguarded)


@dataclass
class PairState:
    """Per-pair results of one evaluation; L links, O obstacles.

    Attributes:
        S: (L, O) minimum pseudo-distance of each link to each obstacle (eq. 7).
        lam: (L, O) position lambda* of the minimiser along each segment, in [0, 1] (eq. 8).
        point: (L, O, 3) the minimising point q_c in the world frame [m].
        grad: (L, O, 3) dS/dx at that point [1/m].
    """

    S: NDArray[np.float64]
    lam: NDArray[np.float64]
    point: NDArray[np.float64]
    grad: NDArray[np.float64]

    def min_per_obstacle(self) -> NDArray[np.float64]:
        """(O,) minimum over links (eq. 9)."""
        return self.S.min(axis=0)


class PairField:
    """Pseudo-distance field of a fixed set of obstacles seen by links of fixed radii.

    Everything that depends only on the radii and the obstacles (inflated semi-axes, weights,
    exponents, rotations) is computed once here, so that :meth:`evaluate` does only the
    per-cycle arithmetic.

    Args:
        obstacles: the O obstacles.
        radii: (L,) link radii [m].
    """

    def __init__(self, obstacles: Sequence[Hyperquadric], radii: NDArray[np.float64]) -> None:
        self.obstacles = list(obstacles)
        self.radii = np.asarray(radii, dtype=float)
        L, O = len(self.radii), len(self.obstacles)
        self.n_links, self.n_obstacles = L, O
        if O == 0:
            self.center = np.zeros((0, 3))
            self.rotation = np.zeros((0, 3, 3))
            self.H = np.zeros((L, 0, 3))
            self.expo = np.ones((0, 3))
            self.quadric = np.zeros(0, bool)
        else:
            self.center = np.stack([o.center for o in self.obstacles])  # (O, 3)
            self.rotation = np.stack([o.rotation for o in self.obstacles])  # (O, 3, 3)
            self.H = np.stack([o.inflated_axes(self.radii) for o in self.obstacles], axis=1)
            self.expo = np.stack([o.exponents for o in self.obstacles])  # (O, 3)
            self.quadric = np.array([o.is_quadric for o in self.obstacles])
        self.W = 1.0 / self.H**2  # (L, O, 3)
        self.axis_aligned = bool(np.all(self.rotation == np.eye(3)))
        self.all_quadric = bool(np.all(self.quadric))
        self._hq = np.flatnonzero(~self.quadric)  # obstacles that need the 1-D search

    # -- frames ---------------------------------------------------------------------------
    def _to_local(self, v: NDArray[np.float64]) -> NDArray[np.float64]:
        """(L, O, 3) world vectors -> obstacle frames."""
        if self.axis_aligned:
            return v
        return np.einsum("loi,oij->loj", v, self.rotation)

    def _to_world(self, v: NDArray[np.float64]) -> NDArray[np.float64]:
        if self.axis_aligned:
            return v
        return np.einsum("loj,oij->loi", v, self.rotation)

    # -- evaluation -----------------------------------------------------------------------
    def evaluate(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> PairState:
        """All L x O pairs for segments a (L, 3) -> b (L, 3)."""
        if self.axis_aligned and self.all_quadric:
            return self._evaluate_aligned_quadrics(a, b)
        N = self._to_local(a[:, None, :] - self.center[None, :, :])  # eq. 4: N, (L, O, 3)
        d = (b - a)[:, None, :]  # eq. 4: U = B_i - A_i, (L, 1, 3)
        U = d if self.axis_aligned else np.einsum("lxi,oij->loj", d, self.rotation)
        UW = U * self.W
        num = (UW * N).sum(axis=-1)
        den = (UW * U).sum(axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            lam = np.where(den > 0, -num / den, 0.0)  # eq. 6
        np.clip(lam, 0.0, 1.0, out=lam)  # eqs. 7-8
        if not self.all_quadric:
            Ub = np.broadcast_to(U, N.shape)[:, self._hq]
            lam[:, self._hq] = self._bisect(N[:, self._hq], Ub, self._hq)
        u = N + lam[..., None] * U  # eq. 8: q_c in the obstacle frame
        if self.all_quadric:
            uW = u * self.W
            S = (uW * u).sum(axis=-1) - 1.0  # eq. 2 / eq. 10
            g_local = 2.0 * uW
        else:
            S, g_local = self._general(u)
        point = self._to_world(u) + self.center[None]
        return PairState(S=S, lam=lam, point=point, grad=self._to_world(g_local))

    def _evaluate_aligned_quadrics(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> PairState:
        """Fast path: spheres and axis-aligned ellipsoids (the common case)."""
        W = self.W
        N = a[:, None, :] - self.center[None, :, :]  # eq. 4: N
        U = (b - a)[:, None, :]  # eq. 4: U
        UW = U * W
        den = (UW * U).sum(axis=-1)
        lam = -(UW * N).sum(axis=-1) / np.maximum(den, 1e-300)  # eq. 6
        np.clip(lam, 0.0, 1.0, out=lam)  # eqs. 7-8
        u = N + lam[..., None] * U  # eq. 8
        uW = u * W
        S = (uW * u).sum(axis=-1) - 1.0  # eq. 2
        return PairState(S=S, lam=lam, point=u + self.center[None], grad=2.0 * uW)

    def _general(self, u: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        s = u / self.H
        e2 = 2.0 * self.expo[None]
        a = np.abs(s)
        S = np.sum(a**e2, axis=-1) - 1.0  # eq. 1
        g = e2 * a ** (e2 - 1.0) * np.sign(s) / self.H
        return S, g

    def _bisect(
        self, N: NDArray[np.float64], U: NDArray[np.float64], idx: NDArray[np.intp]
    ) -> NDArray[np.float64]:
        """Minimiser of the convex S(lambda) on [0, 1] from the monotone slope dS/dlambda:
        bisection to a 1e-6 bracket, then Newton steps kept inside it (a step that leaves the
        bracket is replaced by bisection)."""
        H = self.H[:, idx]
        e2 = 2.0 * self.expo[idx][None]
        V = U / H

        def slopes(lam: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
            s = N / H + lam[..., None] * V
            a = np.abs(s)
            d1 = np.sum(e2 * a ** (e2 - 1.0) * np.sign(s) * V, axis=-1)
            d2 = np.sum(e2 * (e2 - 1.0) * a ** (e2 - 2.0) * V * V, axis=-1)
            return d1, d2

        d0, _ = slopes(np.zeros(N.shape[:2]))
        d1, _ = slopes(np.ones(N.shape[:2]))
        lo, hi = np.zeros(N.shape[:2]), np.ones(N.shape[:2])
        for _ in range(BISECTION_STEPS):  # shrink the bracket to 2^-20 of the segment
            mid = 0.5 * (lo + hi)
            pos = slopes(mid)[0] > 0
            hi = np.where(pos, mid, hi)
            lo = np.where(pos, lo, mid)
        lam = 0.5 * (lo + hi)
        for _ in range(NEWTON_STEPS):  # then Newton, kept inside the bracket
            g1, g2 = slopes(lam)
            pos = g1 > 0
            hi = np.where(pos, lam, hi)
            lo = np.where(pos, lo, lam)
            with np.errstate(divide="ignore", invalid="ignore"):
                step = lam - g1 / g2
            ok = (g2 > 0) & (step > lo) & (step < hi)
            lam = np.where(ok, step, 0.5 * (lo + hi))
        lam = np.where(d0 >= 0, 0.0, lam)
        return np.where(d1 <= 0, 1.0, lam)

    def at_points(
        self, x: NDArray[np.float64], link: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """S (P, O) and dS/dx (P, O, 3) at points x (P, 3) inflated by link ``link``'s radius."""
        if self.axis_aligned and self.all_quadric:
            u = x[:, None, :] - self.center[None]
            uW = u * self.W[link][None]
            return (uW * u).sum(axis=-1) - 1.0, 2.0 * uW  # eq. 2
        u = self._to_local(x[:, None, :] - self.center[None])
        H = np.broadcast_to(self.H[link][None], u.shape)
        if self.all_quadric:
            W = 1.0 / H**2
            return np.einsum("lok,lok->lo", u * W, u) - 1.0, self._to_world(2.0 * u * W)
        s = u / H
        e2 = 2.0 * self.expo[None]
        a = np.abs(s)
        S = np.sum(a**e2, axis=-1) - 1.0
        return S, self._to_world(e2 * a ** (e2 - 1.0) * np.sign(s) / H)
