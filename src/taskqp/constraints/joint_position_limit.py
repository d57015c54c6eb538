"""Joint position limits as a discrete-time barrier on the box of q_dot."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..checks import real
from ..kernels import kernel
from .base import Barrier, Constraint

if TYPE_CHECKING:
    from ..state import CycleState


@dataclass
class JointPositionLimits(Barrier):
    """q_lower + margin <= q <= q_upper - margin as the barriers h = q_upper - margin - q and
    h = q - q_lower - margin (:class:`~taskqp.constraints.base.Barrier`); each involves one
    joint, so they go to the QP as the box

        rate (q_lower + margin - q) <= q_dot <= rate (q_upper - margin - q).

    A joint that starts beyond a limit is driven back at rate ``gain``.

    Attributes:
        gain: barrier rate [1/s].
        margin: [rad] kept from each limit.
    """

    gain: float = 20.0
    margin: float = 0.0
    trusted = True
    rows = Constraint.rows  # the barrier rows are a box: see box()

    def __post_init__(self) -> None:
        real("JointPositionLimits.gain", self.gain, "a positive rate [1/s]", gt=0.0,
             finite=False)
        real("JointPositionLimits.margin", self.margin, "a finite margin >= 0 [rad]", ge=0.0)

    def compute_barrier(self, state: CycleState
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64], None]:
        """(h (2 nv,), dh/dq (2 nv, nv), None): upper barriers first, then lower ones."""
        r = state.robot
        eye = np.eye(r.nv)
        h = np.concatenate([r.q_upper - self.margin - state.q, state.q - r.q_lower - self.margin])
        return h, np.vstack([-eye, eye]), None

    def box(self, state: CycleState, lb: NDArray[np.float64], ub: NDArray[np.float64]
            ) -> None:
        robot = state.robot
        # infinite limits give -inf / +inf here, which leave the box as it is
        _position_box(state.q, robot.q_lower, robot.q_upper, float(self.margin),
                      self.rate(state.dt), lb, ub)


@kernel
def _position_box(q, q_lo, q_hi, margin, rate, lb, ub):
    """lb = max(lb, rate (q_lo + margin - q)), ub = min(ub, rate (q_hi - margin - q)), in
    place."""
    for j in range(q.shape[0]):
        lb[j] = max(lb[j], rate * (q_lo[j] + margin - q[j]))
        ub[j] = min(ub[j], rate * (q_hi[j] - margin - q[j]))
