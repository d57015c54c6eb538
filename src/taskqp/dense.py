"""Dense products and an SPD solve on a few dozen numbers, as plain compiled loops.

Inside a kernel, numba compiles ``A @ B`` and ``np.linalg.solve`` through its BLAS and LAPACK
bindings, with their shape checks and error messages: each use with new argument types cost
0.5-6 s of the first compile after an install (``@`` six times over and its shape-error
message machinery 6.7 s, ``np.linalg.solve`` 5.9 s, of the default run's 43 s; docs/
benchmarks.md, "First-run compile time"). On 7 joints a loop is as fast, and compiles in a
fraction of that. The kernels call these; each has a numpy twin in ``tests/kernels``.
"""

from __future__ import annotations

import numpy as np

from .kernels import kernel


@kernel
def matmul(A, B):
    """A (m, k) @ B (k, n) -> (m, n)."""
    m, k = A.shape
    n = B.shape[1]
    out = np.zeros((m, n))
    for i in range(m):
        for p in range(k):
            a = A[i, p]
            for j in range(n):
                out[i, j] += a * B[p, j]
    return out


@kernel
def gram(A):
    """A.T @ A (n, n) of A (m, n)."""
    m, n = A.shape
    out = np.zeros((n, n))
    for p in range(m):
        for i in range(n):
            a = A[p, i]
            for j in range(i, n):
                out[i, j] += a * A[p, j]
    for i in range(n):
        for j in range(i):
            out[i, j] = out[j, i]
    return out


@kernel
def matvec(A, x):
    """A (m, n) @ x (n,) -> (m,)."""
    m, n = A.shape
    out = np.zeros(m)
    for i in range(m):
        s = 0.0
        for j in range(n):
            s += A[i, j] * x[j]
        out[i] = s
    return out


@kernel
def tmatvec(A, x):
    """A.T @ x (n,) of A (m, n) and x (m,)."""
    m, n = A.shape
    out = np.zeros(n)
    for p in range(m):
        xp = x[p]
        for j in range(n):
            out[j] += A[p, j] * xp
    return out


@kernel
def spd_solve(H, r):
    """x (n,) with H x = r for a symmetric positive definite H (n, n), by Cholesky; NaN
    everywhere when a pivot is not positive (H is not, to working precision)."""
    n = H.shape[0]
    L = np.zeros((n, n))
    x = np.empty(n)
    for j in range(n):
        d = H[j, j]
        for p in range(j):
            d -= L[j, p] * L[j, p]
        if not d > 0.0:
            x[:] = np.nan
            return x
        L[j, j] = np.sqrt(d)
        for i in range(j + 1, n):
            s = H[i, j]
            for p in range(j):
                s -= L[i, p] * L[j, p]
            L[i, j] = s / L[j, j]
    for i in range(n):  # L y = r
        s = r[i]
        for p in range(i):
            s -= L[i, p] * x[p]
        x[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):  # L^T x = y
        s = x[i]
        for p in range(i + 1, n):
            s -= L[p, i] * x[p]
        x[i] = s / L[i, i]
    return x


@kernel
def svd(A):
    """The thin singular value decomposition A (m, n) = sum_j s_j u_j v_j^T by one-sided
    (Hestenes) Jacobi: (s (m,) in decreasing order, U (m, m), V (n, m)), with v_j = 0 where
    s_j = 0 (at least m - n of them when m > n). The columns of A^T are rotated in pairs until
    they are orthogonal to working precision: A^T U = V diag(s). On a few rows this is a few
    hundred operations, where LAPACK's gesdd through numba costs ~5 us of set-up a call."""
    m, n = A.shape
    W = np.ascontiguousarray(A.T)  # (n, m): its columns become s_j v_j
    U = np.zeros((m, m))
    for j in range(m):
        U[j, j] = 1.0
    for _ in range(60):  # sweeps; a handful converge it (quadratically, once near)
        rotated = False
        for p in range(m - 1):
            for q in range(p + 1, m):
                alpha, beta, gamma = 0.0, 0.0, 0.0
                for i in range(n):
                    alpha += W[i, p] * W[i, p]
                    beta += W[i, q] * W[i, q]
                    gamma += W[i, p] * W[i, q]
                if gamma == 0.0 or abs(gamma) <= 1e-15 * np.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + np.sqrt(1.0 + zeta * zeta))
                c = 1.0 / np.sqrt(1.0 + t * t)
                s = c * t
                for i in range(n):
                    wp, wq = W[i, p], W[i, q]
                    W[i, p] = c * wp - s * wq
                    W[i, q] = s * wp + c * wq
                for i in range(m):
                    up, uq = U[i, p], U[i, q]
                    U[i, p] = c * up - s * uq
                    U[i, q] = s * up + c * uq
        if not rotated:
            break
    sv = np.empty(m)
    for j in range(m):
        acc = 0.0
        for i in range(n):
            acc += W[i, j] * W[i, j]
        sv[j] = np.sqrt(acc)
    order = np.empty(m, dtype=np.int64)  # decreasing s, by insertion (m is small)
    for j in range(m):
        k = j
        while k > 0 and sv[order[k - 1]] < sv[j]:
            order[k] = order[k - 1]
            k -= 1
        order[k] = j
    s_out = np.empty(m)
    U_out = np.empty((m, m))
    V = np.zeros((n, m))
    for k in range(m):
        j = order[k]
        s_out[k] = sv[j]
        for i in range(m):
            U_out[i, k] = U[i, j]
        if sv[j] > 0.0:
            for i in range(n):
                V[i, k] = W[i, j] / sv[j]
    return s_out, U_out, V


@kernel
def complement(V, r):
    """An orthonormal basis Z (n, n - r) of the complement of the first r columns of V (n, *),
    orthonormal themselves: the last n - r columns of the Q of their Householder QR."""
    n = V.shape[0]
    R = np.empty((n, r))
    for i in range(n):
        for j in range(r):
            R[i, j] = V[i, j]
    vs = np.zeros((r, n))  # the reflectors I - 2 v v^T / (v^T v), v stored from row j on
    betas = np.zeros(r)
    for j in range(r):
        norm2 = 0.0
        for i in range(j, n):
            norm2 += R[i, j] * R[i, j]
        norm = np.sqrt(norm2)
        alpha = -norm if R[j, j] >= 0.0 else norm
        for i in range(j, n):
            vs[j, i] = R[i, j]
        vs[j, j] -= alpha
        beta = 0.0
        for i in range(j, n):
            beta += vs[j, i] * vs[j, i]
        betas[j] = beta
        if beta == 0.0:
            continue
        for c in range(j, r):
            d = 0.0
            for i in range(j, n):
                d += vs[j, i] * R[i, c]
            f = 2.0 * d / beta
            for i in range(j, n):
                R[i, c] -= f * vs[j, i]
    k = n - r
    Z = np.zeros((n, k))
    for c in range(k):
        Z[r + c, c] = 1.0
    for j in range(r - 1, -1, -1):  # Z = H_0 H_1 ... H_{r-1} [0; I]
        if betas[j] == 0.0:
            continue
        for c in range(k):
            d = 0.0
            for i in range(j, n):
                d += vs[j, i] * Z[i, c]
            f = 2.0 * d / betas[j]
            for i in range(j, n):
                Z[i, c] -= f * vs[j, i]
    return Z


@kernel
def pinv(A, rcond, damping):
    """The pseudo-inverse (n, m) of A (m, n) from :func:`svd`: sum_j v_j u_j^T / s_j over
    s_j > rcond s_max (numpy.linalg.pinv's cut); with damping > 0 the damped least-squares
    inverse A^T (A A^T + damping^2 I)^-1 = sum_j v_j u_j^T s_j / (s_j^2 + damping^2)."""
    m, n = A.shape
    s, U, V = svd(A)
    out = np.zeros((n, m))
    cut = rcond * s[0] if m else 0.0
    for j in range(m):
        if damping > 0.0:
            w = s[j] / (s[j] * s[j] + damping * damping)
        elif s[j] > cut:
            w = 1.0 / s[j]
        else:
            continue
        for i in range(n):
            f = w * V[i, j]
            for c in range(m):
                out[i, c] += f * U[c, j]
    return out
