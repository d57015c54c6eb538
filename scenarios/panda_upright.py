"""A Franka Panda carries its tool upright round a horizontal circle (the panda_shelf circle,
radius 0.1 m in 4 s, without its obstacles), with a ball above the path that the elbow passes
within its margin. Run it with ``--tasks qp_pose`` (the default stack with the tool's
orientation held): the hand keeps its start orientation within 0.2 degrees while tracking; with
the default stack, which tracks the position alone, the hand turns by 18 degrees as the arm
swings round (tests/test_pose_scenario.py; metrics.json's ``ee_orientation_drift``)."""

import numpy as np

from taskqp import Circle, Scenario, load_robot, sphere


def scenario() -> Scenario:
    return Scenario(
        name="panda_upright",
        robot=load_robot("panda"),
        q0=[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],  # hand tcp at (0.307, 0, 0.487)
        obstacles=[sphere("ball", (0.30, 0.25, 0.75), 0.04)],
        reference=Circle(center=(0.407, 0.0, 0.487), radius=0.1, period=4.0, theta0=np.pi),
        dt=0.001,
        duration=4.0,
    )
