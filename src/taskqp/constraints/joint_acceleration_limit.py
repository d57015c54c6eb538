"""Joint acceleration limits on the box of q_dot, from the previous cycle's command."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ConfigError
from ..frame import Frame
from .base import Constraint


@dataclass
class JointAccelerationLimits(Constraint):
    """|q_dot - q_dot_prev| <= a_max * dt, q_dot_prev the previous cycle's command.

    Real controllers reject acceleration steps (libfranka: 10 rad/s^2 on the FR3); as a hard
    constraint of the QP the bound is solved together with the barriers, instead of being
    imposed after them. Where it conflicts with a joint-limit barrier the box keeps the upper
    bound (see QPController.constraint_rows); where it conflicts with a pseudo-distance row,
    level 1 is softened.

    Attributes:
        a_max: one limit for every joint, or one per joint [rad/s^2].
    """

    a_max: float | ArrayLike = 10.0

    def __post_init__(self) -> None:
        a = np.asarray(self.a_max, dtype=float)
        if not np.all(np.isfinite(a)) or np.any(a <= 0):
            raise ConfigError("JointAccelerationLimits.a_max", self.a_max,
                              "positive accelerations [rad/s^2]")

    def box(self, frame: Frame, lb: NDArray[np.float64], ub: NDArray[np.float64]) -> None:
        step = np.asarray(self.a_max, dtype=float) * frame.dt
        np.maximum(lb, frame.qdot_prev - step, out=lb)
        np.minimum(ub, frame.qdot_prev + step, out=ub)
