"""The report's figures, in the style of the paper's figures 6-14 (matplotlib, PNG).

Each function takes the runs it draws (dictionaries from ``runs.run`` with their series) and
writes one PNG; one panel per stack, the paper's figure number in the title.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..files import atomic  # noqa: E402
from ..scenario import Scenario  # noqa: E402
from .runs import D_PM, LABELS  # noqa: E402

Run = dict[str, Any]
OBSTACLE_COLORS = ("tab:blue", "tab:green", "tab:red", "tab:purple", "tab:brown")
AXIS_COLORS = ("tab:red", "tab:green", "tab:blue")


def _save(fig: Any, path: Path) -> Path:
    with atomic(path) as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)
    return path


def _grid(n: int, title: str, size: tuple[float, float] = (6.0, 3.6), **kw: Any):
    cols = 2 if n > 1 else 1
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(size[0] * cols, size[1] * rows),
                             constrained_layout=True, squeeze=False, **kw)
    fig.suptitle(title, fontsize=13)
    flat = list(axes.ravel())
    for ax in flat[n:]:
        ax.remove()
    return fig, flat[:n]


def _title(run: Run) -> str:
    tasks = run["spec"]["tasks"]
    hit = [o["name"] for o in run["metrics"]["obstacles"] if o["collision_intervals"]]
    return LABELS.get(tasks, tasks) + (f"  (collides with {', '.join(hit)})" if hit else "")


def arm_paths(sc: Scenario, runs: Sequence[Run], path: Path, n_poses: int = 7) -> Path:
    """Fig. 6 / 10: arm configurations, end-effector path, desired circle and obstacles (3D)."""
    fig, axes = _grid(len(runs), "Arm configurations and end-effector path (paper Fig. 6 / 10)",
                      size=(6.0, 5.2), subplot_kw={"projection": "3d"})
    ts = np.linspace(0.0, sc.duration, 300)
    ref = sc.reference.sample(ts)
    u, v = np.mgrid[0:2 * np.pi:24j, 0:np.pi:12j]
    cmap = plt.get_cmap("viridis")
    for ax, run in zip(axes, runs, strict=False):
        s = run["series"]
        for j, o in enumerate(sc.obstacles):
            r = o.semi_axes
            ax.plot_surface(o.center[0] + r[0] * np.cos(u) * np.sin(v),
                            o.center[1] + r[1] * np.sin(u) * np.sin(v),
                            o.center[2] + r[2] * np.cos(v),
                            color=OBSTACLE_COLORS[j % len(OBSTACLE_COLORS)], alpha=0.45,
                            linewidth=0)
            ax.text(o.center[0], o.center[1], o.center[2] + 0.06, o.name.replace("obstacle_", "O"),
                    fontsize=8, ha="center")
        idx = np.linspace(0, len(s["t"]) - 1, n_poses).round().astype(int)
        for i, k in enumerate(idx):
            a, b = sc.robot.segments(s["q"][k])
            pts = np.vstack([a[:1], b])  # the chain: first capsule start, then every end
            ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "-o", color=cmap(i / max(1, n_poses - 1)),
                    lw=1.6, ms=2.5, alpha=0.8,
                    label=f"t = {s['t'][k]:.1f} s" if i in (0, n_poses - 1) else None)
        ax.plot(ref[:, 0], ref[:, 1], ref[:, 2], "k--", lw=1.0, label="desired circle")
        ax.plot(s["x_ee"][:, 0], s["x_ee"][:, 1], s["x_ee"][:, 2], color="tab:orange", lw=1.8,
                label="end effector")
        ax.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]", xlim=(-0.25, 0.45),
               ylim=(-0.25, 0.45), zlim=(0.0, 0.9))
        ax.set_box_aspect((0.7, 0.7, 0.9))
        ax.view_init(elev=22, azim=-55)
        ax.set_title(_title(run), fontsize=10)
        ax.legend(fontsize=7, loc="upper left")
    return _save(fig, path)


def pseudo_distance(sc: Scenario, runs: Sequence[Run], path: Path) -> Path:
    """Fig. 7 / 11: minimum pseudo-distance of the arm to each obstacle against time."""
    fig, axes = _grid(len(runs), "Minimum pseudo-distance S (eq. 9) to each obstacle "
                      "(paper Fig. 7 / 11)")
    for ax, run in zip(axes, runs, strict=False):
        s = run["series"]
        for j, o in enumerate(sc.obstacles):
            ax.plot(s["t"], s["S_min"][:, j], color=OBSTACLE_COLORS[j % len(OBSTACLE_COLORS)],
                    lw=1.3, label=o.name)
        ax.axhline(D_PM, color="gray", ls="--", lw=1,
                   label=f"threshold d_pm = {D_PM:g}")
        ax.axhline(0.0, color="black", lw=1, label="contact S = 0")
        ax.set(xlabel="time [s]", ylabel="min S [-]", ylim=(-1.2, 3 * D_PM + 1),
               title=_title(run))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    return _save(fig, path)


def tracking_error(sc: Scenario, runs: Sequence[Run], path: Path, bound: float) -> Path:
    """Fig. 8 / 12: tracking error, total and per axis, with the geometric lower bound."""
    fig, axes = _grid(len(runs), "Tracking error x_d - x (paper Fig. 8 / 12)")
    for ax, run in zip(axes, runs, strict=False):
        s = run["series"]
        e = 1e3 * (s["x_d"] - s["x_ee"])
        ax.plot(s["t"], np.linalg.norm(e, axis=1), color="black", lw=1.6, label="|e|")
        for i, axis in enumerate("xyz"):
            ax.plot(s["t"], e[:, i], color=AXIS_COLORS[i], lw=1.0, label=f"e_{axis}")
        ax.axhline(1e3 * bound, color="tab:orange", ls="--", lw=1,
                   label=f"collision-free lower bound on max |e| ({1e3 * bound:.0f} mm)")
        ax.axhline(20.0, color="gray", ls=":", lw=1, label="paper's claim: 20 mm")
        ax.set(xlabel="time [s]", ylabel="error [mm]", title=_title(run))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    return _save(fig, path)


def joint_angles(sc: Scenario, runs: Sequence[Run], path: Path) -> Path:
    """Fig. 9 / 14: joint angles against time, with the joint limits."""
    lo, hi = np.degrees(sc.robot.q_lower), np.degrees(sc.robot.q_upper)
    levels = sorted(set(np.round(np.abs(np.concatenate([lo, hi])), 1)))
    fig, axes = _grid(len(runs), "Joint angles (paper Fig. 9 / 14); dashed: the limits "
                      + ", ".join(f"±{v:g}°" for v in levels) + "; dots: beyond a limit")
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, run in zip(axes, runs, strict=False):
        s = run["series"]
        q = np.degrees(s["q"])
        for i in range(q.shape[1]):
            c = colors[i % len(colors)]
            ax.plot(s["t"], q[:, i], color=c, lw=1.3, label=f"q{i + 1}")
            out = (q[:, i] > hi[i]) | (q[:, i] < lo[i])
            if np.any(out):
                ax.plot(s["t"][out], q[out, i], ".", color=c, ms=3)
        for lim in levels:
            ax.axhline(lim, color="gray", ls="--", lw=0.8)
            ax.axhline(-lim, color="gray", ls="--", lw=0.8)
        ax.set(xlabel="time [s]", ylabel="joint angle [deg]", ylim=(-190, 190),
               title=_title(run))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, ncol=4, loc="lower left")
    return _save(fig, path)


def repulsion(sc: Scenario, runs: Sequence[Run], path: Path) -> Path:
    """Fig. 13: the repulsive velocity adjustment Delta x_adj per axis against time."""
    fig, axes = _grid(len(runs), "Virtual repulsion Δx_adj = scale · F (eqs. 17-20, paper "
                      "Fig. 13)")
    for ax, run in zip(axes, runs, strict=False):
        s = run["series"]
        t = s["t"][: len(s["repulsion"])]
        for i, axis in enumerate("xyz"):
            ax.plot(t, s["repulsion"][:, i], color=AXIS_COLORS[i], lw=1.2, label=f"Δx_adj,{axis}")
        ax.plot(t, np.linalg.norm(s["repulsion"], axis=1), color="black", lw=0.8, ls=":",
                label="|Δx_adj|")
        ax.set(xlabel="time [s]", ylabel="velocity adjustment [m/s]", title=_title(run))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    return _save(fig, path)


def step_size(table: dict[str, dict[tuple[float, str], Run]], path: Path, bound: float) -> Path:
    """Max tracking error against the control period for every stack and timing law;
    crosses mark runs that collide."""
    fig, ax = plt.subplots(figsize=(7.5, 4.5), constrained_layout=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (tasks, cells) in enumerate(table.items()):
        for timing, ls in (("smooth", "-"), ("constant", "--")):
            pts = sorted((dt, r) for (dt, tm), r in cells.items() if tm == timing
                         and "metrics" in r)
            if not pts:
                continue
            dts = np.array([p[0] for p in pts])
            err = np.array([1e3 * p[1]["metrics"]["tracking_error"]["max"] for p in pts])
            ax.plot(dts, err, ls, marker="o", color=colors[i], label=f"{LABELS[tasks]}, {timing}")
            hit = np.array([p[1]["metrics"]["collided"] for p in pts])
            if np.any(hit):
                ax.plot(dts[hit], err[hit], "x", color="black", ms=10, mew=2)
    ax.plot([], [], "x", color="black", ms=10, mew=2, label="collides")
    ax.axhline(1e3 * bound, color="tab:orange", ls=":", lw=1,
               label=f"collision-free lower bound ({1e3 * bound:.0f} mm)")
    ax.axhline(50.0, color="gray", ls=":", lw=1, label="paper: 50 mm at dt = 0.1 s")
    ax.set(xscale="log", yscale="log", xlabel="control period dt [s]",
           ylabel="max tracking error [mm]", title="Step size and timing law")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="best")
    return _save(fig, path)
