"""A per-stack compiled plan: the QP cycle of the shipped tasks and constraints in one kernel.

:meth:`QPController.solve <taskqp.controllers.qp.QPController.solve>` asks each constraint for
its box and rows and each task for its rows, stacks them and hands them to the compiled cascade:
a dozen kernels and some 170 Python calls a cycle, which cost more than the arithmetic
(``python -m benchmarks.boundary``). When every component of a stack is one this module knows
-- :class:`~taskqp.tasks.Tracking` (with or without the field it drives at its nominal
velocity), :class:`~taskqp.tasks.Damping`, :class:`~taskqp.tasks.Posture`, the position,
velocity and acceleration limits, :class:`~taskqp.constraints.PseudoDistance` and
:class:`~taskqp.constraints.SelfCollision`, each of those classes itself, not a subclass --
:func:`build` makes a :class:`QPPlan` (:class:`taskqp.Controller` asks it when it is made),
and each cycle :func:`_cycle` runs the boxes, the rows,
the tasks, the cascade and the binding constraints in one call. It calls the very kernels the
Python path calls, in the same order, on the same numbers, so the command is the Python path's
to the last bit (``tests/controllers/test_plan.py`` holds the two to that on the shipped
scenarios, still and moving, near obstacles and folding).

Anything the plan does not cover runs the Python path: a stack with a user's task or
constraint (or a subclass), a yielding box (the jerk limit), a time limit, a strict
controller, another solver than DAQP's C one; and, cycle by cycle, level 1 failing (the
ladder), rows that are not finite, a field with no obstacle. The kinematics, the pair
distances and the cycle's lazy queries stay the state's, so a task or a constraint outside the
plan sees the same state either way.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..constraints.joint_acceleration_limit import JointAccelerationLimits, _acceleration_box
from ..constraints.joint_position_limit import JointPositionLimits, _position_box
from ..constraints.joint_velocity_limit import JointVelocityLimits, _velocity_box
from ..constraints.pseudo_distance import PseudoDistance
from ..constraints.pseudo_distance import _rows as _pd_rows
from ..constraints.pseudo_distance import _rows_near as _pd_rows_near
from ..constraints.self_collision import SelfCollision
from ..constraints.self_collision import _rows as _sc_rows
from ..kernels import kernel
from ..tasks.posture import Damping, Posture, _pull
from ..tasks.repulsion import DynamicRepulsion, _still
from ..tasks.tracking import Tracking, _rows_field
from ..tasks.tracking import _rows as _track_rows
from .backends import BIG
from .base import Solution
from .cascade import COMMAND, cascade
from .qp import _STATUS, _binding, _combine_boxes, _finite_rows

if TYPE_CHECKING:
    from ..state import CycleState
    from .qp import QPController

# the box and row constraints and the tasks the plan knows, by code
_POSITION, _VELOCITY, _ACCELERATION = 0, 1, 2
_PSEUDO, _SELF = 0, 1
_TRACK, _TRACK_FIELD, _DAMP, _POSTURE = 0, 1, 2, 3
#: _cycle's outcome when its rows are not finite (the Python path then brakes)
NOT_FINITE = 3

_NO_LAST, _NO_STEP = np.zeros((0, 0)), np.zeros(0)


class QPPlan:
    """The compiled cycle of one QPController (made by :func:`build`): the components it
    reads each cycle, by role. Their settings are read every cycle, as the Python path reads
    them, so a setting changed in a running loop acts at once."""

    def __init__(self, ctrl: QPController, boxes: list, pseudo: PseudoDistance | None,
                 self_col: SelfCollision | None, tracking: Tracking, posture: Posture | None,
                 nv: int) -> None:
        self.ctrl = ctrl
        self.box_kinds = np.array([_box_kind(c) for c in boxes], dtype=np.int64)
        self.position = next((c for c in boxes if type(c) is JointPositionLimits), None)
        self.velocity = next((c for c in boxes if type(c) is JointVelocityLimits), None)
        self.acceleration = next((c for c in boxes if type(c) is JointAccelerationLimits),
                                 None)
        self.row_kinds = np.array([_PSEUDO if type(c) is PseudoDistance else _SELF
                                   for c in ctrl._rows], dtype=np.int64)
        self.pseudo, self.self_col = pseudo, self_col
        self.tracking, self.posture = tracking, posture
        field = tracking.repulsion is not None
        kinds, roots, ends, kept = [], [], [], []
        end = 0
        for level in ctrl.levels:
            k_kept = 0
            for i, task in enumerate(level.tasks):
                kinds.append(_TRACK_FIELD if (type(task) is Tracking and field) else
                             _TRACK if type(task) is Tracking else
                             _DAMP if type(task) is Damping else _POSTURE)
                roots.append(level.roots[i])
                k = 3 if type(task) is Tracking else nv
                end += k
                if i < level.n_kept:
                    k_kept += k
            ends.append(end)
            kept.append(k_kept)
        self.task_kinds = np.array(kinds, dtype=np.int64)
        self.roots = np.array(roots, dtype=np.float64)
        self.ends, self.kept = tuple(ends), tuple(kept)  # (the cascade's own types)
        # stand-ins for an absent component's arguments, made once
        self._none = np.zeros(nv)
        z2, z1 = _NO_LAST, _NO_STEP
        self._no_pd = (z2, z2, np.zeros((0, 0, 3)), z2, 0.0, 1, z2, z2, z1, 0.0, z1, 0.0, 0.0,
                       0.0, False, math.inf, z1, False)
        self._no_sc = (False, z1, z1, z1, np.zeros((0, 3)), np.zeros(0, dtype=np.int64),
                       np.zeros(0, dtype=np.int64), 0.0, 1, 0.0, z1, 0.0, 0.0, math.inf)
        self._no_field = (math.inf, z2, z1, 0, np.zeros((0, 3)), np.zeros((0, 3)), 0.0, 0.0, 0.0,
                          False, 0.0, 0.0)
        self._nv = nv
        #: set by the controller's warm-up once the Python path's kernels are loaded: before
        #: that the plan does not run (taskqp.rehearsal says why the order matters)
        self.ready = False

    def solve(self, state: CycleState) -> Solution | None:
        """The cycle's Solution, or None when the Python path must run (module docstring)."""
        ctrl, nv = self.ctrl, self._nv
        tr, rep = self.tracking, self.tracking.repulsion
        w = state.world
        if state.robot.nv != nv:
            return None
        if rep is not None and (len(w) == 0 or rep.velocity != "command"
                                or rep.drive is not tr or type(rep) is not DynamicRepulsion):
            return None
        robot, dt, q, prev = state.robot, state.dt, state.q, state.qdot_prev
        none = self._none
        pos, vel, acc = self.position, self.velocity, self.acceleration
        if pos is not None:
            pos_args = (float(pos.margin), pos.rate(dt), pos._limits(robot),
                        pos.a_max is not None, float(pos.tolerance), float(pos.braking_share))
        else:
            pos_args = (0.0, 0.0, none, False, 0.0, 0.0)
        vel_scale = float(vel.scale) if vel is not None else 0.0
        acc_a = acc._limits(robot) if acc is not None else none
        f = state.field
        pd = self.pseudo
        if pd is not None:
            pairs = state.pairs  # (the kinematics, then every link x obstacle pair)
            S_last, dq, elapsed = state.last_step if pd.curvature else (_NO_LAST, _NO_STEP, 0.0)
            pd_args = (pairs.S, pairs.lam, pairs.grad, pd._rates(state), float(pd.activation),
                       int(pd.max_pairs), pd.pair_bounds(f), S_last, dq, elapsed,
                       prev if pd.braking else _NO_STEP, float(pd.braking_share), pd.rate(dt),
                       min(float(pd.points_zone), float(pd.activation)), bool(pd.points),
                       float(pairs.S_low), pd._lams, bool(pd.moving and w.moving))
        else:
            pd_args = self._no_pd
        sc = self.self_col
        sp = robot.self_pairs
        if sc is not None and len(sp):
            p = state.self_pairs
            sc_args = (True, p.clearance, p.s, p.t, p.normal, sp.first, sp.second,
                       float(sc.activation), int(sc.max_pairs), float(sc.margin),
                       prev if sc.braking else _NO_STEP, float(sc.braking_share),
                       sc.rate(dt), float(p.low))
        else:
            sc_args = self._no_sc
        gain = tr.gain
        cap = math.inf if tr.max_feedback is None else float(tr.max_feedback)
        if rep is not None:
            lin, ang = (w.linear, w.angular) if rep.relative or not w.moving else _still(len(w))
            field_args = (float(state.reach), f.ball, f.power, state.n_links - 1, lin, ang,
                          float(rep.beta), float(rep.threshold), float(rep.min_S),
                          rep.cutoff == "smooth", float(rep.scale), float(rep.max_speed))
        else:
            field_args = self._no_field
        po = self.posture
        if po is not None:
            po._constants(state)
            posture_args = (state.q_start if po._q_ref is None else po._q_ref, po._scale,
                            float(po.gain))
        else:
            posture_args = (none, none, 0.0)
        x, codes, outcome, free, active, lb, ub, nominal, adj = _cycle(
            self.box_kinds, q, prev, dt, robot.q_lower, robot.q_upper, *pos_args,
            robot.v_max, vel_scale, acc_a, ctrl._lbs, ctrl._ubs,
            self.row_kinds, ctrl._row_end, state.J_a, state.J_b, state.a, state.b,
            *f.search_arrays(),
            w.linear, w.angular, *pd_args, *sc_args,
            self.task_kinds, self.roots, self.ends, self.kept, state.x_ee, state.J_ee,
            state.x_d, state.xd_dot, gain.k0, gain.k, cap, *field_args, *posture_args,
            ctrl._free, ctrl.eps, ctrl.rank_tol, ctrl.relax, ctrl._setting, ctrl.active_tol)
        if outcome != COMMAND:
            return None  # the Python path: the ladder, the brake (it computes it all again)
        ctrl._free = free
        state.set_box(lb, ub, ctrl._lbs, ctrl._ubs)
        state.memo(tr._nominal_key, lambda s: nominal)
        if rep is not None:
            state.memo(rep, lambda s: adj)
        names = ctrl._names
        return Solution(x, tuple([_STATUS[c] for c in codes.tolist()]),
                        tuple([names[i] for i in active.tolist()]) if active.shape[0] else ())


def _box_kind(c: object) -> int:
    return (_POSITION if type(c) is JointPositionLimits else
            _VELOCITY if type(c) is JointVelocityLimits else _ACCELERATION)


def build(ctrl: QPController, state: CycleState) -> QPPlan | None:
    """The plan of ``ctrl`` for the robot and world of ``state``, or None when some part of the
    stack is not one the plan covers (the Python path then runs every cycle)."""
    if (ctrl._setting is None or ctrl.time_limit is not None or state.read_only
            or ctrl._n_hard != len(ctrl._boxes)):
        return None
    kinds = [type(c) for c in ctrl.constraints]
    known = (JointPositionLimits, JointVelocityLimits, JointAccelerationLimits,
             PseudoDistance, SelfCollision)
    if any(k not in known for k in kinds) or any(kinds.count(k) > 1 for k in known):
        return None
    # each constraint overrides box() or rows(), as the controller found them
    if {type(c) for c in ctrl._boxes} - set(known[:3]) or {type(c) for c in ctrl._rows} - {
            PseudoDistance, SelfCollision}:
        return None
    tasks = [t for level in ctrl.levels for t in level.tasks]
    types = [type(t) for t in tasks]
    if (any(t not in (Tracking, Damping, Posture) for t in types)
            or types.count(Tracking) != 1 or types.count(Posture) > 1):
        return None
    if not ctrl.levels or not ctrl.levels[0].tasks:
        return None
    tracking = next(t for t in tasks if type(t) is Tracking)
    rep = tracking.repulsion
    if rep is not None and type(rep) is not DynamicRepulsion:
        return None
    nv = state.robot.nv
    if state.robot.nq != nv:  # (last_step's difference on the configuration manifold)
        return None
    pseudo = next((c for c in ctrl.constraints if type(c) is PseudoDistance), None)
    self_col = next((c for c in ctrl.constraints if type(c) is SelfCollision), None)
    posture = next((t for t in tasks if type(t) is Posture), None)
    return QPPlan(ctrl, list(ctrl._boxes), pseudo, self_col, tracking, posture, nv)


@kernel
def _cycle(box_kinds, q, prev, dt, q_lo, q_hi, pos_margin, pos_rate, pos_a, pos_has_a,
           pos_tol, pos_share, v_max, vel_scale, acc_a, lbs, ubs,
           row_kinds, row_end, J_a, J_b, a, b, center, rotation, aligned, H, W, expo,
           quadric, linear, angular,
           S, lam, grad, rates, pd_act, pd_max, pd_bound, S_last, dq, elapsed, pd_prev,
           pd_share, pd_rate, pd_zone, pd_points, S_low, lams, pd_moving,
           sc_on, clearance, s, t, normal, first, second, sc_act, sc_max, sc_margin, sc_prev,
           sc_share, sc_rate, sc_low,
           task_kinds, roots, ends, kept, x_ee, J_ee, x_d, xd_dot, k0, k, cap,
           reach, ball, power, link, f_lin, f_ang, beta, threshold, min_S, smooth, f_scale,
           max_speed, q_ref, p_scale, p_gain,
           free, eps, rank_tol, relax, setting, tol):
    """One QP cycle of the plan's components, as QPController.solve's Python path computes it
    (constraint_rows, _cascade with the compiled cascade, _binding) from the same kernels.

    Writes each box constraint's box into lbs, ubs (nb, nv) and each row constraint's end row
    into row_end. Returns (qdot (nv,) [rad/s], the levels' status codes, outcome -- cascade's,
    or NOT_FINITE --, free next cycle, the binding constraints' indices, the combined box lb,
    ub (nv,) [rad/s], Tracking's nominal velocity (3,) [m/s] and the field's adjustment (3,)
    [m/s]); past an outcome other than COMMAND only the outcome means anything.
    """
    nv = q.shape[0]
    # the boxes (QPController.constraint_rows): each constraint's own, then combined
    for i in range(box_kinds.shape[0]):
        for j in range(nv):
            lbs[i, j] = -BIG
            ubs[i, j] = BIG
        kind = box_kinds[i]
        if kind == _POSITION:
            _position_box(q, q_lo, q_hi, pos_margin, pos_rate, prev, pos_a, pos_has_a,
                          pos_tol, pos_share, dt, lbs[i], ubs[i])
        elif kind == _VELOCITY:
            _velocity_box(v_max, vel_scale, lbs[i], ubs[i])
        else:
            _acceleration_box(prev, acc_a, dt, lbs[i], ubs[i])
    lb, ub = _combine_boxes(lbs, ubs)
    # the rows, in the constraints' order (each none while its pairs are clear)
    G_pd, h_pd = np.zeros((0, nv)), np.zeros(0)
    G_sc, h_sc = np.zeros((0, nv)), np.zeros(0)
    m = 0
    for i in range(row_kinds.shape[0]):
        if row_kinds[i] == _PSEUDO:
            if not S_low >= pd_act:  # (NaN: rows, as PseudoDistance.rows)
                if pd_points and S_low < pd_zone:
                    G_pd, h_pd = _pd_rows_near(
                        S, lam, grad, J_a, J_b, rates, pd_act, pd_max, pd_bound, S_last, dq,
                        elapsed, lb, ub, pd_prev, pd_share, pd_rate, dt, pd_zone, a, b,
                        center, rotation, aligned, H, W, expo, quadric, linear, angular, lams,
                        pd_moving)
                else:
                    G_pd, h_pd = _pd_rows(S, lam, grad, J_a, J_b, rates, pd_act, pd_max,
                                          pd_bound, S_last, dq, elapsed, lb, ub, pd_prev,
                                          pd_share, pd_rate, dt)
            m += h_pd.shape[0]
        else:
            if sc_on and not sc_low >= sc_act:
                G_sc, h_sc = _sc_rows(clearance, s, t, normal, first, second, J_a, J_b,
                                      sc_act, sc_max, sc_margin, lb, ub, sc_prev, sc_share,
                                      sc_rate, dt)
            m += h_sc.shape[0]
        row_end[i] = m
    G, h = np.empty((m, nv)), np.empty(m)
    r = 0
    for i in range(row_kinds.shape[0]):
        Gi, hi = (G_pd, h_pd) if row_kinds[i] == _PSEUDO else (G_sc, h_sc)
        for rr in range(hi.shape[0]):
            h[r] = hi[rr]
            for c in range(nv):
                G[r, c] = Gi[rr, c]
            r += 1
    nominal, adj = np.zeros(3), np.zeros(3)
    none = np.zeros(0, dtype=np.int64)
    if not _finite_rows(G, h, lb, ub):
        return lb, none, NOT_FINITE, False, none, lb, ub, nominal, adj
    # the tasks' rows, level after level, each scaled by sqrt(weight) (stack_level)
    n = ends[len(ends) - 1]
    A_all, b_all = np.empty((n, nv)), np.empty(n)
    r = 0
    for i in range(task_kinds.shape[0]):
        kind, w_i = task_kinds[i], roots[i]
        if kind == _TRACK or kind == _TRACK_FIELD:
            if kind == _TRACK:
                bt = _track_rows(x_ee, x_d, xd_dot, k0, k, cap)
                nominal = bt
            else:
                bt, nominal, adj = _rows_field(
                    x_ee, x_d, xd_dot, k0, k, cap, center, rotation, aligned, H, W, expo,
                    quadric, reach, ball, power, link, f_lin, f_ang, beta, threshold, min_S,
                    smooth, f_scale, max_speed)
            for rr in range(3):
                b_all[r + rr] = w_i * bt[rr]
                for c in range(nv):
                    A_all[r + rr, c] = w_i * J_ee[rr, c]
            r += 3
        elif kind == _DAMP:  # (I, 0)
            for rr in range(nv):
                b_all[r + rr] = w_i * 0.0
                for c in range(nv):
                    A_all[r + rr, c] = w_i * (1.0 if c == rr else 0.0)
            r += nv
        else:  # Posture: (diag(scale), -gain scale (q - q_ref))
            bp = _pull(q, q_ref, p_scale, p_gain)
            for rr in range(nv):
                b_all[r + rr] = w_i * bp[rr]
                for c in range(nv):
                    A_all[r + rr, c] = w_i * (p_scale[rr] if c == rr else 0.0)
            r += nv
    x, codes, outcome, free = cascade(A_all, b_all, ends, kept, G, h, lb, ub, free, eps,
                                      rank_tol, relax, setting)
    if outcome != COMMAND:
        return x, codes, outcome, False, none, lb, ub, nominal, adj
    return (x, codes, outcome, free, _binding(x, G, h, row_end, lbs, ubs, lb, ub, tol), lb, ub,
            nominal, adj)
