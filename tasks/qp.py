"""The default controller: a strict two-level QP.

Level 1 tracks the reference (feed-forward, error feedback, dynamic repulsion on the end
effector) with a little joint damping; level 2 spends the remaining freedom on staying near the
start posture. The pseudo-distance (eq. 11), self-collision and the joint position, velocity
and acceleration limits are hard constraints; the acceleration limits are the robot's own
(``a_max="robot"``): its maker's where taskqp knows them, else what its joint torques give,
at most 50 rad/s^2 (taskqp.acceleration).
Why these numbers: docs/tuning.md.
"""

from taskqp import OutputGuard, Stack
from taskqp.constraints import (
    JointAccelerationLimits,
    JointPositionLimits,
    JointVelocityLimits,
    PseudoDistance,
    SelfCollision,
)
from taskqp.tasks import AdaptiveGain, Damping, DynamicRepulsion, Posture, Tracking

# the warning zone: the paper's d_pm read as a bound on S (S = 3 is a 0.06 m clearance
# between its spheres and links; docs/paper-notes.md). A controller setting, not the world's.
D_PM = 3.0
# the robot's own acceleration limits, resolved when the controller meets the robot (so a live
# loop's load_stack("qp") gets them too): the Panda's are libfranka's (7.5-20 rad/s^2); the
# UR5's and xArm7's what their torques give against gravity in their worst pose (9-50); the
# iiwa14's torques give more than 50 on every joint, so 50. At 50 on the MuJoCo plant the
# Panda's, UR5's and xArm7's joint loops saturate and the arm no longer does what the barriers
# were solved for (docs/reliability.md); tasks/qp_a50.py is 50 on every joint
A_MAX = "robot"


def stack(scenario):
    tracking = Tracking(
        gain=AdaptiveGain(k=(400, 400, 400), k0=(50, 50, 50)),  # K_e = diag(50 + 400|e|) 1/s
        repulsion=DynamicRepulsion(beta=2.0, scale=0.05, threshold=D_PM),
    )
    return Stack(
        mode="qp",
        solver="daqp",  # or "proxqp", "osqp", ... (docs/benchmarks.md compares them)
        levels=[
            [tracking, Damping(weight=1e-3)],
            [Posture(target="initial", gain=1.0)],
        ],
        constraints=[
            # a 5 mm margin between every link and every obstacle (each pair's bound on S,
            # docs/geometry.md), kept at lambda* and at five points along each link (the ends,
            # quarters and middle: a long link sliding past a steep box, docs/reliability.md)
            PseudoDistance(margin=0.005, activation=D_PM, gain=50.0, points=5),
            # 10 mm between the robot's own capsules (the pairs robot.self_pairs checks: not
            # neighbours, not disabled by its SRDF), rows for pairs closer than 8 cm
            SelfCollision(margin=0.01, activation=0.08, gain=50.0),
            # 2 mrad inside each position limit, for a real cell: its joints overshoot a
            # command that stops them (0.4 mrad on the MuJoCo plant) and its encoders are noisy
            # (1 mrad in the realistic cell; docs/reliability.md, "Faults")
            # and braked at 0.7 of the acceleration limit; within 2 mrad past a limit (as far as
            # encoder noise puts a measured joint) it is braked at a_max, not stopped at once
            JointPositionLimits(gain=20.0, margin=0.002, a_max=A_MAX, tolerance=0.002),
            JointVelocityLimits(),
            JointAccelerationLimits(a_max=A_MAX),
        ],
        guard=OutputGuard(a_max=A_MAX, position_tolerance=0.002),
    )
