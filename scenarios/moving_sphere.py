"""The paper's iiwa14 and circle with one sphere that moves: it crosses the circle along -y at
0.3 m/s, through the path of the end effector. The default stack keeps its margin because its
pseudo-distance barrier knows the sphere's velocity (docs/moving-obstacles.md); with
``--set PseudoDistance.moving=False`` the same stack comes closer than its margin."""

from taskqp import Circle, Scenario, constant_velocity, load_robot, sphere

START = (0.2, 0.75, 0.6)  # [m]: beyond the circle (centre (0.2, 0.3, 0.6), radius 0.1)
VELOCITY = (0.0, -0.3, 0.0)  # [m/s]


def scenario() -> Scenario:
    return Scenario(
        name="moving_sphere",
        robot=load_robot("iiwa14", link_radius=0.03),
        q0=[-0.1639, 0.7263, 1.2648, 2.0117, -0.8201, -2.0944, -1.4991],
        reference=Circle(center=(0.2, 0.3, 0.6), radius=0.1, period=3.0, timing="smooth"),
        obstacles=[sphere("ball", START, 0.03)],
        motions={"ball": constant_velocity(START, VELOCITY)},
        dt=0.001,
        duration=3.0,
    )
