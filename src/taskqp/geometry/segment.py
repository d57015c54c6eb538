"""Minimum pseudo-distance over link segments, all link x obstacle pairs at once (eqs. 3-9).

A link is the segment A_i B_i with radius r_i. Along it, M(lambda) = N + lambda U with N = A_i - c
and U = B_i - A_i in the obstacle frame (eq. 4, with U read as B_i - A_i). For a quadric
(m = n = p = 1) S(lambda) is a parabola and its minimiser has the closed form (eqs. 5-6)

    lambda* = -(U^T W N) / (U^T W U),   W = diag(1/h^2),

clamped to [0, 1] (eqs. 7-8: lambda* <= 0 gives A_i, lambda* >= 1 gives B_i). For higher
exponents F(lambda), eq. 1's sum, is still convex (a sum of |affine|^(2k), 2k >= 2), so its
slope is monotone and a bisection on its sign, finished by Newton steps, finds the minimiser;
S = F^(1/e_max) - 1 (geometry.hyperquadric) has the same one.

The closest point's gradient ``grad`` is dS/dx there; by the envelope theorem the derivative of
the segment minimum with respect to the joints is grad^T J_p, with J_p the Jacobian of the
material point at lambda* (lambda* held fixed).

Broad phase (``reach``): a pair that cannot have S below ``reach`` is not searched. The set
S <= s of an inflated shape lies in a ball about its centre: radius h_max sqrt(1 + s) for a
quadric (S = sum u_i^2 / h_i^2 - 1 >= |u|^2 / h_max^2 - 1), |h| (1 + s)^(k/2) for exponents
e_i with k = e_max / e_min (each term of F is at most F = (1 + S)^e_max, so
|u_i| <= h_i (1 + s)^(e_max / (2 e_i)); for s < 0 the power is at most 1/2). A point at distance
d from the centre therefore has S >= (d / rho)^p - 1 with rho that ball's radius at s = 0 and
p = 2 / k (p = 2 where d < rho). The bound is taken first at the distance from the centre to
the box around every segment, once per obstacle, then at the distance to the pair's own
segment; a pair whose bound is at least ``reach`` gets that bound as its S, its lambda* 0,
its point A_i, a zero gradient and ``exact`` False (docs/benchmarks.md, "Broad phase").
First of all, an obstacle whose bound at the box with the largest of its links' balls is
at least ``reach`` gets that one bound for every link: among many obstacles most are such,
and their pairs cost a few stores each (a bounded pair's lambda* and gradient, already 0 in
the arrays of the last evaluation, are not written again).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ..kernels import kernel
from .hyperquadric import Hyperquadric

BISECTION_STEPS = 20  # bracket the minimiser of a non-quadric obstacle to 1e-6 ...
NEWTON_STEPS = 5  # ... then converge quadratically (safeguarded)


class Poses(Protocol):
    """What the field reads of a world (:class:`taskqp.world.World` is one)."""

    shapes: list[Hyperquadric]
    center: NDArray[np.float64]
    rotation: NDArray[np.float64]
    aligned: NDArray[np.bool_]


@dataclass
class PairState:
    """Per-pair results of one evaluation; L links, O obstacles.

    Attributes:
        S: (L, O) minimum pseudo-distance of each link to each obstacle (eq. 7).
        lam: (L, O) position lambda* of the minimiser along each segment, in [0, 1] (eq. 8).
        point: (L, O, 3) the minimising point q_c in the world frame [m].
        grad: (L, O, 3) dS/dx at that point [1/m].
        S_min: (O,) the minimum over links of S (eq. 9).
        exact: (L, O) False where the broad phase skipped the pair: its S is then a lower
            bound at or above the evaluation's ``reach`` (module docstring), its gradient 0.
        skipped: how many pairs the broad phase skipped.
        S_low: the least S of all (S_min.min(); inf without pairs).

    Every S below the evaluation's ``reach`` is exact, and so is every S_min below it.
    """

    S: NDArray[np.float64]
    lam: NDArray[np.float64]
    point: NDArray[np.float64]
    grad: NDArray[np.float64]
    S_min: NDArray[np.float64]
    exact: NDArray[np.bool_]
    skipped: int
    S_low: float = math.inf


class PairField:
    """Pseudo-distance field of a world's obstacles seen by links of fixed radii.

    Everything that depends only on the radii and the obstacles' shapes (inflated semi-axes,
    exponents) is computed once here; the poses are read from the world's arrays at every
    evaluation, so an obstacle moved with :meth:`World.set_pose` is seen at the next call and
    nothing is rebuilt. :meth:`evaluate` is one compiled loop over the pairs
    (:mod:`taskqp.kernels`), closed form for quadrics, bisection + Newton for the others.

    Args:
        world: the obstacles (a :class:`~taskqp.world.World`).
        radii: (L,) link radii [m].
    """

    def __init__(self, world: Poses, radii: NDArray[np.float64]) -> None:
        self.world = world
        self.radii = np.asarray(radii, dtype=float)
        shapes = world.shapes
        L, n_obs = len(self.radii), len(shapes)
        self.n_links, self.n_obstacles = L, n_obs
        if n_obs == 0:
            self.H = np.zeros((L, 0, 3))
            self.expo = np.ones((0, 3))
            self.quadric = np.zeros(0, bool)
        else:
            self.H = np.stack([o.inflated_axes(self.radii) for o in shapes], axis=1)
            self.expo = np.stack([o.exponents for o in shapes])  # (O, 3)
            self.quadric = np.array([o.is_quadric for o in shapes])
        self.H = np.ascontiguousarray(self.H, dtype=np.float64)  # (L, O, 3) for the kernels
        self.W = 1.0 / self.H**2  # (L, O, 3): the quadric weights of eq. 2
        # the broad phase's balls (module docstring): radius rho (L, O) [m] of the ball that
        # holds S <= 0, and the power p (O,) of S >= (d / rho)^p - 1 beyond it
        self.ball = np.where(self.quadric[None, :], self.H.max(axis=2),
                             np.linalg.norm(self.H, axis=2))
        self.power = 2.0 * self.expo.min(axis=1) / self.expo.max(axis=1)
        # (O,) 1 / the largest of each obstacle's balls squared: the bound for every link at once
        self.far = 1.0 / self.ball.max(axis=0, initial=0.0) ** 2 if L else np.zeros(n_obs)
        self._bounds: dict[tuple[str, float], NDArray[np.float64]] = {}

    # -- margins --------------------------------------------------------------------------
    def margin_bounds(self, margin: float) -> NDArray[np.float64]:
        """(L, O) the S below which no pair may go for its link's surface to stay ``margin``
        [m] clear of the obstacle's (computed once per margin; docs/geometry.md).

        For an obstacle Omega containing the ball of radius h_min about its centre (every
        hyperquadric with exponents >= 1 does), the scaled copy c + s (Omega - c) contains the
        Minkowski sum of Omega and the ball of radius (s - 1) h_min. With S = F^(1/e_max) - 1,
        the set S <= c of the inflated shape contains its copy scaled by sqrt(1 + c), and the
        inflated shape is Omega scaled by k = 1 + r / h_min ("scaled") or contains Omega and
        the ball h_min + r ("axes"). S >= c therefore keeps the axis r + margin away when

            scaled:  k sqrt(1 + c) = 1 + (r + margin) / h_min
            axes:    sqrt(1 + c) = 1 + (r + margin) / (h_min + r)   (spheres: exact, below)

        For a sphere either gives ((R_s + margin) / R_s)^2 - 1, exact: S = c there is a
        clearance of exactly ``margin``."""
        return self._cached(("margin", float(margin)), lambda: self._margin_bounds(margin))

    def guaranteed_margins(self, bounds: NDArray[np.float64]) -> NDArray[np.float64]:
        """(L, O) the clearance [m] that S >= bounds (L, O) guarantees each pair: the inverse
        of :meth:`margin_bounds` (negative where a bound guarantees no clearance at all)."""
        out = np.empty((self.n_links, self.n_obstacles))
        r = self.radii
        for j, o in enumerate(self.world.shapes):
            h_min = float(o.semi_axes.min())
            root = np.sqrt(1.0 + np.maximum(bounds[:, j], -1.0))
            if o.is_sphere or o.inflation == "scaled":
                out[:, j] = (1.0 + r / h_min) * root * h_min - h_min - r
            else:
                out[:, j] = (root - 1.0) * (h_min + r) - r
        return out

    def uniform_bounds(self, bound: float) -> NDArray[np.float64]:
        """(L, O) filled with ``bound``: one S bound for every pair (eq. 11's d^2)."""
        return self._cached(("bound", float(bound)),
                            lambda: np.full((self.n_links, self.n_obstacles), float(bound)))

    def _cached(self, key: tuple[str, float], make: Callable[[], NDArray[np.float64]]
                ) -> NDArray[np.float64]:
        got = self._bounds.get(key)
        if got is None:
            got = self._bounds[key] = np.ascontiguousarray(make(), dtype=np.float64)
        return got

    def _margin_bounds(self, margin: float) -> NDArray[np.float64]:
        out = np.empty((self.n_links, self.n_obstacles))
        r = self.radii
        for j, o in enumerate(self.world.shapes):
            h_min = float(o.semi_axes.min())
            if o.is_sphere or o.inflation == "scaled":
                s = (1.0 + (r + margin) / h_min) / (1.0 + r / h_min)
            else:
                s = 1.0 + (r + margin) / (h_min + r)
            out[:, j] = s**2 - 1.0
        return out

    # -- evaluation -----------------------------------------------------------------------
    def evaluate(self, a: NDArray[np.float64], b: NDArray[np.float64],
                 reach: float = math.inf, out: PairState | None = None) -> PairState:
        """All L x O pairs for segments a (L, 3) -> b (L, 3) [m], at the world's poses; a
        pair that cannot come below ``reach`` in S is bounded, not searched (module
        docstring; inf: every pair searched). S, lam, point, grad and exact are new arrays,
        or ``out``'s written over (writable, of L x O pairs: a cycle's buffers,
        :class:`taskqp.state.CycleState`, or an earlier evaluation's: a bounded pair's lam and
        grad are not written again, they are 0 already); S_min is new either way."""
        L, n_obs = self.n_links, self.n_obstacles
        if out is None:  # (exact False with lam and grad 0: what the kernel may leave alone)
            out = PairState(np.empty((L, n_obs)), np.zeros((L, n_obs)),
                            np.empty((L, n_obs, 3)), np.zeros((L, n_obs, 3)), np.empty(0),
                            np.zeros((L, n_obs), dtype=np.bool_), 0)
        w = self.world
        S_min, skipped, S_low = _pairs(
            np.ascontiguousarray(a, dtype=np.float64), np.ascontiguousarray(b, dtype=np.float64),
            w.center, w.rotation, w.aligned, self.H, self.W, self.expo, self.quadric,
            BISECTION_STEPS, NEWTON_STEPS, float(reach), self.ball, self.far, self.power, out.S,
            out.lam, out.point, out.grad, out.exact)
        return PairState(out.S, out.lam, out.point, out.grad, S_min, out.exact, skipped, S_low)

    def search_arrays(self) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                     NDArray[np.bool_], NDArray[np.float64],
                                     NDArray[np.float64], NDArray[np.float64],
                                     NDArray[np.bool_]]:
        """(center, rotation, aligned, H, W, expo, quadric): the world's poses and this
        field's shapes, as :meth:`along`'s kernel reads them (for a kernel that searches
        along links itself, PseudoDistance's rows near an obstacle)."""
        w = self.world
        return w.center, w.rotation, w.aligned, self.H, self.W, self.expo, self.quadric

    def along(self, a: NDArray[np.float64], b: NDArray[np.float64],
              pairs: NDArray[np.int64], lams: NDArray[np.float64]
              ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """S (k, n), the points (k, n, 3) [m] and dS/dx there (k, n, 3) at the positions
        lams (n,) along the link of each pair (flat indices link * O + obstacle, (k,))."""
        return _along(np.ascontiguousarray(a, dtype=np.float64),
                      np.ascontiguousarray(b, dtype=np.float64), *self.search_arrays(), pairs,
                      lams)

    def at_points(
        self, x: NDArray[np.float64], link: int, reach: float = math.inf
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """S (P, O) and dS/dx (P, O, 3) at points x (P, 3) inflated by link ``link``'s radius;
        where the ball bound at the point's distance from an obstacle's centre is at least
        ``reach``, S is that bound and dS/dx 0 (module docstring; inf: every value exact)."""
        x = np.ascontiguousarray(x, dtype=np.float64).reshape(-1, 3)
        w = self.world
        return _points(x, w.center, w.rotation, w.aligned, self.H[link], self.W[link],
                       self.expo, self.quadric, float(reach), self.ball[link], self.power)


# -- kernels: one pair at a time, compiled (taskqp.kernels) ------------------------------------
# Helpers called inside the loops take scalars, or whole arrays and an index (_local, _world,
# _ball_bound); the quadric branch is written out in each loop. A helper kernel called with
# array views (h[li, o], rotation[o]) is not inlined by numba and cost ~110 ns a call, more
# than the pair itself (docs/benchmarks.md, "Broad phase, and what 1000 obstacles ...").

@kernel
def _value(u, h, e, grad):
    """S at u (3,) in the obstacle frame of a non-quadric hyperquadric, dS/du into grad
    (quadrics take the closed form inside the pair kernels).

    S = F^(1/e_max) - 1 with F = sum |u_i/h_i|^(2 e_i) (eq. 1's sum; see the hyperquadric
    module for why it is normalised), computed through logarithms so that a far point of a
    steep shape neither overflows nor loses its gradient."""
    emax = max(e[0], e[1], e[2])
    lmax = -np.inf
    for i in range(3):
        ai = abs(u[i] / h[i])
        grad[i] = 2.0 * e[i] * np.log(ai) if ai > 0.0 else -np.inf  # log of each term
        lmax = max(lmax, grad[i])
    if lmax == -np.inf:  # the centre
        for i in range(3):
            grad[i] = 0.0
        return -1.0
    total = 0.0
    for i in range(3):
        total += np.exp(grad[i] - lmax)
    logF = lmax + np.log(total)
    scale = logF / emax - logF  # log of F^(1/e_max - 1)
    for i in range(3):
        si = u[i] / h[i]
        ai = abs(si)
        if ai > 0.0:
            # (1/e_max) F^(1/e_max - 1) 2 e_i |s_i|^(2 e_i - 1) sign(s_i) / h_i
            grad[i] = (2.0 * e[i] / emax) * np.exp(scale + (2.0 * e[i] - 1.0) * np.log(ai)) \
                * np.sign(si) / h[i]
        else:
            grad[i] = 0.0
    return np.exp(logF / emax) - 1.0


@kernel
def _slope(N, U, lam, h, e):
    """dF/dlambda and d2F/dlambda2 at lambda along N + lambda U (obstacle frame), both divided
    by one positive factor (the largest term's) so that neither overflows: their signs and
    their ratio, all the minimiser needs, are F's."""
    lmax = -np.inf
    for i in range(3):
        ai = abs((N[i] + lam * U[i]) / h[i])
        e2 = 2.0 * e[i]
        if ai > 0.0:
            lmax = max(lmax, (e2 - 1.0) * np.log(ai), (e2 - 2.0) * np.log(ai))
        elif e2 == 2.0:
            lmax = max(lmax, 0.0)
    if lmax == -np.inf:
        lmax = 0.0
    d1 = 0.0
    d2 = 0.0
    for i in range(3):
        si = (N[i] + lam * U[i]) / h[i]
        vi = U[i] / h[i]
        ai = abs(si)
        e2 = 2.0 * e[i]
        if ai > 0.0:
            la = np.log(ai)
            d1 += e2 * np.exp((e2 - 1.0) * la - lmax) * np.sign(si) * vi
            d2 += e2 * (e2 - 1.0) * np.exp((e2 - 2.0) * la - lmax) * vi * vi
        elif e2 == 2.0:
            d2 += 2.0 * np.exp(-lmax) * vi * vi
    return d1, d2


@kernel
def _minimiser(N, U, h, e, bisection_steps, newton_steps):
    """lambda* in [0, 1] minimising S(N + lambda U) for a non-quadric hyperquadric."""
    # F(lambda), and with it S, is convex: its slope is monotone. Bisection on the slope's sign to a
    # 2^-20 bracket, then Newton steps kept inside the bracket (safeguarded).
    if _slope(N, U, 0.0, h, e)[0] >= 0.0:
        return 0.0
    if _slope(N, U, 1.0, h, e)[0] <= 0.0:
        return 1.0
    lo, hi = 0.0, 1.0
    for _ in range(bisection_steps):
        mid = 0.5 * (lo + hi)
        if _slope(N, U, mid, h, e)[0] > 0.0:
            hi = mid
        else:
            lo = mid
    lam = 0.5 * (lo + hi)
    for _ in range(newton_steps):
        g1, g2 = _slope(N, U, lam, h, e)
        if g1 > 0.0:
            hi = lam
        else:
            lo = lam
        step = lam - g1 / g2 if g2 > 0.0 else -1.0
        lam = step if lo < step < hi else 0.5 * (lo + hi)
    return lam


@kernel
def _local(R, o, x, y, z):
    """R[o]^T (x, y, z): a world vector in obstacle o's frame (R (O, 3, 3))."""
    return (R[o, 0, 0] * x + R[o, 1, 0] * y + R[o, 2, 0] * z,
            R[o, 0, 1] * x + R[o, 1, 1] * y + R[o, 2, 1] * z,
            R[o, 0, 2] * x + R[o, 1, 2] * y + R[o, 2, 2] * z)


@kernel
def _world(R, o, x, y, z):
    """R[o] (x, y, z): a vector in obstacle o's frame in the world frame (R (O, 3, 3))."""
    return (R[o, 0, 0] * x + R[o, 0, 1] * y + R[o, 0, 2] * z,
            R[o, 1, 0] * x + R[o, 1, 1] * y + R[o, 1, 2] * z,
            R[o, 2, 0] * x + R[o, 2, 1] * y + R[o, 2, 2] * z)


@kernel
def _ball_bound(d, rho, p):
    """The lower bound on S at distance d [m] from an obstacle's centre whose S <= 0 lies in
    the ball of radius rho [m], p = 2 e_min / e_max (module docstring)."""
    x = d / rho
    if x < 1.0 or p == 2.0:
        return x * x - 1.0
    return x**p - 1.0


@kernel
def _ball_bound_sq(d2, w, p):
    """:func:`_ball_bound` from the squared distance d2 [m^2] and w = 1 / rho^2 [1/m^2]: no
    square root, for a loop over many obstacles that rules most of them out."""
    x2 = d2 * w
    if x2 < 1.0 or p == 2.0:
        return x2 - 1.0
    return x2 ** (0.5 * p) - 1.0


@kernel
def _pairs(a, b, center, rotation, aligned, H, W, expo, quadric, bisection_steps, newton_steps,
           reach, ball, far, power, S, lam, point, grad, exact):
    """S (L, O), lambda* (L, O), closest point (L, O, 3), dS/dx there (L, O, 3) and exact
    (L, O), written into the arrays given (every entry; a pair that ``exact`` says False on
    entry must have lambda* and dS/dx 0 already, as this kernel leaves a bounded pair, and
    is not written again); returns the minimum over links (O,), the number of pairs skipped
    and the least S (inf without pairs). W (L, O, 3) = 1 / H^2; aligned (O,): the
    obstacle's frame is the world's; pairs whose bound at the balls ball (L, O), power (O,)
    is at least reach are bounded, not searched, and an obstacle whose bound at the largest
    of its balls (far (O,) = 1 / that radius^2) is at least reach is bounded for every link
    at once (module docstring). (The outputs are the caller's: each array a kernel hands
    back costs ~0.2 us to box.)"""
    L, n_obs = a.shape[0], center.shape[0]
    S_min = np.full(n_obs, np.inf)
    skipped = 0
    N = np.empty(3)
    U = np.empty(3)
    u = np.empty(3)
    g = np.empty(3)
    broad = reach < np.inf and L > 0
    d_box = np.zeros(n_obs)  # each centre's distance to the box around every segment [m]
    rest = np.arange(n_obs)  # the obstacles not bounded for every link at once, first n_rest
    n_rest = n_obs
    if broad:
        lo0, lo1, lo2 = np.inf, np.inf, np.inf
        hi0, hi1, hi2 = -np.inf, -np.inf, -np.inf
        for li in range(L):
            lo0, hi0 = min(lo0, a[li, 0], b[li, 0]), max(hi0, a[li, 0], b[li, 0])
            lo1, hi1 = min(lo1, a[li, 1], b[li, 1]), max(hi1, a[li, 1], b[li, 1])
            lo2, hi2 = min(lo2, a[li, 2], b[li, 2]), max(hi2, a[li, 2], b[li, 2])
        n_rest = 0
        for o in range(n_obs):
            c0, c1, c2 = center[o, 0], center[o, 1], center[o, 2]
            e0 = max(lo0 - c0, 0.0, c0 - hi0)
            e1 = max(lo1 - c1, 0.0, c1 - hi1)
            e2 = max(lo2 - c2, 0.0, c2 - hi2)
            d2 = e0 * e0 + e1 * e1 + e2 * e2
            bound = _ball_bound_sq(d2, far[o], power[o])  # at the largest ball
            if bound >= reach:  # no link can come below reach: one bound for the column
                for li in range(L):
                    S[li, o] = bound
                    if exact[li, o]:  # (a bounded pair's lambda* and gradient are 0 already)
                        lam[li, o], exact[li, o] = 0.0, False
                        grad[li, o, 0], grad[li, o, 1], grad[li, o, 2] = 0.0, 0.0, 0.0
                    point[li, o, 0], point[li, o, 1], point[li, o, 2] = (
                        a[li, 0], a[li, 1], a[li, 2])
                S_min[o] = bound
                skipped += L
            else:
                d_box[o] = np.sqrt(d2)
                rest[n_rest] = o
                n_rest += 1
    for li in range(L):
        a0, a1, a2 = a[li, 0], a[li, 1], a[li, 2]
        v0, v1, v2 = b[li, 0] - a0, b[li, 1] - a1, b[li, 2] - a2  # B - A, world frame
        vv = v0 * v0 + v1 * v1 + v2 * v2
        for j in range(n_rest):
            o = rest[j]
            c0, c1, c2 = center[o, 0], center[o, 1], center[o, 2]
            n0, n1, n2 = a0 - c0, a1 - c1, a2 - c2  # A - c, world frame
            if broad:
                bound = _ball_bound(d_box[o], ball[li, o], power[o])
                if bound < reach:  # then at the pair's own segment
                    t = -(n0 * v0 + n1 * v1 + n2 * v2) / vv if vv > 0.0 else 0.0
                    t = min(max(t, 0.0), 1.0)
                    e0, e1, e2 = n0 + t * v0, n1 + t * v1, n2 + t * v2
                    bound = _ball_bound(np.sqrt(e0 * e0 + e1 * e1 + e2 * e2), ball[li, o],
                                        power[o])
                if bound >= reach:
                    S[li, o] = bound
                    if exact[li, o]:
                        lam[li, o], exact[li, o] = 0.0, False
                        grad[li, o, 0], grad[li, o, 1], grad[li, o, 2] = 0.0, 0.0, 0.0
                    point[li, o, 0], point[li, o, 1], point[li, o, 2] = a0, a1, a2
                    S_min[o] = min(S_min[o], bound)
                    skipped += 1
                    continue
            exact[li, o] = True
            # eq. 4 in the obstacle frame: N = R^T (A - c), U = R^T (B - A)
            u0, u1, u2 = v0, v1, v2
            if not aligned[o]:
                n0, n1, n2 = _local(rotation, o, n0, n1, n2)
                u0, u1, u2 = _local(rotation, o, v0, v1, v2)
            if quadric[o]:  # closed form (eqs. 5-8) and eq. 2, in scalars
                w0, w1, w2 = W[li, o, 0], W[li, o, 1], W[li, o, 2]
                den = w0 * u0 * u0 + w1 * u1 * u1 + w2 * u2 * u2
                t = -(w0 * u0 * n0 + w1 * u1 * n1 + w2 * u2 * n2) / den if den > 0.0 else 0.0
                t = min(max(t, 0.0), 1.0)  # eqs. 6-8
                u0, u1, u2 = n0 + t * u0, n1 + t * u1, n2 + t * u2
                Sp = w0 * u0 * u0 + w1 * u1 * u1 + w2 * u2 * u2 - 1.0
                g0, g1, g2 = 2.0 * w0 * u0, 2.0 * w1 * u1, 2.0 * w2 * u2
            else:  # 1-D search along the segment, then eq. 1
                N[0], N[1], N[2] = n0, n1, n2
                U[0], U[1], U[2] = u0, u1, u2
                h = H[li, o]
                t = _minimiser(N, U, h, expo[o], bisection_steps, newton_steps)
                u[0], u[1], u[2] = n0 + t * u0, n1 + t * u1, n2 + t * u2
                Sp = _value(u, h, expo[o], g)
                u0, u1, u2 = u[0], u[1], u[2]
                g0, g1, g2 = g[0], g[1], g[2]
            S[li, o] = Sp
            S_min[o] = min(S_min[o], Sp)
            lam[li, o] = t
            if not aligned[o]:  # back to the world frame
                u0, u1, u2 = _world(rotation, o, u0, u1, u2)
                g0, g1, g2 = _world(rotation, o, g0, g1, g2)
            point[li, o, 0], point[li, o, 1], point[li, o, 2] = u0 + c0, u1 + c1, u2 + c2
            grad[li, o, 0], grad[li, o, 1], grad[li, o, 2] = g0, g1, g2
    S_low = np.inf
    for o in range(n_obs):
        S_low = min(S_low, S_min[o])
    return S_min, skipped, S_low


@kernel
def _along(a, b, center, rotation, aligned, H, W, expo, quadric, pairs, lams):
    """S (k, n), point (k, n, 3) and dS/dx (k, n, 3) at a + lam (b - a) for each pair
    (flat index link * O + obstacle) and each lam of lams (n,)."""
    n_obs = center.shape[0]
    k, n = pairs.shape[0], lams.shape[0]
    S = np.empty((k, n))
    point = np.empty((k, n, 3))
    grad = np.empty((k, n, 3))
    u = np.empty(3)
    g = np.empty(3)
    for m in range(k):
        li, o = pairs[m] // n_obs, pairs[m] % n_obs
        for j in range(n):
            t = lams[j]
            p0 = a[li, 0] + t * (b[li, 0] - a[li, 0])
            p1 = a[li, 1] + t * (b[li, 1] - a[li, 1])
            p2 = a[li, 2] + t * (b[li, 2] - a[li, 2])
            point[m, j, 0], point[m, j, 1], point[m, j, 2] = p0, p1, p2
            u0, u1, u2 = p0 - center[o, 0], p1 - center[o, 1], p2 - center[o, 2]
            if not aligned[o]:
                u0, u1, u2 = _local(rotation, o, u0, u1, u2)
            if quadric[o]:  # eq. 2 in scalars
                w0, w1, w2 = W[li, o, 0], W[li, o, 1], W[li, o, 2]
                S[m, j] = w0 * u0 * u0 + w1 * u1 * u1 + w2 * u2 * u2 - 1.0
                g0, g1, g2 = 2.0 * w0 * u0, 2.0 * w1 * u1, 2.0 * w2 * u2
            else:  # eq. 1, normalised
                u[0], u[1], u[2] = u0, u1, u2
                S[m, j] = _value(u, H[li, o], expo[o], g)
                g0, g1, g2 = g[0], g[1], g[2]
            if not aligned[o]:
                g0, g1, g2 = _world(rotation, o, g0, g1, g2)
            grad[m, j, 0], grad[m, j, 1], grad[m, j, 2] = g0, g1, g2
    return S, point, grad


@kernel
def _points(x, center, rotation, aligned, h_link, w_link, expo, quadric, reach, ball_link,
            power):
    """S (P, O) and dS/dx (P, O, 3) at points x (P, 3); h_link (O, 3) inflated semi-axes,
    w_link = 1 / h_link^2; where the bound at the balls ball_link (O,), power (O,) is at
    least reach, the bound and a zero gradient."""
    P, n_obs = x.shape[0], center.shape[0]
    S = np.empty((P, n_obs))
    grad = np.empty((P, n_obs, 3))
    u = np.empty(3)
    g = np.empty(3)
    broad = reach < np.inf
    for o in range(n_obs):
        for p in range(P):
            u0, u1, u2 = x[p, 0] - center[o, 0], x[p, 1] - center[o, 1], x[p, 2] - center[o, 2]
            if broad:
                bound = _ball_bound(np.sqrt(u0 * u0 + u1 * u1 + u2 * u2), ball_link[o],
                                    power[o])
                if bound >= reach:
                    S[p, o] = bound
                    grad[p, o, 0], grad[p, o, 1], grad[p, o, 2] = 0.0, 0.0, 0.0
                    continue
            if not aligned[o]:
                u0, u1, u2 = _local(rotation, o, u0, u1, u2)
            if quadric[o]:  # eq. 2 in scalars
                w0, w1, w2 = w_link[o, 0], w_link[o, 1], w_link[o, 2]
                S[p, o] = w0 * u0 * u0 + w1 * u1 * u1 + w2 * u2 * u2 - 1.0
                g0, g1, g2 = 2.0 * w0 * u0, 2.0 * w1 * u1, 2.0 * w2 * u2
            else:  # eq. 1, normalised
                u[0], u[1], u[2] = u0, u1, u2
                S[p, o] = _value(u, h_link[o], expo[o], g)
                g0, g1, g2 = g[0], g[1], g[2]
            if not aligned[o]:
                g0, g1, g2 = _world(rotation, o, g0, g1, g2)
            grad[p, o, 0], grad[p, o, 1], grad[p, o, 2] = g0, g1, g2
    return S, grad
