"""Joint velocity limits on the box of q_dot."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..checks import real
from ..kernels import kernel
from .base import Constraint

if TYPE_CHECKING:
    from ..state import CycleState


@dataclass
class JointVelocityLimits(Constraint):
    """|q_dot| <= scale * v_max, v_max from the robot model [rad/s].

    Attributes:
        scale: fraction of the model's limits, in (0, 1].
    """

    scale: float = 1.0

    trusted = True
    pair_reach = -math.inf  # never reads state.pairs

    def __post_init__(self) -> None:
        real("JointVelocityLimits.scale", self.scale, "a fraction in (0, 1]", gt=0.0, le=1.0)

    def box(self, state: CycleState, lb: NDArray[np.float64], ub: NDArray[np.float64]
            ) -> None:
        _velocity_box(state.robot.v_max, float(self.scale), lb, ub)


@kernel
def _velocity_box(v_max, scale, lb, ub):
    """lb = max(lb, -scale v_max), ub = min(ub, scale v_max), in place."""
    for j in range(lb.shape[0]):
        v = scale * v_max[j]
        lb[j] = max(lb[j], -v)
        ub[j] = min(ub[j], v)
