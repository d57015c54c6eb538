"""How tightly the fitted capsules hold each arm's links: per link, its mesh's vertices, the
capsules fitted to them, and their volume against the mesh's convex hull (docs/geometry.md).

    python -m benchmarks.capsules [robot ...]     # default: every example-robot-data arm
"""

from __future__ import annotations

import sys
import time

import numpy as np
from scipy.spatial import ConvexHull

from taskqp.robot import _CAPSULES, erd_arms, load_robot


def main() -> None:
    from tests.test_robot_geometry import _mesh_vertices  # the tests' independent reader

    names = sys.argv[1:] or erd_arms()
    print("| robot | source | link (joint) | vertices | capsules | radii [mm] | "
          "capsules / hull volume |")
    print("|---|---|---|---|---|---|---|")
    ratios = []
    for name in names:
        _CAPSULES.clear()
        t0 = time.perf_counter()
        robot = load_robot(name)
        took = time.perf_counter() - t0
        if "meshes" not in robot.geometry:
            print(f"| {name} | {robot.geometry} | (kept) | | {len(robot.capsules)} | | |")
            continue
        for j, pts in sorted(_mesh_vertices(robot).items()):
            caps = [c for c in robot.capsules if c.joint == j]
            vol = sum(np.pi * c.radius**2 * c.length + 4 / 3 * np.pi * c.radius**3 for c in caps)
            hull = ConvexHull(pts).volume
            ratios.append(vol / hull)
            radii = ", ".join(f"{1e3 * c.radius:.1f}" for c in caps)
            print(f"| {name} | {robot.geometry} ({took:.1f} s) | {robot.model.names[j]} ({j}) | "
                  f"{len(pts)} | {len(caps)} | {radii} | {vol / hull:.2f} |")
    if ratios:
        r = np.array(ratios)
        print(f"\n{len(r)} links: capsules / hull volume median {np.median(r):.2f}, "
              f"max {r.max():.2f}, min {r.min():.2f}")


if __name__ == "__main__":
    main()
