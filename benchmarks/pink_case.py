"""Case 3: Pink side by side with taskqp's default QP (needs the ``bench`` extra: pin-pink).

What is the same: the robot (taskqp's iiwa14 URDF, loaded by Pinocchio for both), the link
capsules (the same four segments and radii, as coal capsules for Pink), the three spheres, the
reference (the paper's circle), dt, and the QP solver: taskqp's default calls DAQP directly,
Pink runs once with DAQP and once with proxsuite through qpsolvers (its only way to a solver),
and taskqp is compared with the faster of the two.
What is not: Pink weighs one frame-position task (it has no strict priorities and no
feed-forward velocity), its barrier is Pink's SelfCollisionBarrier on coal capsule-sphere
distances (d_min = 0) instead of the pseudo-distance, and its limits are Pink's defaults
(configuration and velocity). Pink's start is the paper's q0 clipped into the joint limits
(the paper's q0 lies 4.9e-6 rad beyond joint 6's, and Pink refuses to start there). Timed per
cycle: Pink's ``Configuration.update`` (kinematics, Jacobians, collision distances) plus
``solve_ik``; taskqp's ``Controller.step``.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import pinocchio as pin

import taskqp

from .timing import run_plain, stats_us


def available() -> bool:
    try:
        import pink  # noqa: F401
    except ImportError:
        return False
    return True


def _collision_model(sc: taskqp.Scenario) -> tuple[pin.GeometryModel, int]:
    """taskqp's link capsules and the scenario's spheres as coal objects, every
    capsule-sphere pair a collision pair."""
    import coal

    robot = sc.robot
    geom = pin.GeometryModel()
    links = []
    for c in robot.capsules:
        u = c.b - c.a
        length = float(np.linalg.norm(u))
        z = u / length
        x = np.cross([0.0, 1.0, 0.0], z) if abs(z[1]) < 0.9 else np.cross([1.0, 0.0, 0.0], z)
        x /= np.linalg.norm(x)
        rot = np.column_stack([x, np.cross(z, x), z])
        place = pin.SE3(rot, 0.5 * (c.a + c.b))
        links.append(geom.addGeometryObject(pin.GeometryObject(
            c.name, c.joint, place, coal.Capsule(c.radius, length))))
    obs = [geom.addGeometryObject(pin.GeometryObject(
        o.name, 0, pin.SE3(np.eye(3), o.center), coal.Sphere(float(o.semi_axes[0]))))
        for o in sc.obstacles]
    for li in links:
        for oi in obs:
            geom.addCollisionPair(pin.CollisionPair(li, oi))
    return geom, len(links) * len(obs)


def run_pink(sc: taskqp.Scenario, with_barrier: bool = True, solver: str = "daqp"
             ) -> dict[str, Any]:
    """One whole run of Pink on the scenario: cycle times, and what the run did."""
    import pink
    from pink.barriers import SelfCollisionBarrier
    from pink.exceptions import NoSolutionFound
    from pink.tasks import FrameTask

    robot = sc.robot
    model = robot.model
    data = model.createData()
    geom, n_pairs = _collision_model(sc)
    q = np.clip(sc.q0, model.lowerPositionLimit, model.upperPositionLimit)
    conf = pink.Configuration(model, data, q, collision_model=geom if with_barrier else None)
    task = FrameTask(robot.ee_frame, position_cost=1.0, orientation_cost=0.0)
    barriers = [SelfCollisionBarrier(n_collision_pairs=n_pairs, gain=20.0,
                                     safe_displacement_gain=1.0, d_min=0.0)] \
        if with_barrier else []
    T, dt = sc.steps, sc.dt
    times = np.empty(T)
    err = np.empty(T)
    dmin = np.full(T, np.inf)
    clock = time.perf_counter
    failed = 0
    for k in range(T):
        x_d, _ = sc.reference(k * dt)
        t0 = clock()
        conf.update(q)
        target = conf.get_transform_frame_to_world(robot.ee_frame).copy()
        target.translation = x_d
        task.set_target(target)
        try:
            v = pink.solve_ik(conf, [task], dt, solver=solver, barriers=barriers,
                              safety_break=False)
        except NoSolutionFound:  # Pink raises; a controller must not: stand still
            v = np.zeros(model.nv)
            failed += 1
        times[k] = clock() - t0
        err[k] = float(np.linalg.norm(x_d - conf.get_transform_frame_to_world(
            robot.ee_frame).translation))
        if with_barrier:
            dmin[k] = min(r.min_distance for r in conf.collision_data.distanceResults)
        q = pin.integrate(model, q, v * dt)
    return {"cycle_us": stats_us(times), "max_error_m": float(err.max()),
            "min_distance_m": float(dmin.min()) if with_barrier else None,
            "pairs": n_pairs if with_barrier else 0, "failed_cycles": failed}


def case_pink(sc: taskqp.Scenario, reps: int) -> dict[str, Any]:
    """Pink with the barrier, Pink without, and taskqp's default QP, interleaved."""
    import logging

    import pink

    logging.disable(logging.WARNING)  # Pink logs every cycle a joint sits on its limit
    try:
        return _case_pink(sc, reps, pink.__version__)
    finally:
        logging.disable(logging.NOTSET)


def _case_pink(sc: taskqp.Scenario, reps: int, version: str) -> dict[str, Any]:
    solvers = ("daqp", "proxqp")
    pk: dict[str, list[dict[str, Any]]] = {s: [] for s in solvers}
    pk0: list[dict[str, Any]] = []
    tq: list[np.ndarray] = []
    run_pink(sc)  # warm-up
    for _ in range(reps):
        for s in solvers:
            pk[s].append(run_pink(sc, True, s))
        pk0.append(run_pink(sc, False))
        tq.append(run_plain(sc, taskqp.load_stack("qp", sc)))

    def merged(rs: list[dict[str, Any]]) -> float:
        return float(np.median([r["cycle_us"]["median"] for r in rs]))

    def barrier_row(rs: list[dict[str, Any]]) -> dict[str, Any]:
        return {"cycle_us_median": merged(rs),
                "p99_us": float(np.median([r["cycle_us"]["p99"] for r in rs])),
                "max_error_m": rs[-1]["max_error_m"], "min_distance_m": rs[-1]["min_distance_m"],
                "pairs": rs[-1]["pairs"], "failed_cycles": rs[-1]["failed_cycles"]}

    t = np.concatenate(tq)
    rows = {s: barrier_row(pk[s]) for s in solvers}
    best = min(solvers, key=lambda s: rows[s]["cycle_us_median"])
    out = {
        "pink_version": version,
        "pink_barrier": rows[best] | {"solver": best},
        "pink_barrier_by_solver": rows,
        "pink_no_barrier": {"cycle_us_median": merged(pk0), "solver": "daqp"},
        "taskqp_qp": {"cycle_us_median": float(np.median(t)) * 1e6,
                      "p99_us": float(np.percentile(t, 99)) * 1e6},
    }
    out["ratio_taskqp_to_pink"] = out["taskqp_qp"]["cycle_us_median"] / \
        out["pink_barrier"]["cycle_us_median"]
    return out
