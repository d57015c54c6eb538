"""Figures (matplotlib, PNG): the comparison of several stacks on one scenario."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .files import atomic  # noqa: E402
from .result import Result  # noqa: E402


def _jerk(r: Result) -> np.ndarray:
    """(T,) the largest |(q_dot_k - 2 q_dot_{k-1} + q_dot_{k-2})| / dt^2 over the joints of
    each command, from rest (as metrics.command_jerk)."""
    qd = r.qdot
    if not len(qd):
        return np.zeros(0)
    padded = np.vstack([np.zeros((2, qd.shape[1])), qd])
    return np.abs(np.diff(padded, n=2, axis=0)).max(axis=1) / r.scenario.dt**2


def compare_figure(results: Sequence[Result], path: str | Path) -> Path:
    """End-effector paths (top view), minimum pseudo-distance, tracking error and the jerk of
    the commands of each run."""
    sc = results[0].scenario
    fig, axes = plt.subplots(2, 2, figsize=(14, 10), constrained_layout=True)
    (ax_p, ax_s), (ax_e, ax_j) = axes
    ts = np.linspace(0.0, sc.duration, 400)
    ref = sc.reference.sample(ts)
    ax_p.plot(ref[:, 0], ref[:, 1], "k--", lw=1, label="desired")
    r_link = float(sc.robot.radii[-1])
    for o in sc.obstacles:
        xy = (float(o.center[0]), float(o.center[1]))
        ax_p.add_patch(plt.Circle(xy, float(o.semi_axes[0]), color="tab:red", alpha=0.5))
        ax_p.add_patch(plt.Circle(xy, float(o.inflated_axes(r_link)[0]),
                                  color="tab:red", fill=False, ls=":"))
        ax_p.annotate(o.name, o.center[:2], fontsize=8, ha="center", va="center")
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, r in enumerate(results):
        c = colors[i % len(colors)]
        lbl = r.stack.name + (" (collides)" if r.metrics.get("collided") else "")
        ax_p.plot(r.x_ee[:, 0], r.x_ee[:, 1], color=c, lw=1.5, label=lbl)
        if r.S_min.shape[1]:
            ax_s.plot(r.t, r.S_min.min(axis=1), color=c, lw=1.2, label=r.stack.name)
        ax_e.plot(r.t, 1e3 * r.error, color=c, lw=1.2, label=r.stack.name)
        jerk = _jerk(r)
        if len(jerk):
            ax_j.plot(r.t[1:], np.maximum(jerk, 1.0), color=c, lw=0.8, label=r.stack.name)
        limit = r.metrics.get("jerk", {}).get("limit")
        if isinstance(limit, float):
            ax_j.axhline(limit, color=c, ls="--", lw=1, label=f"{r.stack.name}: its limit")
    ax_p.set(xlabel="x [m]", ylabel="y [m]", title="end-effector path (top view)")
    ax_p.set_aspect("equal")
    ax_p.legend(fontsize=8, loc="best")
    zone = results[0].stack.activation_zone() or 3.0
    ax_s.axhline(zone, color="gray", ls="--", lw=1, label=f"threshold S = {zone:g}")
    ax_s.axhline(0.0, color="black", lw=1, label="contact S = 0")
    ax_s.set(xlabel="time [s]", ylabel="min pseudo-distance S [-]",
             title="minimum pseudo-distance (all links, all obstacles)")
    ax_s.set_ylim(-1.2, max(3 * zone, 1.0))
    ax_s.legend(fontsize=8)
    ax_e.set(xlabel="time [s]", ylabel="|x_d - x| [mm]", title="tracking error")
    ax_e.legend(fontsize=8)
    ax_j.set(xlabel="time [s]", ylabel="largest |jerk| over the joints [rad/s^3]",
             title="jerk of the commands sent (from rest; metrics.json 'jerk')", yscale="log")
    ax_j.legend(fontsize=8)
    for ax in (ax_s, ax_e, ax_j):
        ax.grid(alpha=0.3)
    with atomic(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return Path(path)
