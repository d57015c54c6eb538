"""End-effector position tracking with feed-forward and error feedback (eqs. 12, 22, 24, 26)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..checks import real
from ..errors import ConfigError
from ..kernels import kernel
from .base import Task
from .repulsion import DynamicRepulsion

if TYPE_CHECKING:
    from ..state import CycleState


def _gain3(name: str, value: ArrayLike) -> NDArray[np.float64]:
    try:
        k = np.broadcast_to(np.asarray(value, dtype=float), (3,)).copy()
    except (TypeError, ValueError):
        raise ConfigError(name, value, "non-negative finite gains (one or three numbers)") \
            from None
    if not np.all(np.isfinite(k)) or np.any(k < 0):
        raise ConfigError(name, value, "non-negative finite gains (one or three numbers)")
    return k


@dataclass
class AdaptiveGain:
    """K_e = diag(k0 + k |e|) per axis (eq. 26 is k0 = 0; eq. 28 is k = (400, 400, 0),
    k0 = (0, 0, 1)).

    Attributes:
        k: (3,) gains on |e| [1/(m s)]: the adaptive, quadratic part K_e e = k |e| e.
        k0: (3,) constant gains [1/s].
    """

    k: NDArray[np.float64] = field(default_factory=lambda: np.array([400.0, 400.0, 0.0]))
    k0: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))

    def __post_init__(self) -> None:
        self.k = _gain3("AdaptiveGain.k", self.k)
        self.k0 = _gain3("AdaptiveGain.k0", self.k0)

    def diagonal(self, e: NDArray[np.float64]) -> NDArray[np.float64]:
        """(3,) diagonal of K_e for the error e (3,) [m]."""
        return self.k0 + self.k * np.abs(e)  # eq. 26


def constant_gain(k: float | ArrayLike) -> AdaptiveGain:
    """K_e = diag(k) [1/s]: the constant gain of classical closed-loop inverse kinematics."""
    return AdaptiveGain(k=np.zeros(3), k0=np.asarray(k, dtype=float))


@dataclass
class Tracking(Task):
    """Track the target with the end-effector position.

    Error e = x_ee - x_d (3,) [m] (the paper's eq. 24 with the opposite sign), Jacobian J_ee
    (eq. 12), and the desired end-effector velocity (eq. 22)

        x_ce = xd_dot + K_e (x_d - x_ee)  (+ Delta x_adj when ``repulsion`` is set: the coherent
        reading of eq. 25)

    Attributes:
        gain: the error gain K_e.
        repulsion: optional dynamic repulsive field added to the end-effector velocity; this
            task drives it (its nominal velocity xd_dot + K_e e is the field's v).
        max_feedback: cap on |K_e e| [m/s] (None: no cap). A large error (after going round
            an obstacle) then returns at a bounded speed instead of saturating the joints.
        weight: weight inside its priority level.
    """

    gain: AdaptiveGain = field(default_factory=lambda: constant_gain(50.0))
    repulsion: DynamicRepulsion | None = None
    max_feedback: float | None = None
    weight: float = 1.0
    trusted = True
    pair_reach = -math.inf  # never reads state.pairs

    def __post_init__(self) -> None:
        if self.max_feedback is not None:
            real("Tracking.max_feedback", self.max_feedback, "a speed > 0 [m/s] or None", gt=0.0,
                 finite=False)
        if not isinstance(self.gain, AdaptiveGain):
            raise ConfigError("Tracking.gain", self.gain, "an AdaptiveGain (or constant_gain(k))")
        if self.repulsion is not None and self.repulsion.drive is None:
            self.repulsion.drive = self
        self._nominal_key = object()  # the memo's key of this task's nominal velocity

    def compute_error(self, state: CycleState) -> NDArray[np.float64]:
        return state.x_ee - state.x_d

    def compute_jacobian(self, state: CycleState) -> NDArray[np.float64]:
        return state.J_ee  # eq. 12: x_dot = J q_dot

    def compute_feedforward(self, state: CycleState) -> NDArray[np.float64]:
        return state.xd_dot

    def compute_feedback(self, state: CycleState, error: NDArray[np.float64]
                         ) -> NDArray[np.float64]:
        """K_e (x_d - x_ee) (3,) [m/s] (eqs. 24, 26), capped at ``max_feedback``."""
        cap = math.inf if self.max_feedback is None else float(self.max_feedback)
        return _feedback(error, self.gain.k0, self.gain.k, cap)

    def compute_adjustment(self, state: CycleState, nominal: NDArray[np.float64]
                           ) -> NDArray[np.float64] | None:
        # this cycle's nominal velocity, for whoever else asks (a field this task drives)
        state.memo(self._nominal_key, lambda s: nominal)
        if self.repulsion is None:
            return None
        return self.repulsion.adjustment(state, nominal)  # eq. 20 at the end effector

    def nominal(self, state: CycleState) -> NDArray[np.float64]:
        """xd_dot + K_e e (3,) [m/s]: the nominal end-effector velocity (eq. 22), computed
        once a cycle (by this task's rows when they were made first)."""
        return state.memo(self._nominal_key, lambda s: s.xd_dot + self.compute_feedback(
            s, self.compute_error(s)))


@kernel
def _feedback(e, k0, k, cap):
    """K_e (-e) with K_e = diag(k0 + k |e|) (eqs. 24, 26) for e = x_ee - x_d, |K_e e| capped
    at cap."""
    fb = np.empty(3)
    n2 = 0.0
    for i in range(3):
        ep = -e[i]  # eq. 24: x_d - x_ee
        fb[i] = (k0[i] + k[i] * abs(ep)) * ep  # eq. 26
        n2 += fb[i] * fb[i]
    if n2 > cap * cap:
        scale = cap / math.sqrt(n2)
        for i in range(3):
            fb[i] *= scale
    return fb
