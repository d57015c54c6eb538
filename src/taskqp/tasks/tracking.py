"""End-effector position tracking with feed-forward and error feedback (eqs. 12, 22, 24, 26)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ConfigError
from ..frame import Frame
from ..jit import kernel
from .base import Task, TaskTerm
from .repulsion import DynamicRepulsion


def _gain3(name: str, value: ArrayLike) -> NDArray[np.float64]:
    k = np.broadcast_to(np.asarray(value, dtype=float), (3,)).copy()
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


def ConstantGain(k: float | ArrayLike) -> AdaptiveGain:
    """K_e = diag(k) [1/s]: the constant gain of classical closed-loop inverse kinematics."""
    return AdaptiveGain(k=np.zeros(3), k0=np.asarray(k, dtype=float))


@dataclass
class Tracking(Task):
    """Track the scenario's reference with the end-effector position.

    Desired end-effector velocity (eq. 22, with eq. 24 e = x_d - x):

        x_ce = xd_dot + K_e e  (+ Delta x_adj when ``repulsion`` is set: the coherent reading)

    Attributes:
        gain: the error gain K_e.
        repulsion: optional dynamic repulsive field added to the end-effector reference.
        max_feedback: cap on |K_e e| [m/s] (None: no cap). A large error (after going round
            an obstacle) then returns at a bounded speed instead of saturating the joints.
        weight: weight inside its priority level.
    """

    gain: AdaptiveGain = field(default_factory=lambda: ConstantGain(50.0))
    repulsion: DynamicRepulsion | None = None
    max_feedback: float | None = None
    weight: float = 1.0

    def __post_init__(self) -> None:
        if self.max_feedback is not None and not self.max_feedback > 0:
            raise ConfigError("Tracking.max_feedback", self.max_feedback, "a speed > 0 [m/s]")

    def command(self, frame: Frame) -> NDArray[np.float64]:
        """xd_dot + K_e e (3,) [m/s]: the nominal end-effector velocity (eq. 22)."""
        cap = math.inf if self.max_feedback is None else float(self.max_feedback)
        return _command(frame.x_d, frame.x_ee, frame.xd_dot, self.gain.k0, self.gain.k, cap)

    def compute(self, frame: Frame) -> TaskTerm:
        v = self.command(frame)
        frame.ee_command = v
        if self.repulsion is not None:
            v = v + self.repulsion.adjustment(frame, v)  # eq. 20 applied at the end effector
        return TaskTerm(frame.J_ee, v, b_ff=frame.xd_dot)  # eq. 12: x_dot = J q_dot


@kernel
def _command(x_d, x_ee, xd_dot, k0, k, cap):  # type: ignore[no-untyped-def]
    """xd_dot + K_e e with K_e = diag(k0 + k |e|) (eqs. 22, 24, 26), |K_e e| capped at cap."""
    fb = np.empty(3)
    n2 = 0.0
    for i in range(3):
        e = x_d[i] - x_ee[i]  # eq. 24
        fb[i] = (k0[i] + k[i] * abs(e)) * e  # eq. 26
        n2 += fb[i] * fb[i]
    scale = 1.0
    if n2 > cap * cap:
        scale = cap / math.sqrt(n2)
    out = np.empty(3)
    for i in range(3):
        out[i] = xd_dot[i] + scale * fb[i]  # eq. 22
    return out
