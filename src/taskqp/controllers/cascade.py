"""The strict-priority cascade in one compiled call: the level algebra and DAQP's C solver.

:class:`~taskqp.controllers.qp.QPController` solves its levels one after another (module
docstring there). On the path nearly every cycle takes -- level 1 solved as posed, each lower
level in the null space of the rows above -- :func:`cascade` does the whole of it in one
kernel: level 1 by its closed form when it met every constraint last cycle and does again,
else by DAQP; each lower level by its free minimiser when that meets the constraints, else by
DAQP in the null-space coordinates (:func:`lower_rows`). DAQP is called from the kernel
(:mod:`~taskqp.controllers.daqp_c`), so no Python runs between the levels: that was 20-30 us a
cycle of solver calls, statuses and array stacking (docs/benchmarks.md).

Anything else -- level 1 failing (the ladder's softened solve and brake), no level with rows,
a time limit (the clock is read between levels), another solver -- is the controller's own
Python path, which is this kernel's twin: ``tests/test_cascade.py`` holds the two to the same
commands and statuses on the shipped stacks and on random problems.
"""

from __future__ import annotations

import math

import numpy as np

from ..dense import complement, gram, matmul, matvec, spd_solve, svd, tmatvec
from ..kernels import kernel
from .backends import BIG
from .daqp_c import quadprog

#: the codes of :func:`cascade`'s level statuses (QPController maps them to LevelStatus)
SOLVED, SKIPPED, DEGRADED = 0, 1, 2
#: :func:`cascade`'s outcome: a command; no level had rows; level 1 could not be solved
COMMAND, NO_ROWS, FAILED = 0, 1, 2


@kernel
def cascade(A_all, b_all, ends, kept, G, h, lb, ub, free, eps, rank_tol, relax, setting):
    """Every level in turn, as QPController._cascade without a time limit.

    Args:
        A_all, b_all: every level's stacked rows A (k, nv) and b (k,), highest level first.
        ends: (L,) where each level's rows end in them (a tuple of ints).
        kept: (L,) how many of each level's first rows the levels below keep (a tuple).
        G, h: (m, nv), (m,) the constraints' rows; lb, ub: (nv,) their box.
        free: level 1's optimum touched no constraint last cycle (try the closed form).
        eps, rank_tol, relax: QPController's regularization, rank_tol and relax.
        setting: DAQP's settings (:func:`~taskqp.controllers.daqp_c.settings`).

    Returns:
        (qdot (nv,) [rad/s], status (L,) codes, outcome, free): the command; each level's
        SOLVED, SKIPPED or DEGRADED; COMMAND, NO_ROWS or FAILED (then qdot means nothing);
        whether to try level 1's closed form next cycle.
    """
    L, nv = len(ends), lb.shape[0]
    status = np.full(L, SKIPPED, dtype=np.int64)
    qdot = np.zeros(nv)
    n_up = 0
    for i in range(L):
        n_up += kept[i]
    upper = np.empty((n_up, nv))
    r_up = 0
    have = False
    for i in range(L):
        start = ends[i - 1] if i else 0
        if ends[i] == start:
            continue
        # copies, C-ordered: the kernels below are then the ones the Python path calls (a
        # slice is typed by its layout, and each layout is a compile of its own)
        A, b = A_all[start:ends[i]].copy(), b_all[start:ends[i]].copy()
        if have:
            x, k, ok = _below(upper[:r_up].copy(), A, b, qdot, G, h, lb, ub, eps, rank_tol,
                              relax, setting)
            if k == 0:  # the levels above use every degree of freedom
                break
            if not ok:
                status[i] = DEGRADED
                break
        else:
            H, g, finite = normal_equations(A, b, eps)
            if not finite:
                return qdot, status, FAILED, False
            x, ok, free = _first(H, g, G, h, lb, ub, free, relax, setting)
            if not ok:
                return qdot, status, FAILED, False
        status[i] = SOLVED
        qdot = x
        have = True
        for r in range(kept[i]):  # (loops, not slices: numba's shape checks take seconds to
            # compile)
            for c in range(nv):
                upper[r_up, c] = A[r, c]
            r_up += 1
    return qdot, status, COMMAND if have else NO_ROWS, free


@kernel
def _first(H, g, G, h, lb, ub, free, relax, setting):
    """Level 1: (x (nv,), solved, free next cycle), as QPController._solve_first."""
    if free:
        x = spd_solve(H, -g)
        if inside(x, G, h, lb, ub, 0.0):
            return x, True, True
    n, m = H.shape[0], G.shape[0]
    bu, bl = np.empty(n + m), np.empty(n + m)
    for j in range(n):
        bu[j], bl[j] = ub[j], lb[j]
    for r in range(m):
        bu[n + r], bl[n + r] = h[r], -BIG
    x, flag = quadprog(H, g, G, bu, bl, np.zeros(n + m, dtype=np.int32), setting)
    ok = (flag == 1 or flag == 2) and _finite(x)
    return x, ok, ok and inside(x, G, h, lb, ub, -relax)


@kernel
def _below(A_up, A, b, qdot, G, h, lb, ub, eps, rank_tol, relax, setting):
    """A lower level in the null space of A_up: (x (nv,), the null space's size, solved), as
    QPController._solve_below."""
    Z, H, g, x, free = lower_level(A_up, A, b, qdot, G, h, lb, ub, eps, rank_tol, relax)
    k = Z.shape[1]
    if k == 0 or free:
        return x, k, True
    if not (_finite(H.ravel()) and _finite(g)):
        return qdot, k, False
    C, u = lower_rows(G, h, Z, qdot, lb, ub, relax)
    m = k + u.shape[0]
    bu, bl = np.full(m, BIG), np.full(m, -BIG)
    for r in range(u.shape[0]):
        bu[k + r] = u[r]
    z, flag = quadprog(H, g, np.ascontiguousarray(C), bu, bl, np.zeros(m, dtype=np.int32),
                       setting)
    return qdot + matvec(Z, z), k, (flag == 1 or flag == 2) and _finite(z)


@kernel
def _finite(x):
    """No NaN or inf in x (n,)."""
    for v in x:
        if not math.isfinite(v):
            return False
    return True


@kernel
def normal_equations(A, b, eps):
    """H = A^T A + eps I (n, n) and g = -A^T b (n,) of min |A x - b|^2 + eps |x|^2, and
    whether A and b are finite."""
    finite = True
    for x in A.flat:
        finite = finite and math.isfinite(x)
    for x in b:
        finite = finite and math.isfinite(x)
    H = gram(A)
    for i in range(H.shape[0]):
        H[i, i] += eps
    return H, -tmatvec(A, b), finite


@kernel
def lower_level(A_up, A, b, qdot, G, h, lb, ub, eps, rank_tol, relax):
    """Null-space basis Z (n, k) of A_up, the level's H (k, k) and g (k,) in z, its free
    minimiser x = qdot + Z z (n,), and whether x meets the constraints to within relax."""
    n = A_up.shape[1]
    sv, _, V = svd(A_up)  # (Jacobi: LAPACK's set-up alone cost more, dense.svd)
    top = max(sv[0], 1.0) if sv.shape[0] else 1.0
    r = np.int64(0)  # (not the literal 0: complement would be compiled for that too)
    for s in sv:
        if s > rank_tol * top:
            r += 1
    Z = complement(V, r)  # (n, k), orthonormal
    k = n - r
    if k == 0:
        return Z, np.zeros((0, 0)), np.zeros(0), qdot, False
    AZ = matmul(A, Z)
    H = gram(AZ)
    for i in range(k):
        H[i, i] += eps
    g = -tmatvec(AZ, b - matvec(A, qdot))
    z = spd_solve(H, -g)  # (NaN where H is not positive definite: then x is not inside)
    x = qdot + matvec(Z, z)
    return Z, H, g, x, inside(x, G, h, lb, ub, relax)


@kernel
def lower_rows(G, h, Z, qdot, lb, ub, relax):
    """The constraints in z: rows [G Z; Z; -Z] <= [h - G qdot; ub - qdot; qdot - lb], each
    scaled to unit norm and widened by relax; rows z cannot move (a joint the levels above
    fix completely) are left out."""
    m, n, k = G.shape[0], Z.shape[0], Z.shape[1]
    GZ = matmul(G, Z)
    Gq = matvec(G, qdot)
    C = np.empty((m + 2 * n, k))
    u = np.empty(m + 2 * n)
    rows = 0
    for i in range(m + 2 * n):
        norm2 = 0.0
        for j in range(k):
            if i < m:
                c = GZ[i, j]
            elif i < m + n:
                c = Z[i - m, j]
            else:
                c = -Z[i - m - n, j]
            C[rows, j] = c
            norm2 += c * c
        if norm2 <= 1e-18:
            continue
        if i < m:
            ui = h[i] - Gq[i]
        elif i < m + n:
            ui = ub[i - m] - qdot[i - m]
        else:
            ui = qdot[i - m - n] - lb[i - m - n]
        norm = math.sqrt(norm2)
        for j in range(k):
            C[rows, j] /= norm
        # widened by relax in the rows' own units (as _inside checks a closed-form level) or,
        # for a row longer than 1, by relax after normalising (a solver's tolerance scales
        # with the row)
        u[rows] = ui / norm + relax if norm >= 1.0 else (ui + relax) / norm
        rows += 1
    return C[:rows], u[:rows]


@kernel
def inside(x, G, h, lb, ub, tol):
    """G x <= h + tol and lb - tol <= x <= ub + tol (False for NaN)."""
    for i in range(G.shape[0]):
        gx = 0.0
        for j in range(x.shape[0]):
            gx += G[i, j] * x[j]
        if not gx - h[i] <= tol:
            return False
    for j in range(x.shape[0]):
        if not (lb[j] - tol <= x[j] <= ub[j] + tol):
            return False
    return True
