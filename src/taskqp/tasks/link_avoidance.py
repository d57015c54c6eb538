"""Avoidance velocity of the link point closest to an obstacle (eqs. 13, 20, 23)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from ..frame import Frame
from .base import Task, TaskTerm
from .repulsion import DynamicRepulsion


@dataclass
class LinkAvoidance(Task):
    """Drive the closest link point away from the closest obstacle: J0 q_dot = x0_dot (eq. 13).

    The closest point is the minimiser of eq. 9 over every link and obstacle. While its
    pseudo-distance S is below ``threshold``, its desired velocity is (eq. 23, coherent reading)

        x0_dot = V_max tanh(k (1 - S / S_th)) / tanh(k) * n,   n = grad S / |grad S|,

    V_max at contact, zero at the threshold, pointing away from the obstacle. ``profile=
    "printed"`` evaluates eq. 23 as printed instead: V_max tanh(4 d_pm - 8 S) n for S > d_pm,
    zero otherwise (see docs/paper-notes.md). Beyond the threshold the task has no rows.

    Attributes:
        threshold: S_th, the pseudo-distance below which the task acts.
        v_max: V_max [m/s].
        sharpness: k of the tanh profile.
        profile: ``"tanh"`` (coherent) or ``"printed"``.
        repulsion: when set, x_c = x0_dot + Delta x_adj (eq. 20 as printed: the end-effector
            field added to the closest point's velocity).
        weight: weight inside its priority level.
    """

    threshold: float = 3.0
    v_max: float = 0.2
    sharpness: float = 4.0
    profile: Literal["tanh", "printed"] = "tanh"
    repulsion: DynamicRepulsion | None = None
    weight: float = 1.0

    def __post_init__(self) -> None:
        if not self.threshold > 0:
            raise ConfigError("LinkAvoidance.threshold", self.threshold, "a positive S")
        if not self.v_max >= 0:
            raise ConfigError("LinkAvoidance.v_max", self.v_max, "a speed >= 0 [m/s]")
        if self.profile not in ("tanh", "printed"):
            raise ConfigError("LinkAvoidance.profile", self.profile, "'tanh' or 'printed'")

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

    def compute(self, frame: Frame) -> TaskTerm:
        li, oi, S = frame.closest_pair()
        if li < 0 or not self.active(S):
            return TaskTerm.empty(frame.robot.nv)
        g = frame.pairs.grad[li, oi]
        # eq. 23: speed(S) along n = grad S / |grad S|
        x0_dot: NDArray[np.float64] = g * (self.speed(S) / max(math.sqrt(float(g @ g)), 1e-12))
        if self.repulsion is not None:
            x0_dot = x0_dot + self.repulsion.adjustment(frame, frame.ee_command)  # eq. 20
        lam = float(frame.pairs.lam[li, oi])
        J0 = (1.0 - lam) * frame.J_a[li] + lam * frame.J_b[li]  # eq. 13, lambda* held fixed
        return TaskTerm(J0, x0_dot)
