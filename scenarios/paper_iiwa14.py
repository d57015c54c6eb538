"""Section IV of Yang et al. (IEEE Access 2022): a KUKA LBR iiwa 14 R820 tracks a circle among
three spheres.

Circle (eq. 27): centre (0.2, 0.3, 0.6), radius 0.1 m, one turn in 3 s, starting at
(0.3, 0.3, 0.6). Spheres of radius r_obs = 0.03 m; links of radius r_i = 0.03 m, so
R_s = 0.06 m (eq. 2). d_pm = 3 read as a bound on S (S = 3 <=> 0.06 m clearance).
"""

from taskqp import Circle, Scenario, load_robot, sphere


def scenario() -> Scenario:
    return Scenario(
        name="paper_iiwa14",
        robot=load_robot("iiwa14", link_radius=0.03),  # r_i
        q0=[-0.1639, 0.7263, 1.2648, 2.0117, -0.8201, -2.0944, -1.4991],
        obstacles=[
            sphere("obstacle_1", center=(0.3, 0.0, 0.4), radius=0.03),
            sphere("obstacle_2", center=(0.0, 0.1, 0.6), radius=0.03),
            sphere("obstacle_3", center=(0.1, 0.3, 0.6), radius=0.03),  # on the circle
        ],
        reference=Circle(center=(0.2, 0.3, 0.6), radius=0.1, period=3.0, timing="smooth"),
        dt=0.001,
        duration=3.0,
    )
