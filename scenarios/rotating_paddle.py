"""A rotating, non-spherical obstacle: a box-like hyperquadric paddle (semi-axes 0.16 x 0.025 x
0.04 m, exponents 3) turns about the vertical at 1.5 rad/s beside the iiwa14's circle, its tip
sweeping across the path of the end effector and the forearm. Its surface moves by the
rotation alone (its centre is still), so the barrier's dS/dt comes from w x (p - c)
(docs/moving-obstacles.md): with it the default stack keeps its margin; with
``--set PseudoDistance.moving=False`` it loses it (tests/test_moving.py)."""

import numpy as np

from taskqp import Circle, Hyperquadric, Scenario, constant_velocity, load_robot

CENTER = (0.2, 0.62, 0.6)  # [m]: 0.22 m beyond the far side of the circle
SPIN = (0.0, 0.0, 1.5)  # [rad/s]


def scenario() -> Scenario:
    paddle = Hyperquadric("paddle", CENTER, (0.16, 0.025, 0.04), exponents=(3, 3, 3))
    return Scenario(
        name="rotating_paddle",
        robot=load_robot("iiwa14", link_radius=0.03),
        q0=[-0.1639, 0.7263, 1.2648, 2.0117, -0.8201, -2.0944, -1.4991],
        reference=Circle(center=(0.2, 0.3, 0.6), radius=0.1, period=3.0, timing="smooth"),
        obstacles=[paddle],
        motions={"paddle": constant_velocity(CENTER, np.zeros(3), angular=SPIN)},
        dt=0.001,
        duration=3.0,
    )
