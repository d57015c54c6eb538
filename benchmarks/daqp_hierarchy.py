"""DAQP's native hierarchical mode against taskqp's cascade, on the default stack's own problems.

    python -m benchmarks.daqp_hierarchy [--every 5] [--rounds 5]
                                        [--out benchmarks/results/daqp_hierarchy.md]

The problems: every ``--every``-th cycle of the default stack on each shipped scenario, with
level 1 = tracking and level 2 = posture under the hard constraints (pseudo-distance rows,
position, velocity and acceleration limits). The default stack's level 1 also holds Damping, a
regulariser whose rows the cascade does not preserve below; a hierarchy of constraints cannot
say that (it keeps every row of a level), so it is left out here, on both sides.

* cascade: taskqp's QP mode as it runs (``QPController``: level 1 by DAQP, warm-started
  closed form when free; level 2 in the null space of the tracking rows, closed form when
  free, else DAQP on the constraints in z).
* hierarchy: one ``daqp.solve(eps I, 0, rows, bu, bl, sense, break_points=...)`` with the
  constraints and the box as the first priority level, the tracking rows (bu = bl = b) as the
  second and the posture rows as the third (https://darnstrom.github.io/daqp/start/advanced/hiqp).

Both answers are judged on each level's own objective |A_k x - b_k|^2 and on the constraints'
violation; the times are each method's per-problem median over ``--rounds`` interleaved rounds.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import daqp
import numpy as np
from numpy.typing import NDArray

from taskqp import Controller, Stack, World
from taskqp.app.config import available, load_scenario, load_stack
from taskqp.controllers import cascade as cascade_kernels
from taskqp.controllers import qp as qpmod
from taskqp.controllers.backends import BIG, make_backend
from taskqp.controllers.stacking import stack_level

EPS = 1e-10  # the cascade's regularisation (Stack.regularization)


@dataclass
class Problem:
    G: NDArray[np.float64]
    h: NDArray[np.float64]
    lb: NDArray[np.float64]
    ub: NDArray[np.float64]
    A: list[NDArray[np.float64]]
    b: list[NDArray[np.float64]]


def two_levels(scenario_name: str) -> tuple[object, Stack]:
    sc = load_scenario(scenario_name)
    st = load_stack("qp", sc)
    tracking, posture = st.levels[0][0], st.levels[1][0]
    return sc, Stack(mode="qp", solver="daqp", levels=[[tracking], [posture]],
                     constraints=st.constraints)


def record(scenario_name: str, every: int) -> list[Problem]:
    """The problems of every ``every``-th cycle of a closed-loop run."""
    import pinocchio as pin

    sc, st = two_levels(scenario_name)
    ctrl = Controller(st, sc.robot, World(sc.obstacles_at(0.0)), sc.dt)
    ctrl.warm_up(sc.q0, sc.reference)
    q = sc.q0.copy()
    out = []
    for k in range(sc.steps):
        for name, m in sc.motions.items():
            p, R, v, w = m(k * sc.dt)
            ctrl.world.set_pose(name, p, R, linear=v, angular=w)
        res = ctrl.step(q, k * sc.dt, sc.reference)
        if k % every == 0:
            G, h, lb, ub = ctrl.mode.constraint_rows(ctrl.state)
            A, b = [], []
            for level in ctrl.mode.levels:
                Ak, bk, _, _ = stack_level(level, ctrl.state, feedforward=False)
                A.append(np.array(Ak))
                b.append(np.array(bk))
            out.append(Problem(np.array(G), np.array(h), np.array(lb), np.array(ub), A, b))
        q = pin.integrate(sc.robot.model, q, res.qdot * sc.dt)
    return out


def cascade(ctrl: qpmod.QPController, p: Problem) -> tuple[NDArray[np.float64], bool]:
    """The command and whether level 1 was solved (else the controller would soften it)."""
    H, g, _ = cascade_kernels.normal_equations(p.A[0], p.b[0], ctrl.eps)
    x, ok = ctrl._solve_first(H, g, p.G, p.h, p.lb, p.ub)
    x2, _ = ctrl._solve_below(p.A[0], p.A[1], p.b[1], x, p.G, p.h, p.lb, p.ub)
    return (x if x2 is None else x2), ok


def hierarchy(p: Problem, rho_soft: float) -> tuple[NDArray[np.float64], int]:
    n = p.lb.shape[0]
    rows = np.vstack([p.G, np.eye(n), *p.A])
    bu = np.concatenate([p.h, p.ub, *p.b])
    bl = np.concatenate([np.full(len(p.h), -BIG), p.lb, *p.b])
    sense = np.zeros(len(bu), dtype=np.intc)
    ends = np.cumsum([0, len(p.h) + n] + [len(b) for b in p.b])
    # H: the cascade's eps I (with H=None, DAQP 0.11 returns exit flag -8 and no solution, the
    # documented example included); rho_soft: with the default 1e-6 a higher level is kept
    # only to about 1e-6 (x1 + x2 = 1 above x = (3, 3) gives 0.4999995 each)
    x, _, flag, _ = daqp.solve(EPS * np.eye(n), np.zeros(n), rows, bu, bl, sense,
                               break_points=ends.astype(np.intc), rho_soft=rho_soft,
                               primal_tol=1e-9)
    return np.asarray(x, dtype=float), int(flag)


def level_one(p: Problem) -> float | None:
    """The least level-1 objective under the constraints, by an independent solver
    (proxsuite through qpsolvers), or None where it finds none (an infeasible level 1, which
    the cascade softens: not a problem both methods pose alike)."""
    import qpsolvers

    H = p.A[0].T @ p.A[0] + EPS * np.eye(p.lb.shape[0])
    G = p.G if p.G.shape[0] else None
    x = qpsolvers.solve_qp(H, -p.A[0].T @ p.b[0], G, p.h if G is not None else None,
                           lb=p.lb, ub=p.ub, solver="proxqp", eps_abs=1e-10)
    if x is None or judge(p, x)[1] > 1e-7:
        return None
    return judge(p, x)[0][0]


def judge(p: Problem, x: NDArray[np.float64]) -> tuple[list[float], float]:
    objectives = [float(np.sum((A @ x - b) ** 2)) for A, b in zip(p.A, p.b, strict=True)]
    violation = max(float(np.max(p.G @ x - p.h, initial=0.0)),
                    float(np.max(x - p.ub, initial=0.0)), float(np.max(p.lb - x, initial=0.0)))
    return objectives, violation


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--every", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--rho-soft", type=float, default=1e-9,
                    help="DAQP's rho_soft (1e-6 its default; 1e-12 gave exit flag 3 and a "
                    "worse level 1 than 1e-9 on the paper scene)")
    ap.add_argument("--out", default="benchmarks/results/daqp_hierarchy.md")
    args = ap.parse_args(argv)
    lines = [
        "# DAQP's hierarchical mode against the cascade",
        "",
        f"`python -m benchmarks.daqp_hierarchy --every {args.every} --rounds {args.rounds} "
        f"--rho-soft {args.rho_soft:g}` (module docstring: the problems and both methods). "
        "Level-1 excess: each method's level-1 objective above the least one an independent "
        "solver finds under the constraints (proxsuite; problems where it finds none, an "
        "infeasible level 1, are left out; so are the problems where the cascade's level 1 "
        "failed, counted in their own column); level-2 gap: |cascade - hierarchy| on level 2.",
        "",
        "| scenario | problems | with rows | cascade [µs] | hierarchy [µs] | ratio | "
        "level-1 excess: cascade, hierarchy (max) | level-2 gap (max) | "
        "violation: cascade, hierarchy (max) | cascade level 1 failed | hierarchy exit flags |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in available("scenarios"):
        print(f"{name}: recording ...", file=sys.stderr)
        judged = [(p, level_one(p)) for p in record(name, args.every)]
        probs = [p for p, f in judged if f is not None]
        best = [f for _, f in judged if f is not None]
        sc, st = two_levels(name)
        ctrl = qpmod.QPController(st.levels, st.constraints, make_backend("daqp", st.tolerance),
                                  st.regularization)
        ctrl._setup(probs[0].lb.shape[0])
        t_c = np.zeros((args.rounds, len(probs)))
        t_h = np.zeros((args.rounds, len(probs)))
        xs_c, xs_h, flags, failed = [], [], [], []
        for r in range(args.rounds):
            ctrl._free = False
            for i, p in enumerate(probs):
                t0 = time.perf_counter()
                xc, ok = cascade(ctrl, p)
                t1 = time.perf_counter()
                xh, flag = hierarchy(p, args.rho_soft)
                t2 = time.perf_counter()
                t_c[r, i], t_h[r, i] = t1 - t0, t2 - t1
                if r == 0:
                    xs_c.append(xc)
                    failed.append(not ok)
                    xs_h.append(xh)
                    flags.append(flag)  # 1 optimal, 2 soft optimal (a lower level not met exactly)
        excess = np.zeros((len(probs), 2))
        gap2 = np.zeros(len(probs))
        viol = np.zeros((len(probs), 2))
        for i, p in enumerate(probs):
            oc, vc = judge(p, xs_c[i])
            oh, vh = judge(p, xs_h[i])
            excess[i] = (np.nan if failed[i] else oc[0] - best[i]), oh[0] - best[i]
            gap2[i] = abs(oc[1] - oh[1])
            viol[i] = vc, vh
        mc, mh = 1e6 * np.median(t_c), 1e6 * np.median(t_h)
        with_rows = sum(1 for p in probs if p.G.shape[0])
        fl = ", ".join(f"{f}: {flags.count(f)}" for f in sorted(set(flags)))
        lines.append(
            f"| {name} | {len(probs)} | {with_rows} | {mc:.1f} | {mh:.1f} | {mh / mc:.2f} | "
            f"{np.nanmax(excess[:, 0]):.1e}, {excess[:, 1].max():.1e} | {gap2.max():.1e} | "
            f"{np.nanmax(np.where(failed, np.nan, viol[:, 0])):.1e}, {viol[:, 1].max():.1e} | "
            f"{sum(failed)} | {fl} |")
    text = "\n".join(lines) + "\n"
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
