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

from ..files import write_json, write_text
from ..metrics import BUDGET
from ..pool import default_jobs, run_all
from .scenes import InvalidScene, SceneSpec, make_scene

__all__ = ["SceneSpec", "Sweep", "run_scene", "scene_stack", "specs", "summarize", "sweep"]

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
          fold: float = 0.0, pose: float = 0.0) -> list[SceneSpec]:
    """n scenes, the robots taken in turn; a share ``moving`` of the obstacles moves, a share
    ``fold`` of the scenes folds the arm into itself, a share ``pose`` holds the tool's
    orientation (:class:`SceneSpec`)."""
    return [SceneSpec(seed, i, robots[i % len(robots)], tasks, dt, duration, solver, moving,
                      fold, pose) for i in range(n)]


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
                           "tasks": spec.tasks}
    try:
        sc, drawn = make_scene(spec)
    except InvalidScene as exc:
        return row | {"status": "invalid", "reason": str(exc)}
    row |= drawn
    try:
        st = scene_stack(spec, sc, drawn)
        with np.errstate(all="ignore"):
            res = simulate(sc, st, compute_metrics=False)
            res.metrics = compute_metrics(res, RESOLUTION)
    except TaskqpError as exc:
        return row | {"status": "invalid", "reason": str(exc)}
    except Exception as exc:  # a crash is a result of the sweep, with where it happened
        tb = traceback.extract_tb(exc.__traceback__)[-1]
        return row | {"status": "crash", "reason": f"{type(exc).__name__}: {exc} "
                      f"({Path(tb.filename).name}:{tb.lineno})"}
    m = res.metrics
    jl = m["joint_limits"]
    a_lim = _acceleration_limit(st)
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
        "acceleration_limit": a_lim,
        "limit_excess": bool(jl["max_position_excess"] > POSITION_TOL
                             or jl["max_velocity_ratio"] > 1.0 + VELOCITY_TOL
                             or (a_lim is not None
                                 and m["max_joint_acceleration"] > a_lim * (1 + 1e-6))),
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
    }
    row["wall_s"] = time.perf_counter() - t0
    return row


def _acceleration_limit(stack: Any) -> float | None:
    """The smallest acceleration limit the stack promises (guard or constraint) [rad/s^2]."""
    lims = []
    if stack.guard is not None and stack.guard.a_max is not None:
        lims.append(float(np.min(stack.guard.a_max)))
    for c in stack.constraints:
        if type(c).__name__ == "JointAccelerationLimits":
            lims.append(float(np.min(c.a_max)))
    return min(lims) if lims else None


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
    out = []
    for (robot, tasks), rs in groups.items():
        ok = [r for r in rs if r["status"] == "ok"]
        good = [r for r in ok if not r.get("collided_avoidable", r["collided"])
                and not r["limit_excess"] and not r.get("self_collided")
                and not (r.get("collided_meshes") and r.get("collided_avoidable", True))]
        err = [r["error_max"] for r in ok]
        out.append({
            "robot": robot, "tasks": tasks, "scenes": len(rs),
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
            "judged_on_meshes": sum(r.get("collided_meshes") is not None for r in ok),
            "collisions_meshes": sum(bool(r.get("collided_meshes")) for r in ok),
            "near_misses": sum(r["near_miss"] for r in ok),
            "margins_missed": sum(r.get("margin_missed", False) for r in ok),
            "limit_excess": sum(r["limit_excess"] for r in ok),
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
        })
    return out


def render(summary: Sequence[dict[str, Any]], rows: Sequence[dict[str, Any]],
           command: str) -> str:
    """The sweep's markdown: the summary table, then every scene that was not a success."""
    head = ["robot", "stack", "scenes", "invalid at start", "run", "with moving obstacles",
            "folding / holding the tool", "success",
            "collisions: capsules / meshes (scenes judged on meshes)",
            "of them in avoidable cycles", "self-collisions (in folding scenes)",
            "tool turned, holding scenes: max [deg]",
            f"near misses (< {1e3 * RESOLUTION / 2:g} mm)", "margin missed", "limit excess",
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
            str(s["collisions_avoidable"]),
            f"{s['self_collisions']} ({s['self_collisions_fold']})",
            "-" if math.isnan(s["orientation_drift_max_pose"]) else
            f"{math.degrees(s['orientation_drift_max_pose']):.2f}",
            str(s["near_misses"]), str(s["margins_missed"]),
            str(s["limit_excess"]),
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
    bad = [r for r in rows if r["status"] != "ok" or r["collided"] or r["limit_excess"]
           or r.get("collided_meshes") or r.get("self_collided")]
    if bad:
        lines += ["", "Scenes that were not a success (rerun one with `--scene INDEX`):", ""]
        for r in bad:
            what = r.get("reason") if r["status"] != "ok" else ", ".join(
                w for w, on in (("collides" + ("" if r.get("collided_avoidable", True) else
                                               " only after unavoidable cycles"),
                                 r["collided"]),
                                ("collides with itself", bool(r.get("self_collided"))),
                                ("its meshes collide", bool(r.get("collided_meshes"))),
                                ("exceeds a limit", r["limit_excess"])) if on)
            lines.append(f"- scene {r['index']} ({r['robot']}, {r['status']}): {what}")
    infeasible = [r for r in rows if r["status"] == "ok" and r["infeasible_cycles"]]
    if infeasible:
        lines += ["", "Scenes with infeasible cycles (each cycle softened or braked, counted): "
                  + ", ".join(f"{r['index']} ({r['infeasible_cycles']})" for r in infeasible)]
    return "\n".join(lines) + "\n"


def sweep(scene_specs: Sequence[SceneSpec], out: str | Path, jobs: int | None = None,
          command: str = "taskqp sweep", progress: bool = True) -> Sweep:
    """Run every scene and write ``sweep.md``, ``sweep.json`` (rows and summary) under out."""
    jobs = default_jobs() if jobs is None else jobs
    finished: dict[int, dict[str, Any]] = {}
    try:
        rows = run_all(run_scene, list(scene_specs), jobs=jobs, what="scene",
                       label=lambda s: f"{s.robot} #{s.index}", progress=progress,
                       done=finished)
    except KeyboardInterrupt:  # keep what was run, say so, and stop
        rows = [finished[i] for i in sorted(finished)]
        _save(rows, scene_specs, Path(out), command, interrupted=True)
        raise
    return _save(rows, scene_specs, Path(out), command, interrupted=False)


def _save(rows: list[dict[str, Any]], scene_specs: Sequence[SceneSpec], out: Path,
          command: str, interrupted: bool) -> Sweep:
    summary = summarize(rows)
    table = render(summary, rows, command)
    if interrupted:
        table = (f"**Interrupted after {len(rows)} of {len(scene_specs)} scenes**; the table "
                 "holds those.\n\n" + table)
    data = {"command": command, "interrupted": interrupted,
            "specs": [asdict(s) for s in scene_specs], "summary": summary, "rows": rows}
    write_json(out / "sweep.json", data, indent=1)
    write_text(out / "sweep.md", table)
    return Sweep(rows, summary, table, [out / "sweep.md", out / "sweep.json"])
