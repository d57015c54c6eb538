"""Prioritised QP: levels solved one after another, each keeping the optimum of those above.

Level k solves

    min  sum_t w_t |A_t q_dot - b_t|^2 + eps |q_dot|^2
    s.t. A_j q_dot = A_j q_dot*_{k-1}   for every task row j of the levels above
         G q_dot <= h,  lb <= q_dot <= ub   (every constraint, at every level)

Regularisers (e.g. Damping) add to their level's cost but reserve nothing below.
Because a level's cost is strictly convex in A_j q_dot, all its optima share A_j q_dot, so the
equalities keep exactly the optimal set of the levels above (strict priorities, not weights).
The equality rows are orthonormalised by an SVD first, so that dependent rows (e.g. an
avoidance Jacobian equal to the end-effector Jacobian) never reach the solver. eps (tiny)
makes every level's solution unique without changing what it preserves.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ..constraints.base import Constraint
from ..frame import Frame
from ..tasks.base import Task
from .backends import QPBackend
from .stacking import stack_level


class QPController:
    """Strict-priority QP over task levels with hard constraints.

    Args:
        levels: ordered priority levels of tasks.
        constraints: hard constraints, applied at every level.
        backend: the QP solver.
        regularization: eps added to every level's Hessian.
        rank_tol: singular values of the stacked upper-level rows below this are dropped.
    """

    mode = "qp"

    def __init__(
        self,
        levels: Sequence[Sequence[Task]],
        constraints: Sequence[Constraint],
        backend: QPBackend,
        regularization: float = 1e-10,
        rank_tol: float = 1e-9,
    ) -> None:
        self.levels = [list(lv) for lv in levels]
        self.constraints = list(constraints)
        self.backend = backend
        self.solver = backend.name
        self.eps = regularization
        self.rank_tol = rank_tol
        self.last_ok = True
        self.last_degraded = False

    def constraint_rows(
        self, frame: Frame
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray]:
        nv = frame.robot.nv
        lb, ub = np.full(nv, -np.inf), np.full(nv, np.inf)
        Gs, hs = [], []
        for c in self.constraints:
            c.box(frame, lb, ub)
            G, h = c.rows(frame)
            if G.shape[0]:
                Gs.append(G)
                hs.append(h)
        lb = np.minimum(lb, ub)  # a joint beyond a limit: the box must stay non-empty
        G = np.vstack(Gs) if Gs else np.zeros((0, nv))
        h = np.concatenate(hs) if hs else np.zeros(0)
        return G, h, lb, ub

    def solve(self, frame: Frame) -> NDArray[np.float64]:
        """q_dot (nv,) [rad/s]."""
        nv = frame.robot.nv
        G, h, lb, ub = self.constraint_rows(frame)
        eye = self.eps * np.eye(nv)
        qdot = np.clip(np.zeros(nv), lb, ub)
        upper: list[NDArray[np.float64]] = []
        ok, degraded, first = True, False, True
        for level in self.levels:
            A, b, _, kept = stack_level(level, frame)
            if A.shape[0] == 0:
                continue
            H = A.T @ A + eye
            g = -A.T @ b
            if upper:
                Aeq, beq = self._equalities(np.vstack(upper), qdot)
            else:
                Aeq, beq = np.zeros((0, nv)), np.zeros(0)
            x, level_ok = self.backend.solve(H, g, Aeq, beq, G, h, lb, ub)
            if not level_ok:
                if first:
                    ok = False  # no valid command: the (clipped) zero velocity stands
                else:
                    degraded = True  # keep the solution of the levels above
                break
            first = False
            qdot = x
            if kept:
                upper.append(A[:kept])
        self.last_ok, self.last_degraded = ok, degraded
        return qdot

    def _equalities(
        self, A_up: NDArray[np.float64], qdot: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        U, s, Vt = np.linalg.svd(A_up, full_matrices=False)
        r = int(np.sum(s > self.rank_tol * max(s[0], 1.0)))
        Aeq = Vt[:r]
        return Aeq, Aeq @ qdot
