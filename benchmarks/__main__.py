"""Run every benchmark case in one process and write JSON and a markdown table.

    python -m benchmarks            # full: several repetitions, the whole paper run each
    python -m benchmarks --quick    # a short smoke run (CI), numbers meaningless

Each case is measured in this process, side by side with its comparison, on this machine.
Medians and p99 are over all cycles of all repetitions; ratios are of medians.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from pathlib import Path

import daqp
import numpy as np
import pinocchio as pin
import proxsuite

import taskqp
from taskqp.app.recording import Recorder

from . import pink_case
from .timing import run_instrumented, run_plain, stats_us

STACKS = [("traditional_eq14", None), ("paper_eq25", None), ("paper_eq25_ee", None),
          ("qp", "daqp"), ("qp", "proxqp"), ("qp", "qpsolvers:daqp"), ("qp", "osqp")]


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def case_stacks(sc: taskqp.Scenario, reps: int) -> list[dict]:
    """Every stack, repetitions interleaved (stack A, B, ..., then A, B, ... again), so that
    the machine's drift spreads over all stacks alike. The cycle is the plain loop's (what a
    user's loop gets); the stages come from an instrumented run of the same stack, whose clocks
    add their own few microseconds (its total is the ``instrumented_us`` column)."""
    keys = ("kinematics", "distances", "assembly", "solve")
    parts = {(n, s): {k: [] for k in (*keys, "plain")} for n, s in STACKS}
    for n, s in STACKS:  # warm-up, discarded
        run_instrumented(sc, taskqp.load_stack(n, sc, solver=s))
        run_plain(sc, taskqp.load_stack(n, sc, solver=s))
    for _ in range(reps):
        for n, s in STACKS:
            b = run_instrumented(sc, taskqp.load_stack(n, sc, solver=s))
            for k in keys:
                parts[(n, s)][k].append(getattr(b, k))
            parts[(n, s)]["plain"].append(run_plain(sc, taskqp.load_stack(n, sc, solver=s)))
    rows = []
    for (name, solver), p in parts.items():
        cat = {k: np.concatenate(v) for k, v in p.items()}
        total = sum(cat[k] for k in keys)
        label = name if solver is None else f"{name} ({solver})"
        rows.append({"stack": label, "cycle_us": stats_us(cat["plain"]),
                     "instrumented_us": stats_us(total),
                     **{f"{k}_us": stats_us(cat[k]) for k in keys}})
        log(f"  {label}: median {rows[-1]['cycle_us']['median']:.1f} us")
    return rows


def case_floor(sc: taskqp.Scenario, reps: int) -> dict:
    """Pinocchio FK + the Jacobians of the same points (one getJointJacobian per capsule joint
    and the end-effector frame) + one solve of the default stack's level-1 problem, replayed
    on that stack's own states: the issue's floor with a persistent, warm-started proxsuite
    dense QP, and the same with one DAQP call (the default stack's solver)."""
    robot = sc.robot
    from taskqp.controllers import qp as qp_module

    captured: list[tuple] = []
    orig = qp_module.QPController._solve_first

    def capture(self, H, g, G, h, lb, ub):  # type: ignore[no-untyped-def]
        captured.append((H.copy(), g.copy(), G.copy(), h.copy(), lb.copy(), ub.copy()))
        return orig(self, H, g, G, h, lb, ub)

    qp_module.QPController._solve_first = capture
    qp_module.QPController.compiled_cascade = False  # level 1's problems, in Python
    try:
        b = run_instrumented(sc, taskqp.load_stack("qp", sc), keep_states=True)
    finally:
        qp_module.QPController._solve_first = orig
        qp_module.QPController.compiled_cascade = True
    joints = sorted({c.joint for c in robot.capsules} - {0})
    fid = robot.model.getFrameId(robot.ee_frame)
    model, data = robot.model, robot.data
    LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    n_in = max(len(c[3]) for c in captured)
    padded = [(H, g, *_pad(C, u, n_in, robot.nv), lb, ub) for H, g, C, u, lb, ub in captured]
    lo = np.full(n_in, -1e20)
    clock = time.perf_counter

    def kinematics(q: np.ndarray) -> None:
        pin.computeJointJacobians(model, data, q)
        for j in joints:
            pin.getJointJacobian(model, data, j, LWA)
        pin.updateFramePlacement(model, data, fid)
        pin.getFrameJacobian(model, data, fid, LWA)

    prox_t, daqp_t = [], []
    sense = np.zeros(robot.nv + n_in, dtype=np.int32)
    for _ in range(reps):  # the two floors interleaved, repetition by repetition
        qp = proxsuite.proxqp.dense.QP(robot.nv, 0, n_in, True)
        qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        qp.settings.eps_abs = 1e-9
        H, g, Cp, up, lbk, ubk = padded[0]
        qp.init(H=H, g=g, A=None, b=None, C=Cp, l=lo, u=up, l_box=lbk, u_box=ubk)
        t = np.zeros(len(padded))
        for k, ((q, _), (H, g, Cp, up, lbk, ubk)) in enumerate(zip(b.states, padded, strict=False)):
            t0 = clock()
            kinematics(q)
            qp.update(H=H, g=g, C=Cp, l=lo, u=up, l_box=lbk, u_box=ubk)
            qp.solve()
            t[k] = clock() - t0
        prox_t.append(t)
        t = np.zeros(len(padded))
        for k, ((q, _), (H, g, Cp, up, lbk, ubk)) in enumerate(zip(b.states, padded, strict=False)):
            t0 = clock()
            kinematics(q)
            daqp.solve(H, g, Cp, np.concatenate([ubk, up]), np.concatenate([lbk, lo]), sense)
            t[k] = clock() - t0
        daqp_t.append(t)
    return {"cycle_us": stats_us(np.concatenate(prox_t)),
            "daqp_cycle_us": stats_us(np.concatenate(daqp_t)), "inequality_rows": n_in,
            "jacobians": len(joints) + 1}


def _pad(C: np.ndarray, u: np.ndarray, n: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """Inequalities padded to n rows with 0 x <= 1 (always satisfied)."""
    k = len(u)
    Cp = np.zeros((n, nv))
    up = np.ones(n)
    if k:
        Cp[:k], up[:k] = C, u
    return Cp, up


def scattered(sc: taskqp.Scenario, n: int, seed: int = 0) -> list:
    """Obstacle 3 (on the path) plus n - 1 spheres scattered in a 3 m x 3 m x 1.5 m workspace,
    kept at least 0.3 m from the arm's start and from the circle."""
    rng = np.random.default_rng(seed)
    a, b = sc.robot.segments(sc.q0)
    path = sc.reference.sample(np.linspace(0, sc.duration, 200))
    keep = [sc.obstacles[2]]
    while len(keep) < n:
        c = rng.uniform([-1.5, -1.5, 0.0], [1.5, 1.5, 1.5])
        lam = np.clip(np.einsum("lk,lk->l", c - a, b - a) / np.einsum("lk,lk->l", b - a, b - a),
                      0, 1)
        d_arm = np.linalg.norm(a + lam[:, None] * (b - a) - c, axis=1).min()
        if d_arm > 0.3 and np.linalg.norm(path - c, axis=1).min() > 0.3:
            keep.append(taskqp.sphere(f"s{len(keep)}", c, 0.03))
    return keep


def case_scaling(sc: taskqp.Scenario, reps: int, counts: list[int]) -> list[dict]:
    """The default stack among 1 ... 1000 obstacles, beside the paper's 3, interleaved; the
    largest count also with the broad phase off (every pair searched)."""
    import dataclasses

    scenes = {(3, None): sc} | {(n, None): dataclasses.replace(
        sc, obstacles=scattered(sc, n), name=f"{n} obstacles") for n in counts}
    scenes[(counts[-1], math.inf)] = scenes[(counts[-1], None)]
    times: dict[tuple, list[np.ndarray]] = {k: [] for k in scenes}
    dist: dict[tuple, list[np.ndarray]] = {k: [] for k in scenes}
    for _ in range(reps):
        for key, s in scenes.items():
            b = run_instrumented(s, taskqp.load_stack("qp", s), reach=key[1])
            times[key].append(b.total)
            dist[key].append(b.distances)
    rows = []
    base = float(np.median(np.concatenate(times[(3, None)])))
    for key in [*[(n, None) for n in counts], (counts[-1], math.inf), (3, None)]:
        n, t = key[0], np.concatenate(times[key])
        rows.append({"obstacles": n, "cycle_us": stats_us(t),
                     "distances_us": stats_us(np.concatenate(dist[key])),
                     "ratio_to_paper_scene": float(np.median(t)) / base} |
                    ({"paper_scene": True} if key == (3, None) else {}) |
                    ({"broad_phase": False} if key[1] is not None else {}))
        if n != 3:
            off = " (broad phase off)" if key[1] is not None else ""
            log(f"  {n} obstacles{off}: median {rows[-1]['cycle_us']['median']:.1f} us")
    return rows


def case_broad_phase(sc: taskqp.Scenario, reps: int, n: int) -> dict:
    """The default stack among obstacle 3 and n - 1 box-like hyperquadrics (exponents 3,
    semi-axes 3 cm, rotated: their pairs take the 1-D search) where the scattered spheres of
    case 4 are, with the broad phase and without (every pair searched), beside the paper's 3,
    interleaved."""
    import dataclasses

    rng = np.random.default_rng(1)
    boxes = [o if i == 0 else taskqp.Hyperquadric(
        o.name, o.center, np.full(3, 0.03), np.full(3, 3.0),
        pin.rpy.rpyToMatrix(*rng.uniform(-3.0, 3.0, 3)))
        for i, o in enumerate(scattered(sc, n))]
    scene = dataclasses.replace(sc, obstacles=boxes, name=f"{n} hyperquadrics")
    runs = {"paper": (sc, None), "on": (scene, None), "off": (scene, math.inf)}
    times: dict[str, list[np.ndarray]] = {k: [] for k in runs}
    dist: dict[str, list[np.ndarray]] = {k: [] for k in runs}
    for _ in range(reps):
        for key, (s, reach) in runs.items():
            b = run_instrumented(s, taskqp.load_stack("qp", s), reach=reach)
            times[key].append(b.total)
            dist[key].append(b.distances)
    base = float(np.median(np.concatenate(times["paper"])))
    out: dict = {"obstacles": n}
    for key in runs:
        t = np.concatenate(times[key])
        out[key] = {"cycle_us": stats_us(t), "distances_us": stats_us(np.concatenate(dist[key])),
                    "ratio_to_paper_scene": float(np.median(t)) / base}
    log(f"  {n} hyperquadrics: x{out['on']['ratio_to_paper_scene']:.2f} the paper scene, "
        f"x{out['off']['ratio_to_paper_scene']:.2f} with the broad phase off")
    return out


def case_panda(sc: taskqp.Scenario, reps: int, quick: bool) -> dict:
    """The default stack on the Panda among hyperquadrics (scenarios/panda_shelf.py: a box-like
    hyperquadric of exponents 3, whose pairs take the 1-D search, and an ellipsoid) beside
    the paper scene, interleaved."""
    panda = taskqp.load_scenario("panda_shelf", duration=0.3 if quick else None)
    times: dict[str, list[np.ndarray]] = {"paper": [], "panda": []}
    dist: dict[str, list[np.ndarray]] = {"paper": [], "panda": []}
    for _ in range(reps):
        for name, s in (("paper", sc), ("panda", panda)):
            b = run_instrumented(s, taskqp.load_stack("qp", s))
            times[name].append(b.total)
            dist[name].append(b.distances)
    out = {n: {"cycle_us": stats_us(np.concatenate(times[n])),
               "distances_us": stats_us(np.concatenate(dist[n]))} for n in times}
    out["ratio"] = out["panda"]["cycle_us"]["median"] / out["paper"]["cycle_us"]["median"]
    log(f"  panda_shelf: x{out['ratio']:.2f} the paper scene")
    return out


def case_solvers(sc: taskqp.Scenario, reps: int) -> dict:
    """The default stack's own QPs, captured from one paper run and replayed through each
    solver: level 1 (warm-started proxsuite, persistent per row count, vs DAQP) and the lower
    levels that needed a solver (cold proxsuite vs DAQP). Time per solve, and how the two
    answers compare: objective difference (DAQP - proxsuite) and worst constraint violation."""
    from taskqp.controllers import backends
    from taskqp.controllers import qp as qp_module

    level1: list[tuple] = []
    lower: list[tuple] = []
    orig_first = qp_module.QPController._solve_first
    orig_solve = qp_module.QPController._solve

    def first(self, H, g, G, h, lb, ub):  # type: ignore[no-untyped-def]
        level1.append((H.copy(), g.copy(), G.copy(), h.copy(), lb.copy(), ub.copy()))
        return orig_first(self, H, g, G, h, lb, ub)

    def solve(self, H, g, Aeq, beq, G, h, lb, ub, warm=True, **kw):  # type: ignore[no-untyped-def]
        if not warm:
            lower.append((H.copy(), g.copy(), G.copy(), h.copy(), lb.copy(), ub.copy()))
        return orig_solve(self, H, g, Aeq, beq, G, h, lb, ub, warm, **kw)

    qp_module.QPController._solve_first = first
    qp_module.QPController._solve = solve
    qp_module.QPController.compiled_cascade = False  # each level's problem, in Python
    try:
        # no warm-up: its rehearsal's made-up problems (an infeasible level 1 among them)
        # are not the run's
        taskqp.simulate(sc, taskqp.load_stack("qp", sc), compute_metrics=False, warm_up=False)
    finally:
        qp_module.QPController._solve_first = orig_first
        qp_module.QPController._solve = orig_solve
        qp_module.QPController.compiled_cascade = True
    clock = time.perf_counter
    out: dict = {}
    for name, problems, warm in (("level1", level1, True), ("lower", lower, False)):
        t_prox, t_daqp = [], []
        for _ in range(reps):
            prox, dq = backends.ProxqpBackend(1e-9), backends.DaqpBackend(1e-9)
            xs = []
            for H, g, G, h, lb, ub in problems:
                ne = np.zeros((0, H.shape[0]))
                t0 = clock()
                xp, _ = prox.solve(H, g, ne, np.zeros(0), G, h, lb, ub, warm=warm)
                t1 = clock()
                xd, _ = dq.solve(H, g, ne, np.zeros(0), G, h, lb, ub)
                t2 = clock()
                t_prox.append(t1 - t0)
                t_daqp.append(t2 - t1)
                xs.append((xp, xd))

        def f(x, H, g):  # type: ignore[no-untyped-def]
            return 0.5 * x @ H @ x + g @ x

        def viol(x, G, h, lb, ub):  # type: ignore[no-untyped-def]
            v = max(0.0, float(np.max(lb - x)), float(np.max(x - ub)))
            return max(v, float(np.max(G @ x - h))) if len(h) else v

        if not problems:
            out[name] = {"problems": 0}
            continue
        df = [f(xd, H, g) - f(xp, H, g) for (xp, xd), (H, g, *_) in zip(xs, problems, strict=False)]
        out[name] = {
            "problems": len(problems),
            "proxsuite_us": stats_us(np.array(t_prox)), "daqp_us": stats_us(np.array(t_daqp)),
            "objective_daqp_minus_proxsuite": {"min": float(min(df)), "max": float(max(df))},
            "daqp_better_by_more_than_1e-9": int(sum(d < -1e-9 for d in df)),
            "proxsuite_better_by_more_than_1e-9": int(sum(d > 1e-9 for d in df)),
            "max_violation_proxsuite": max(viol(xp, *pr[2:])
                                           for (xp, _), pr in zip(xs, problems, strict=True)),
            "max_violation_daqp": max(viol(xd, *pr[2:])
                                      for (_, xd), pr in zip(xs, problems, strict=True)),
        }
        log(f"  {name}: {len(problems)} problems, proxsuite "
            f"{out[name]['proxsuite_us']['median']:.1f} us, "
            f"DAQP {out[name]['daqp_us']['median']:.1f} us")
    return out


def case_recording(sc: taskqp.Scenario, reps: int, tmp: Path) -> dict:
    """Whole simulate() loop without and with the Rerun file recording, alternated."""
    st = taskqp.load_stack("qp", sc)
    off, on = [], []
    for r in range(reps):
        t0 = time.perf_counter()
        taskqp.simulate(sc, st, compute_metrics=False)
        off.append(time.perf_counter() - t0)
        rec = Recorder(tmp / f"bench_{r}.rrd", sc.name, st.name)
        t0 = time.perf_counter()
        taskqp.simulate(sc, st, on_chunk=rec.chunk, compute_metrics=False)
        rec.close()
        on.append(time.perf_counter() - t0)
    m_off, m_on = float(np.median(off)), float(np.median(on))
    return {"without_s": m_off, "with_s": m_on, "overhead": m_on / m_off - 1.0,
            "per_cycle_us": (m_on - m_off) / sc.steps * 1e6}


def markdown(res: dict) -> str:
    out = [f"Machine: {res['machine']}; taskqp {res['taskqp']}; "
           f"{res['repetitions']} repetition(s) of {res['steps']} cycles per case.", ""]
    fl = res["floor"]["cycle_us"]["median"]
    fd = res["floor"]["daqp_cycle_us"]["median"]
    out += ["| stack | cycle median [us] | p99 [us] | p99/median | p99.9/median | max [us] "
            "| instrumented | kinematics | distances | assembly | solve | x floor "
            "| x DAQP floor |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["stacks"]:
        c = r["cycle_us"]
        out.append(f"| {r['stack']} | {c['median']:.1f} | {c['p99']:.1f} | "
                   f"{c['p99'] / c['median']:.2f} | {c['p99_9'] / c['median']:.2f} | "
                   f"{c['max']:.0f} | {r['instrumented_us']['median']:.1f} | "
                   f"{r['kinematics_us']['median']:.1f} | "
                   f"{r['distances_us']['median']:.1f} | {r['assembly_us']['median']:.1f} | "
                   f"{r['solve_us']['median']:.1f} | {c['median'] / fl:.1f} | "
                   f"{c['median'] / fd:.1f} |")
    f = res["floor"]
    out += ["", f"Floor (Pinocchio FK + {f['jacobians']} Jacobians + one warm-started proxsuite "
            f"dense solve, {f['inequality_rows']} inequality rows): median "
            f"{f['cycle_us']['median']:.1f} us, p99 {f['cycle_us']['p99']:.1f} us. "
            f"The same with one DAQP call instead: median {f['daqp_cycle_us']['median']:.1f} us, "
            f"p99 {f['daqp_cycle_us']['p99']:.1f} us.", ""]
    out += ["| problems | count | proxsuite median / p99 [us] | DAQP median / p99 [us] | "
            "objective DAQP - proxsuite (min, max) | DAQP better / proxsuite better (> 1e-9) | "
            "max violation proxsuite / DAQP |", "|---|---|---|---|---|---|---|"]
    for name, r in res["solvers"].items():
        if not r["problems"]:
            out.append(f"| {name} | 0 | | | | | |")
            continue
        o = r["objective_daqp_minus_proxsuite"]
        out.append(f"| {name} | {r['problems']} | {r['proxsuite_us']['median']:.1f} / "
                   f"{r['proxsuite_us']['p99']:.1f} | {r['daqp_us']['median']:.1f} / "
                   f"{r['daqp_us']['p99']:.1f} | {o['min']:.1e}, {o['max']:.1e} | "
                   f"{r['daqp_better_by_more_than_1e-9']} / "
                   f"{r['proxsuite_better_by_more_than_1e-9']} | "
                   f"{r['max_violation_proxsuite']:.1e} / {r['max_violation_daqp']:.1e} |")
    out += ["", "| obstacles | cycle median [us] | p99 [us] | distances median [us] | "
            "x paper scene (3, same run) |", "|---|---|---|---|---|"]
    for r in sorted(res["scaling"], key=lambda r: (r["obstacles"], "broad_phase" in r)):
        off = ", broad phase off" if "broad_phase" in r else ""
        out.append(f"| {r['obstacles']}{off} | {r['cycle_us']['median']:.1f} | "
                   f"{r['cycle_us']['p99']:.1f} | {r['distances_us']['median']:.1f} | "
                   f"{r['ratio_to_paper_scene']:.2f} |")
    if "broad_phase" in res:
        bp = res["broad_phase"]
        out += ["", f"| {bp['obstacles']} box-like hyperquadrics (default QP) | cycle median [us] "
                "| p99 [us] | distances median [us] | x paper scene (3, same run) |",
                "|---|---|---|---|---|"]
        for key, label in (("on", "broad phase on (default)"), ("off", "broad phase off"),
                           ("paper", "paper scene")):
            r = bp[key]
            out.append(f"| {label} | {r['cycle_us']['median']:.1f} | {r['cycle_us']['p99']:.1f} "
                       f"| {r['distances_us']['median']:.1f} | "
                       f"{r['ratio_to_paper_scene']:.2f} |")
    if "panda" in res:
        pa = res["panda"]
        out += ["", "| scene (default QP) | cycle median [us] | p99 [us] | distances median [us] |",
                "|---|---|---|---|"]
        for n, label in (("paper", "paper_iiwa14"), ("panda", "panda_shelf")):
            c, d = pa[n]["cycle_us"], pa[n]["distances_us"]
            out.append(f"| {label} | {c['median']:.1f} | {c['p99']:.1f} | {d['median']:.1f} |")
        out.append(f"\nThe Panda among hyperquadrics at x{pa['ratio']:.2f} the paper scene's "
                   "median, same run.")
    if "pink" in res:
        pk = res["pink"]
        out += ["", f"Pink {pk['pink_version']} side by side (same robot, capsules, spheres, "
                "reference, dt; benchmarks/pink_case.py says what differs):", "",
                "| controller | cycle median [us] | p99 [us] | notes |", "|---|---|---|---|"]
        for solver, b in pk["pink_barrier_by_solver"].items():
            out.append(
                f"| Pink ({solver} via qpsolvers), SelfCollisionBarrier on {b['pairs']} "
                f"capsule-sphere pairs | {b['cycle_us_median']:.1f} | {b['p99_us']:.1f} | "
                f"{b['failed_cycles']} cycles raised NoSolutionFound (counted, then v = 0); "
                f"max error {1e3 * b['max_error_m']:.1f} mm; min distance "
                f"{1e3 * b['min_distance_m']:.1f} mm |")
        out += [f"| Pink (daqp), no barrier | {pk['pink_no_barrier']['cycle_us_median']:.1f} "
                "| | |",
                f"| taskqp default QP (daqp) | {pk['taskqp_qp']['cycle_us_median']:.1f} | "
                f"{pk['taskqp_qp']['p99_us']:.1f} | x the faster Pink with barrier "
                f"({pk['pink_barrier']['solver']}): {pk['ratio_taskqp_to_pink']:.2f} |"]
    rc = res["recording"]
    out += ["", f"Recording: {rc['without_s']:.3f} s without, {rc['with_s']:.3f} s with "
            f"(+{100 * rc['overhead']:.1f} %, {rc['per_cycle_us']:.1f} us a cycle)."]
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="short smoke run (numbers meaningless)")
    p.add_argument("--reps", type=int, default=None, help="repetitions per case (default 5)")
    p.add_argument("--out", default="benchmarks/results", help="folder for bench.json/bench.md")
    args = p.parse_args(argv)
    reps = args.reps or (1 if args.quick else 5)
    sc = taskqp.load_scenario("paper_iiwa14", duration=0.3 if args.quick else None)
    counts = [1, 10, 100] if args.quick else [1, 10, 100, 1000]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    res = {
        "machine": f"{platform.machine()}, {platform.python_implementation()} "
                   f"{platform.python_version()}, numpy {np.__version__}, pin {pin.__version__}, "
                   f"proxsuite {proxsuite.__version__}",
        "taskqp": taskqp.__version__, "quick": args.quick, "repetitions": reps,
        "steps": sc.steps,
    }
    log("case 1: stacks on the paper scenario")
    res["stacks"] = case_stacks(sc, reps)
    log("case 2: the Pinocchio + proxsuite floor")
    res["floor"] = case_floor(sc, reps)
    log("case 2b: proxsuite and DAQP on the default stack's own problems")
    res["solvers"] = case_solvers(sc, reps)
    if pink_case.available():
        log("case 3: Pink side by side")
        res["pink"] = pink_case.case_pink(sc, reps)
    else:
        log("case 3: skipped (pip install -e '.[bench]' installs pin-pink)")
    log("case 4: scaling with the number of obstacles")
    res["scaling"] = case_scaling(sc, reps, counts)
    log("case 4b: the broad phase among box-like hyperquadrics")
    res["broad_phase"] = case_broad_phase(sc, reps, 30 if args.quick else 300)
    log("case 6: the Panda among hyperquadrics beside the paper scene")
    res["panda"] = case_panda(sc, reps, args.quick)
    log("case 5: recording overhead")
    res["recording"] = case_recording(sc, reps, out)
    for f in out.glob("bench_*.rrd"):
        f.unlink()
    (out / "bench.json").write_text(json.dumps(res, indent=2) + "\n")
    md = markdown(res)
    (out / "bench.md").write_text(md)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
