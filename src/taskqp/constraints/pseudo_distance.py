"""Pseudo-distance constraint -S(q) + d^2 <= 0 for every link-obstacle pair (eq. 11).

d^2 is either the paper's one bound on S for every pair (``bound``) or, by default, the bound of
each pair that keeps a ``margin`` in metres between the link's surface and the obstacle's
(geometry.segment.PairField.margin_bounds, docs/geometry.md). Each cycle the constraint is the
discrete-time barrier (constraints.base.Barrier) on h = S - d^2:

    -dS/dq q_dot <= (gamma / dt) (S - d^2),    gamma = min(1, gain * dt),

one row per pair whose S is below ``activation`` (the nearest ``max_pairs`` of them).
dS/dq = grad S^T J_p at the pair's closest point (envelope theorem, see geometry.segment).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..checks import real
from ..errors import ConfigError
from ..kernels import kernel
from .base import Barrier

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
    """

    margin: float | None = None
    bound: float | None = None
    activation: float = 3.0
    gain: float = 50.0
    max_pairs: int = 8
    moving: bool = True
    trusted = True

    def __post_init__(self) -> None:
        if self.bound is not None and self.margin is not None:
            raise ConfigError("PseudoDistance.margin", self.margin,
                              f"not set while bound = {self.bound!r} is (one of them: a margin "
                              "in metres, or one bound on S)")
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

    def pair_bounds(self, field: PairField) -> NDArray[np.float64]:
        """(L, O) the S bound of every pair (made once per field and setting)."""
        if self.bound is not None:
            return field.uniform_bounds(float(self.bound))
        margin = DEFAULT_MARGIN if self.margin is None else float(self.margin)
        out = field.margin_bounds(margin)
        if out.size and float(out.max()) >= self.activation:
            raise ConfigError("PseudoDistance.margin", margin,
                              f"a margin whose S bound (up to {float(out.max()):.3g}) is below "
                              f"activation = {self.activation}: lower the margin or raise "
                              "the activation")
        return out

    @property
    def activation_zone(self) -> float:
        """The S below which pairs get a row."""
        return float(self.activation)

    def _rates(self, state: CycleState) -> NDArray[np.float64]:
        return state.pair_rates if self.moving else state.zero_rates()

    def compute_barrier(self, state: CycleState
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(S - bound (k,), dS/dq (k, nv), dS/dt (k,)) of the nearest active pairs."""
        pairs = state.pairs
        return _barriers(pairs.S, pairs.lam, pairs.grad, state.J_a, state.J_b,
                         self._rates(state), float(self.activation), int(self.max_pairs),
                         self.pair_bounds(state.field))

    def rows(self, state: CycleState) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The barrier rows of :meth:`compute_barrier` in one kernel (the hot path): the same
        -dh/dq q_dot <= rate h + dh/dt as the base's generic rows, at the base's rate."""
        pairs = state.pairs
        return _rows(pairs.S, pairs.lam, pairs.grad, state.J_a, state.J_b, self._rates(state),
                     float(self.activation), int(self.max_pairs), self.pair_bounds(state.field),
                     self.rate(state.dt))


@kernel
def _barriers(S, lam, grad, J_a, J_b, rates, activation, max_pairs, bound):
    """h (k,) = S - bound (bound (L, O): each pair's), dh/dq (k, nv) and dh/dt (k,) (from
    ``rates`` (L, O)) of every pair with S < activation (the nearest max_pairs)."""
    L, n_obs = S.shape
    nv = J_a.shape[2]
    cand = np.empty(L * n_obs, dtype=np.int64)
    k = 0
    for i in range(L * n_obs):
        if S.flat[i] < activation:
            cand[k] = i
            k += 1
    cand = cand[:k]
    if k > max_pairs:  # the nearest max_pairs pairs
        order = np.argsort(np.array([S.flat[i] for i in cand]))
        cand = cand[order[:max_pairs]]
        k = max_pairs
    J = np.empty((k, nv))
    h = np.empty(k)
    h_t = np.empty(k)
    m = 0
    for i in cand:
        li, oi = i // n_obs, i % n_obs
        t = lam[li, oi]
        norm2 = 0.0
        for n in range(nv):
            # dS/dq = grad^T J_p, J_p the closest point's Jacobian, lambda* fixed (envelope)
            acc = 0.0
            for c in range(3):
                acc += grad[li, oi, c] * ((1.0 - t) * J_a[li, c, n] + t * J_b[li, c, n])
            J[m, n] = acc
            norm2 += acc * acc
        # a link no joint moves (a robot's base) cannot change its S: its row would only
        # make the QP infeasible
        if norm2 > 1e-24:
            h[m] = S[li, oi] - bound[li, oi]  # eq. 11: h = S - d^2
            h_t[m] = rates[li, oi]
            m += 1
    return h[:m], J[:m], h_t[:m]


@kernel
def _rows(S, lam, grad, J_a, J_b, rates, activation, max_pairs, bound, rate):
    """G = -dh/dq (k, nv), u = rate h + dh/dt (k,) of :func:`_barriers`."""
    h, J, h_t = _barriers(S, lam, grad, J_a, J_b, rates, activation, max_pairs, bound)
    for m in range(h.shape[0]):
        h[m] = rate * h[m] + h_t[m]
        for n in range(J.shape[1]):
            J[m, n] = -J[m, n]
    return J, h
