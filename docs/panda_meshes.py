"""docs/figures/panda_meshes.png: the Panda's visual meshes (what the recording shows) beside
the capsules the controller and the metrics use, at the start of panda_self_collision.

    .venv/bin/python docs/panda_meshes.py
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

import taskqp  # noqa: E402

OUT = Path(__file__).with_name("figures") / "panda_meshes.png"
LIGHT = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])


def _capsule(a: np.ndarray, b: np.ndarray, r: float, n: int = 16) -> np.ndarray:
    """(n, 3 n, 3) points of a capsule's surface: a cylinder a -> b with a hemisphere on each
    end, as one grid (rings along the axis, n points round each)."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    w = axis / length if length > 0 else np.array([0.0, 0.0, 1.0])
    u = np.cross(w, [1.0, 0.0, 0.0] if abs(w[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    phi = np.linspace(0.0, 2.0 * np.pi, n)
    polar = np.concatenate([np.linspace(-np.pi / 2, 0.0, n), np.linspace(0.0, np.pi / 2, n)])
    along = np.concatenate([np.zeros(n), np.full(n, length)])
    ring = np.cos(polar)[:, None, None] * (np.cos(phi)[None, :, None] * u
                                           + np.sin(phi)[None, :, None] * v)
    return a + (along + r * np.sin(polar))[:, None, None] * w + r * ring


def main() -> None:
    sc = taskqp.load_scenario("panda_self_collision")
    robot = sc.robot
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, sc.q0)
    fig = plt.figure(figsize=(11, 5.5))
    a, b = robot.segments(sc.q0)
    for k, (title, meshes, caps) in enumerate((("visual meshes (the recording)", True, False),
                                               ("capsules (the controller, the metrics)",
                                                False, True))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        if meshes:
            for m in robot.visual_meshes():
                M = data.oMi[m.joint]
                tri = (m.vertices @ M.rotation.T + M.translation)[m.triangles]  # (T, 3, 3)
                normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
                normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
                lit = 0.3 + 0.7 * np.abs(normal @ LIGHT)  # both sides: meshes are not closed
                base = np.minimum(m.color[:3], 0.8)  # white materials as light grey
                ax.add_collection3d(Poly3DCollection(tri, facecolors=lit[:, None] * base,
                                                     edgecolor="none"))
        if caps:
            for i, c in enumerate(robot.capsules):
                s = _capsule(a[i], b[i], c.radius)
                ax.plot_surface(s[..., 0], s[..., 1], s[..., 2], color=f"C{i % 10}",
                                alpha=0.55, linewidth=0)
        ax.set_title(title)
        ax.set_xlim(-0.45, 0.45)
        ax.set_ylim(-0.45, 0.45)
        ax.set_zlim(0.0, 0.9)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=18, azim=-60)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
    n_mesh = len(robot.visual_meshes())
    fig.suptitle(f"Panda at the start of panda_self_collision: {n_mesh} visual meshes, "
                 f"{len(robot.capsules)} capsules ({robot.geometry})")
    fig.tight_layout()
    fig.savefig(OUT, dpi=110)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
