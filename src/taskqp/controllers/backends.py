"""QP back-ends: a persistent, warm-started proxsuite solver, and any solver of qpsolvers.

Every back-end solves

    min 1/2 x^T H x + g^T x   s.t.  A x = b,  C x <= u,  lb <= x <= ub

and returns (x, ok), ok the solver's own verdict (QPController checks that x is finite); lb,
ub and u are finite (+-BIG for "no bound"). ``"daqp"`` (the default)
calls DAQP's dual active-set solver directly, with the box as DAQP's simple bounds;
``"proxqp"`` keeps one proxsuite dense QP per problem shape, updated in place and warm-started
from its previous solution; ``"qpsolvers:NAME"`` and any other name go through
``qpsolvers.solve_qp`` (which sets the solver up on every call).

Why DAQP by default (docs/benchmarks.md): on the 7-variable problems of a control cycle it is
2-3x faster than a warm-started proxsuite solve at level 1 and about 10x at the cold lower
levels, and more accurate (an active-set method ends on the exact optimum of its active set;
proxsuite's ALM stops at its tolerance, and on a few lower-level problems short of the
optimum).
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Protocol

import daqp
import numpy as np
import proxsuite
import qpsolvers
from numpy.typing import NDArray

from ..errors import SolverNotFound
from . import daqp_c

BIG = 1e20  #: "no bound": the bounds the controller passes are finite, inf becomes +-BIG

# qpsolvers converts dense matrices for sparse solvers (osqp) and says so on every call; the
# problems here are 7-dimensional and dense by nature, so the note is noise for our users.
warnings.filterwarnings("ignore", message="Converted matrix", module="qpsolvers")
warnings.filterwarnings("ignore", message="The default value of raise_error",
                        category=PendingDeprecationWarning)


class SolverFailure(ArithmeticError):
    """A solver gave up on a problem for numerical reasons (not a programming error): the
    controller treats the level as failed and takes its ladder."""


class QPBackend(Protocol):
    name: str

    def solve(
        self,
        H: NDArray[np.float64],
        g: NDArray[np.float64],
        A: NDArray[np.float64],
        b: NDArray[np.float64],
        C: NDArray[np.float64],
        u: NDArray[np.float64],
        lb: NDArray[np.float64],
        ub: NDArray[np.float64],
        warm: bool = True,
    ) -> tuple[NDArray[np.float64], bool]: ...


class ProxqpBackend:
    """proxsuite.proxqp.dense.QP objects, one per (n_eq, n_in), initialised once."""

    name = "proxqp"

    def __init__(self, eps_abs: float = 1e-9, max_iter: int = 100, max_iter_in: int = 100
                 ) -> None:
        # proxsuite's own caps (10000 outer x 1500 inner iterations) let one degenerate solve
        # run for seconds; these bound a solve to milliseconds, and a level that hits them
        # fails like any other (the ladder takes over; 3 iterations is the median here)
        self.eps_abs, self.max_iter, self.max_iter_in = eps_abs, max_iter, max_iter_in
        self._qps: dict[tuple[int, int, int, bool], proxsuite.proxqp.dense.QP] = {}
        self._lower: dict[int, NDArray[np.float64]] = {}
        self._ok = (
            proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED,
            proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE,
        )

    def _l_in(self, n_in: int) -> NDArray[np.float64]:
        l_in = self._lower.get(n_in)
        if l_in is None:
            l_in = self._lower[n_in] = np.full(n_in, -BIG)
        return l_in

    def _new_qp(self, n: int, n_eq: int, n_in: int, warm: bool) -> proxsuite.proxqp.dense.QP:
        qp = proxsuite.proxqp.dense.QP(n, n_eq, n_in, True)
        s = qp.settings
        if warm:  # must be set before init(): proxsuite 0.8.0 crashes when it is changed after
            s.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        s.eps_abs, s.eps_rel = self.eps_abs, 0.0
        s.max_iter, s.max_iter_in = self.max_iter, self.max_iter_in
        # the default infeasibility thresholds (1e-4) misfire on problems whose optimum is a
        # vertex of the box and the equality rows, as lower priority levels often are
        s.eps_primal_inf = s.eps_dual_inf = min(self.eps_abs, 1e-8)
        s.verbose = False
        return qp

    def solve(self, H, g, A, b, C, u, lb, ub, warm=True):
        """``warm=False`` for problems whose variables mean something else from one call to
        the next (a lower level's null-space coordinates): a previous result would be a
        bad start, so those keep their own, cold-started solver objects."""
        n, n_eq, n_in = H.shape[0], A.shape[0], C.shape[0]
        key = (n, n_eq, n_in, warm)
        Ap, bp = (A, b) if n_eq else (None, None)
        Cp, lp, up = (C, self._l_in(n_in), u) if n_in else (None, None, None)
        qp = self._qps.get(key)
        if qp is None:
            qp = self._new_qp(n, n_eq, n_in, warm=warm)
            qp.init(H=H, g=g, A=Ap, b=bp, C=Cp, l=lp, u=up, l_box=lb, u_box=ub)
            self._qps[key] = qp
        else:
            qp.update(H=H, g=g, A=Ap, b=bp, C=Cp, l=lp, u=up, l_box=lb, u_box=ub)
        qp.solve()
        x = np.array(qp.results.x)
        ok = qp.results.info.status in self._ok and math.isfinite(float(x.sum()))
        if not ok and warm:
            # warm starts occasionally end in a false infeasibility certificate: retry once
            # from scratch before giving up
            qp = self._new_qp(n, n_eq, n_in, warm=False)
            qp.init(H=H, g=g, A=Ap, b=bp, C=Cp, l=lp, u=up, l_box=lb, u_box=ub)
            qp.solve()
            x = np.array(qp.results.x)
            ok = qp.results.info.status in self._ok and math.isfinite(float(x.sum()))
        return x, ok


class DaqpBackend:
    """DAQP (Arnstrom, Bemporad, Axehill 2022) through its own Python binding: the box as
    simple bounds, equalities as rows of sense 5. Nothing to keep between calls: a dual
    active-set method on a handful of variables starts from the empty active set in a few
    iterations (warm-starting it from last cycle's active set measured no faster)."""

    name = "daqp"
    _EQUALITY = 5  # DAQP's sense flag of an equality row

    def __init__(self, eps_abs: float = 1e-9, iter_limit: int = 1000) -> None:
        self.primal_tol = max(eps_abs, 1e-12)
        self.iter_limit = iter_limit
        #: DAQP's settings for its C solver called from kernels (daqp_c); None: this DAQP's
        #: struct layout is not known, and its Python binding is called
        self.setting = (daqp_c.settings(self.primal_tol, iter_limit) if daqp_c.agrees()
                        else None)
        self._fixed: dict[tuple[int, int, int], tuple[NDArray, NDArray, NDArray]] = {}

    def _arrays(self, n: int, n_eq: int, n_in: int) -> tuple[NDArray, NDArray, NDArray]:
        """(sense, upper bounds, lower bounds), each (n + n_eq + n_in,), made once per shape;
        the bounds are filled in place every call (the inequality rows' lower bound stays
        -BIG)."""
        key = (n, n_eq, n_in)
        out = self._fixed.get(key)
        if out is None:
            m = n + n_eq + n_in
            sense = np.zeros(m, dtype=np.int32)
            sense[n : n + n_eq] = self._EQUALITY
            out = self._fixed[key] = (sense, np.empty(m), np.full(m, -BIG))
        return out

    def solve(self, H, g, A, b, C, u, lb, ub, warm=True):
        n, n_eq, n_in = H.shape[0], A.shape[0], C.shape[0]
        sense, bu, bl = self._arrays(n, n_eq, n_in)
        bu[:n], bl[:n] = ub, lb  # the box: DAQP's simple bounds
        if n_eq:
            rows = np.vstack([A, C])
            bu[n : n + n_eq] = bl[n : n + n_eq] = b
        else:
            rows = C
        bu[n + n_eq :] = u
        if self.setting is not None:
            x, flag = daqp_c.quadprog(H, g, np.ascontiguousarray(rows), bu, bl, sense,
                                      self.setting)
        else:
            x, _, flag, _ = daqp.solve(H, g, rows, bu, bl, sense, primal_tol=self.primal_tol,
                                       iter_limit=self.iter_limit)
        # 1 optimal, 2 soft optimal; QPController._solve checks that x is finite
        return x, flag == 1 or flag == 2


class QpsolversBackend:
    """Any solver qpsolvers knows, by name (set up anew on every call)."""

    def __init__(self, name: str, eps_abs: float = 1e-9) -> None:
        if name not in qpsolvers.available_solvers:
            raise SolverNotFound(name, sorted(qpsolvers.available_solvers))
        self.name = name
        self._opts: dict[str, Any] = {}
        if name == "osqp":
            self._opts = {"eps_abs": eps_abs, "eps_rel": 0.0, "polishing": False, "verbose": False}
        elif name in ("proxqp",):
            self._opts = {"eps_abs": eps_abs, "eps_rel": 0.0}

    def solve(self, H, g, A, b, C, u, lb, ub, warm=True):
        kw: dict = {}
        if A.shape[0]:
            kw.update(A=A, b=b)
        if C.shape[0]:
            kw.update(G=C, h=u)
        try:
            x = qpsolvers.solve_qp(
                H, g, lb=np.maximum(lb, -BIG), ub=np.minimum(ub, BIG), solver=self.name,
                **kw, **self._opts,
            )
        except (qpsolvers.SolverError, ArithmeticError, np.linalg.LinAlgError):
            raise SolverFailure(self.name) from None  # numerical trouble: a failed level
        if x is None or not np.all(np.isfinite(x)):
            return np.zeros(H.shape[0]), False
        return np.asarray(x, dtype=float), True


def make_backend(name: str, eps_abs: float = 1e-9) -> QPBackend:
    """``"daqp"``: DAQP directly; ``"proxqp"``: persistent proxsuite; ``"qpsolvers:NAME"`` or
    any other name: qpsolvers."""
    if name == "daqp":
        return DaqpBackend(eps_abs)
    if name == "proxqp":
        return ProxqpBackend(eps_abs)
    return QpsolversBackend(name.removeprefix("qpsolvers:"), eps_abs)


def available_solvers() -> list[str]:
    return sorted(set(qpsolvers.available_solvers) | {"daqp", "proxqp"})
