"""Joint position limits as a discrete-time barrier on the box of q_dot."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from ..frame import Frame
from .base import Constraint


@dataclass
class JointPositionLimits(Constraint):
    """q_lower <= q <= q_upper, enforced as gamma (q_lower - q) / dt <= q_dot <=
    gamma (q_upper - q) / dt with gamma = min(1, gain * dt).

    A joint that starts beyond a limit is driven back at rate ``gain``.

    Attributes:
        gain: barrier rate [1/s].
        margin: [rad] kept from each limit.
    """

    gain: float = 20.0
    margin: float = 0.0

    def __post_init__(self) -> None:
        if not self.gain > 0:
            raise ConfigError("JointPositionLimits.gain", self.gain, "a positive rate [1/s]")
        if not self.margin >= 0:
            raise ConfigError("JointPositionLimits.margin", self.margin, "a margin >= 0 [rad]")

    def box(self, frame: Frame, lb: NDArray[np.float64], ub: NDArray[np.float64]) -> None:
        robot = frame.robot
        k = min(1.0, self.gain * frame.dt) / frame.dt
        # infinite limits give -inf / +inf here, which leave the box as it is
        np.maximum(lb, k * (robot.q_lower + self.margin - frame.q), out=lb)
        np.minimum(ub, k * (robot.q_upper - self.margin - frame.q), out=ub)
