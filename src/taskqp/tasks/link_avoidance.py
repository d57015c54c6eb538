"""Avoidance velocity of the link point closest to an obstacle (eqs. 13, 20, 23)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from ..checks import real
from ..errors import ConfigError
from .base import Task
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
