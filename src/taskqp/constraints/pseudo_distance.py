"""Pseudo-distance constraint -S(q) + d^2 <= 0 for every link-obstacle pair (eq. 11).

d^2 is either the paper's one bound on S for every pair (``bound``) or, by default, the bound of
each pair that keeps a ``margin`` in metres between the link's surface and the obstacle's
(geometry.segment.PairField.margin_bounds, docs/geometry.md). Each cycle the constraint is the
discrete-time barrier (constraints.base.Barrier) on h = S - d^2:

    -dS/dq q_dot <= (gamma / dt) (S - d^2),    gamma = min(1, gain * dt),

one row per pair whose S is below ``activation`` (the nearest ``max_pairs`` of them).
dS/dq = grad S^T J_p at the pair's closest point (envelope theorem, see geometry.segment).

Two terms keep the margin the first-order barrier loses at a coarse period (docs/geometry.md,
"Keeping the margin from cycle to cycle"):

- ``curvature``: the linear prediction S + dt dS/dq q_dot misses 1/2 dt^2 q_dot^T H q_dot (the
  links swing on arcs, the closest point slides); where it is negative the barrier loses part
  of the margin every cycle. Each row is tightened by what the prediction missed on the
  previous step, beta = S_k - S_{k-1} - dS/dq|_k (q_k - q_{k-1}) - (t_k - t_{k-1}) dS/dt|_k
  (>= 0), which is -1/2 dq^T H dq to third order, scaled to the fastest step along dq the
  command's box allows.
- ``braking``: the barrier lets h shrink by the fraction gamma a cycle, which asks for more
  deceleration than the acceleration limits give when the arm comes in fast. Each row's
  approach rate is capped at the v with v dt + v^2 dt / (2 d) <= h, d the share
  ``braking_share`` of the most one step inside the command's box can raise dS/dt: from there
  the arm can still stop before h = 0 using that share of its deceleration, leaving the rest
  to the other rows.

So each row is

    -dS/dq q_dot <= min((gamma / dt) h, v(h)) + dS/dt - beta / dt.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..checks import real
from ..errors import ConfigError
from ..geometry.segment import _along  # (a kernel: called from _rows_near)
from ..kernels import kernel
from .base import Barrier, no_rows

DEFAULT_MARGIN = 0.005  # [m] beyond the link's radius

if TYPE_CHECKING:
    from ..geometry import PairField
    from ..state import CycleState


@dataclass
class PseudoDistance(Barrier):
    """Keep every link at pseudo-distance S >= ``bound`` from every obstacle (eq. 11).

    Attributes:
        margin: the clearance [m] to keep between every link's surface and every obstacle's
            (default 0.005 when ``bound`` is not given); each pair gets the S bound that
            guarantees it for its shape and link radius.
        bound: instead of a margin, one bound on S for every pair (eq. 11's d^2; 0 is
            contact). The paper's stacks use 0.2 (5.73 mm for its spheres and links).
        activation: pairs with S below this get a row; farther pairs never reach the QP.
        gain: barrier rate [1/s]; gamma = min(1, gain * dt).
        max_pairs: most rows per cycle (the nearest pairs).
        moving: add dS/dt from the obstacles' twists to each row (docs/moving-obstacles.md),
            so that an approaching obstacle is met with the margin kept; False keeps the
            static barrier (the obstacle's motion unknown to it).
        points: besides each pair's minimiser lambda* (eq. 9), also constrain S at this many
            evenly spaced points of the link (0: lambda* alone; 2: its two ends; 5: ends,
            quarters and middle). Within one cycle the rest of a long link can close in on a
            steep obstacle while lambda* holds (docs/reliability.md); each point below the
            ``points_zone`` adds a row.
        points_zone: the S below which those points get rows (only near the bound can the
            rest of a link close in within a step; farther, lambda*'s row is enough).
        curvature: tighten each row by the second-order term its linear prediction missed on
            the previous step (module docstring); False: the first-order barrier alone.
        braking: cap each row's approach rate at what the arm can still stop from within the
            command's box (its acceleration limits) before the bound (module docstring);
            False: the barrier rate alone.
        braking_share: the share of the box's deceleration one row counts on when it caps its
            approach (the rest is left to the other rows: a link between two obstacles, or
            sliding round one, needs both; docs/geometry.md measures the window around 0.4).
    """

    margin: float | None = None
    bound: float | None = None
    activation: float = 3.0
    gain: float = 50.0
    max_pairs: int = 8
    moving: bool = True
    points: int = 0
    points_zone: float = 1.0
    curvature: bool = True
    braking: bool = True
    braking_share: float = 0.4
    trusted = True

    def __post_init__(self) -> None:
        if self.bound is not None and self.margin is not None:
            raise ConfigError("PseudoDistance.margin", self.margin,
                              f"None while bound = {self.bound!r} is set (one of them: a margin "
                              "in metres, or one bound on S; with --set, add "
                              "PseudoDistance.margin=None)")
        if self.bound is not None:
            bound = real("PseudoDistance.bound", self.bound, "a finite S")
            real("PseudoDistance.activation", self.activation, f"an S above bound = {bound}",
                 gt=bound, finite=False)
        else:
            real("PseudoDistance.margin", DEFAULT_MARGIN if self.margin is None else self.margin,
                 "a clearance >= 0 in metres", ge=0.0)
            real("PseudoDistance.activation", self.activation, "an S above 0", gt=0.0,
                 finite=False)
        real("PseudoDistance.gain", self.gain, "a positive rate [1/s]", gt=0.0, finite=False)
        if not (isinstance(self.max_pairs, (int, np.integer)) and self.max_pairs >= 1):
            raise ConfigError("PseudoDistance.max_pairs", self.max_pairs, "an integer >= 1")
        if not (isinstance(self.points, (int, np.integer)) and not isinstance(self.points, bool)
                and (self.points == 0 or self.points >= 2)):
            raise ConfigError("PseudoDistance.points", self.points,
                              "0 (lambda* alone) or an integer >= 2 (points along each link)")
        real("PseudoDistance.points_zone", self.points_zone, "an S (points below it get rows)")
        real("PseudoDistance.braking_share", self.braking_share, "a share in (0, 1]", gt=0.0,
             le=1.0)
        for name in ("curvature", "braking", "moving"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ConfigError(f"PseudoDistance.{name}", getattr(self, name), "True or False")
        self._lams = np.linspace(0.0, 1.0, int(self.points)) if self.points else np.zeros(0)
        self._checked: NDArray[np.float64] | None = None  # margin bounds known to fit below

    def prepare(self, state: CycleState) -> None:
        """Every pair's S bound for the state's field (:meth:`pair_bounds`), made and checked
        when the controller is made: otherwise the first cycle with a pair near an obstacle
        would make it, and a margin beyond the activation would fail there, mid-run."""
        self.pair_bounds(state.field)

    def pair_bounds(self, field: PairField) -> NDArray[np.float64]:
        """(L, O) the S bound of every pair (made once per field and setting)."""
        if self.bound is not None:
            return field.uniform_bounds(float(self.bound))
        margin = DEFAULT_MARGIN if self.margin is None else float(self.margin)
        out = field.margin_bounds(margin)  # the same array for the same field and margin
        if out is not self._checked:  # checked once, not every cycle
            if out.size and float(out.max()) >= self.activation:
                raise ConfigError("PseudoDistance.margin", margin,
                                  f"a margin whose S bound (up to {float(out.max()):.3g}) is "
                                  f"below activation = {self.activation}: lower the margin or "
                                  "raise the activation")
            self._checked = out
        return out

    @property
    def activation_zone(self) -> float:
        """The S below which pairs get a row."""
        return float(self.activation)

    @property
    def pair_reach(self) -> float:  # type: ignore[override]
        """Pairs are read up to the activation (the points' zone is below it)."""
        return float(self.activation)

    def _rates(self, state: CycleState) -> NDArray[np.float64]:
        return state.pair_rates if self.moving else state.zero_rates()

    def compute_barrier(self, state: CycleState
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(S - bound (k,), dS/dq (k, nv), dh/dt (k,)) of the nearest active pairs, and near an
        obstacle of the extra points along their links; dh/dt is dS/dt less the curvature and
        braking terms (module docstring)."""
        near, args = self._args(state)
        return _barriers_near(*args) if near else _barriers(*args)

    def rows(self, state: CycleState) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The barrier rows of :meth:`compute_barrier` in one kernel (the hot path): the same
        -dh/dq q_dot <= rate h + dh/dt as the base's generic rows, at the base's rate. No
        rows, without the kernel, while every pair is at or above the activation (S_low: the
        least S, exact or the broad phase's bound)."""
        if state.pairs.S_low >= self.activation:
            return no_rows(state.robot.nv)
        return self._kernel_rows(state)

    def rehearse(self, state: CycleState) -> None:
        """The rows' kernel at this state, which :meth:`rows` skips while every pair is clear
        (the one near an obstacle is met when the rehearsal brings one in)."""
        self._kernel_rows(state)

    def _kernel_rows(self, state: CycleState) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        near, args = self._args(state)
        return _rows_near(*args) if near else _rows(*args)

    def _args(self, state: CycleState) -> tuple[bool, tuple[Any, ...]]:
        """(near, the kernels' arguments): near an obstacle (a pair inside the points' zone)
        the extra points are searched and get rows in the same kernel (one call, no stacking
        in Python: the slow cycles are these), else only the pairs at lambda* do."""
        pairs = state.pairs
        args: tuple[Any, ...] = (
            pairs.S, pairs.lam, pairs.grad, state.J_a, state.J_b, self._rates(state),
            float(self.activation), int(self.max_pairs), self.pair_bounds(state.field),
            *self._context(state))
        zone = min(float(self.points_zone), float(self.activation))
        if not (self.points and pairs.S_low < zone):
            return False, args
        world = state.world
        return True, (*args, zone, state.a, state.b, *state.field.search_arrays(),
                      world.linear, world.angular, self._lams,
                      bool(self.moving and world.moving))

    def _context(self, state: CycleState) -> tuple[Any, ...]:
        """The kernels' arguments after the pairs': (S_last, dq, elapsed) of state.last_step
        (S_last (0, 0) with curvature off), the command's box lb, ub (state.qdot_box), the
        previous command (empty with braking off) and the braking share, the barrier rate
        [1/s] and dt [s]."""
        S_last, dq, elapsed = state.last_step if self.curvature else (_NO_LAST, _NO_STEP, 0.0)
        lb, ub = state.qdot_box
        prev = state.qdot_prev if self.braking else _NO_STEP
        return (S_last, dq, elapsed, lb, ub, prev, float(self.braking_share),
                self.rate(state.dt), state.dt)


_NO_LAST, _NO_STEP = np.zeros((0, 0)), np.zeros(0)  # no previous cycle
#: what rounding can leave of the curvature term's beta, relative to 1 + |S| (:func:`_missed`);
#: 1e-12 in S is ~1e-13 m of clearance at a 10 cm sphere
BETA_ROUNDING = 1e-12


@kernel
def _missed(row, li, oi, S, S_last, rates, dq, elapsed, lb, ub, dt):
    """beta / dt [1/s]: what the linear prediction missed on the last step for pair (li, oi)
    whose dS/dq at lambda* is ``row`` (nv,), beta = S - S_last - row dq - elapsed dS/dt
    (>= 0; 0 without S_last), scaled to the fastest next step along dq that the command's box
    lb, ub (nv,) allows (beta is quadratic in the step; empty or unbounded box: unscaled)."""
    if S_last.shape[0] == 0:
        return 0.0
    lin = 0.0
    for n in range(dq.shape[0]):
        lin += row[n] * dq[n]
    # less what rounding alone can leave (S and S_last each good to a few ulps; steep
    # hyperquadrics lose a few more): a step of an ulp or two (a command of ~1e-17 rad/s, the
    # first cycle of a reference that starts at rest) leaves beta ~1e-16, which the scaling
    # below would blow up by (its fastest step / that step)^2 into a barrier no command meets
    beta = S[li, oi] - S_last[li, oi] - lin - elapsed * rates[li, oi] - BETA_ROUNDING * (
        1.0 + abs(S[li, oi]))
    if beta <= 0.0:
        return 0.0
    if lb.shape[0] == dq.shape[0]:
        n2, reach, bounded = 0.0, 0.0, True
        for n in range(dq.shape[0]):
            v = max(abs(lb[n]), abs(ub[n]))
            bounded = bounded and v < 1e6
            n2 += dq[n] * dq[n]
            reach += abs(dq[n]) * v
        if bounded and n2 > 0.0:
            ratio = reach * elapsed / n2  # most |u . q_dot| dt in the box / |dq|, u = dq/|dq|
            if ratio > 1.0:
                beta *= ratio * ratio
    return beta / dt


@kernel
def _braking(row, h, lb, ub, prev, share, rate, dt):
    """How much [1/s] to cut the barrier's allowed approach rate rate * h so that the arm can
    still stop before h = 0 (docs/geometry.md): a step can raise dS/dt by at most
    d = sum_n row_n (ub_n - prev_n or lb_n - prev_n) (the box lb, ub around the previous
    command prev, (nv,)), of which the row counts on ``share``; approaching at v it needs
    h >= v dt + v^2 dt / (2 share d); 0 without a bounded box (prev empty: braking off)."""
    if prev.shape[0] != row.shape[0] or lb.shape[0] != row.shape[0] or h <= 0.0:
        return 0.0
    d = 0.0
    for n in range(row.shape[0]):
        if abs(lb[n]) >= 1e6 or abs(ub[n]) >= 1e6:
            return 0.0  # a joint without a speed or acceleration bound: no braking limit
        d += row[n] * (ub[n] - prev[n]) if row[n] > 0.0 else row[n] * (lb[n] - prev[n])
    d *= share
    if d <= 0.0:
        return 0.0
    # the largest v with v dt + v^2 dt / (2 d) <= h
    v = d * (np.sqrt(1.0 + 2.0 * h / (d * dt)) - 1.0)
    return rate * h - v if rate * h > v else 0.0


@kernel
def _link_row(g, J_a, J_b, li, t, row):
    """row (nv,) = g^T ((1 - t) J_a[li] + t J_b[li]): dS/dq of the point at t along link li
    whose dS/dx is g (3,); returns |row|^2."""
    norm2 = 0.0
    for q in range(row.shape[0]):
        acc = 0.0
        for d in range(3):
            acc += g[d] * ((1.0 - t) * J_a[li, d, q] + t * J_b[li, d, q])
        row[q] = acc
        norm2 += acc * acc
    return norm2


@kernel
def _nearest(S, activation, max_pairs):
    """Flat indices (k,) of the pairs with S < activation, the nearest max_pairs of them (in
    increasing S when there are more)."""
    L, n_obs = S.shape
    cand = np.empty(L * n_obs, dtype=np.int64)
    k = 0
    for i in range(L * n_obs):
        if S.flat[i] < activation:
            cand[k] = i
            k += 1
    if k <= max_pairs:
        return cand[:k]
    # the nearest max_pairs pairs, in increasing S (ties: in index order), by selection: a
    # loop over k x max_pairs numbers compiles in a fraction of a second, np.argsort's
    # quicksort in several (docs/benchmarks.md, "First-run compile time")
    out = np.empty(max_pairs, dtype=np.int64)
    taken = np.zeros(k, dtype=np.bool_)
    for r in range(max_pairs):
        best = -1
        for i in range(k):
            if not taken[i] and (best < 0 or S.flat[cand[i]] < S.flat[cand[best]]):
                best = i
        taken[best] = True
        out[r] = cand[best]
    return out


@kernel
def _sample_barriers(cand, lam_star, lams, S, point, grad, J_a, J_b, center, linear, angular,
                     moving, activation, bound, S_pair, grad_pair, rates, S_last, dq, elapsed,
                     lb, ub, prev, share, rate, dt):
    """h (m,) = S - bound, dh/dq (m, nv) and dh/dt (m,) at the extra points of the pairs
    cand (k,): S, point, grad (k, n(, 3)) at lams (n,) along each link (PairField.along);
    points within 1e-3 of the pair's lambda* (it has its row), above the activation, or on a
    link no joint moves are skipped. dh/dt less the pair's :func:`_missed` (S_pair, grad_pair
    and rates (L, O(, 3)) at lambda*) and the row's :func:`_braking`."""
    n_obs = center.shape[0]
    k, n = S.shape
    nv = J_a.shape[2]
    h = np.empty(k * n)
    J = np.empty((k * n, nv))
    h_t = np.empty(k * n)
    row_star = np.empty(nv)  # dS/dq at the pair's lambda*, for its curvature term
    m = 0
    for c in range(k):
        li, oi = cand[c] // n_obs, cand[c] % n_obs
        miss = 0.0
        if S_last.shape[0]:
            _link_row(grad_pair[li, oi], J_a, J_b, li, lam_star[li, oi], row_star)
            miss = _missed(row_star, li, oi, S_pair, S_last, rates, dq, elapsed, lb, ub, dt)
        for j in range(n):
            t = lams[j]
            if abs(t - lam_star[li, oi]) < 1e-3 or S[c, j] >= activation:
                continue
            norm2 = _link_row(grad[c, j], J_a, J_b, li, t, J[m])
            if norm2 <= 1e-24:
                continue
            h[m] = S[c, j] - bound[li, oi]
            s_t = 0.0
            if moving:  # -grad . (v + w x (p - c)), the material point held
                r0 = point[c, j, 0] - center[oi, 0]
                r1 = point[c, j, 1] - center[oi, 1]
                r2 = point[c, j, 2] - center[oi, 2]
                w0, w1, w2 = angular[oi, 0], angular[oi, 1], angular[oi, 2]
                v0 = linear[oi, 0] + w1 * r2 - w2 * r1
                v1 = linear[oi, 1] + w2 * r0 - w0 * r2
                v2 = linear[oi, 2] + w0 * r1 - w1 * r0
                s_t = -(grad[c, j, 0] * v0 + grad[c, j, 1] * v1 + grad[c, j, 2] * v2)
            h_t[m] = s_t - miss - _braking(J[m], h[m], lb, ub, prev, share, rate, dt)
            m += 1
    return h[:m], J[:m], h_t[:m]


@kernel
def _barriers(S, lam, grad, J_a, J_b, rates, activation, max_pairs, bound, S_last, dq, elapsed,
              lb, ub, prev, share, rate, dt):
    """h (k,) = S - bound (bound (L, O): each pair's), dh/dq (k, nv) and dh/dt (k,) (from
    ``rates`` (L, O), less :func:`_missed` and :func:`_braking`) of every pair with
    S < activation (the nearest max_pairs)."""
    L, n_obs = S.shape
    nv = J_a.shape[2]
    cand = _nearest(S, activation, max_pairs)
    k = cand.shape[0]
    J = np.empty((k, nv))
    h = np.empty(k)
    h_t = np.empty(k)
    m = 0
    for i in cand:
        li, oi = i // n_obs, i % n_obs
        # dS/dq = grad^T J_p, J_p the closest point's Jacobian, lambda* fixed (envelope)
        norm2 = _link_row(grad[li, oi], J_a, J_b, li, lam[li, oi], J[m])
        h[m] = S[li, oi] - bound[li, oi]  # eq. 11: h = S - d^2
        if norm2 > 1e-24:
            h_t[m] = (rates[li, oi]
                      - _missed(J[m], li, oi, S, S_last, rates, dq, elapsed, lb, ub, dt)
                      - _braking(J[m], h[m], lb, ub, prev, share, rate, dt))
            m += 1
        elif rates[li, oi] < 0.0 and rate * h[m] + rates[li, oi] < 0.0:
            # a point no joint moves (a robot's base, a shoulder on two joint axes) that an
            # obstacle approaches faster than the barrier allows: no command keeps it. Its
            # zero row makes level 1 infeasible, and the cycle is counted as unavoidable
            # (docs/moving-obstacles.md); a still or receding one has no row (it would only
            # make the QP infeasible for nothing)
            for n in range(nv):
                J[m, n] = 0.0
            h_t[m] = rates[li, oi]
            m += 1
    return h[:m], J[:m], h_t[:m]


@kernel
def _rows(S, lam, grad, J_a, J_b, rates, activation, max_pairs, bound, S_last, dq, elapsed,
          lb, ub, prev, share, rate, dt):
    """G = -dh/dq (k, nv), u = rate h + dh/dt (k,) of :func:`_barriers`."""
    h, J, h_t = _barriers(S, lam, grad, J_a, J_b, rates, activation, max_pairs, bound, S_last,
                          dq, elapsed, lb, ub, prev, share, rate, dt)
    return as_rows(h, J, h_t, rate)


@kernel
def _barriers_near(S, lam, grad, J_a, J_b, rates, activation, max_pairs, bound, S_last, dq,
                   elapsed, lb, ub, prev, share, rate, dt, zone, a, b, center, rotation,
                   aligned, H, W, expo, quadric, linear, angular, lams, moving):
    """h (m,), dh/dq (m, nv), dh/dt (m,) of :func:`_barriers` and below them those of
    :func:`_sample_barriers` at the points lams (n,) of the nearest pairs under ``zone``: the
    search along each link is :func:`segment._along` on the segments a, b (L, 3) and the
    field's arrays (PairField.search_arrays)."""
    h, J, h_t = _barriers(S, lam, grad, J_a, J_b, rates, activation, max_pairs, bound, S_last,
                          dq, elapsed, lb, ub, prev, share, rate, dt)
    cand = _nearest(S, zone, max_pairs)
    S2, point, grad2 = _along(a, b, center, rotation, aligned, H, W, expo, quadric, cand, lams)
    h2, J2, t2 = _sample_barriers(cand, lam, lams, S2, point, grad2, J_a, J_b, center, linear,
                                  angular, moving, zone, bound, S, grad, rates, S_last, dq,
                                  elapsed, lb, ub, prev, share, rate, dt)
    k, k2, nv = h.shape[0], h2.shape[0], J_a.shape[2]
    h_all, J_all, t_all = np.empty(k + k2), np.empty((k + k2, nv)), np.empty(k + k2)
    # (loops: slice assignment brings numba's shape-check messages, seconds to compile)
    for r in range(k + k2):
        src_h, src_J, src_t, i = (h, J, h_t, r) if r < k else (h2, J2, t2, r - k)
        h_all[r], t_all[r] = src_h[i], src_t[i]
        for n in range(nv):
            J_all[r, n] = src_J[i, n]
    return h_all, J_all, t_all


@kernel
def _rows_near(S, lam, grad, J_a, J_b, rates, activation, max_pairs, bound, S_last, dq,
               elapsed, lb, ub, prev, share, rate, dt, zone, a, b, center, rotation, aligned,
               H, W, expo, quadric, linear, angular, lams, moving):
    """G = -dh/dq, u = rate h + dh/dt of :func:`_barriers_near`."""
    h, J, h_t = _barriers_near(S, lam, grad, J_a, J_b, rates, activation, max_pairs, bound,
                               S_last, dq, elapsed, lb, ub, prev, share, rate, dt, zone, a, b,
                               center, rotation, aligned, H, W, expo, quadric, linear,
                               angular, lams, moving)
    return as_rows(h, J, h_t, rate)


@kernel
def as_rows(h, J, h_t, rate):
    """(G, u) = (-J, rate h + h_t) of barriers h (k,), dh/dq J (k, nv), dh/dt h_t (k,), in
    place: the rows -dh/dq q_dot <= rate h + dh/dt of constraints.base.Barrier."""
    for m in range(h.shape[0]):
        h[m] = rate * h[m] + h_t[m]
        for n in range(J.shape[1]):
            J[m, n] = -J[m, n]
    return J, h
