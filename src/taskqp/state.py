"""What one control cycle knows, and the kinematic queries it answers on demand.

A :class:`CycleState` belongs to one :class:`~taskqp.controller.Controller`. At the start of each
cycle the controller gives it the measured joint state, the time and the target; everything
else (forward kinematics, point and frame Jacobians, the link x obstacle pairs, the end
effector's pseudo-distance) is computed the first time a task or constraint asks for it and
cached until the next cycle, so a stack pays only for what it uses and a new task needs no edit
here. Tasks and constraints only read it, and a quantity several of them share (the repulsive
adjustment) is computed once by its owner through :meth:`CycleState.memo` and handed to
whoever asks. With ``read_only=True`` (``Controller(strict=True)``, for developing a task)
every array it hands out is read-only, so a task that writes into one fails at once; by default
they are not, because numba compiles a kernel anew for every mix of read-only and writable
arguments, and the loop must never compile.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .chain import Chain, points_and_jacobians
from .geometry import PairField, PairState
from .geometry.capsule_pairs import SelfPairState
from .geometry.capsule_pairs import evaluate as self_pair_distances
from .kernels import kernel
from .robot import RobotModel
from .world import World

T = TypeVar("T")
_MISSING = object()




class CycleState:
    """The state of one cycle: inputs set by the controller, queries answered on demand.

    Inputs (read-only properties):
        robot, world, dt [s]; q (nq,) [rad] measured; t [s]; x_d (3,) [m], xd_dot (3,) [m/s]
        the end-effector target; qdot_measured (nv,) [rad/s] or None; qdot_prev (nv,)
        [rad/s] the controller's previous command; accel_prev (nv,) [rad/s^2] its
        acceleration; q_start (nq,) the first configuration
        since the controller was made or reset.

    Queries (computed when first read in a cycle, then cached):
        x_ee (3,), J_ee (3, nv): end-effector position [m] and Jacobian;
        a, b (L, 3), J_a, J_b (L, 3, nv): capsule endpoints and their Jacobians;
        pairs: :class:`~taskqp.geometry.PairState` of every link x obstacle pair (its arrays
        but S_min are the state's own, written over by the next cycle's);
        self_pairs: :class:`~taskqp.geometry.capsule_pairs.SelfPairState` of every checked
        pair of the robot's own capsules (robot.self_pairs; its arrays are the state's own,
        written over by the next cycle's: copy what must outlive the cycle);
        :meth:`closest_pair`, :meth:`ee_pseudo_distance`, :meth:`frame_placement`,
        :meth:`frame_jacobian`, :meth:`memo`; :attr:`last_step` (the previous cycle's pair S
        and the joint step since, which the controller records with :meth:`finish`);
        :attr:`qdot_box`, :attr:`qdot_boxes` and :attr:`last_qdot_boxes` (the command's box,
        and each box constraint's own, this and the previous cycle).
    """

    def __init__(self, robot: RobotModel, world: World, dt: float, read_only: bool = False,
                 reach: float = math.inf) -> None:
        self.robot = robot
        self.read_only = read_only
        #: pairs that cannot come below this S are bounded, not searched (Stack.pair_reach)
        self.reach = float(reach)
        self.world = world
        self.dt = float(dt)
        self.field = PairField(world, robot.radii)
        L = len(robot.capsules)
        self.n_links = L
        joints = [c.joint for c in robot.capsules] * 2 + [robot.ee_joint]
        local = [c.a for c in robot.capsules] + [c.b for c in robot.capsules] + [robot.ee_local]
        self._ujoints = sorted(set(joints))
        self._pj = np.array([self._ujoints.index(j) for j in joints])
        self._local = np.array(local, dtype=float)  # (P, 3) in the joint frames
        self._moves = np.ascontiguousarray(robot.support[joints], dtype=np.bool_)  # (P, nv)
        self._world_M = pin.SE3.Identity().homogeneous  # joint 0 (the universe)
        self._M = np.empty((len(self._ujoints), 4, 4))
        # one kernel from q when every joint has one axis (taskqp.chain), else Pinocchio's
        self._chain = Chain.of(robot.model)
        self._pj_joint = np.array(joints, dtype=np.int64)  # (P,) the points' joints
        self._pin = False  # whether robot.data holds this cycle's kinematics
        self._q = np.zeros(robot.nq)
        self._q_start = np.zeros(robot.nq)
        self._prev = np.zeros(robot.nv)
        self._no_acc = np.zeros(robot.nv)
        self._no_acc.flags.writeable = False
        self._acc = self._no_acc
        self._qd: NDArray[np.float64] | None = None
        self._t = 0.0
        self._x_d = np.zeros(3)
        self._xd_dot = np.zeros(3)
        self._kin = False
        self._pairs: PairState | None = None
        self._self: SelfPairState | None = None
        self._self_buf: SelfPairState | None = None  # self_pairs' arrays, reused each cycle
        self._pairs_buf: PairState | None = None  # pairs' (all but S_min), reused each cycle
        self._radii = np.ascontiguousarray(robot.radii, dtype=float)
        self._rates: NDArray[np.float64] | None = None
        self._still: NDArray[np.float64] | None = None
        self._ee_pd: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        self._frames: dict[tuple[int, int], Any] = {}  # frame Jacobians (key 0, 1), placements (-1)
        self._memo: dict[int, Any] = {}
        # the previous cycle, for what the linear prediction of its step missed
        self._last_q = np.zeros(robot.nq)
        self._last_t = 0.0
        self._last_S = np.zeros((0, 0))  # (L, O) of the previous cycle, if _has_last
        self._has_last = False
        self._no_boxes = np.zeros((0, robot.nv))
        self._boxes = (self._no_boxes, self._no_boxes)  # each constraint's box, this cycle
        self._last_lbs, self._last_ubs = self._no_boxes, self._no_boxes
        self._has_last_box = False  # the previous cycle's boxes, for last_qdot_boxes
        self._dq = np.zeros(robot.nv)
        self._no_last = np.zeros((0, 0))
        self._no_box = np.zeros(0)
        self._box: tuple[NDArray[np.float64], NDArray[np.float64]] = (self._no_box,
                                                                      self._no_box)

    # -- the controller's side --------------------------------------------------------------
    def begin(
        self,
        q: NDArray[np.float64],
        t: float,
        qdot_prev: NDArray[np.float64],
        q_start: NDArray[np.float64],
        qdot_measured: NDArray[np.float64] | None = None,
        accel_prev: NDArray[np.float64] | None = None,
    ) -> None:
        """Start a cycle (called by the controller, never by a task): every cached query is
        dropped. The arrays are the controller's own; the state hands them out read-only."""
        self._q, self._t, self._prev, self._q_start = q, float(t), qdot_prev, q_start
        self._qd = qdot_measured
        self._acc = self._no_acc if accel_prev is None else accel_prev
        self._kin = False
        self._pin = False
        self._pairs = None
        self._self = None
        self._rates = None
        self._ee_pd = None
        self._box = (self._no_box, self._no_box)
        self._boxes = (self._no_boxes, self._no_boxes)
        if self._frames:
            self._frames.clear()
        if self._memo:
            self._memo.clear()

    def set_box(self, lb: NDArray[np.float64], ub: NDArray[np.float64],
                lbs: NDArray[np.float64] | None = None, ubs: NDArray[np.float64] | None = None
                ) -> None:
        """The box lb <= q_dot <= ub (nv,) [rad/s] of this cycle's constraints, and the boxes
        lbs, ubs (nb, nv) it combines (called by the QP mode before the constraint rows and
        the yielding boxes, which may read them as :attr:`qdot_box`, :attr:`qdot_boxes`)."""
        if lbs is None or ubs is None:
            lbs = ubs = self._no_boxes
        if self.read_only:  # the mode's own arrays: hand out frozen copies
            lb, ub, lbs, ubs = lb.copy(), ub.copy(), lbs.copy(), ubs.copy()
            _freeze(lb, ub)
            _freeze(lbs, ubs)
        self._box = (lb, ub)
        self._boxes = (lbs, ubs)

    @property
    def qdot_box(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(lb, ub) (nv,) the command's box from the constraints' boxes (velocity,
        acceleration and position limits) [rad/s], once the QP mode has combined them;
        before that, or in projection mode, two empty arrays."""
        return self._box

    @property
    def qdot_boxes(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(lbs, ubs) (nb, nv) [rad/s]: each box constraint's own box, whose combination is
        :attr:`qdot_box` (-BIG / +BIG where one sets no bound); (0, nv) before the QP mode set
        them, or in projection mode."""
        return self._boxes

    @property
    def last_qdot_boxes(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The previous cycle's :attr:`qdot_boxes` (how fast each limit moves: the jerk
        limit's anticipation); (0, nv) on a first cycle or when it had none."""
        if not self._has_last_box:
            return self._no_boxes, self._no_boxes
        return self._last_lbs, self._last_ubs

    def finish(self) -> None:
        """End a cycle (called by the controller after its command): remember q, t and, if
        the cycle evaluated them, the pairs' S, for :attr:`last_step` of the next cycle."""
        self._last_q[:] = self._q
        self._last_t = self._t
        lbs, ubs = self._boxes
        self._has_last_box = lbs.shape[0] > 0
        if self._has_last_box:
            if self._last_lbs.shape != lbs.shape:
                self._last_lbs, self._last_ubs = np.empty_like(lbs), np.empty_like(ubs)
            self._last_lbs[:] = lbs
            self._last_ubs[:] = ubs
        self._has_last = self._pairs is not None
        if self._pairs is not None:
            S = self._pairs.S
            if self._last_S.shape != S.shape:
                self._last_S = np.empty_like(S)
            # a bound is no S to measure a step's miss on: inf where the pair was bounded
            _remember(S, self._pairs.exact, self._last_S)

    def forget(self) -> None:
        """Forget the previous cycle (a new run)."""
        self._has_last = False
        self._has_last_box = False

    def set_target(self, x_d: NDArray[np.float64], xd_dot: NDArray[np.float64]) -> None:
        """The end-effector target of this cycle (called by the controller)."""
        self._x_d, self._xd_dot = x_d, xd_dot

    # -- inputs ------------------------------------------------------------------------------
    @property
    def q(self) -> NDArray[np.float64]:
        return self._q

    @property
    def t(self) -> float:
        return self._t

    @property
    def qdot_prev(self) -> NDArray[np.float64]:
        return self._prev

    @property
    def accel_prev(self) -> NDArray[np.float64]:
        """(nv,) [rad/s^2] the acceleration of the previous command, (q_dot_prev - the one
        before) / dt; zero on a controller's first cycle and after ``reset()`` (a run starts
        at rest)."""
        return self._acc

    @property
    def qdot_measured(self) -> NDArray[np.float64] | None:
        return self._qd

    @property
    def qdot(self) -> NDArray[np.float64]:
        """The measured joint velocity when the loop gave one, else the previous command."""
        return self._prev if self._qd is None else self._qd

    @property
    def q_start(self) -> NDArray[np.float64]:
        return self._q_start

    @property
    def x_d(self) -> NDArray[np.float64]:
        return self._x_d

    @property
    def xd_dot(self) -> NDArray[np.float64]:
        return self._xd_dot

    @property
    def n_obstacles(self) -> int:
        return len(self.world)

    # -- kinematics ---------------------------------------------------------------------------
    def _pinocchio(self) -> None:
        """robot.data's FK and world Jacobian at this cycle's q (for frame queries)."""
        if not self._pin:
            pin.computeJointJacobians(self.robot.model, self.robot.data, self._q)
            self._pin = True

    def _kinematics(self) -> None:
        ch = self._chain
        if ch is not None:
            pts, Jp = points_and_jacobians(self._q, ch.joints, ch.placements, ch.axes,
                                           self._pj_joint, self._local, self._moves)
        else:
            self._pinocchio()
            oMi, M = self.robot.data.oMi, self._M
            for i, j in enumerate(self._ujoints):
                M[i] = oMi[j].homogeneous if j else self._world_M
            pts, Jp = _points_and_jacobians(M, self._pj, self._local, self.robot.data.J,
                                            self._moves)
        if self.read_only:
            _freeze(pts, Jp)
        L = self.n_links
        self._a, self._b, self._x_ee = pts[:L], pts[L : 2 * L], pts[2 * L]
        self._J_a, self._J_b, self._J_ee = Jp[:L], Jp[L : 2 * L], Jp[2 * L]
        self._kin = True

    @property
    def x_ee(self) -> NDArray[np.float64]:
        if not self._kin:
            self._kinematics()
        return self._x_ee

    @property
    def J_ee(self) -> NDArray[np.float64]:
        if not self._kin:
            self._kinematics()
        return self._J_ee

    @property
    def a(self) -> NDArray[np.float64]:
        if not self._kin:
            self._kinematics()
        return self._a

    @property
    def b(self) -> NDArray[np.float64]:
        if not self._kin:
            self._kinematics()
        return self._b

    @property
    def J_a(self) -> NDArray[np.float64]:
        if not self._kin:
            self._kinematics()
        return self._J_a

    @property
    def J_b(self) -> NDArray[np.float64]:
        if not self._kin:
            self._kinematics()
        return self._J_b

    def frame_placement(self, name: str) -> pin.SE3:
        """World placement of the model frame ``name``. Cached for the cycle."""
        fid = self.robot.frame_id(name)
        key = (fid, -1)
        M = self._frames.get(key)
        if M is None:
            self._pinocchio()
            frame = self.robot.model.frames[fid]
            M = self._frames[key] = self.robot.data.oMi[frame.parentJoint] * frame.placement
        return M

    def frame_jacobian(self, name: str, world_aligned: bool = True) -> NDArray[np.float64]:
        """(6, nv) Jacobian of frame ``name``, linear rows first: in the world-aligned frame at
        the frame's origin (default), or in the frame itself. Cached for the cycle."""
        fid = self.robot.frame_id(name)
        key = (fid, int(world_aligned))
        J = self._frames.get(key)
        if J is None:
            self._pinocchio()
            rf = pin.LOCAL_WORLD_ALIGNED if world_aligned else pin.LOCAL
            J = self._frames[key] = pin.getFrameJacobian(
                self.robot.model, self.robot.data, fid, rf)
            if self.read_only:
                _freeze(J)
        return J

    # -- distances ----------------------------------------------------------------------------
    @property
    def pairs(self) -> PairState:
        """Every link x obstacle pair: S, lambda*, closest point, grad S (eqs. 4-9)."""
        if self._pairs is None:
            buf = self._pairs_buf  # last cycle's arrays, written over (none in strict mode)
            if buf is not None and buf.S.shape != (self.field.n_links, self.field.n_obstacles):
                buf = None
            p = self.field.evaluate(self.a, self.b, self.reach, buf)
            if self.read_only:
                _freeze(p.S, p.lam, p.point, p.grad, p.S_min, p.exact)
            else:
                self._pairs_buf = p
            self._pairs = p
        return self._pairs

    @property
    def self_pairs(self) -> SelfPairState:
        """Every checked pair of the robot's own capsules (robot.self_pairs): clearance, the
        closest points and the normal between them (geometry.capsule_pairs)."""
        if self._self is None:
            sp = self.robot.self_pairs
            buf = self._self_buf  # last cycle's arrays, written over (none in strict mode)
            if buf is not None and buf.clearance.shape[0] != sp.first.shape[0]:
                buf = None
            p = self_pair_distances(self.a, self.b, sp.first, sp.second, self._radii, buf)
            if self.read_only:
                _freeze(p.clearance, p.s, p.t, p.p, p.q, p.normal)
            else:
                self._self_buf = p
            self._self = p
        return self._self

    @property
    def pair_rates(self) -> NDArray[np.float64]:
        """(L, O) dS/dt of every pair from the obstacles' twists, the closest material point
        held (envelope theorem): -grad S . (v + w x (p - c)) [1/s]; zeros in a still world."""
        if self._rates is None:
            p, w = self.pairs, self.world
            if w.moving:
                self._rates = _pair_rates(p.point, p.grad, w.center, w.linear, w.angular)
                if self.read_only:
                    _freeze(self._rates)
            else:
                self._rates = self.zero_rates()
        return self._rates

    @property
    def last_step(self) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
        """(S_last (L, O), dq (nv,), elapsed [s]): every pair's S in the previous cycle (inf
        where the broad phase bounded it), the joint step taken since (q - q_last, [rad]) and
        the time since; S_last is (0, 0) when there was no previous cycle with pairs (the
        first cycle, after a reset, or when the world's obstacles changed)."""
        S = self._last_S
        if (not self._has_last or S.shape != (self.n_links, self.n_obstacles)
                or self._t <= self._last_t):
            return self._no_last, self._dq, 0.0
        if self.robot.nq == self.robot.nv:
            np.subtract(self._q, self._last_q, out=self._dq)
        else:  # continuous joints: the step on the configuration manifold
            self._dq[:] = pin.difference(self.robot.model, self._last_q, self._q)
        if self.read_only:  # the buffers are rewritten next cycle: hand out frozen copies
            S, dq = S.copy(), self._dq.copy()
            _freeze(S, dq)
            return S, dq, self._t - self._last_t
        return S, self._dq, self._t - self._last_t

    def zero_rates(self) -> NDArray[np.float64]:
        """(L, O) zeros: the dS/dt of a still world (made once per shape)."""
        z = self._still
        if z is None or z.shape != (self.n_links, self.n_obstacles):
            z = self._still = np.zeros((self.n_links, self.n_obstacles))
            if self.read_only:
                _freeze(z)
        return z

    def closest_pair(self) -> tuple[int, int, float]:
        """(link, obstacle, S) of the pair with the smallest pseudo-distance (eq. 9)."""
        if self.n_obstacles == 0:
            return -1, -1, np.inf
        S = self.pairs.S
        flat = int(S.argmin())  # (the method: np.argmin wraps it in two Python calls)
        li, oi = divmod(flat, self.n_obstacles)
        return li, oi, float(S[li, oi])

    def ee_pseudo_distance(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """S (O,) and dS/dx (O, 3) at the end effector, inflated by the last link's radius
        (beyond the stack's reach, the broad phase's bound and a zero gradient)."""
        if self._ee_pd is None:
            S, g = self.field.at_points(self.x_ee[None], self.n_links - 1, self.reach)
            self._ee_pd = (S[0], g[0])
            if self.read_only:
                _freeze(*self._ee_pd)
        return self._ee_pd

    # -- shared terms -------------------------------------------------------------------------
    def memo(self, owner: object, compute: Callable[[CycleState], T]) -> T:
        """``compute(self)`` the first time ``owner`` asks in this cycle, the same value after:
        how a quantity that several tasks use is computed once, by one owner."""
        key = id(owner)
        v = self._memo.get(key, _MISSING)
        if v is _MISSING:
            v = self._memo[key] = compute(self)
        return v

    def memoized(self, owner: object) -> Any:
        """What ``owner`` computed through :meth:`memo` this cycle, or None."""
        return self._memo.get(id(owner))


def _freeze(*arrays: NDArray[Any]) -> None:
    for a in arrays:
        a.flags.writeable = False


@kernel
def _remember(S, exact, last):
    """last (L, O) = S where exact, inf where the pair was only bounded (one pass, where a
    copy and a masked fill were three numpy calls)."""
    for li in range(S.shape[0]):
        for o in range(S.shape[1]):
            last[li, o] = S[li, o] if exact[li, o] else np.inf


@kernel
def _pair_rates(point, grad, center, linear, angular):
    """dS/dt (L, O) of every pair's closest point p under obstacle o's twist (v, w): the
    obstacle frame moves, so u = R^T (p - c) changes by -R^T (v + w x (p - c)) and
    dS/dt = -grad S . (v + w x (p - c)) with grad S in the world frame."""
    L, n_obs = point.shape[0], point.shape[1]
    out = np.empty((L, n_obs))
    for o in range(n_obs):
        v0, v1, v2 = linear[o, 0], linear[o, 1], linear[o, 2]
        w0, w1, w2 = angular[o, 0], angular[o, 1], angular[o, 2]
        for li in range(L):
            r0 = point[li, o, 0] - center[o, 0]
            r1 = point[li, o, 1] - center[o, 1]
            r2 = point[li, o, 2] - center[o, 2]
            u0 = v0 + w1 * r2 - w2 * r1
            u1 = v1 + w2 * r0 - w0 * r2
            u2 = v2 + w0 * r1 - w1 * r0
            out[li, o] = -(grad[li, o, 0] * u0 + grad[li, o, 1] * u1 + grad[li, o, 2] * u2)
    return out


@kernel
def _points_and_jacobians(M, pj, local, J6, moves):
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
