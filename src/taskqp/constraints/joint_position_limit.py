"""Joint position limits as a discrete-time barrier on the box of q_dot."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..acceleration import per_joint
from ..checks import accelerations, real
from ..guard import brake_speed
from ..kernels import kernel
from .base import Barrier, Constraint

if TYPE_CHECKING:
    from ..robot import RobotModel
    from ..state import CycleState


@dataclass
class JointPositionLimits(Barrier):
    """q_lower + margin <= q <= q_upper - margin as the barriers h = q_upper - margin - q and
    h = q - q_lower - margin (:class:`~taskqp.constraints.base.Barrier`); each involves one
    joint, so they go to the QP as the box

        rate (q_lower + margin - q) <= q_dot <= rate (q_upper - margin - q).

    A joint that starts beyond a limit is driven back at rate ``gain``.

    With an acceleration limit ``a_max`` the box also keeps each joint slow enough to stop at
    ``braking_share`` of a_max before its limit (``brake_speed``: room is left for a plant
    that lags and for encoder noise), and never asks a joint to slow down by more than
    a_max dt in one cycle where the full a_max still stops it within ``tolerance`` past the
    limit (near a limit, the noise of a measured q moves the barrier by more than the
    acceleration box allows; docs/reliability.md, "Limits under encoder noise").

    Attributes:
        gain: barrier rate [1/s].
        margin: [rad] kept from each limit.
        a_max: [rad/s^2] the acceleration limit, one for every joint or one per joint, or
            ``"robot"`` (as the stack's JointAccelerationLimits); None: no braking bound.
        tolerance: [rad] how far past a limit (by the measured q) the joint may be braked at
            a_max rather than stopped at once.
        braking_share: the share of a_max, in (0, 1], the box counts on to stop a joint before
            its limit (0.7: at 0.5, sweep scene 825 turned one cycle infeasible at 50
            rad/s^2; docs/reliability.md).
    """

    gain: float = 20.0
    margin: float = 0.0
    a_max: float | ArrayLike | str | None = None
    tolerance: float = 0.0
    braking_share: float = 0.7
    trusted = True
    pair_reach = -math.inf  # never reads state.pairs
    rows = Constraint.rows  # the barrier rows are a box: see box()

    def __post_init__(self) -> None:
        real("JointPositionLimits.gain", self.gain, "a positive rate [1/s]", gt=0.0,
             finite=False)
        real("JointPositionLimits.margin", self.margin, "a finite margin >= 0 [rad]", ge=0.0)
        real("JointPositionLimits.tolerance", self.tolerance, "a finite tolerance >= 0 [rad]",
             ge=0.0)
        real("JointPositionLimits.braking_share", self.braking_share, "a share in (0, 1]",
             gt=0.0, le=1.0)
        accelerations("JointPositionLimits.a_max", self.a_max, none_ok=True)
        self._a: tuple[int, NDArray[np.float64]] | None = None  # (id(robot), a_max per joint)

    def compute_barrier(self, state: CycleState
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64], None]:
        """(h (2 nv,), dh/dq (2 nv, nv), None): upper barriers first, then lower ones."""
        r = state.robot
        eye = np.eye(r.nv)
        h = np.concatenate([r.q_upper - self.margin - state.q, state.q - r.q_lower - self.margin])
        return h, np.vstack([-eye, eye]), None

    def prepare(self, state: CycleState) -> None:
        """The acceleration limit of each joint, for the state's robot."""
        self._limits(state.robot)

    def _limits(self, robot: RobotModel) -> NDArray[np.float64]:
        if self._a is None or self._a[0] != id(robot):  # per robot, once (zeros: no a_max)
            self._a = (id(robot), per_joint(0.0 if self.a_max is None else self.a_max, robot))
        return self._a[1]

    def box(self, state: CycleState, lb: NDArray[np.float64], ub: NDArray[np.float64]
            ) -> None:
        robot = state.robot
        a = self._limits(robot)
        # infinite limits give -inf / +inf here, which leave the box as it is
        _position_box(state.q, robot.q_lower, robot.q_upper, float(self.margin),
                      self.rate(state.dt), state.qdot_prev, a, self.a_max is not None,
                      float(self.tolerance), float(self.braking_share), state.dt, lb, ub)


@kernel
def _position_box(q, q_lo, q_hi, margin, rate, prev, a, has_a, tol, share, dt, lb, ub):
    """lb = max(lb, rate (q_lo + margin - q)), ub = min(ub, rate (q_hi - margin - q)), in
    place; with ``has_a`` also within the braking speed at ``share`` of a_max, and yielding to the
    acceleration box where the full a_max stops the joint within ``tol`` past the limit."""
    for j in range(q.shape[0]):
        up = q_hi[j] - margin - q[j]
        down = q[j] - q_lo[j] - margin
        hi = rate * up
        lo = -rate * down
        if has_a:
            if up > 0.0:
                hi = min(hi, brake_speed(share * a[j], up, dt))
            if down > 0.0:
                lo = max(lo, -brake_speed(share * a[j], down, dt))
            adt = a[j] * dt
            if hi < prev[j] - adt:
                hi = max(hi, min(prev[j] - adt, brake_speed(a[j], q_hi[j] + tol - q[j], dt)))
            if lo > prev[j] + adt:
                lo = min(lo, max(prev[j] + adt, -brake_speed(a[j], q[j] - q_lo[j] + tol, dt)))
        lb[j] = max(lb[j], lo)
        ub[j] = min(ub[j], hi)
