"""Escape that is physically impossible: a ball (r = 0.05 m) thrown at 3 m/s at the iiwa14's
forearm while its end effector holds still. The arm's joints reach at most 1.3 to 2.4 rad/s
and the default stack's 50 rad/s^2: no command within those limits retreats the forearm as fast
as the ball comes, so the pseudo-distance barrier cannot be met. Those cycles are counted as
"unavoidable" in metrics.json (apart from controller failures); the ladder sends the best
retreat the limits allow, the run never crashes, and a contact that follows them is reported as
such (docs/moving-obstacles.md)."""

import numpy as np

from taskqp import Line, Scenario, constant_velocity, load_robot, sphere

Q0 = [-0.1639, 0.7263, 1.2648, 2.0117, -0.8201, -2.0944, -1.4991]  # the moving_sphere start
ELBOW = np.array([0.2875, 0.127, 0.574])  # the middle of the forearm (link 5) at Q0 [m]
SPEED = 3.0  # [m/s]
DIRECTION = np.array([-1.0, 0.0, 0.0])  # thrown along -x, from 0.6 m beyond the forearm


def scenario() -> Scenario:
    start = ELBOW - 0.6 * DIRECTION
    hold = (0.3, 0.3, 0.6)  # the end effector at Q0
    return Scenario(
        name="thrown_ball",
        robot=load_robot("iiwa14", link_radius=0.03),
        q0=Q0,
        reference=Line(start=hold, goal=hold, duration=1.0),
        obstacles=[sphere("ball", start, 0.05)],
        motions={"ball": constant_velocity(start, SPEED * DIRECTION)},
        dt=0.001,
        duration=0.8,
    )
