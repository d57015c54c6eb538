"""Self-collision: every checked pair of the robot's own capsules keeps a clearance margin.

For capsules i and j (the pairs of :mod:`taskqp.self_pairs`) the barrier is

    h = c - margin,   c = |P - Q| - r_i - r_j   [m],

the clearance between the two capsules' surfaces (geometry.capsule_pairs), with
dh/dq = n^T (J_P - J_Q) at the closest points (envelope theorem). Each cycle it is the same
discrete-time barrier as the pseudo-distance constraint's (constraints.base.Barrier):

    -dc/dq q_dot <= min((gamma / dt) h, v(h)),

one row per pair whose clearance is below ``activation`` (the nearest ``max_pairs``), with the
same braking cap v(h) (constraints.pseudo_distance: the approach rate from which the arm can
still stop before h = 0 with a share of the command box's deceleration). Both capsules move
with the arm, so there is no dh/dt. Capsules are fitted around the links' collision meshes
(docs/geometry.md): a capsule clearance above zero means the meshes do not touch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..checks import real
from ..errors import ConfigError
from ..kernels import kernel
from .base import Barrier, no_rows
from .pseudo_distance import _braking, _nearest, as_rows

if TYPE_CHECKING:
    from ..state import CycleState


@dataclass
class SelfCollision(Barrier):
    """Keep ``margin`` [m] between every checked pair of the robot's capsules.

    Attributes:
        margin: the clearance to keep between the two capsules' surfaces [m].
        activation: pairs whose clearance is below this [m] get a row.
        gain: barrier rate [1/s]; gamma = min(1, gain * dt).
        max_pairs: most rows per cycle (the nearest pairs).
        braking: cap each row's approach rate at what the arm can still stop from within the
            command's box (module docstring); False: the barrier rate alone.
        braking_share: the share of the box's deceleration one row counts on.
    """

    margin: float = 0.01
    activation: float = 0.08
    gain: float = 50.0
    max_pairs: int = 8
    braking: bool = True
    braking_share: float = 0.4
    trusted = True
    pair_reach = -math.inf  # never reads state.pairs
    # when level 1 must be softened (an obstacle faster than the arm), the robot's own links
    # give way last: an obstacle's contact may be unavoidable, folding into itself is not
    soften_weight = 1000.0

    def __post_init__(self) -> None:
        real("SelfCollision.margin", self.margin, "a clearance >= 0 in metres", ge=0.0)
        real("SelfCollision.activation", self.activation,
             f"a clearance in metres above margin = {self.margin}", gt=float(self.margin))
        real("SelfCollision.gain", self.gain, "a positive rate [1/s]", gt=0.0, finite=False)
        if not (isinstance(self.max_pairs, (int, np.integer)) and not isinstance(
                self.max_pairs, bool) and self.max_pairs >= 1):
            raise ConfigError("SelfCollision.max_pairs", self.max_pairs, "an integer >= 1")
        real("SelfCollision.braking_share", self.braking_share, "a share in (0, 1]", gt=0.0,
             le=1.0)
        if not isinstance(self.braking, (bool, np.bool_)):
            raise ConfigError("SelfCollision.braking", self.braking, "True or False")

    def _args(self, state: CycleState) -> tuple[object, ...]:
        sp, pairs = state.self_pairs, state.robot.self_pairs
        lb, ub = state.qdot_box
        prev = state.qdot_prev if self.braking else _NO_STEP
        return (sp.clearance, sp.s, sp.t, sp.normal, pairs.first, pairs.second, state.J_a,
                state.J_b, float(self.activation), int(self.max_pairs), float(self.margin),
                lb, ub, prev, float(self.braking_share), self.rate(state.dt), state.dt)

    def compute_barrier(self, state: CycleState
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(c - margin (k,), dc/dq (k, nv), -braking cut (k,)) of the nearest active pairs."""
        if not len(state.robot.self_pairs):
            nv = state.robot.nv
            return np.zeros(0), np.zeros((0, nv)), np.zeros(0)
        return _barriers(*self._args(state))

    def rows(self, state: CycleState) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """-dc/dq q_dot <= rate h + dh/dt, in one kernel (the hot path); no rows, without the
        kernel, while every pair is clear of the activation (most cycles)."""
        if not len(state.robot.self_pairs) or state.self_pairs.low >= self.activation:
            return no_rows(state.robot.nv)
        return _rows(*self._args(state))

    def rehearse(self, state: CycleState) -> None:
        """The rows' kernel, which :meth:`rows` skips while every pair is clear."""
        if len(state.robot.self_pairs):
            _rows(*self._args(state))

    def active_pairs(self, state: CycleState) -> NDArray[np.int64]:
        """Indices into robot.self_pairs of the pairs that get a row this cycle."""
        if not len(state.robot.self_pairs):
            return np.zeros(0, dtype=np.int64)
        return _active(state.self_pairs.clearance, float(self.activation),
                       int(self.max_pairs))


_NO_STEP = np.zeros(0)


@kernel
def _active(clearance, activation, max_pairs):
    """Indices (k,) of the pairs with clearance < activation, the nearest max_pairs (in
    increasing clearance when there are more): pseudo_distance's selection on one row."""
    return _nearest(clearance.reshape((1, clearance.shape[0])), activation, max_pairs)


@kernel
def _barriers(clearance, s, t, normal, first, second, J_a, J_b, activation, max_pairs, margin,
              lb, ub, prev, share, rate, dt):
    """h (k,) = c - margin, dh/dq (k, nv) = n^T (J_P - J_Q), dh/dt (k,) = -braking cut of the
    nearest pairs below activation; pairs whose row vanishes (no joint moves one capsule
    against the other) are dropped."""
    cand = _active(clearance, activation, max_pairs)
    k, nv = cand.shape[0], J_a.shape[2]
    h = np.empty(k)
    J = np.zeros((k, nv))
    h_t = np.empty(k)
    m = 0
    for r in range(k):
        p = cand[r]
        i, j = first[p], second[p]
        norm2 = 0.0
        for c in range(nv):
            acc = 0.0
            for d in range(3):
                jp = (1.0 - s[p]) * J_a[i, d, c] + s[p] * J_b[i, d, c]
                jq = (1.0 - t[p]) * J_a[j, d, c] + t[p] * J_b[j, d, c]
                acc += normal[p, d] * (jp - jq)
            J[m, c] = acc
            norm2 += acc * acc
        if norm2 <= 1e-24:
            for c in range(nv):
                J[m, c] = 0.0
            continue
        h[m] = clearance[p] - margin
        h_t[m] = -_braking(J[m], h[m], lb, ub, prev, share, rate, dt)
        m += 1
    return h[:m], J[:m], h_t[:m]


@kernel
def _rows(clearance, s, t, normal, first, second, J_a, J_b, activation, max_pairs, margin,
          lb, ub, prev, share, rate, dt):
    """G = -dh/dq (k, nv), u = rate h + dh/dt (k,) of :func:`_barriers`."""
    h, J, h_t = _barriers(clearance, s, t, normal, first, second, J_a, J_b, activation,
                          max_pairs, margin, lb, ub, prev, share, rate, dt)
    return as_rows(h, J, h_t, rate)
