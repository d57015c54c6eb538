"""taskqp in a loop you own: the arm is integrated here with Pinocchio (your robot or simulator
would stand in), a sphere is moved by hand every cycle, and the run is logged to Rerun.

    .venv/bin/python examples/live_loop.py            # writes out/live_loop.rrd
    .venv/bin/python examples/live_loop.py --view     # also streams to a Rerun viewer

Open the file with ``.venv/bin/rerun out/live_loop.rrd``. The ball's velocity is handed to the
world with its pose, and the pseudo-distance barrier adds the resulting dS/dt to its rows
(docs/moving-obstacles.md), so S stays at its bound (a 5 mm margin) while the ball comes down
onto the arm.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import rerun as rr

import taskqp
from taskqp.constraints import (
    JointAccelerationLimits,
    JointPositionLimits,
    JointVelocityLimits,
    PseudoDistance,
)
from taskqp.tasks import AdaptiveGain, Damping, DynamicRepulsion, Posture, Tracking

DT = 0.001  # [s] a 1 kHz loop
DURATION = 3.0  # [s]


def make_stack() -> taskqp.Stack:
    """The default stack of tasks/qp.py, written out."""
    tracking = Tracking(gain=AdaptiveGain(k=(400, 400, 400), k0=(50, 50, 50)),
                        repulsion=DynamicRepulsion(beta=2.0, scale=0.05, threshold=3.0))
    return taskqp.Stack(
        levels=[[tracking, Damping(weight=1e-3)], [Posture(target="initial", gain=1.0)]],
        constraints=[PseudoDistance(margin=0.005, activation=3.0, points=5),
                     JointPositionLimits(), JointVelocityLimits(),
                     # the robot's own limits: its maker's where taskqp knows them, else what
                     # its joint torques give, at most 50 rad/s^2 (50 on the iiwa14)
                     JointAccelerationLimits(a_max="robot")],
        guard=taskqp.OutputGuard(a_max="robot"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--view", action="store_true", help="stream to a Rerun viewer too")
    ap.add_argument("--out", default="out/live_loop.rrd")
    args = ap.parse_args()

    robot = taskqp.load_robot("iiwa14", link_radius=0.03)
    world = taskqp.World([taskqp.sphere("ball", (0.1, 0.3, 0.75), 0.03),
                          taskqp.sphere("post", (0.3, 0.0, 0.4), 0.03)])
    ctrl = taskqp.Controller(make_stack(), robot, world, dt=DT)
    circle = taskqp.Circle(center=(0.2, 0.3, 0.6), radius=0.1, period=3.0)

    rr.init("taskqp_live_loop")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    rr.save(args.out)
    if args.view:
        rr.spawn(connect=False)
        rr.connect_grpc()

    q = np.array([-0.1639, 0.7263, 1.2648, 2.0117, -0.8201, -2.0944, -1.4991])
    # every kernel a cycle can call, compiled (or loaded from numba's cache) before the loop
    ctrl.warm_up(q, target=circle)
    worst_S, worst_err, statuses = math.inf, 0.0, {}
    # the S bound that keeps the 5 mm margin for these spheres and links (the same for all)
    bound = float(ctrl.stack.constraints[0].pair_bounds(ctrl.state.field).min())
    for k in range(int(DURATION / DT)):
        t = k * DT
        # the ball comes down onto the circle and goes back up (a person's hand, say)
        z = 0.675 + 0.075 * math.cos(2 * math.pi * t / DURATION)
        vz = -0.075 * 2 * math.pi / DURATION * math.sin(2 * math.pi * t / DURATION)
        world.set_pose("ball", (0.1, 0.3, z), linear=(0.0, 0.0, vz))

        res = ctrl.step(q, t, target=circle)  # one call a cycle: the command and its status
        q = pin.integrate(robot.model, q, res.qdot * DT)  # your robot does this part

        worst_S = min(worst_S, float(res.S_min.min()))
        worst_err = max(worst_err, float(np.linalg.norm(res.x_d - res.x_ee)))
        statuses[res.status] = statuses.get(res.status, 0) + 1
        if k % 20 == 0:  # 50 Hz is plenty for a viewer; one rr.log costs tens of microseconds
            rr.set_time("sim_time", duration=t)
            rr.log("world/ee", rr.Points3D([res.x_ee], radii=0.01))
            rr.log("world/ball", rr.Points3D([world.pose("ball")[0]], radii=0.03))
            rr.log("plots/min_S", rr.Scalars(res.S_min))
            rr.log("plots/cycle_us", rr.Scalars([1e6 * res.time]))
    rr.disconnect()
    print(f"live loop: {k + 1} cycles, smallest S {worst_S:.4f} (bound {bound:.4f}: a 5 mm "
          f"margin), largest tracking "
          f"error {1e3 * worst_err:.1f} mm, statuses {statuses}; wrote {args.out}")


if __name__ == "__main__":
    main()
