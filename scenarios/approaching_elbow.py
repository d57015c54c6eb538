"""A ball driven at the iiwa14's elbow while the end effector holds its pose (run with
``--tasks qp_pose``, the default stack with the tool's orientation held). The ball (r = 0.05 m)
comes at 0.15 m/s along the line from the shoulder-wrist axis through the elbow and stops where
the elbow was; with position and orientation fixed the arm has one joint of freedom left, its
elbow's swing about that axis, and gives way with it: the end effector stays within a few
millimetres (tests/test_pose_scenario.py, docs/scenarios.md)."""

import numpy as np

from taskqp import Line, Scenario, constant_velocity, load_robot, sphere

Q0 = [-0.1639, 0.7263, 1.2648, 2.0117, -0.8201, -2.0944, -1.4991]  # the moving_sphere start
SHOULDER, ELBOW, WRIST = (np.array([0.0, 0.0, 0.36]), np.array([0.275, -0.046, 0.674]),
                          np.array([0.3, 0.3, 0.474]))  # joints 2, 4, 6 at Q0 [m]
SPEED = 0.15  # [m/s]


def scenario() -> Scenario:
    axis = (WRIST - SHOULDER) / np.linalg.norm(WRIST - SHOULDER)
    radial = ELBOW - SHOULDER - ((ELBOW - SHOULDER) @ axis) * axis
    out = radial / np.linalg.norm(radial)  # from the axis out through the elbow
    start, stop = ELBOW + 0.3 * out, ELBOW - 0.02 * out  # stops just past where the elbow was
    travel = float(np.linalg.norm(stop - start)) / SPEED
    hold = (0.3, 0.3, 0.6)  # the end effector at Q0
    return Scenario(
        name="approaching_elbow",
        robot=load_robot("iiwa14", link_radius=0.03),
        q0=Q0,
        reference=Line(start=hold, goal=hold, duration=1.0),
        obstacles=[sphere("ball", start, 0.05)],
        motions={"ball": constant_velocity(start, -SPEED * out, t0=0.2, t1=0.2 + travel)},
        dt=0.001,
        duration=3.0,
    )
