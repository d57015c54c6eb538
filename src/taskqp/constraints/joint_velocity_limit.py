"""Joint velocity limits on the box of q_dot."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from ..frame import Frame
from .base import Constraint


@dataclass
class JointVelocityLimits(Constraint):
    """|q_dot| <= scale * v_max, v_max from the robot model [rad/s].

    Attributes:
        scale: fraction of the model's limits, in (0, 1].
    """

    scale: float = 1.0

    def __post_init__(self) -> None:
        if not 0 < self.scale <= 1:
            raise ConfigError("JointVelocityLimits.scale", self.scale, "a fraction in (0, 1]")

    def box(self, frame: Frame, lb: NDArray[np.float64], ub: NDArray[np.float64]) -> None:
        v = self.scale * frame.robot.v_max
        np.maximum(lb, -v, out=lb)
        np.minimum(ub, v, out=ub)
