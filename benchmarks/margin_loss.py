"""Where the default stack loses its promised margin in the sweep (docs/reliability.md): six of
the sweep's scenes (seed 0) that missed it, each run at the sweep's period (10 ms) and at 1 ms,
with the link capsules as they are and cut into four shorter segments each (more points on
each link that the pseudo-distance barrier constrains).

    python -m benchmarks.margin_loss
"""

from __future__ import annotations

import dataclasses

from taskqp import load_stack
from taskqp.app.metrics import compute_metrics
from taskqp.app.simulate import simulate
from taskqp.app.sweep.scenes import SceneSpec, make_scene
from taskqp.robot import Capsule, RobotModel

SCENES = [(160, "iiwa14"), (97, "panda"), (889, "panda"), (92, "iiwa14"), (518, "ur5_robot"),
          (592, "iiwa14")]


def split(robot: RobotModel, n: int) -> RobotModel:
    """The same robot with every capsule cut into n consecutive ones of the same radius."""
    caps = [Capsule(f"{c.name}/{i}", c.joint, c.a + (c.b - c.a) * i / n,
                    c.a + (c.b - c.a) * (i + 1) / n, c.radius)
            for c in robot.capsules for i in range(n)]
    return RobotModel(robot.name, robot.model, caps, robot.ee_frame, robot.urdf_path,
                      robot.geometry, robot.meshes, robot.meshes_inside)


def main() -> None:
    print("| scene | robot | obstacles | dt [s] | segments per capsule | margin slack [mm] | "
          "infeasible cycles |")
    print("|---|---|---|---|---|---|---|")
    for idx, robot in SCENES:
        for dt in (0.01, 0.001):
            for n in (1, 4):
                sc, drawn = make_scene(SceneSpec(seed=0, index=idx, robot=robot, dt=dt,
                                                 duration=1.5))
                sc = dataclasses.replace(sc, robot=split(sc.robot, n))
                stack = load_stack("tasks/qp.py", sc)
                stack.constraints[0].max_pairs = 8 * n  # the same pairs, cut in n
                res = simulate(sc, stack, compute_metrics=False)
                m = compute_metrics(res, 1e-3)
                slack = min(o["margin_slack"] for o in m["obstacles"])
                print(f"| {idx} | {robot} | {', '.join(drawn['obstacles'])} | {dt:g} | {n} | "
                      f"{1e3 * slack:.3f} | {m['infeasible_cycles']} |", flush=True)


if __name__ == "__main__":
    main()
