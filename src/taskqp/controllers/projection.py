"""Exact recursive null-space projection over ordered priority levels (Siciliano-Slotine).

    q_dot_1 = J_1^+ x_1,   P_1 = I - J_1^+ J_1
    q_dot_k = q_dot_{k-1} + (J_k P_{k-1})^+ (x_k - J_k q_dot_{k-1}),
    P_k = P_{k-1} - (J_k P_{k-1})^+ (J_k P_{k-1})

With the tracking task first and the link avoidance second this is eq. 14. With
``compensation="feedforward"`` the compensation term uses the feed-forward-only solution
(J_k q_dot_ff instead of J_k q_dot_{k-1}), which is eq. 25 exactly as printed:
q_dot = J^+ (xd_dot + K_e e) + (J0 N)^+ (x_c - J0 J^+ xd_dot).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from ..dense import matmul, matvec, pinv
from ..kernels import kernel
from ..tasks.base import Task
from .base import LevelStatus, Solution, braked
from .stacking import Level, stack_level

if TYPE_CHECKING:
    from ..state import CycleState


class ProjectionController:
    """Recursive null-space projection; no inequality constraints.

    Args:
        levels: ordered priority levels; tasks inside a level are stacked with sqrt(weight).
        damping: damping of the pseudo-inverse of every level but the first [same unit as
            the task rows]; keeps joint speeds finite where J_k P_{k-1} loses rank.
        compensation: ``"recursive"`` (exact, eq. 14) or ``"feedforward"`` (eq. 25 as printed).
        rcond: relative cut-off for singular values when damping is 0.
    """

    def __init__(
        self,
        levels: Sequence[Sequence[Task]],
        damping: float = 0.05,
        compensation: Literal["recursive", "feedforward"] = "recursive",
        rcond: float = 1e-10,
    ) -> None:
        # regularisers only matter alone (min-norm, which the pseudo-inverse is already)
        self.levels = [Level.of(lv, regularizers=False) for lv in levels]
        self.damping, self.compensation, self.rcond = damping, compensation, rcond
        self._start: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None

    def prepare(self, state: CycleState) -> None:
        """The recursion's start (q_dot = 0, P = I) for the robot's nv."""
        self._begin(state.robot.nv)

    def _begin(self, nv: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        start = self._start
        if start is None or len(start[0]) != nv:  # (read-only: _project makes new ones)
            start = self._start = (np.zeros(nv), np.eye(nv))
        return start

    def rehearse(self, state: CycleState) -> None:
        """Nothing: every cycle takes the same path (its one kernel runs in the first)."""

    def solve(self, state: CycleState) -> Solution:
        """The command q_dot (nv,) [rad/s]; zero when a task gave NaN or inf."""
        nv = state.robot.nv
        start = self._begin(nv)
        qdot = qdot_ff = start[0]
        P = start[1]
        first = True
        feedforward = self.compensation == "feedforward"
        status: list[LevelStatus] = []
        for level in self.levels:
            A, b, b_ff, _ = stack_level(level, state)
            if A.shape[0] == 0:
                status.append("skipped")
                continue
            qdot, qdot_ff, P = _project(A, b, b_ff, P, qdot, qdot_ff,
                                        0.0 if first else self.damping, self.rcond, feedforward)
            first = False
            status.append("solved")
        # NaN or inf from a task (or a command whose square overflows): stand still (a list's
        # sum of squares: numpy's dot costs more on these few numbers)
        if not math.isfinite(sum([v * v for v in qdot.tolist()])):
            return Solution(np.zeros(nv), braked(len(status)))
        if qdot is start[0]:  # no rows at all: stand still (a new array)
            return Solution(np.zeros(nv), tuple(status))
        return Solution(qdot, tuple(status))


@kernel
def _project(A, b, b_ff, P, qdot, qdot_ff, damping, rcond, feedforward
             ):
    """One level of the recursion: (q_dot_k, q_dot_ff_k, P_k) from those of the level above.
    A (k, nv), b and b_ff (k,), P (nv, nv)."""
    AP = matmul(A, P)
    # (dense: LAPACK's SVD and solve cost ~5 us of set-up a call on these few numbers)
    Pinv = pinv(AP, rcond, damping)  # damped: M^T (M M^T + damping^2 I)^-1
    ref = qdot_ff if feedforward else qdot
    qdot = qdot + matvec(Pinv, b - matvec(A, ref))
    qdot_ff = qdot_ff + matvec(Pinv, b_ff - matvec(A, qdot_ff))
    return qdot, qdot_ff, P - matmul(Pinv, AP)
