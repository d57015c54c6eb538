"""Traditional null-space avoidance, eq. 14:

    q_dot = J^+ x_dot + (J0 N)^+ (x0_dot - J0 J^+ x_dot)

Level 1 tracks the reference's velocity (no error feedback, as printed); level 2 moves the link
point closest to any obstacle away from it (eq. 23) while S is below the threshold.
"""

from taskqp import Stack
from taskqp.tasks import LinkAvoidance, Tracking, constant_gain

# the warning zone: the paper's d_pm read as a bound on S (S = 3 is a 0.06 m clearance
# between its spheres and links; docs/paper-notes.md). A controller setting, not the world's.
D_PM = 3.0


def stack(scenario):
    return Stack(
        mode="projection",
        guard=None,  # the paper ignores joint limits: reproduce it without the output guard
        levels=[
            [Tracking(gain=constant_gain(0.0))],  # x_dot = xd_dot
            [LinkAvoidance(threshold=D_PM, v_max=0.1)],  # x0_dot, eq. 23
        ],
    )
