"""Plain numpy twins of every compiled kernel: the same formula, written with numpy's array
operations and no loops over elements where numpy has one, so that a kernel and its twin share
nothing but the equation. tests/kernels/test_twins.py holds each kernel to its twin on random
inputs."""

from __future__ import annotations

import numpy as np

BIG = 1e20


# -- geometry/segment.py ----------------------------------------------------------------------
def value(u, h, e):
    """S = F^(1/e_max) - 1 and dS/du at u (3,) in the obstacle frame (F: eq. 1's sum)."""
    s = u / h
    F = np.sum(np.abs(s) ** (2 * e))
    dF = 2 * e * np.abs(s) ** (2 * e - 1) * np.sign(s) / h
    m = e.max()
    return F ** (1 / m) - 1.0, F ** (1 / m - 1) * dF / m


def slope(N, U, lam, h, e):
    """dF/dlambda and d2F/dlambda2 along N + lambda U, divided by the largest term's factor."""
    s, v = (N + lam * U) / h, U / h
    e2 = 2 * e
    with np.errstate(divide="ignore"):
        la = np.log(np.abs(s))
    logs = np.concatenate([(e2 - 1) * la, np.where(e2 == 2, 0.0, (e2 - 2) * la)])
    c = np.exp(np.max(logs[np.isfinite(logs)]) if np.isfinite(logs).any() else 0.0)
    return (np.sum(e2 * np.abs(s) ** (e2 - 1) * np.sign(s) * v) / c,
            np.sum(e2 * (e2 - 1) * np.abs(s) ** (e2 - 2) * v * v) / c)


def minimiser(N, U, h, e, bisection_steps, newton_steps):
    """lambda* in [0, 1]: bisection on the slope's sign, then safeguarded Newton."""
    if slope(N, U, 0.0, h, e)[0] >= 0:
        return 0.0
    if slope(N, U, 1.0, h, e)[0] <= 0:
        return 1.0
    lo, hi = 0.0, 1.0
    for _ in range(bisection_steps):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if slope(N, U, mid, h, e)[0] > 0 else (mid, hi)
    lam = 0.5 * (lo + hi)
    for _ in range(newton_steps):
        g1, g2 = slope(N, U, lam, h, e)
        lo, hi = (lo, lam) if g1 > 0 else (lam, hi)
        step = lam - g1 / g2 if g2 > 0 else -1.0
        lam = step if lo < step < hi else 0.5 * (lo + hi)
    return lam


def ball_bound(d, rho, p):
    """S >= (d / rho)^p - 1 beyond the ball rho, (d / rho)^2 - 1 inside it."""
    x = d / rho
    return x * x - 1.0 if x < 1.0 else x**p - 1.0


def pairs(a, b, center, rotation, H, expo, quadric, bisection_steps, newton_steps,
          reach=np.inf):
    """S, lambda*, point, grad (eqs. 4-9), the minimum per obstacle, exact and the count
    skipped: every pair searched, then those whose ball bound (at the box around all
    segments, else at its own segment) is at least reach replaced by the bound; an obstacle
    whose bound at the box and the largest of its balls is at least reach, that bound for
    every link."""
    S, lam, point, grad = _searched(a, b, center, rotation, H, expo, quadric, bisection_steps,
                                    newton_steps)
    exact = np.ones(S.shape, bool)
    if np.isfinite(reach) and len(a):
        ends = np.concatenate([a, b])
        lo, hi = ends.min(axis=0), ends.max(axis=0)
        for o in range(center.shape[0]):
            d_box = np.linalg.norm(np.maximum(0.0, np.maximum(lo - center[o], center[o] - hi)))
            e = expo[o] if not quadric[o] else np.ones(3)
            p = 2 * e.min() / e.max()
            rhos = [H[li, o].max() if quadric[o] else np.linalg.norm(H[li, o])
                    for li in range(len(a))]
            whole = ball_bound(d_box, max(rhos), p)
            if whole >= reach:
                S[:, o], lam[:, o], exact[:, o], point[:, o], grad[:, o] = whole, 0.0, False, a, 0.0
                continue
            for li in range(len(a)):
                rho = H[li, o].max() if quadric[o] else np.linalg.norm(H[li, o])
                bound = ball_bound(d_box, rho, p)
                if bound < reach:
                    v = b[li] - a[li]
                    t = np.clip((center[o] - a[li]) @ v / (v @ v), 0, 1) if v @ v > 0 else 0.0
                    bound = ball_bound(np.linalg.norm(a[li] + t * v - center[o]), rho, p)
                if bound >= reach:
                    S[li, o], lam[li, o], exact[li, o] = bound, 0.0, False
                    point[li, o], grad[li, o] = a[li], 0.0
    return S, lam, point, grad, S.min(axis=0, initial=np.inf), exact, int((~exact).sum())


def _searched(a, b, center, rotation, H, expo, quadric, bisection_steps, newton_steps):
    """S, lambda*, point, grad (eqs. 4-9) for every pair."""
    L, n_obs = a.shape[0], center.shape[0]
    S, lam = np.empty((L, n_obs)), np.empty((L, n_obs))
    point, grad = np.empty((L, n_obs, 3)), np.empty((L, n_obs, 3))
    for o in range(n_obs):
        R = rotation[o]
        N = (a - center[o]) @ R  # R^T (A - c), row-wise
        U = (b - a) @ R
        for li in range(L):
            h = H[li, o]
            if quadric[o]:
                W = 1.0 / h**2
                den = U[li] @ (W * U[li])
                t = float(np.clip(-(U[li] @ (W * N[li])) / den if den > 0 else 0.0, 0.0, 1.0))
            else:
                t = minimiser(N[li], U[li], h, expo[o], bisection_steps, newton_steps)
            u = N[li] + t * U[li]
            S[li, o], g = value(u, h, np.ones(3) if quadric[o] else expo[o])
            lam[li, o] = t
            point[li, o] = R @ u + center[o]
            grad[li, o] = R @ g
    return S, lam, point, grad


def points(x, center, rotation, h_link, expo, reach=np.inf):
    """S (P, O), dS/dx (P, O, 3) at points x (P, 3); where the ball bound at the point is at
    least reach, the bound and a zero gradient."""
    S, g = _points_searched(x, center, rotation, h_link, expo)
    if np.isfinite(reach):
        quadric = np.all(expo == 1.0, axis=1)
        rho = np.where(quadric, h_link.max(axis=1), np.linalg.norm(h_link, axis=1))
        p = 2 * expo.min(axis=1) / expo.max(axis=1)
        for i in range(x.shape[0]):
            for o in range(center.shape[0]):
                bound = ball_bound(np.linalg.norm(x[i] - center[o]), rho[o], p[o])
                if bound >= reach:
                    S[i, o], g[i, o] = bound, 0.0
    return S, g


def _points_searched(x, center, rotation, h_link, expo):
    """S (P, O), dS/dx (P, O, 3) at points x (P, 3)."""
    u = np.einsum("pok,okj->poj", x[:, None, :] - center[None], rotation)  # R^T (x - c)
    s = u / h_link[None]
    e = expo[None]
    m = expo.max(axis=1)[None]  # (1, O)
    F = np.sum(np.abs(s) ** (2 * e), axis=-1)
    dF = 2 * e * np.abs(s) ** (2 * e - 1) * np.sign(s) / h_link[None]
    g_local = (F ** (1 / m - 1) / m)[..., None] * dF
    return F ** (1 / m) - 1.0, np.einsum("oij,poj->poi", rotation, g_local)


# -- state.py -----------------------------------------------------------------------------------
def points_and_jacobians(M, pj, local, J6, moves):
    T = M[pj]  # (P, 4, 4)
    pts = np.einsum("pij,pj->pi", T[:, :3, :3], local) + T[:, :3, 3]
    lin, ang = J6[:3].T, J6[3:].T  # (nv, 3)
    Jp = lin[None] + np.cross(ang[None], pts[:, None, :])  # (P, nv, 3): v + w x p
    return pts, np.where(moves[:, None, :], np.transpose(Jp, (0, 2, 1)), 0.0)


# -- tasks ----------------------------------------------------------------------------------
def feedback(e, k0, k, cap):
    ep = -e
    fb = (k0 + k * np.abs(ep)) * ep
    n = np.linalg.norm(fb)
    return fb * (cap / n) if n > cap else fb


def field(x, v, S, grad_S, centers, linear, angular, beta, threshold, min_S, smooth):
    """U, F of eqs. 17-19 with each obstacle's relative velocity u_o = v - (v_o + w_o x r)."""
    r = x[None] - centers
    u = v[None] - (linear + np.cross(angular, r))
    speed = np.linalg.norm(u, axis=1)
    dist = np.linalg.norm(r, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.sum(r * u, axis=1) / (speed * dist)
    act = (S < threshold) & (speed > 0) & (cos < 0)
    sc = np.maximum(S, min_S)
    g = 1 / sc - (1 / threshold if smooth else 0.0)
    dg = np.where(S > min_S, -1 / sc**2, 0.0)
    mc = np.where(act, -cos, 0.0)
    U = np.where(act, mc**beta * speed * g, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        grad_cos = u / (speed * dist)[:, None] - cos[:, None] * r / dist[:, None] ** 2
        F = (beta * mc[:, None] ** (beta - 1) * (speed * g)[:, None] * grad_cos
             - (mc**beta * speed * dg)[:, None] * grad_S)
    return U, np.where(act[:, None], F, 0.0)


def adjustment(x, v, S, grad_S, centers, linear, angular, beta, threshold, min_S,
               smooth, scale, max_speed):
    _, F = field(x, v, S, grad_S, centers, linear, angular, beta, threshold, min_S, smooth)
    dx = scale * F.sum(axis=0)
    n = np.linalg.norm(dx)
    return dx * (max_speed / n) if n > max_speed else dx


# -- constraints ----------------------------------------------------------------------------
def pair_rates(point, grad, center, linear, angular):
    r = point - center[None]
    u = linear[None] + np.cross(np.broadcast_to(angular[None], r.shape), r)
    return -np.sum(grad * u, axis=-1)


def link_row(g, J_a, J_b, li, t):
    row = g @ ((1 - t) * J_a[li] + t * J_b[li])
    return row, float(row @ row)


def nearest(S, activation, max_pairs):
    flat = np.flatnonzero(S.ravel() < activation)
    return flat[np.argsort(S.ravel()[flat], kind="stable")][:max_pairs] if len(flat) > \
        max_pairs else flat


def along(a, b, center, rotation, H, expo, quadric, pairs, lams):
    """S, point, grad at a + lam (b - a) for each pair and lam."""
    li, oi = np.divmod(pairs, center.shape[0])
    P = a[li][:, None] + lams[None, :, None] * (b[li] - a[li])[:, None]  # (k, n, 3)
    S, grad = np.empty(P.shape[:2]), np.empty(P.shape)
    for m in range(len(pairs)):
        R = rotation[oi[m]]
        for j in range(len(lams)):
            u = R.T @ (P[m, j] - center[oi[m]])
            Sv, g = value(u, H[li[m], oi[m]], np.ones(3) if quadric[oi[m]] else expo[oi[m]])
            S[m, j], grad[m, j] = Sv, R @ g
    return S, P, grad


def missed(row, li, oi, S, S_last, rates, dq, elapsed, lb, ub, dt):
    """beta / dt: the last step's S change less its linear prediction at q_k (row: dS/dq
    there), scaled to the fastest step along dq the box allows."""
    if S_last.size == 0:
        return 0.0
    beta = (S[li, oi] - S_last[li, oi] - row @ dq - elapsed * rates[li, oi]
            - 1e-12 * (1 + abs(S[li, oi])))  # less rounding (pseudo_distance.BETA_ROUNDING)
    if beta <= 0:
        return 0.0
    top = np.maximum(np.abs(lb), np.abs(ub)) if lb.shape == dq.shape else None
    if top is not None and np.all(top < 1e6) and dq @ dq > 0:
        u = dq / np.linalg.norm(dq)
        ratio = (np.abs(u) @ top) * elapsed / np.linalg.norm(dq)
        beta *= max(ratio, 1.0) ** 2
    return beta / dt


def braking(row, h, lb, ub, prev, share, rate, dt):
    """The cut of rate * h to the largest approach v with v dt + v^2 dt / (2 d) <= h, d the
    share of the most a step in the box can raise dS/dt."""
    if prev.shape != row.shape or lb.shape != row.shape or h <= 0:
        return 0.0
    if np.any(np.abs(lb) >= 1e6) or np.any(np.abs(ub) >= 1e6):
        return 0.0
    d = share * float(np.sum(np.where(row > 0, row * (ub - prev), row * (lb - prev))))
    if d <= 0:
        return 0.0
    # the positive root of v^2 dt / (2 d) + v dt - h = 0
    a, b, c = dt / (2 * d), dt, -h
    v = (-b + np.sqrt(b * b - 4 * a * c)) / (2 * a)
    return max(rate * h - v, 0.0)


def sample_barriers(cand, lam_star, lams, S, point, grad, J_a, J_b, center, linear, angular,
                    moving, activation, bound, S_pair, grad_pair, rates, S_last, dq, elapsed,
                    lb, ub, prev, share, rate, dt):
    li, oi = np.divmod(cand, center.shape[0])
    hs, Js, ts = [], [], []
    for c in range(len(cand)):
        t = lam_star[li[c], oi[c]]
        row_star = grad_pair[li[c], oi[c]] @ ((1 - t) * J_a[li[c]] + t * J_b[li[c]])
        miss = missed(row_star, li[c], oi[c], S_pair, S_last, rates, dq, elapsed, lb, ub, dt)
        for j, t in enumerate(lams):
            if abs(t - lam_star[li[c], oi[c]]) < 1e-3 or S[c, j] >= activation:
                continue
            row = grad[c, j] @ ((1 - t) * J_a[li[c]] + t * J_b[li[c]])
            if row @ row <= 1e-24:
                continue
            v = linear[oi[c]] + np.cross(angular[oi[c]], point[c, j] - center[oi[c]])
            h = S[c, j] - bound[li[c], oi[c]]
            hs.append(h)
            Js.append(row)
            ts.append((-grad[c, j] @ v if moving else 0.0) - miss
                      - braking(row, h, lb, ub, prev, share, rate, dt))
    nv = J_a.shape[2]
    return np.array(hs, float), np.array(Js, float).reshape(-1, nv), np.array(ts, float)


def barriers(S, lam, grad, J_a, J_b, rates, activation, max_pairs, bound, S_last, dq, elapsed,
             lb, ub, prev, share, rate, dt):
    flat = np.flatnonzero(S.ravel() < activation)
    flat = flat[np.argsort(S.ravel()[flat], kind="stable")][:max_pairs] if len(flat) > \
        max_pairs else flat
    li, oi = np.divmod(flat, S.shape[1])
    t = lam[li, oi][:, None, None]
    Jp = (1 - t) * J_a[li] + t * J_b[li]  # (k, 3, nv)
    J = np.einsum("kc,kcn->kn", grad[li, oi], Jp)
    movable = np.sum(J * J, axis=1) > 1e-24
    h = S[li, oi] - bound[li, oi]
    r = rates[li, oi]
    # an immovable point approached faster than the barrier allows keeps a zero row
    stuck = ~movable & (r < 0) & (rate * h + r < 0)
    keep = movable | stuck
    miss = np.array([missed(J[m], li[m], oi[m], S, S_last, rates, dq, elapsed, lb, ub, dt)
                     for m in range(len(li))])
    cut = np.array([braking(J[m], h[m], lb, ub, prev, share, rate, dt) for m in range(len(h))])
    h_t = np.where(movable, r - miss - cut, r)
    J = np.where(movable[:, None], J, 0.0)
    return h[keep], J[keep], h_t[keep]


def rows(S, lam, grad, J_a, J_b, rates, activation, max_pairs, bound, S_last, dq, elapsed,
         lb, ub, prev, share, rate, dt):
    h, J, h_t = barriers(S, lam, grad, J_a, J_b, rates, activation, max_pairs, bound, S_last,
                         dq, elapsed, lb, ub, prev, share, rate, dt)
    return -J, rate * h + h_t


def velocity_box(v_max, scale, lb, ub):
    return np.maximum(lb, -scale * v_max), np.minimum(ub, scale * v_max)


def brake_speed(a, room, dt):
    adt = a * dt
    return np.sqrt(adt**2 + 2 * a * np.maximum(room, 0.0)) - adt


def position_box(q, q_lo, q_hi, margin, rate, prev, a, has_a, tol, share, dt, lb, ub):
    up, down = q_hi - margin - q, q - q_lo - margin
    hi, lo = rate * up, -rate * down
    if has_a:
        with np.errstate(invalid="ignore"):  # infinite limits: no braking bound
            hi = np.where(up > 0, np.minimum(hi, brake_speed(share * a, up, dt)), hi)
            lo = np.where(down > 0, np.maximum(lo, -brake_speed(share * a, down, dt)), lo)
        alo, ahi = prev - a * dt, prev + a * dt
        cap_hi = brake_speed(a, q_hi + tol - q, dt)
        cap_lo = -brake_speed(a, q - q_lo + tol, dt)
        hi = np.where(hi < alo, np.maximum(hi, np.minimum(alo, cap_hi)), hi)
        lo = np.where(lo > ahi, np.minimum(lo, np.maximum(ahi, cap_lo)), lo)
    return np.maximum(lb, lo), np.minimum(ub, hi)


def acceleration_box(prev, a, dt, lb, ub):
    return np.maximum(lb, prev - a * dt), np.minimum(ub, prev + a * dt)


def jerk_box(prev, acc, j, share, dt, lbs, ubs, lbs_last, ubs_last, lb, ub):
    """The jerk box: accelerations within j dt of acc, capped by every bounded limit's
    c^2 / (2 share j) + c dt <= w (gap w, closing rate c against the bound's rate), crossing
    caps resolved towards acc."""
    jd = j * dt
    lo, hi = acc - jd, acc + jd
    if len(lbs):
        rated = len(lbs_last) == len(lbs)
        for bounds, last, sign in ((ubs, ubs_last, 1.0), (lbs, lbs_last, -1.0)):
            ok = np.abs(bounds) < 1e6
            rate = np.where(ok & (np.abs(last) < 1e6), (bounds - last) / dt, 0.0) if rated \
                else np.zeros_like(bounds)
            w = np.maximum(sign * (bounds - prev), 0.0)
            js = share * j
            cap = rate - sign * js * dt + sign * np.sqrt((js * dt) ** 2 + 2 * js * w)
            cap = np.where(ok, cap, sign * np.inf)
            if sign > 0:
                hi = np.minimum(hi, cap.min(axis=0))
            else:
                lo = np.maximum(lo, cap.max(axis=0))
    cross = hi < lo
    h2 = np.clip(hi, acc - jd, acc + jd)
    l2 = np.clip(lo, acc - jd, acc + jd)
    mid = 0.5 * (h2 + l2)
    h2, l2 = np.where(h2 < l2, mid, h2), np.where(h2 < l2, mid, l2)
    hi, lo = np.where(cross, h2, hi), np.where(cross, l2, lo)
    return np.maximum(lb, prev + lo * dt), np.minimum(ub, prev + hi * dt)


def toward(prev, acc, j, dt, target, lb, ub):
    """The jerk box shaped so that each joint can stop accelerating at target."""
    jd, g = j * dt, target - prev
    hi = np.maximum(-jd + np.sqrt(jd**2 + 2 * j * np.maximum(g, 0)), acc - jd)
    lo = np.minimum(jd - np.sqrt(jd**2 + 2 * j * np.maximum(-g, 0)), acc + jd)
    ub2 = np.where(g >= 0, np.maximum(np.minimum(ub, prev + hi * dt), lb), ub)
    lb2 = np.where(g < 0, np.minimum(np.maximum(lb, prev + lo * dt), ub), lb)
    return lb2, ub2


# -- controllers/qp.py ----------------------------------------------------------------------
def within(lb, ub, lb_y, ub_y):
    """The intersection of two boxes; where they miss, the first box's point nearest the
    second."""
    lo, hi = np.maximum(lb, lb_y), np.minimum(ub, ub_y)
    near = np.where(ub_y < lb, lb, ub)
    miss = lo > hi
    return np.where(miss, near, lo), np.where(miss, near, hi)


def combine_boxes(lbs, ubs):
    lb = np.maximum(lbs.max(axis=0, initial=-BIG), -BIG)
    ub = np.minimum(ubs.min(axis=0, initial=BIG), BIG)
    return np.minimum(lb, ub), ub


def binding(x, G, h, row_end, lbs, ubs, lb, ub, tol):
    starts = np.concatenate([[0], row_end])[:-1].astype(int)
    hit = G @ x >= h - tol
    rows_ = [bool(hit[s:e].any()) for s, e in zip(starts, row_end, strict=True)]
    boxes = np.any(((ubs == ub[None]) & (x[None] >= ub[None] - tol))
                   | ((lbs == lb[None]) & (x[None] <= lb[None] + tol)), axis=1)
    return np.flatnonzero(np.array(rows_ + list(boxes), dtype=bool))


def normal_equations(A, b, eps):
    return A.T @ A + eps * np.eye(A.shape[1]), -(A.T @ b), bool(np.all(np.isfinite(A))
                                                                  and np.all(np.isfinite(b)))


def inside(x, G, h, lb, ub, tol):
    return bool(np.all(G @ x - h <= tol) and np.all(lb - tol <= x) and np.all(x <= ub + tol))


def unreachable(G, h, lb, ub, tol):
    """Some row's least value over the box lies above its bound."""
    least = np.minimum(G * lb[None], G * ub[None]).sum(axis=1)
    return bool(np.any(least > h + tol))


def finite_rows(M, v, lb, ub):
    return bool(np.all(np.isfinite(M)) and np.all(np.isfinite(v)) and np.all(np.isfinite(lb))
                and np.all(np.isfinite(ub)))


def singular_values(A):
    return np.linalg.svd(A, compute_uv=False) if A.size else np.zeros(min(A.shape))


def pinv(A, rcond, damping):
    if A.shape[0] == 0:
        return np.zeros((A.shape[1], 0))
    if damping == 0.0:
        return np.linalg.pinv(A, rcond)
    return A.T @ np.linalg.inv(A @ A.T + damping**2 * np.eye(A.shape[0]))


def null_projector(A, r):
    """Z Z^T of the null space of A's rows beyond its first r singular directions."""
    Vt = np.linalg.svd(A, full_matrices=True)[2] if A.shape[0] else np.eye(A.shape[1])
    Z = Vt[r:].T
    return Z @ Z.T


def lower_level(A_up, A, b, qdot, G, h, lb, ub, eps, rank_tol, relax):
    _, sv, Vt = np.linalg.svd(A_up, full_matrices=True)
    top = max(sv[0], 1.0) if len(sv) else 1.0
    r = int(np.sum(sv > rank_tol * top))
    Z = Vt[r:].T
    if Z.shape[1] == 0:
        return Z, np.zeros((0, 0)), np.zeros(0), qdot, False
    AZ = A @ Z
    H = AZ.T @ AZ + eps * np.eye(Z.shape[1])
    g = -(AZ.T @ (b - A @ qdot))
    x = qdot + Z @ np.linalg.solve(H, -g)
    return Z, H, g, x, inside(x, G, h, lb, ub, relax)


def lower_rows(G, h, Z, qdot, lb, ub, relax):
    C = np.vstack([G @ Z, Z, -Z])
    u = np.concatenate([h - G @ qdot, ub - qdot, qdot - lb])
    n = np.linalg.norm(C, axis=1)
    keep = n * n > 1e-18
    n, u = n[keep], u[keep]
    return C[keep] / n[:, None], np.where(n >= 1.0, u / n + relax, (u + relax) / n)


# -- controllers/projection.py --------------------------------------------------------------
def project(A, b, b_ff, P, qdot, qdot_ff, damping, rcond, feedforward):
    AP = A @ P
    if damping == 0.0:
        Pinv = np.linalg.pinv(AP, rcond)
    else:
        Pinv = AP.T @ np.linalg.inv(AP @ AP.T + damping**2 * np.eye(AP.shape[0]))
    ref = qdot_ff if feedforward else qdot
    return qdot + Pinv @ (b - A @ ref), qdot_ff + Pinv @ (b_ff - A @ qdot_ff), P - Pinv @ AP


# -- guard.py -------------------------------------------------------------------------------
def bounds(q, prev, q_hi, q_lo, v, a, has_a, dt, tol):
    up, down = np.maximum(q_hi - q, 0.0), np.maximum(q - q_lo, 0.0)
    hi, lo = np.minimum(v, up / dt), np.maximum(-v, -down / dt)
    if has_a:
        adt = a * dt
        hi = np.minimum(hi, brake_speed(a, up, dt))
        lo = np.maximum(lo, -brake_speed(a, down, dt))
        alo, ahi = prev - adt, prev + adt
        if tol > 0:  # within tol of the limit: brake at a_max
            up_t, down_t = q_hi + tol - q, q - q_lo + tol
            hi_t = np.minimum(np.minimum(v, np.maximum(up_t, 0) / dt), brake_speed(a, up_t, dt))
            lo_t = np.maximum(np.maximum(-v, -np.maximum(down_t, 0) / dt),
                              -brake_speed(a, down_t, dt))
            hi = np.where((hi < alo) & (hi_t >= alo), alo, hi)
            lo = np.where((lo > ahi) & (lo_t <= ahi), ahi, lo)
        l2, h2 = np.maximum(lo, alo), np.minimum(hi, ahi)
        miss = l2 > h2
        near = np.clip(np.where(ahi < lo, lo, hi), lo, hi)
        lo, hi = np.where(miss, near, l2), np.where(miss, near, h2)
    return lo, np.maximum(lo, hi)


def apply(q, prev, qdot, q_hi, q_lo, v, a, has_a, dt, tol):
    lo, hi = bounds(q, prev, q_hi, q_lo, v, a, has_a, dt, tol)
    finite = bool(np.all(np.isfinite(qdot)))
    x = np.where(np.isfinite(qdot), qdot, 0.0)
    out = np.clip(x, lo, hi)
    return out, float(np.linalg.norm(out - x)) if finite else np.inf


# -- reference.py ---------------------------------------------------------------------------
def circle(t, center, radius, period, theta0, constant):
    from taskqp.reference import timing_law

    s, ds = timing_law(t / period, "constant" if constant else "smooth")
    th, w = theta0 + 2 * np.pi * s, 2 * np.pi * ds / period
    return (center + radius * np.array([np.cos(th), np.sin(th), 0.0]),
            radius * w * np.array([-np.sin(th), np.cos(th), 0.0]))


# -- geometry/convex.py ------------------------------------------------------------------------
# The same equations solved by scipy's root finders and scalar minimiser instead of the
# kernels' hand-written Newton and bisection loops.
def convex_coordinate(p, h, k, q):
    """u in [0, 1) with h u + k u^q = p, or 2.0 where that u would be 1 or more."""
    from scipy.optimize import brentq

    if p <= 0:
        return 0.0
    if k <= 0:
        return p / h if p / h < 1 else 2.0
    if h + k <= p:
        return 2.0
    return brentq(lambda u: h * u + k * u**q - p, 0.0, 1.0, xtol=1e-300, rtol=1e-15)


def convex_surface_scale(w, e2):
    """t with sum t^(2e) w = 1, as a root in z = log t of log sum exp(2e z + log w)."""
    from scipy.optimize import brentq
    from scipy.special import logsumexp

    m = w > 0
    lw, e = np.log(w[m]), e2[m]
    ends = sorted([-logsumexp(lw) / e.min(), -logsumexp(lw) / e.max()])
    f = lambda z: logsumexp(e * z + lw)  # noqa: E731
    if f(ends[0]) * f(ends[1]) > 0:
        return float(np.exp(ends[0]))
    return float(np.exp(brentq(f, ends[0] - 1e-12, ends[1] + 1e-12, xtol=1e-15)))


def convex_project(p, h, e2):
    """The Lagrange point of {F <= 1} nearest p, x - p + mu grad F = 0, scaled onto F = 1."""
    from scipy.optimize import brentq

    a = np.abs(p)

    def us(s):
        return np.array([convex_coordinate(a[i], h[i], e2[i] * np.exp(s) / h[i], e2[i] - 1)
                         for i in range(3)])

    def F(s):
        return np.sum(np.minimum(us(s), 1.0) ** e2) - 1.0

    hi = np.log(np.max(3 * a * h / e2))
    s = brentq(F, hi - 41.5, hi, xtol=1e-14) if F(hi - 41.5) > 0 else hi - 41.5
    u = np.minimum(us(s), 1.0)
    t = convex_surface_scale(u**e2, e2)
    return np.sign(p) * t * u * h


def convex_level(x, h, e2):
    return float(np.sum(np.abs(x / h) ** e2) - 1.0)


def convex_segment_distance(A, B, h, e2):
    """Distance from A -> B to {F <= 1} (minus the radial depth of the deepest point in F when
    the segment meets it), by a bounded scalar minimisation over lambda."""
    from scipy.optimize import minimize_scalar

    U = B - A
    F = lambda lam: convex_level(A + lam * U, h, e2)  # noqa: E731
    deepest = minimize_scalar(F, bounds=(0, 1), method="bounded", options={"xatol": 1e-12}).x
    deepest = min([0.0, 1.0, deepest], key=F)
    P = A + deepest * U
    if F(deepest) <= 0:
        w = np.abs(P / h) ** e2
        if w.sum() == 0:
            return -float(h.min())
        return -(convex_surface_scale(w, e2) - 1.0) * float(np.linalg.norm(P))

    def dist(lam):
        x = A + lam * U
        return float(np.linalg.norm(x - convex_project(x, h, e2)))

    best = minimize_scalar(dist, bounds=(0, 1), method="bounded", options={"xatol": 1e-10})
    return min(best.fun, dist(0.0), dist(1.0))


def convex_capsule_clearances(a, b, radii, center, rotation, h, e2):
    A, B = (a - center) @ rotation, (b - center) @ rotation
    return np.array([convex_segment_distance(A[k], B[k], h, e2) - radii[k]
                     for k in range(len(a))])


# -- geometry/capsule_pairs.py and constraints/self_collision.py ------------------------------
def _project(a, b, p):
    """lambda in [0, 1] of the point of segment a -> b nearest p."""
    u = b - a
    uu = u @ u
    return 0.0 if uu <= 1e-12 else float(np.clip((p - a) @ u / uu, 0.0, 1.0))


def capsule_pair(a1, b1, a2, b2):
    """(s, t) minimising |a1 + s d1 - (a2 + t d2)| over [0, 1]^2 by enumeration: the
    stationary point of the quadratic if it lies inside the square, and each edge's best
    point (one parameter at 0 or 1, the other the projection); the nearest candidate."""
    d1, d2 = b1 - a1, b2 - a2
    cands = []
    M = np.array([[d1 @ d1, -(d1 @ d2)], [-(d1 @ d2), d2 @ d2]])
    if abs(np.linalg.det(M)) > 1e-12 * max(1e-30, M[0, 0] * M[1, 1]):
        s, t = np.linalg.solve(M, np.array([-(d1 @ (a1 - a2)), d2 @ (a1 - a2)]))
        if 0 <= s <= 1 and 0 <= t <= 1:
            cands.append((s, t))
    for s in (0.0, 1.0):
        cands.append((s, _project(a2, b2, a1 + s * d1)))
    for t in (0.0, 1.0):
        cands.append((_project(a1, b1, a2 + t * d2), t))
    return min(cands, key=lambda st: np.linalg.norm(a1 + st[0] * d1 - a2 - st[1] * d2))


def capsule_pairs(a, b, first, second, radius):
    """(clearance, s, t, p, q, normal) of every pair by :func:`capsule_pair`."""
    st = np.array([capsule_pair(a[i], b[i], a[j], b[j])
                   for i, j in zip(first, second, strict=True)])
    st = st.reshape(-1, 2)
    s, t = st[:, 0], st[:, 1]
    p = a[first] + s[:, None] * (b[first] - a[first])
    q = a[second] + t[:, None] * (b[second] - a[second])
    dist = np.linalg.norm(p - q, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        n = np.where(dist[:, None] > 0, (p - q) / dist[:, None], 0.0)
    return dist - radius[first] - radius[second], s, t, p, q, n


def self_active(clearance, activation, max_pairs):
    return nearest(clearance[None, :], activation, max_pairs)


def self_barriers(clearance, s, t, normal, first, second, J_a, J_b, activation, max_pairs,
                  margin, lb, ub, prev, share, rate, dt):
    """h = c - margin, dh/dq = n^T (J_P - J_Q), dh/dt = -braking, of the active pairs."""
    cand = self_active(clearance, activation, max_pairs)
    i, j = first[cand], second[cand]
    J_P = (1 - s[cand])[:, None, None] * J_a[i] + s[cand][:, None, None] * J_b[i]
    J_Q = (1 - t[cand])[:, None, None] * J_a[j] + t[cand][:, None, None] * J_b[j]
    J = np.einsum("kd,kdn->kn", normal[cand], J_P - J_Q)
    keep = np.sum(J * J, axis=1) > 1e-24
    J, h = J[keep], clearance[cand][keep] - margin
    h_t = np.array([-braking(J[m], h[m], lb, ub, prev, share, rate, dt) for m in range(len(h))])
    return h, J.reshape(-1, J_a.shape[2]), h_t.reshape(-1)


def self_rows(*args):
    h, J, h_t = self_barriers(*args)
    return -J, args[-2] * h + h_t


# -- dense (taskqp.dense) -----------------------------------------------------------------------
def matmul(A, B):
    return A @ B


def gram(A):
    return A.T @ A


def matvec(A, x):
    return A @ x


def tmatvec(A, x):
    return A.T @ x


def spd_solve(H, r):
    return np.linalg.solve(H, r)
