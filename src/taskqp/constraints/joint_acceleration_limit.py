"""Joint acceleration limits on the box of q_dot, from the previous cycle's command."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..acceleration import per_joint
from ..checks import accelerations
from ..kernels import kernel
from .base import Constraint

if TYPE_CHECKING:
    from ..robot import RobotModel
    from ..state import CycleState


@dataclass
class JointAccelerationLimits(Constraint):
    """|q_dot - q_dot_prev| <= a_max * dt, q_dot_prev the previous cycle's command.

    Real controllers reject acceleration steps (libfranka: 10 rad/s^2 on the FR3); as a hard
    constraint of the QP the bound is solved together with the barriers, instead of being
    imposed after them. Where it conflicts with a joint-limit barrier the box keeps the upper
    bound (see QPController.constraint_rows); where it conflicts with a pseudo-distance row,
    level 1 is softened.

    Attributes:
        a_max: one limit for every joint, or one per joint [rad/s^2], or ``"robot"``: the
            robot's own (its maker's, else what its torques give, at most 50;
            :mod:`taskqp.acceleration`).
    """

    a_max: float | ArrayLike | str = 10.0

    trusted = True
    pair_reach = -math.inf  # never reads state.pairs

    def __post_init__(self) -> None:
        accelerations("JointAccelerationLimits.a_max", self.a_max)
        self._a: tuple[int, NDArray[np.float64]] | None = None  # (id(robot), a_max per joint)

    def prepare(self, state: CycleState) -> None:
        """The acceleration limit of each joint, for the state's robot."""
        self._limits(state.robot)

    def _limits(self, robot: RobotModel) -> NDArray[np.float64]:
        if self._a is None or self._a[0] != id(robot):  # per robot, once
            self._a = (id(robot), per_joint(self.a_max, robot))
        return self._a[1]

    def box(self, state: CycleState, lb: NDArray[np.float64], ub: NDArray[np.float64]
            ) -> None:
        _acceleration_box(state.qdot_prev, self._limits(state.robot), state.dt, lb, ub)


@kernel
def _acceleration_box(prev, a, dt, lb, ub):
    """lb = max(lb, prev - a dt), ub = min(ub, prev + a dt), in place."""
    for j in range(prev.shape[0]):
        step = a[j] * dt
        lb[j] = max(lb[j], prev[j] - step)
        ub[j] = min(ub[j], prev[j] + step)
