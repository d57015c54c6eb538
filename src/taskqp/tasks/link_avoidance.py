"""Avoidance velocity of the link point closest to an obstacle (eqs. 13, 20, 23)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from ..checks import real
from ..errors import ConfigError
from ..kernels import kernel
from .base import Task, TaskTerm
from .repulsion import DynamicRepulsion

if TYPE_CHECKING:
    from ..state import CycleState


@dataclass
class LinkAvoidance(Task):
    """Drive the closest link point away from the closest obstacle: J0 q_dot = x0_dot (eq. 13).

    The closest point is the minimiser of eq. 9 over every link and obstacle. While its
    pseudo-distance S is below ``threshold``, its desired velocity is (eq. 23, coherent reading)

        x0_dot = V_max tanh(k (1 - S / S_th)) / tanh(k) * n,   n = grad S / |grad S|,

    V_max at contact, zero at the threshold, pointing away from the obstacle. ``profile=
    "printed"`` evaluates eq. 23 as printed instead: V_max tanh(4 d_pm - 8 S) n for S > d_pm,
    zero otherwise (see docs/paper-notes.md). Beyond the threshold the task has no rows.

    Among moving obstacles the speed is relative to the obstacle (``relative=True``, the
    default): when the obstacle's surface comes towards the point, v_o . n > 0 with v_o the
    obstacle's velocity at the closest point p (v_c + w x (p - c)), the point retreats at
    speed(S) + v_o . n, so that it moves away from the obstacle at speed(S); an obstacle that
    recedes is not followed (its v_o . n < 0 is not subtracted). False: eq. 23 as printed.

    Attributes:
        threshold: S_th, the pseudo-distance below which the task acts.
        v_max: V_max [m/s].
        sharpness: k of the tanh profile.
        profile: ``"tanh"`` (coherent) or ``"printed"``.
        repulsion: when set, x_c = x0_dot + Delta x_adj (eq. 20 as printed: the end-effector
            field added to the closest point's velocity).
        relative: the speed relative to a moving obstacle (above); False: as printed.
        weight: weight inside its priority level.
    """

    threshold: float = 3.0
    v_max: float = 0.2
    sharpness: float = 4.0
    profile: Literal["tanh", "printed"] = "tanh"
    repulsion: DynamicRepulsion | None = None
    relative: bool = True
    weight: float = 1.0
    trusted = True

    def __post_init__(self) -> None:
        real("LinkAvoidance.threshold", self.threshold, "a positive S", gt=0.0, finite=False)
        real("LinkAvoidance.v_max", self.v_max, "a finite speed >= 0 [m/s]", ge=0.0)
        real("LinkAvoidance.sharpness", self.sharpness, "a finite k > 0", gt=0.0)
        if self.profile not in ("tanh", "printed"):
            raise ConfigError("LinkAvoidance.profile", self.profile, "'tanh' or 'printed'")
        if not isinstance(self.relative, (bool, np.bool_)):
            raise ConfigError("LinkAvoidance.relative", self.relative, "True or False")
        self._empty: NDArray[np.float64] | None = None

    def speed(self, S: float) -> float:
        """|x0_dot| [m/s] at pseudo-distance S (eq. 23)."""
        if self.profile == "printed":
            d = self.threshold
            return self.v_max * math.tanh(4.0 * d - 8.0 * S) if S > d else 0.0  # eq. 23
        if S >= self.threshold:
            return 0.0
        k = self.sharpness
        return min(self.v_max * math.tanh(k * (1.0 - S / self.threshold)) / math.tanh(k),
                   self.v_max)

    def active(self, S: float) -> bool:
        """Whether the task acts at the closest pair's pseudo-distance S."""
        return S < self.threshold if self.profile == "tanh" else S > self.threshold

    @property
    def activation_zone(self) -> float:
        """The S below which this task acts (coherent profile)."""
        return float(self.threshold)

    @property
    def pair_reach(self) -> float:  # type: ignore[override]
        """The closest pair is read when it is below the threshold (coherent profile); the
        printed profile acts beyond it, on the closest pair wherever it is (every pair)."""
        return float(self.threshold) if self.profile == "tanh" else math.inf

    def _closest(self, state: CycleState) -> tuple[int, int, float] | None:
        """The closest pair (link, obstacle, S) when the task acts this cycle, else None."""
        li, oi, S = state.closest_pair()
        return None if li < 0 or not self.active(S) else (li, oi, S)

    def compute(self, state: CycleState) -> TaskTerm:
        """The base's rows (J0, x0_dot, plus the field's adjustment when set) with J0 and
        x0_dot in one kernel, :func:`_rows`, for this class itself outside a strict
        controller; a subclass, whose methods may differ, takes the base's methods, its twin
        (tests/tasks/test_link_avoidance.py)."""
        if type(self) is not LinkAvoidance or state.read_only:
            return super().compute(state)
        pair = state.memo(self, self._closest)
        if pair is None:
            return TaskTerm(self._none(state.robot.nv), np.zeros(0))
        li, oi, S = pair
        p, w = state.pairs, state.world
        J, b = _rows(state.J_a, state.J_b, p.lam, p.grad, p.point, w.center, w.linear,
                     w.angular, li, oi, self.speed(S), bool(self.relative and w.moving))
        if self.repulsion is not None:
            adj = self.repulsion.adjustment(state)  # eq. 20: x_c = x0_dot + Delta x_adj
            if adj is not None:
                b = b + adj
        return TaskTerm(J, b)

    def compute_error(self, state: CycleState) -> None:
        return None  # a velocity task: the closest point's velocity, no position error

    def compute_jacobian(self, state: CycleState) -> NDArray[np.float64]:
        """J0 (3, nv) of the closest material point, lambda* held fixed (eq. 13); (0, nv)
        when inactive."""
        pair = state.memo(self, self._closest)
        if pair is None:
            return self._none(state.robot.nv)
        li, oi, _ = pair
        lam = float(state.pairs.lam[li, oi])
        return (1.0 - lam) * state.J_a[li] + lam * state.J_b[li]

    def compute_feedforward(self, state: CycleState) -> NDArray[np.float64]:
        """x0_dot (3,) [m/s] (eq. 23): speed(S) along n = grad S / |grad S|."""
        pair = state.memo(self, self._closest)
        if pair is None:
            return np.zeros(0)
        li, oi, S = pair
        g = state.pairs.grad[li, oi]
        n = g / max(math.sqrt(float(g @ g)), 1e-12)
        speed = self.speed(S)
        w = state.world
        if self.relative and w.moving:  # the obstacle's surface coming at the point
            r = state.pairs.point[li, oi] - w.center[oi]
            v_o = w.linear[oi] + np.cross(w.angular[oi], r)
            speed += max(0.0, float(v_o @ n))
        return n * speed

    def compute_adjustment(self, state: CycleState, nominal: NDArray[np.float64]
                           ) -> NDArray[np.float64] | None:
        if self.repulsion is None or nominal.shape[0] == 0:
            return None
        return self.repulsion.adjustment(state)  # eq. 20: x_c = x0_dot + Delta x_adj

    def _none(self, nv: int) -> NDArray[np.float64]:
        A = self._empty
        if A is None or A.shape[1] != nv:
            A = self._empty = np.zeros((0, nv))
            A.flags.writeable = False
        return A


@kernel
def _rows(J_a, J_b, lam, grad, point, center, linear, angular, li, oi, speed, relative):
    """(J0 (3, nv), x0_dot (3,) [m/s]) of the pair (li, oi): the closest material point's
    Jacobian at lambda* (eq. 13) and speed along n = grad S / |grad S| (eq. 23), plus the
    obstacle surface's approach v_o . n when ``relative`` (LinkAvoidance's methods, in their
    order of operations)."""
    nv = J_a.shape[2]
    t = lam[li, oi]
    J = np.empty((3, nv))
    for d in range(3):
        for c in range(nv):
            J[d, c] = (1.0 - t) * J_a[li, d, c] + t * J_b[li, d, c]
    g0, g1, g2 = grad[li, oi, 0], grad[li, oi, 1], grad[li, oi, 2]
    norm = max(math.sqrt(g0 * g0 + g1 * g1 + g2 * g2), 1e-12)
    n0, n1, n2 = g0 / norm, g1 / norm, g2 / norm
    if relative:  # the obstacle's surface coming at the point
        r0 = point[li, oi, 0] - center[oi, 0]
        r1 = point[li, oi, 1] - center[oi, 1]
        r2 = point[li, oi, 2] - center[oi, 2]
        w0, w1, w2 = angular[oi, 0], angular[oi, 1], angular[oi, 2]
        v0 = linear[oi, 0] + (w1 * r2 - w2 * r1)
        v1 = linear[oi, 1] + (w2 * r0 - w0 * r2)
        v2 = linear[oi, 2] + (w0 * r1 - w1 * r0)
        speed += max(0.0, v0 * n0 + v1 * n1 + v2 * n2)
    b = np.empty(3)
    b[0], b[1], b[2] = n0 * speed, n1 * speed, n2 * speed
    return J, b
