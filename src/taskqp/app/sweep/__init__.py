"""``taskqp sweep``: a stack over many seeded random scenes, on a process pool.

``run_scene(spec) -> row`` is pure and picklable (scene from the spec, one simulation, one
flat dictionary), so a distributed engine can replace :func:`taskqp.pool.run_all`. A scene
that cannot be started is an ``"invalid"`` row, reported apart; an exception inside the run
is a ``"crash"`` row, never a lost sweep.
"""

from __future__ import annotations

import math
import time
import traceback
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...acceleration import per_joint
from ..files import write_json, write_text
from ..metrics import BUDGET
from ..pool import default_jobs, run_all
from . import dimensions
from .dimensions import Vary
from .scenes import InvalidScene, SceneSpec, make_scene

__all__ = ["SceneSpec", "Sweep", "run_scene", "scene_stack", "specs", "stats", "summarize",
           "sweep"]

VELOCITY_TOL = 1e-6  # relative: |q_dot| <= v_max (1 + tol)
#: [m] collision grid of the sweep's metrics (a single run uses 1e-4): between two evaluated
#: samples no capsule point moves more than this, so a contact shallower than half of it could
#: fall between them; scenes whose clearance comes that close are counted as near misses
RESOLUTION = 1e-3
POSITION_TOL = 1e-6  # [rad]
MARGIN_DEFICIT = 1e-5  # [m] what the discrete-time barrier may lose of its margin at 1 ms
#                        (3 um on steep boxes: python -m benchmarks.exponents)


def specs(n: int, seed: int, robots: Sequence[str], tasks: str = "qp", dt: float = 0.01,
          duration: float | None = None, solver: str | None = None, moving: float = 0.0,
          fold: float = 0.0, pose: float = 0.0, plant: str = "kinematic",
          faults: Any = None, vary: Vary = ()) -> list[SceneSpec]:
    """n scenes, the robots taken in turn; a share ``moving`` of the obstacles moves, a share
    ``fold`` of the scenes folds the arm into itself, a share ``pose`` holds the tool's
    orientation; every scene drives ``plant`` with ``faults``, but for the dimensions of
    ``vary``, whose values each scene draws (:class:`SceneSpec`, :mod:`.dimensions`)."""
    faults = None if faults is None or not faults.any else faults
    return [SceneSpec(seed, i, robots[i % len(robots)], tasks, dt, duration, solver, moving,
                      fold, pose, plant, faults, vary) for i in range(n)]


def scene_stack(spec: SceneSpec, sc: Any, drawn: dict[str, Any]) -> Any:
    """The stack a scene runs: ``spec.tasks`` (with ``spec.solver``), and where the scene
    was drawn to hold the tool (``drawn["pose"]``) an OrientationTask added to its level 1,
    as tasks/qp_pose.py adds it to the default stack."""
    import dataclasses

    from ...tasks import OrientationTask
    from ..config import load_stack

    stack = load_stack(spec.tasks, sc, solver=spec.solver)
    if not drawn.get("pose"):
        return stack
    hold = OrientationTask(target="initial", gain=10.0)
    return dataclasses.replace(stack, name=f"{stack.name}+pose",
                               levels=[[*stack.levels[0], hold], *stack.levels[1:]])


def run_scene(spec: SceneSpec) -> dict[str, Any]:
    """One scene: its row of the sweep table."""
    from ...errors import TaskqpError
    from ..metrics import compute_metrics
    from ..simulate import simulate

    t0 = time.perf_counter()
    row: dict[str, Any] = {"index": spec.index, "seed": spec.seed, "robot": spec.robot,
                           "tasks": spec.tasks, "cell": spec.cell()}
    try:
        sc, drawn = make_scene(spec)
    except InvalidScene as exc:
        return row | {"status": "invalid", "reason": str(exc)}
    row |= drawn
    try:
        st = scene_stack(spec, sc, drawn)
        with np.errstate(all="ignore"):
            res = simulate(sc, st, compute_metrics=False, plant=spec.scene_plant(),
                           faults=spec.scene_faults())
            res.metrics = compute_metrics(res, RESOLUTION)
    except TaskqpError as exc:
        return row | {"status": "invalid", "reason": str(exc)}
    except Exception as exc:  # a crash is a result of the sweep, with where it happened
        tb = traceback.extract_tb(exc.__traceback__)[-1]
        return row | {"status": "crash", "reason": f"{type(exc).__name__}: {exc} "
                      f"({Path(tb.filename).name}:{tb.lineno})"}
    m = res.metrics
    jl = m["joint_limits"]
    a_lim = _acceleration_limit(st, sc.robot)
    a_ratio = (None if a_lim is None else
               float(np.max(np.asarray(m["joint_acceleration_per_joint"]) / a_lim)))
    row |= {
        "status": "ok",
        "collided": bool(m["collided"]),
        # a collision not after unavoidable cycles (an obstacle faster than the arm's limits)
        "collided_avoidable": bool(m["collided_avoidable"]),
        "self_collided": bool(m["self_collided"]),
        "self_min_clearance": m["self_collision"]["min_clearance"],
        "moving_obstacles": len(sc.motions),
        "orientation_drift": m["ee_orientation_drift"],
        "unavoidable_cycles": m["unavoidable_cycles"],
        # as the controller saw them through faults (judged on the truth: the line above)
        "unavoidable_cycles_seen": m["unavoidable_cycles_seen"],
        "collided_meshes": m.get("collided_meshes"),  # None: no collision meshes
        "min_clearance": min((o["min_clearance"] for o in m["obstacles"]), default=math.inf),
        "min_clearance_meshes": min((o["min_clearance_meshes"] for o in m["obstacles"]
                                     if "min_clearance_meshes" in o), default=None),
        "link_geometry": m.get("link_geometry"),
        "near_miss": bool(not m["collided"] and min(
            (o["min_clearance"] for o in m["obstacles"]), default=math.inf) < RESOLUTION / 2),
        # below what the barrier promises, by more than its discrete-time deficit
        "margin_missed": bool(min((o.get("margin_slack", math.inf) for o in m["obstacles"]),
                                  default=math.inf) < -MARGIN_DEFICIT),
        "margin_slack": min((o.get("margin_slack", math.inf) for o in m["obstacles"]),
                            default=math.inf),
        "position_excess": jl["max_position_excess"],
        "velocity_ratio": jl["max_velocity_ratio"],
        "max_acceleration": m["max_joint_acceleration"],
        "acceleration_limit": None if a_lim is None else float(a_lim.min()),
        # the largest commanded acceleration over its joint's limit
        "acceleration_ratio": a_ratio,
        "limit_excess": bool(jl["max_position_excess"] > POSITION_TOL
                             or jl["max_velocity_ratio"] > 1.0 + VELOCITY_TOL
                             or (a_ratio is not None and a_ratio > 1 + 1e-6)),
        # the first limit exceeded at or after the first contact (an obstacle or the arm
        # itself, by any judge): the arm pushed, not the controller's own doing
        "limit_excess_after_contact": _after_contact(res, m, a_lim),
        "infeasible_cycles": m["infeasible_cycles"],
        "infeasible_at_start": bool(len(res.ok) and not res.ok[0]),
        "degraded_cycles": m["degraded_cycles"],
        "guard_corrected_cycles": (m["guard"] or {}).get("corrected_cycles", 0),
        "error_max": m["tracking_error"]["max"],
        "error_rms": m["tracking_error"]["rms"],
        "error_final": m["tracking_error"]["final"],
        "cycle_median_us": m["cycle_time_us"]["median"],
        "cycle_p99_us": m["cycle_time_us"]["p99"],
        "cycle_p99_9_us": m["cycle_time_us"]["p99_9"],
        "cycle_max_us": m["cycle_time_us"]["max"],
        "cycles_over_budget": m["cycle_time_us"]["over_budget"],
        "steps": m["steps"],
        "plant": spec.scene_plant(),
        "faults": res.faults,
    }
    judge = m["plant"].get("judge")
    if judge is not None:  # a physics plant's own collision judge, beside taskqp's
        least = [o["min_distance"] for o in judge["obstacles"] if o["min_distance"] is not None]
        row |= {"collided_plant": bool(judge["collided"]),
                "plant_min_distance": min(least, default=None),
                "judges_agree": bool(judge["agrees"]),
                "judge_gap": max((o["gap_to_taskqp"] for o in judge["obstacles"]), default=0.0),
                "torque_saturated_cycles": m["plant"]["torque"]["saturated_cycles"],
                "velocity_tracking_max": m["plant"]["velocity_tracking"]["max"]}
    row["wall_s"] = time.perf_counter() - t0
    return row


def first_contact(m: dict[str, Any]) -> float | None:
    """The time [s] of the run's first contact by any judge (taskqp's capsules, the meshes,
    MuJoCo's, the self-collision pairs), from its metrics; None: none."""
    starts = [iv[0] for o in m["obstacles"] for key in ("collision_intervals",
                                                         "collision_intervals_meshes")
              for iv in o.get(key) or ()]
    starts += [iv[0] for iv in m["self_collision"]["collision_intervals"]]
    judge = (m.get("plant") or {}).get("judge") or {}
    starts += [iv[0] for o in judge.get("obstacles", ()) for iv in o["collision_times"]]
    return min(starts, default=None)


def first_excess(res: Any, a_lim: NDArray[np.float64] | None) -> float | None:
    """The time [s] of the first cycle past a position, speed or acceleration limit (the
    tolerances of the sweep's ``limit_excess``); None: none."""
    robot, dt = res.scenario.robot, res.scenario.dt
    n = len(res.qdot)
    with np.errstate(invalid="ignore"):
        bad = np.any(np.maximum(res.q[:n] - robot.q_upper, robot.q_lower - res.q[:n])
                     > POSITION_TOL, axis=1)
        bad |= np.any(np.abs(res.qdot) > robot.v_max * (1.0 + VELOCITY_TOL), axis=1)
        if a_lim is not None and n > 1:
            bad[1:] |= np.any(np.abs(np.diff(res.qdot, axis=0)) / dt > a_lim * (1 + 1e-6),
                              axis=1)
    k = np.flatnonzero(bad)
    return float(res.t[k[0]]) if k.size else None


def _after_contact(res: Any, m: dict[str, Any], a_lim: NDArray[np.float64] | None) -> bool:
    """A limit exceeded first at or after the first contact."""
    t_excess = first_excess(res, a_lim)
    t_contact = first_contact(m)
    return t_excess is not None and t_contact is not None and t_contact <= t_excess + 1e-12


def _acceleration_limit(stack: Any, robot: Any) -> NDArray[np.float64] | None:
    """(nv,) each joint's tightest acceleration limit the stack promises (guard or
    constraint) on ``robot`` [rad/s^2], or None."""
    lims = []
    if stack.guard is not None and stack.guard.a_max is not None:
        lims.append(per_joint(stack.guard.a_max, robot))
    for c in stack.constraints:
        if type(c).__name__ == "JointAccelerationLimits":
            lims.append(per_joint(c.a_max, robot))
    return np.min(lims, axis=0) if lims else None


@dataclass
class Sweep:
    """The rows of a sweep and where they were written."""

    rows: list[dict[str, Any]]
    summary: list[dict[str, Any]]
    table: str
    paths: list[Path]


def _pct(v: Sequence[float], p: float) -> float:
    return float(np.percentile(v, p)) if len(v) else float("nan")


def summarize(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One line per (robot, tasks) and one for all."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["robot"], r["tasks"]), []).append(r)
    if len(groups) > 1:
        groups[("all", "all")] = list(rows)
    return [{"robot": robot, "tasks": tasks} | stats(rs)
            for (robot, tasks), rs in groups.items()]


def stats(rs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """What a group of rows counts: a line of the summary or of a dimension's table."""
    ok = [r for r in rs if r["status"] == "ok"]
    good = [r for r in ok if not r.get("collided_avoidable", r["collided"])
            and not r["limit_excess"] and not r.get("self_collided")
            and r.get("judges_agree", True)
            and not (r.get("collided_meshes") and r.get("collided_avoidable", True))]
    err = [r["error_max"] for r in ok]
    return {
        "scenes": len(rs),
        "invalid_at_start": sum(r["status"] == "invalid" for r in rs),
        "run": len(ok),
        "success_rate": len(good) / len(ok) if ok else float("nan"),
        "collisions": sum(r["collided"] for r in ok),
        "collisions_avoidable": sum(r.get("collided_avoidable", r["collided"]) for r in ok),
        "self_collisions": sum(bool(r.get("self_collided")) for r in ok),
        "scenes_moving": sum(r.get("moving_obstacles", 0) > 0 for r in ok),
        "scenes_fold": sum(r.get("reference") == "fold" for r in ok),
        "self_collisions_fold": sum(bool(r.get("self_collided")) for r in ok
                                    if r.get("reference") == "fold"),
        "scenes_pose": sum(bool(r.get("pose")) for r in ok),
        "orientation_drift_max_pose": max((r["orientation_drift"] for r in ok
                                           if r.get("pose")), default=float("nan")),
        "unavoidable_cycles": sum(r.get("unavoidable_cycles", 0) for r in ok),
        "scenes_with_unavoidable_cycles": sum(r.get("unavoidable_cycles", 0) > 0
                                              for r in ok),
        "unavoidable_cycles_seen": sum(r.get("unavoidable_cycles_seen", 0) for r in ok),
        "judged_on_meshes": sum(r.get("collided_meshes") is not None for r in ok),
        "on_plant": sum("collided_plant" in r for r in ok),
        "collisions_plant": sum(bool(r.get("collided_plant")) for r in ok),
        "judges_disagree": sum(r.get("judges_agree") is False for r in ok),
        "collisions_meshes": sum(bool(r.get("collided_meshes")) for r in ok),
        "near_misses": sum(r["near_miss"] for r in ok),
        "margins_missed": sum(r.get("margin_missed", False) for r in ok),
        "limit_excess": sum(r["limit_excess"] for r in ok),
        "limit_excess_after_contact": sum(bool(r.get("limit_excess_after_contact"))
                                          for r in ok),
        "crashes": sum(r["status"] == "crash" for r in rs),
        "infeasible_cycles": sum(r["infeasible_cycles"] for r in ok),
        "scenes_with_infeasible_cycles": sum(r["infeasible_cycles"] > 0 for r in ok),
        "infeasible_at_start": sum(r["infeasible_at_start"] for r in ok),
        "degraded_cycles": sum(r["degraded_cycles"] for r in ok),
        "guard_corrected_cycles": sum(r["guard_corrected_cycles"] for r in ok),
        "error_max_median": _pct(err, 50), "error_max_p95": _pct(err, 95),
        "error_max_max": max(err) if err else float("nan"),
        "error_final_median": _pct([r["error_final"] for r in ok], 50),
        "cycle_median_us": _pct([r["cycle_median_us"] for r in ok], 50),
        "cycle_p99_us_max": max((r["cycle_p99_us"] for r in ok), default=float("nan")),
        "cycles": sum(r["steps"] for r in ok),
        "cycles_over_budget": sum(r["cycles_over_budget"] for r in ok),
        "scenes_p99_over_budget": sum(r["cycle_p99_us"] > 1e6 * BUDGET for r in ok),
    }


def render(summary: Sequence[dict[str, Any]], rows: Sequence[dict[str, Any]],
           command: str, dims: dict[str, list[dict[str, Any]]] | None = None) -> str:
    """The sweep's markdown: the summary table, a table per varied dimension (``dims``,
    :func:`.dimensions.tables`), then every scene that was not a success."""
    head = ["robot", "stack", "scenes", "invalid at start", "run", "with moving obstacles",
            "folding / holding the tool", "success",
            "collisions: capsules / meshes (scenes judged on meshes)",
            "on MuJoCo: scenes / its collisions / judges disagree",
            "of them in avoidable cycles", "self-collisions (in folding scenes)",
            "tool turned, holding scenes: max [deg]",
            f"near misses (< {1e3 * RESOLUTION / 2:g} mm)", "margin missed",
            "limit excess (after contact)",
            "crashes",
            "infeasible cycles (scenes)", "of them unavoidable (scenes)", "infeasible at start",
            "max error median / p95 / max [mm]", "final error median [mm]",
            "cycle median / worst p99 [us]",
            f"cycles over {1e6 * BUDGET:.0f} us (scenes with p99 over it)"]
    lines = [f"Generated by `{command}`.", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in summary:
        lines.append("| " + " | ".join([
            s["robot"], s["tasks"], str(s["scenes"]), str(s["invalid_at_start"]), str(s["run"]),
            str(s["scenes_moving"]), f"{s['scenes_fold']} / {s['scenes_pose']}",
            f"{100 * s['success_rate']:.1f} %",
            f"{s['collisions']} / {s['collisions_meshes']} ({s['judged_on_meshes']})",
            f"{s['on_plant']} / {s['collisions_plant']} / {s['judges_disagree']}"
            if s["on_plant"] else "-",
            str(s["collisions_avoidable"]),
            f"{s['self_collisions']} ({s['self_collisions_fold']})",
            "-" if math.isnan(s["orientation_drift_max_pose"]) else
            f"{math.degrees(s['orientation_drift_max_pose']):.2f}",
            str(s["near_misses"]), str(s["margins_missed"]),
            f"{s['limit_excess']} ({s['limit_excess_after_contact']})",
            str(s["crashes"]),
            f"{s['infeasible_cycles']} ({s['scenes_with_infeasible_cycles']})",
            f"{s['unavoidable_cycles']} ({s['scenes_with_unavoidable_cycles']})",
            str(s["infeasible_at_start"]),
            f"{1e3 * s['error_max_median']:.1f} / {1e3 * s['error_max_p95']:.1f} / "
            f"{1e3 * s['error_max_max']:.1f}",
            f"{1e3 * s['error_final_median']:.2f}",
            f"{s['cycle_median_us']:.0f} / {s['cycle_p99_us_max']:.0f}",
            f"{s['cycles_over_budget']} of {s['cycles']} "
            f"({100 * s['cycles_over_budget'] / max(s['cycles'], 1):.2f} %; "
            f"{s['scenes_p99_over_budget']})",
        ]) + " |")
    if dims:
        lines += dimensions.render(dims)
    bad = [r for r in rows if r["status"] != "ok" or r["collided"] or r["limit_excess"]
           or r.get("collided_meshes") or r.get("self_collided")
           or r.get("collided_plant") or r.get("judges_agree") is False]
    if bad:
        lines += ["", "Scenes that were not a success (rerun one with `--scene INDEX`):", ""]
        for r in bad:
            what = r.get("reason") if r["status"] != "ok" else ", ".join(
                w for w, on in (("collides" + ("" if r.get("collided_avoidable", True) else
                                               " only after unavoidable cycles"),
                                 r["collided"]),
                                ("collides with itself", bool(r.get("self_collided"))),
                                ("its meshes collide", bool(r.get("collided_meshes"))),
                                ("MuJoCo sees a collision", bool(r.get("collided_plant"))),
                                ("the judges disagree", r.get("judges_agree") is False),
                                ("exceeds a limit after contact", r["limit_excess"]
                                 and bool(r.get("limit_excess_after_contact"))),
                                ("exceeds a limit", r["limit_excess"]
                                 and not r.get("limit_excess_after_contact"))) if on)
            lines.append(f"- scene {r['index']} ({r['robot']}, {r['status']}): {what}")
    infeasible = [r for r in rows if r["status"] == "ok" and r["infeasible_cycles"]]
    if infeasible:
        lines += ["", "Scenes with infeasible cycles (each cycle softened or braked, counted): "
                  + ", ".join(f"{r['index']} ({r['infeasible_cycles']})" for r in infeasible)]
    return "\n".join(lines) + "\n"


def sweep(scene_specs: Sequence[SceneSpec], out: str | Path, jobs: int | None = None,
          command: str = "taskqp sweep", progress: bool = True, engine: str = "processes",
          scheduler: str | None = None, security: Any = None) -> Sweep:
    """Run every scene and write ``sweep.md``, ``sweep.json`` (rows and summary) under out:
    on a local process pool (``engine="processes"``) or on Dask (``"dask"``: a local
    cluster, or the scheduler at ``scheduler``, with Dask's TLS ``security``;
    :mod:`taskqp.app.cluster`)."""
    jobs = default_jobs() if jobs is None else jobs
    finished: dict[int, dict[str, Any]] = {}
    where = (f"dask: {scheduler}" if scheduler is not None else
             f"dask: a local cluster of {jobs} workers" if engine == "dask" else
             f"processes: a pool of {jobs}")
    label = lambda s: f"{s.robot} #{s.index}"  # noqa: E731
    try:
        if engine == "dask" or scheduler is not None:
            from ..cluster import run_on_dask

            rows = run_on_dask(run_scene, list(scene_specs), jobs=jobs, scheduler=scheduler,
                               security=security, what="scene", label=label,
                               progress=progress, done=finished)
        else:
            rows = run_all(run_scene, list(scene_specs), jobs=jobs, what="scene",
                           label=label, progress=progress, done=finished)
    except KeyboardInterrupt:  # keep what was run, say so, and stop
        rows = [finished[i] for i in sorted(finished)]
        _save(rows, scene_specs, Path(out), command, interrupted=True, engine=where)
        raise
    return _save(rows, scene_specs, Path(out), command, interrupted=False, engine=where)


def _save(rows: list[dict[str, Any]], scene_specs: Sequence[SceneSpec], out: Path,
          command: str, interrupted: bool, engine: str = "") -> Sweep:
    summary = summarize(rows)
    vary = scene_specs[0].vary if scene_specs else ()
    dims = dimensions.tables(rows, vary, stats)
    table = render(summary, rows, command, dims)
    if interrupted:
        table = (f"**Interrupted after {len(rows)} of {len(scene_specs)} scenes**; the table "
                 "holds those.\n\n" + table)
    data = {"command": command, "interrupted": interrupted, "engine": engine,
            "specs": [asdict(s) for s in scene_specs], "summary": summary,
            "dimensions": dims, "rows": rows}
    write_json(out / "sweep.json", data, indent=1)
    write_text(out / "sweep.md", table)
    return Sweep(rows, summary, table, [out / "sweep.md", out / "sweep.json"])
