"""Prioritised QP: levels solved one after another, each keeping the optimum of those above.

Level k solves

    min  sum_t w_t |A_t q_dot - b_t|^2 + eps |q_dot|^2
    s.t. A_j q_dot = A_j q_dot*_{k-1}   for every task row j of the levels above
         G q_dot <= h,  lb <= q_dot <= ub   (every constraint, at every level)

Regularisers (e.g. Damping) add to their level's cost but reserve nothing below.
Because a level's cost is strictly convex in A_j q_dot, all its optima share A_j q_dot, so the
equalities keep exactly the optimal set of the levels above (strict priorities, not weights).
The equalities are not passed to the solver: an SVD of the rows above gives an orthonormal
basis Z of their null space (dependent rows, e.g. an avoidance Jacobian equal to the
end-effector Jacobian, drop out), and the level is solved for z in q_dot = q_dot* + Z z, with
the constraints (and the box, as rows) widened by a tiny ``relax``. That keeps the levels above
exactly and leaves z = 0 feasible, where equality rows on top of active inequalities made
proxsuite run to its iteration cap. eps (tiny) makes every level's solution unique without
changing what it preserves.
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
        slack_weight: penalty on the inequality slack when level 1 must be softened.
        relax: lower levels see the inequality rows and the box widened by this much: the
            level above satisfies them only to the solver's tolerance, and a lower level
            would otherwise face an empty or single-point feasible set (proxsuite then runs
            to its iteration cap).
    """

    mode = "qp"

    def __init__(
        self,
        levels: Sequence[Sequence[Task]],
        constraints: Sequence[Constraint],
        backend: QPBackend,
        regularization: float = 1e-10,
        rank_tol: float = 1e-9,
        slack_weight: float = 1e4,
        relax: float = 1e-7,
    ) -> None:
        self.levels = [list(lv) for lv in levels]
        self.constraints = list(constraints)
        self.backend = backend
        self.solver = backend.name
        self.eps = regularization
        self.rank_tol = rank_tol
        self.slack_weight = slack_weight
        self.relax = relax
        self._no_eq, self._no_b = np.zeros((0, 0)), np.zeros(0)
        self._below: dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
        self._eye = np.zeros((0, 0))  # eps * I, made once for the robot's nv
        self.last_ok = True
        self.last_degraded = False
        self.last_rung = 0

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
        """q_dot (nv,) [rad/s]; never raises on numerical trouble (see :attr:`last_rung`).

        The ladder when level 1 cannot be solved:
          rung 0: solved as posed;
          rung 1: the inequality rows are softened, G q_dot - s <= h with s >= 0 and a
                  penalty ``slack_weight`` |s|^2, so the nearest-to-feasible command is used;
          rung 2: brake: q_dot = 0 clipped to the box (the joint-limit barrier).
        Rungs 1 and 2 count as infeasible cycles; a failed lower level keeps the levels above
        (a degraded cycle).
        """
        nv = frame.robot.nv
        G, h, lb, ub = self.constraint_rows(frame)
        if self._eye.shape[0] != nv:
            self._eye = self.eps * np.eye(nv)
            self._no_eq = np.zeros((0, nv))
        eye = self._eye
        brake = np.clip(np.zeros(nv), lb, ub)
        if not (np.all(np.isfinite(G)) and np.all(np.isfinite(h))
                and not np.any(np.isnan(lb)) and not np.any(np.isnan(ub))):
            self.last_ok, self.last_degraded, self.last_rung = False, False, 2
            return np.where(np.isfinite(brake), brake, 0.0)
        qdot = brake
        upper: list[NDArray[np.float64]] = []
        degraded, first, rung = False, True, 0
        for level in self.levels:
            A, b, _, kept = stack_level(level, frame)
            if A.shape[0] == 0:
                continue
            if upper:
                Z = self._nullspace(np.vstack(upper))
                if Z.shape[1] == 0:
                    break  # the levels above use every degree of freedom
                x, level_ok = self._solve_below(A, b, Z, qdot, G, h, lb, ub)
            else:
                H, g = A.T @ A + eye, -A.T @ b
                x, level_ok = self._solve(H, g, self._no_eq, self._no_b, G, h, lb, ub)
            if not level_ok and first:
                x, level_ok = self._softened(H, g, G, h, lb, ub)
                rung = 1 if level_ok else 2
                if not level_ok:
                    qdot = brake
                    break
            elif not level_ok:
                degraded = True  # keep the solution of the levels above
                break
            first = False
            qdot = x
            if kept:
                upper.append(A[:kept])
            if rung:
                break  # a softened level 1 leaves nothing exact to build on
        self.last_ok, self.last_degraded, self.last_rung = rung == 0, degraded, rung
        return qdot

    def _solve(self, H, g, Aeq, beq, G, h, lb, ub, warm=True):  # type: ignore[no-untyped-def]
        if not (np.all(np.isfinite(H)) and np.all(np.isfinite(g)) and np.all(np.isfinite(beq))):
            return np.zeros(H.shape[0]), False
        try:
            x, ok = self.backend.solve(H, g, Aeq, beq, G, h, lb, ub, warm=warm)
        except Exception:  # a solver that raises is a failed level, never a crashed loop
            return np.zeros(H.shape[0]), False
        return x, ok and bool(np.all(np.isfinite(x)))

    def _softened(self, H, g, G, h, lb, ub):  # type: ignore[no-untyped-def]
        """Level 1 with slack s >= 0 on every inequality row (rung 1)."""
        n, m = H.shape[0], G.shape[0]
        if m == 0:
            return np.zeros(n), False
        # rows scaled to O(1), so that the slack penalty neither swamps nor vanishes
        scale = 1.0 / np.maximum(np.maximum(np.linalg.norm(G, axis=1), np.abs(h)), 1.0)
        G, h = G * scale[:, None], h * scale
        Hs = np.zeros((n + m, n + m))
        Hs[:n, :n] = H
        Hs[n:, n:] = self.slack_weight * np.eye(m)
        gs = np.concatenate([g, np.zeros(m)])
        Gs = np.hstack([G, -np.eye(m)])
        lbs = np.concatenate([lb, np.zeros(m)])
        ubs = np.concatenate([ub, np.full(m, np.inf)])
        x, ok = self._solve(Hs, gs, np.zeros((0, n + m)), np.zeros(0), Gs, h, lbs, ubs)
        return x[:n], ok

    def _nullspace(self, A_up: NDArray[np.float64]) -> NDArray[np.float64]:
        """(nv, k) orthonormal basis of the null space of the rows kept above."""
        _, s, Vt = np.linalg.svd(A_up, full_matrices=True)
        r = int(np.sum(s > self.rank_tol * max(s[0], 1.0)))
        return Vt[r:].T

    def _solve_below(self, A, b, Z, qdot, G, h, lb, ub):  # type: ignore[no-untyped-def]
        """A lower level in the null space of the levels above: q_dot = q_dot* + Z z.

        The levels above hold exactly by construction (no equality rows for the solver), and
        the constraints, widened by ``relax``, leave z = 0 strictly feasible: the level above
        met them to the solver's tolerance only.
        """
        k, r = Z.shape[1], self.relax
        AZ = A @ Z
        eye_k, free = self._below.get(k) or self._below.setdefault(
            k, (self.eps * np.eye(k), np.full(k, np.inf)))  # made once per null-space size
        H = AZ.T @ AZ + eye_k
        g = -AZ.T @ (b - A @ qdot)
        C = np.vstack([G @ Z, Z, -Z])  # constraint rows, then the box as rows
        u = np.concatenate([h - G @ qdot, ub - qdot, qdot - lb])
        # unit rows: the same relax for every row, none that dwarfs the others; rows z cannot
        # move (a joint the levels above fix completely) are left out
        norm = np.sqrt(np.einsum("ij,ij->i", C, C))
        keep = norm > 1e-9
        C, u = C[keep] / norm[keep, None], u[keep] / norm[keep] + r
        # z lives in this cycle's basis Z: last cycle's z is no start for it
        z, ok = self._solve(H, g, np.zeros((0, k)), self._no_b, C, u, -free, free, warm=False)
        return qdot + Z @ z, ok
