"""The per-cycle shared evaluation.

Each control cycle, :meth:`Frame.update` computes once what every task and constraint reads:
forward kinematics and the world Jacobian (one Pinocchio call), the positions and Jacobians of
every capsule endpoint and of the end effector (vectorised), every link x obstacle pair's
minimum pseudo-distance, minimiser, closest point and gradient, and the reference. Tasks and
constraints only combine these arrays.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .geometry import Hyperquadric, PairField, PairState
from .jit import kernel
from .reference import Reference
from .robot import RobotModel


class Frame:
    """Shared per-cycle state of one robot among fixed obstacles.

    Attributes (valid after :meth:`update`):
        q: (nq,) configuration; t: time [s]; dt: control period [s].
        x_ee: (3,) end-effector position [m]; J_ee: (3, nv) its Jacobian.
        a, b: (L, 3) capsule endpoints [m]; J_a, J_b: (L, 3, nv) their Jacobians.
        pairs: :class:`PairState` of all L x O pairs.
        x_d, xd_dot: (3,) reference position [m] and velocity [m/s].
        q0: (nq,) the configuration of the first update (the run's start).
        qdot_prev: (nv,) the previous cycle's command [rad/s].
        ee_command: (3,) nominal end-effector velocity x_d_dot + K_e e of this cycle [m/s]
            (written by the tracking task; x_d_dot before it runs).
        force: (3,) the repulsive velocity adjustment Delta x_adj of this cycle [m/s]
            (written by the repulsion field when a task uses it; zero otherwise).
    """

    def __init__(
        self,
        robot: RobotModel,
        obstacles: Sequence[Hyperquadric],
        reference: Reference,
        dt: float,
    ) -> None:
        self.robot = robot
        self.obstacles = list(obstacles)
        self.reference = reference
        self.dt = float(dt)
        self.field = PairField(self.obstacles, robot.radii)
        L = len(robot.capsules)
        self.n_links, self.n_obstacles = L, len(self.obstacles)
        joints = [c.joint for c in robot.capsules] * 2 + [robot.ee_joint]
        local = [c.a for c in robot.capsules] + [c.b for c in robot.capsules] + [robot.ee_local]
        self._ujoints = sorted(set(joints))
        self._pj = np.array([self._ujoints.index(j) for j in joints])
        self._local = np.array(local, dtype=float)  # (P, 3) in the joint frames
        self._moves = np.ascontiguousarray(robot.support[joints], dtype=np.bool_)  # (P, nv)
        self._world = pin.SE3.Identity().homogeneous  # joint 0 (the universe)
        self.q = np.zeros(robot.nq)
        self.q0: NDArray[np.float64] | None = None  # the first configuration seen
        self.t = 0.0
        self.qdot_prev = np.zeros(robot.nv)
        self.force = np.zeros(3)
        self.ee_command = np.zeros(3)
        self._ee_pd: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None

    def update(self, q: NDArray[np.float64], t: float) -> Frame:
        """Evaluate everything at configuration q (nq,) and time t [s]."""
        self.update_kinematics(q, t)
        self.update_distances()
        return self

    def update_kinematics(self, q: NDArray[np.float64], t: float) -> None:
        """Positions and Jacobians of every point, and the reference (first half of update)."""
        robot, data = self.robot, self.robot.data
        self.q, self.t = q, t
        if self.q0 is None:
            self.q0 = np.array(q, dtype=float)
        pin.computeJointJacobians(robot.model, data, q)  # FK + world Jacobian, once
        oMi = data.oMi
        M = np.array([oMi[j].homogeneous if j else self._world for j in self._ujoints])
        pts, Jp = _points_and_jacobians(M, self._pj, self._local, data.J, self._moves)
        self.points, self.J_points = pts, Jp
        L = self.n_links
        self.a, self.b, self.x_ee = pts[:L], pts[L : 2 * L], pts[2 * L]
        self.J_a, self.J_b, self.J_ee = Jp[:L], Jp[L : 2 * L], Jp[2 * L]
        self.x_d, self.xd_dot = self.reference(t)
        self.force = np.zeros(3)
        self.ee_command = self.xd_dot
        self._ee_pd = None

    def update_distances(self) -> None:
        """Every link x obstacle pair (second half of update)."""
        self.pairs: PairState = self.field.evaluate(self.a, self.b)

    # -- derived quantities, computed on demand -----------------------------------------------
    def pair_jacobian(self, links: NDArray[np.intp], obstacles: NDArray[np.intp]) -> NDArray:
        """(K, 3, nv) Jacobians of the closest points of the given pairs (lambda* fixed)."""
        lam = self.pairs.lam[links, obstacles][:, None, None]
        return (1.0 - lam) * self.J_a[links] + lam * self.J_b[links]

    def pair_gradient_rows(self, links: NDArray[np.intp], obstacles: NDArray[np.intp]) -> NDArray:
        """(K, nv) rows dS/dq of the given pairs (envelope theorem: grad^T J_p)."""
        g = self.pairs.grad[links, obstacles]  # (K, 3)
        return np.einsum("kc,kcn->kn", g, self.pair_jacobian(links, obstacles))

    def closest_pair(self) -> tuple[int, int, float]:
        """(link, obstacle, S) of the pair with the smallest pseudo-distance (eq. 9)."""
        if self.n_obstacles == 0:
            return -1, -1, np.inf
        flat = int(np.argmin(self.pairs.S))
        li, oi = divmod(flat, self.n_obstacles)
        return li, oi, float(self.pairs.S[li, oi])

    def ee_pseudo_distance(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """S (O,) and dS/dx (O, 3) at the end effector, inflated by the last link's radius."""
        if self._ee_pd is None:
            S, g = self.field.at_points(self.x_ee[None], self.n_links - 1)
            self._ee_pd = (S[0], g[0])
        return self._ee_pd


@kernel
def _points_and_jacobians(M, pj, local, J6, moves):  # type: ignore[no-untyped-def]
    """World positions (P, 3) of the points ``local`` (P, 3) fixed in joint frames M[pj]
    (4 x 4 placements), and their Jacobians (P, 3, nv) from the world Jacobian J6 (6, nv):
    v_p = v_O + w x p for every joint column that moves the point (``moves`` (P, nv))."""
    P, nv = local.shape[0], J6.shape[1]
    pts = np.empty((P, 3))
    Jp = np.zeros((P, 3, nv))
    for p in range(P):
        T = M[pj[p]]
        for i in range(3):
            pts[p, i] = T[i, 0] * local[p, 0] + T[i, 1] * local[p, 1] + T[i, 2] * local[p, 2] \
                + T[i, 3]
        x, y, z = pts[p, 0], pts[p, 1], pts[p, 2]
        for n in range(nv):
            if moves[p, n]:
                Jp[p, 0, n] = J6[0, n] + J6[4, n] * z - J6[5, n] * y
                Jp[p, 1, n] = J6[1, n] + J6[5, n] * x - J6[3, n] * z
                Jp[p, 2, n] = J6[2, n] + J6[3, n] * y - J6[4, n] * x
    return pts, Jp
