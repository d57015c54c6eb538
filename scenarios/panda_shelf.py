"""A Franka Panda (from example-robot-data, with its collision capsules) tracks a horizontal
circle past a tilted ellipsoid that sits on the path and a box-like hyperquadric (exponents 3)
that the hand and forearm pass under."""

import numpy as np

from taskqp import Circle, Hyperquadric, Scenario, ellipsoid, load_robot


def scenario() -> Scenario:
    tilt = np.pi / 6  # the ellipsoid's long axis, turned 30 degrees about z
    rz = np.array([[np.cos(tilt), -np.sin(tilt), 0], [np.sin(tilt), np.cos(tilt), 0], [0, 0, 1]])
    return Scenario(
        name="panda_shelf",
        robot=load_robot("panda"),
        q0=[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],  # hand tcp at (0.307, 0, 0.487)
        obstacles=[
            ellipsoid("ellipsoid", center=(0.407, 0.1, 0.487), semi_axes=(0.03, 0.02, 0.04),
                      rotation=rz),
            Hyperquadric("box", center=(0.5, -0.12, 0.66), semi_axes=(0.04, 0.04, 0.04),
                         exponents=(3, 3, 3)),
        ],
        reference=Circle(center=(0.407, 0.0, 0.487), radius=0.1, period=4.0, theta0=np.pi),
        dt=0.001,
        duration=4.0,
    )
