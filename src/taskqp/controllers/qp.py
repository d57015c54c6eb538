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

import math
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .. import checks
from ..constraints.base import Constraint
from ..dense import spd_solve
from ..kernels import kernel
from ..tasks.base import Task
from .backends import BIG, DaqpBackend, QPBackend, SolverFailure
from .base import LevelStatus, Solution, braked
from .cascade import COMMAND, cascade, inside, lower_level, lower_rows, normal_equations
from .stacking import Level, stack_level

if TYPE_CHECKING:
    from ..state import CycleState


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
        active_tol: a row or bound within this of the command binds [rad/s, or the row's unit].
        time_limit: seconds a cycle's solve may take, from its start (the constraint rows
            included); a level that would start past it is not solved: the cycle sends the
            levels above ("degraded"), or the brake if level 1 has not started ("braked"), and
            says it was late. A solve already started runs to its end (DAQP on these
            7-variable problems: tens of microseconds). None: no limit.
        clock: the time source [s] of the limit (tests give a fake one).
    """

    #: solve the levels in one kernel (:mod:`~taskqp.controllers.cascade`) when the solver is
    #: DAQP and there is no time limit; False: level by level in Python, the kernel's twin
    #: (for a benchmark that captures each level's problem, or a debugger)
    compiled_cascade: bool = True
    #: run a cycle of the shipped tasks and constraints in one kernel when the stack is made
    #: of them (:mod:`~taskqp.controllers.plan`; the same commands to the bit, a median cycle
    #: 16-21 % shorter), from the controller's warm-up on (``Controller.warm_up``, which
    #: loads the Python path's kernels first); off by default: the kernel costs numba about
    #: 6 s to compile, which a first run after an install would pay (docs/benchmarks.md, "A
    #: compiled plan"). True on the class, or on one controller's mode before its warm-up,
    #: turns it on
    compiled_plan: bool = False

    def __init__(
        self,
        levels: Sequence[Sequence[Task]],
        constraints: Sequence[Constraint],
        backend: QPBackend,
        regularization: float = 1e-10,
        rank_tol: float = 1e-9,
        slack_weight: float = 1e4,
        relax: float = 1e-7,
        active_tol: float = 1e-6,
        time_limit: float | None = None,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        self.levels = [Level.of(lv) for lv in levels]
        self.constraints = list(constraints)
        # only the constraints that override box() / rows() are called for them each cycle
        boxes = [c for c in self.constraints if type(c).box is not Constraint.box]
        # the boxes that yield (the jerk limit) last: the others' box is combined without them
        self._boxes = [c for c in boxes if not c.yields] + [c for c in boxes if c.yields]
        self._n_hard = len(boxes) - sum(c.yields for c in boxes)
        self._rows = [c for c in self.constraints if type(c).rows is not Constraint.rows]
        self._names = tuple(type(c).__name__ for c in self._rows + self._boxes)
        self._soften = np.array([float(c.soften_weight) for c in self._rows])
        self.backend = backend
        self.eps = regularization
        self.rank_tol = rank_tol
        self.slack_weight = slack_weight
        self.relax = relax
        self.active_tol = active_tol
        self.time_limit = time_limit
        self.clock = clock
        self._nv = -1  # what the per-robot constants below were made for
        self._below: dict[int, NDArray[np.float64]] = {}  # a free box (+BIG) per null-space size
        self._free = False  # whether last cycle's level 1 met every constraint unconstrained
        # DAQP's settings when the levels can be solved in one kernel (controllers.cascade)
        self._setting = backend.setting if isinstance(backend, DaqpBackend) else None
        #: the stack's compiled cycle (a controllers.plan.QPPlan, which taskqp.Controller
        #: makes when the stack has one; None: the Python path below)
        self.plan: Any = None

    def prepare(self, state: CycleState) -> None:
        """The arrays that depend only on the robot's nv (:meth:`_setup`)."""
        if self._nv != state.robot.nv:
            self._setup(state.robot.nv)

    def _setup(self, nv: int) -> None:
        """Arrays that depend only on nv, made once."""
        self._nv = nv
        self._no_eq, self._no_b = np.zeros((0, nv)), np.zeros(0)
        nb = len(self._boxes)
        self._lbs, self._ubs = np.empty((nb, nv)), np.empty((nb, nv))  # one box per constraint
        self._box_rows = [(c, self._lbs[i], self._ubs[i]) for i, c in enumerate(self._boxes)]
        self._row_end = np.zeros(len(self._rows), dtype=np.int64)
        self._yield = (self._no_b, self._no_b)  # this cycle's yielding box, if any

    def constraint_rows(
        self, state: CycleState
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray]:
        """(G (m, nv), h (m,), lb (nv,), ub (nv,)) of every constraint; "no bound" is
        -BIG / +BIG, so that the solvers see finite numbers."""
        nv = state.robot.nv
        if self._nv != nv:
            self._setup(nv)
        lbs, ubs = self._lbs, self._ubs
        lbs.fill(-BIG)
        ubs.fill(BIG)
        nh = self._n_hard
        for c, lb_c, ub_c in self._box_rows[:nh]:
            c.box(state, lb_c, ub_c)
        # a joint beyond a limit: the box must stay non-empty (lb <= ub)
        lb, ub = _combine_boxes(lbs[:nh], ubs[:nh])
        # what the next command can be (the barrier's curvature, braking; the jerk limit)
        state.set_box(lb, ub, lbs[:nh], ubs[:nh])
        if nh < lbs.shape[0]:  # a yielding box (the jerk limit), which may read that box
            for c, lb_c, ub_c in self._box_rows[nh:]:
                c.box(state, lb_c, ub_c)
            self._yield = _combine_boxes(lbs[nh:], ubs[nh:])
        Gs, hs = [], []
        m = 0
        for i, c in enumerate(self._rows):
            G, h = c.rows(state)
            if not c.trusted or state.read_only:
                G = checks.matrix(c, "rows (G)", G, nv)
                h = checks.vector(c, "rows (h)", h, G.shape[0])
            if G.shape[0]:
                Gs.append(G)
                hs.append(h)
                m += G.shape[0]
            self._row_end[i] = m
        if not Gs:
            return self._no_eq, self._no_b, lb, ub
        if len(Gs) == 1:
            return Gs[0], hs[0], lb, ub
        return np.vstack(Gs), np.concatenate(hs), lb, ub

    def solve(self, state: CycleState) -> Solution:
        """The command (nv,) [rad/s] and each level's status; never raises on numerical
        trouble.

        The ladder when level 1 cannot be solved:
          rung 0: solved as posed ("solved");
          rung 1: the inequality rows are softened, G q_dot - s <= h with s >= 0 and a
                  penalty ``slack_weight`` |s|^2, so the nearest-to-feasible command is used
                  ("softened");
          rung 2: brake: q_dot = 0 clipped to the box, the joint-limit barrier ("braked").
        A failed lower level keeps the levels above ("degraded"). Past ``time_limit`` no
        level starts: the cycle is late (:class:`Solution`).

        A yielding box (the jerk limit) is a second pass: the levels are solved in the box of
        the hard constraints first, and when that command is outside the yielding box, again
        inside it (shaped by its ``approach`` towards the command), and if level 1
        cannot be solved there, inside the bare yielding box. Level 1 unsolved in both: the
        first pass's command is sent and the Solution says ``jerk_relaxed``. The
        barriers and limits never give way to it; a cycle whose command changes little
        (most cycles of a smooth reference) solves once.
        """
        plan = self.plan
        if plan is not None and plan.ready and self.compiled_plan and self.compiled_cascade:
            sol = plan.solve(state)
            if sol is not None:
                return sol
        start = self.clock()
        G, h, lb, ub = self.constraint_rows(state)
        n_levels = len(self.levels)
        yielding = self._n_hard < len(self._boxes)
        if not _finite_rows(G, h, lb, ub):  # NaN or inf from a constraint: brake
            brake = np.clip(np.zeros(self._nv), lb, ub)
            return Solution(np.where(np.isfinite(brake), brake, 0.0),
                            braked(n_levels), jerk_relaxed=yielding)
        rows: list[tuple[NDArray[np.float64], NDArray[np.float64], int] | None] = (
            [None] * n_levels)  # each level's rows, stacked once for both passes
        qdot, status, late = self._cascade(state, G, h, lb, ub, start, rows)
        relaxed = False
        if yielding:
            # the smooth pass, when the command just found leaves the yielding box (the jerk
            # limit): the same levels in that box, shaped so that each joint approaches the
            # command without overshooting it; when level 1 cannot be solved there, the first
            # pass's command stands (counted)
            lb_y, ub_y = self._yield
            if (qdot is not None and status[0] == "solved"
                    and not inside(qdot, self._no_eq, self._no_b, lb_y, ub_y, self.active_tol)):
                lb_s, ub_s = lb_y.copy(), ub_y.copy()
                for c in self._boxes[self._n_hard:]:
                    c.approach(state, qdot, lb_s, ub_s)
                lb_s, ub_s = _within(lb, ub, lb_s, ub_s)
                # shaped, else the bare jerk box (a barrier may need all of it; made only
                # when the shaped pass fails)
                for bare in (False, True):
                    if bare:
                        lb_s, ub_s = _within(lb, ub, lb_y, ub_y)
                    q2, s2, late2 = self._cascade(state, G, h, lb_s, ub_s, start, rows)
                    if q2 is not None and s2[0] == "solved":
                        qdot, status, late = q2, s2, late2
                        lb, ub = lb_s, ub_s
                        break
            # the command leaves the jerk box: it gave way to the barriers or limits
            relaxed = qdot is None or not inside(qdot, self._no_eq, self._no_b, lb_y, ub_y,
                                                  self.active_tol)
        if qdot is None or "braked" in status:  # nothing to solve, or level 1 failed: brake
            qdot = np.clip(np.zeros(self._nv), lb, ub)
        active = _binding(qdot, G, h, self._row_end, self._lbs, self._ubs, lb, ub,
                          self.active_tol)
        names = tuple([self._names[i] for i in active.tolist()]) if active.shape[0] else ()
        unavoidable = (status[0] in ("softened", "braked") and state.world.moving
                       and G.shape[0] > 0 and bool(_unreachable(G, h, lb, ub, self.active_tol)))
        return Solution(qdot, tuple(status), names, late, unavoidable, relaxed)

    def _cascade(self, state, G, h, lb, ub, start, rows
                 ) -> tuple[NDArray[np.float64] | None, list[LevelStatus], bool]:
        """Every level in turn within the rows G, h and the box lb, ub: (the command or
        None, each level's status, whether the time limit cut it short). ``rows`` caches
        each level's stacked rows for a second pass."""
        if self.compiled_cascade and self._setting is not None and self.time_limit is None:
            As, bs, ends, keeps = [], [], [], []
            end = 0
            for i, level in enumerate(self.levels):
                got = rows[i]
                if got is None:
                    A, b, _, k = stack_level(level, state, feedforward=False)
                    got = rows[i] = (A, b, k)
                As.append(got[0])
                bs.append(got[1])
                end += got[0].shape[0]
                ends.append(end)
                keeps.append(got[2])
            # every level's rows in one array (a tuple of arrays would be typed by each one's
            # layout and writeability), each level's end and kept rows as tuples of ints
            x, codes, outcome, self._free = cascade(
                np.concatenate(As) if len(As) > 1 else np.ascontiguousarray(As[0]),
                np.concatenate(bs) if len(bs) > 1 else np.ascontiguousarray(bs[0]),
                tuple(ends), tuple(keeps), G, h, lb, ub, self._free, self.eps, self.rank_tol,
                self.relax, self._setting)
            if outcome == COMMAND:
                return x, [_STATUS[c] for c in codes.tolist()], False
            # no level had rows, or level 1 failed: the ladder, below (the rows are stacked)
        qdot = None
        upper: list[NDArray[np.float64]] = []
        status: list[LevelStatus] = []
        late = False
        for i, level in enumerate(self.levels):
            if self._past(start):
                late = True  # no level starts past the limit
                status.append("degraded" if qdot is not None else "braked")
                break
            stacked = rows[i]
            if stacked is None:
                A, b, _, kept = stack_level(level, state, feedforward=False)
                stacked = rows[i] = (A, b, kept)
            A, b, kept = stacked
            if A.shape[0] == 0:
                status.append("skipped")
                continue
            A = _writable(A)
            if qdot is not None:
                A_up = upper[0] if len(upper) == 1 else np.vstack(upper)
                x, level_ok = self._solve_below(A_up, A, b, qdot, G, h, lb, ub)
                if x is None:  # the levels above use every degree of freedom
                    status.append("skipped")
                    break
                if not level_ok:  # keep the solution of the levels above
                    status.append("degraded")
                    break
                status.append("solved")
            else:
                H, g, finite = normal_equations(A, b, self.eps)
                x, level_ok = (self._solve_first(H, g, G, h, lb, ub) if finite
                               else (None, False))
                if not level_ok and self._past(start):
                    late = True  # no time for the softened solve: the brake
                    status.append("braked")
                    break
                if not level_ok:
                    x, level_ok = (self._softened(H, g, G, h, lb, ub) if finite
                                   else (None, False))
                    status.append("softened" if level_ok else "braked")
                    if not level_ok:
                        break
                    qdot = x
                    break  # a softened level 1 leaves nothing exact to build on
                status.append("solved")
            qdot = x
            if kept:
                upper.append(A[:kept] if kept < A.shape[0] else A)
        status += ["skipped"] * (len(self.levels) - len(status))
        return qdot, status, late

    def _past(self, start: float) -> bool:
        """Whether this cycle's solve, started at ``start`` [s], is past the time limit."""
        return self.time_limit is not None and self.clock() - start > self.time_limit

    def rehearse(self, state: CycleState) -> None:
        """The paths a cycle takes only now and then, once, with this stack's own rows at
        ``state`` (a scratch controller's last cycle, :mod:`taskqp.rehearsal`), so that the
        kernels see the array types of the loop: each row constraint's own rare kernels
        (:meth:`Constraint.rehearse`), a level 1 made infeasible by two added rows
        (the ladder's softened solve), and each lower level with a row added that its free
        minimiser breaks (its rows in z, a cold solve)."""
        G, h, lb, ub = self.constraint_rows(state)
        for c in self._rows:
            c.rehearse(state)  # kernels rows() skips while nothing is near
        nv = self._nv
        qdot: NDArray[np.float64] | None = None
        upper: list[NDArray[np.float64]] = []
        for level in self.levels:
            A, b, _, kept = stack_level(level, state, feedforward=False)
            if A.shape[0] == 0:
                continue
            A = _writable(A)
            if qdot is None:
                H, g, _ = normal_equations(A, b, self.eps)
                e0 = np.eye(1, nv)
                G2 = np.vstack([G, e0, -e0])  # x_0 <= -0.5 and x_0 >= 0.5
                h2 = np.concatenate([h, [-0.5, -0.5]])
                self._solve_first(H, g, G2, h2, lb, ub)
                self._unconstrained(H, g, G2, h2, lb, ub, 0.0)  # (the closed form's solve)
                self._softened(H, g, G2, h2, lb, ub)
                _unreachable(G2, h2, lb, ub, self.active_tol)  # the unavoidable check
                qdot = np.zeros(nv)
            else:
                A_up = upper[0] if len(upper) == 1 else np.vstack(upper)
                x, _ = self._solve_below(A_up, A, b, qdot, G, h, lb, ub)
                if x is None:
                    break
                step = x - qdot
                size = float(np.linalg.norm(step))
                if size > 0.0:  # a row half-way to the free minimiser
                    row = (step / size)[None, :]
                    G3 = np.vstack([G, row])
                    h3 = np.concatenate([h, [float(row[0] @ qdot) + 0.5 * size]])
                    self._solve_below(A_up, A, b, qdot, G3, h3, lb, ub)
            if kept:
                upper.append(A[:kept] if kept < A.shape[0] else A)
        self._free = False

    def _solve_first(self, H, g, G, h, lb, ub):
        """Level 1: in closed form when it met every constraint last cycle and does again,
        else by the solver (warm-started)."""
        if self._free:
            x = self._unconstrained(H, g, G, h, lb, ub, 0.0)
            if x is not None:
                return x, True
        x, ok = self._solve(H, g, self._no_eq, self._no_b, G, h, lb, ub, checked=True)
        # try the closed form next cycle only if this cycle's optimum touched nothing
        self._free = ok and inside(x, G, h, lb, ub, -self.relax)
        return x, ok

    def _unconstrained(self, H, g, G, h, lb, ub, relax):
        """The minimiser of 1/2 x^T H x + g^T x if it meets G x <= h + relax and the box
        widened by relax, else None. H is positive definite (eps I), so when the free
        minimiser is feasible it is the constrained optimum, exactly."""
        x = spd_solve(H, -g)  # (NaN where H is not positive definite to working precision)
        if not inside(x, G, h, lb, ub, relax):  # (False for NaN too)
            return None
        return x

    def _solve(self, H, g, Aeq, beq, G, h, lb, ub, warm=True, checked=False
               ):
        """The backend's solve, never raising; ``checked``: H and g are known finite."""
        if not checked and not _finite_rows(H, g, beq, beq):  # (no level passes equalities)
            return np.zeros(H.shape[0]), False
        try:
            x, ok = self.backend.solve(H, g, Aeq, beq, G, h, lb, ub, warm=warm)
        except SolverFailure:  # a solver's numerical failure is a failed level
            return np.zeros(H.shape[0]), False
        return x, ok and math.isfinite(sum(x.tolist()))  # (a list's sum: 3x numpy's here)

    def _softened(self, H, g, G, h, lb, ub):
        """Level 1 with slack s >= 0 on every inequality row (rung 1)."""
        n, m = H.shape[0], G.shape[0]
        if m == 0:
            return np.zeros(n), False
        # rows scaled to O(1), so that the slack penalty neither swamps nor vanishes
        scale = 1.0 / np.maximum(np.maximum(np.linalg.norm(G, axis=1), np.abs(h)), 1.0)
        G, h = G * scale[:, None], h * scale
        Hs = np.zeros((n + m, n + m))
        Hs[:n, :n] = H
        # each row's slack weighted by its constraint's soften_weight (rows in _rows order)
        counts = np.diff(self._row_end, prepend=0)
        weights = np.repeat(self._soften, counts) if counts.sum() == m else np.ones(m)
        Hs[n:, n:] = np.diag(self.slack_weight * weights)
        gs = np.concatenate([g, np.zeros(m)])
        Gs = np.hstack([G, -np.eye(m)])
        lbs = np.concatenate([lb, np.zeros(m)])
        ubs = np.concatenate([ub, np.full(m, BIG)])
        x, ok = self._solve(Hs, gs, np.zeros((0, n + m)), np.zeros(0), Gs, h, lbs, ubs)
        return x[:n], ok

    def _solve_below(self, A_up, A, b, qdot, G, h, lb, ub):
        """A lower level in the null space Z of the rows kept above: q_dot = q_dot* + Z z.

        The levels above hold exactly by construction (no equality rows for the solver), and
        the constraints, widened by ``relax``, leave z = 0 strictly feasible: the level above
        met them to the solver's tolerance only. When the level's free minimiser meets the
        constraints to within ``relax`` it is the answer (no solver call). Returns (None,
        True) when the levels above use every degree of freedom.
        """
        try:
            Z, H, g, x, free = lower_level(A_up, A, b, qdot, G, h, lb, ub, self.eps,
                                            self.rank_tol, self.relax)
        except np.linalg.LinAlgError:  # an SVD or solve that fails on a degenerate level
            return qdot, False
        if Z.shape[1] == 0:
            return None, True
        if free:
                return x, True
        k = Z.shape[1]
        C, u = lower_rows(G, h, Z, qdot, lb, ub, self.relax)
        free_box = self._below.get(k)
        if free_box is None:
            free_box = self._below[k] = np.full(k, BIG)  # made once per null-space size
        # z lives in this cycle's basis Z: last cycle's z is no start for it
        z, ok = self._solve(H, g, np.zeros((0, k)), self._no_b, C, u, -free_box, free_box,
                            warm=False)
        return qdot + Z @ z, ok


def _writable(A: NDArray[np.float64]) -> NDArray[np.float64]:
    """A, or a copy of a task's frozen rows: the level kernels are compiled for writable
    arrays (what the compiled cascade passes them), and a read-only one would be a second
    compile of each."""
    return A if A.flags.writeable else A.copy()


#: cascade's status codes as level statuses
_STATUS: tuple[LevelStatus, ...] = ("solved", "skipped", "degraded")


@kernel
def _combine_boxes(lbs, ubs):
    """The box (lb, ub) (nv,) of all constraints' boxes lbs, ubs (nb, nv): the largest lower
    and smallest upper bound, with lb lowered to ub where they cross (a joint beyond a limit:
    the box must stay non-empty)."""
    nb, nv = lbs.shape
    lb = np.full(nv, -BIG)
    ub = np.full(nv, BIG)
    for i in range(nb):
        for j in range(nv):
            lb[j] = max(lb[j], lbs[i, j])
            ub[j] = min(ub[j], ubs[i, j])
    for j in range(nv):
        lb[j] = min(lb[j], ub[j])
    return lb, ub


@kernel
def _within(lb, ub, lb_y, ub_y):
    """The box (nv,) of a yielding box lb_y, ub_y inside the box lb, ub of the other
    constraints: their intersection, and where a joint's two miss, the point of lb, ub
    nearest to lb_y, ub_y (the others win)."""
    nv = lb.shape[0]
    lo, hi = np.empty(nv), np.empty(nv)
    for j in range(nv):
        lo[j] = max(lb[j], lb_y[j])
        hi[j] = min(ub[j], ub_y[j])
        if lo[j] > hi[j]:
            lo[j] = hi[j] = lb[j] if ub_y[j] < lb[j] else ub[j]
    return lo, hi


@kernel
def _binding(x, G, h, row_end, lbs, ubs, lb, ub, tol):
    """Which constraints bind at x (nv,): a row constraint r (its rows end at row_end[r]) when
    one of its rows has G x >= h - tol, a box constraint i when x is within tol of a bound of
    the combined box (lb, ub) that constraint i set: their indices (k,), rows first."""
    nr, nb = row_end.shape[0], lbs.shape[0]
    out = np.zeros(nr + nb, dtype=np.bool_)
    start = 0
    for r in range(nr):
        for i in range(start, row_end[r]):
            gx = 0.0
            for j in range(x.shape[0]):
                gx += G[i, j] * x[j]
            if gx >= h[i] - tol:
                out[r] = True
        start = row_end[r]
    for i in range(nb):
        for j in range(x.shape[0]):
            if (ubs[i, j] == ub[j] and x[j] >= ub[j] - tol) or (
                    lbs[i, j] == lb[j] and x[j] <= lb[j] + tol):
                out[nr + i] = True
    idx = np.empty(nr + nb, dtype=np.int64)
    k = 0
    for i in range(nr + nb):
        if out[i]:
            idx[k] = i
            k += 1
    return idx[:k]


@kernel
def _unreachable(G, h, lb, ub, tol):
    """Whether some row r of G q_dot <= h (m, nv) cannot be met by any q_dot in the box
    lb <= q_dot <= ub (nv,): min over the box of G_r q_dot = sum_n min(G_rn lb_n, G_rn ub_n)
    exceeds h_r by more than tol."""
    for r in range(G.shape[0]):
        least = 0.0
        for n in range(G.shape[1]):
            g = G[r, n]
            least += g * lb[n] if g > 0.0 else g * ub[n]
        if least > h[r] + tol:
            return True
    return False


@kernel
def _finite_rows(M, v, lb, ub):
    """No NaN or inf in M (m, n), v (m,), lb, ub."""
    for x in M.flat:
        if not math.isfinite(x):
            return False
    for x in v:
        if not math.isfinite(x):
            return False
    for j in range(lb.shape[0]):
        if not (math.isfinite(lb[j]) and math.isfinite(ub[j])):
            return False
    return True
