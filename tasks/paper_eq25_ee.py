"""Eq. 25 in its coherent reading: the repulsion Delta x_adj moves the end-effector reference.

    q_dot = J^+ (xd_dot + K_e e + Delta x_adj) + (J0 N)^+ (x0_dot - J0 q_dot_1)

with q_dot_1 the first term (exact recursive null-space projection) and K_e of eq. 28.
"""

from taskqp import Stack
from taskqp.tasks import AdaptiveGain, DynamicRepulsion, LinkAvoidance, Tracking

# the warning zone: the paper's d_pm read as a bound on S (S = 3 is a 0.06 m clearance
# between its spheres and links; docs/paper-notes.md). A controller setting, not the world's.
D_PM = 3.0


def stack(scenario):
    repulsion = DynamicRepulsion(beta=2.0, scale=0.05, threshold=D_PM, max_speed=1.5)
    return Stack(
        mode="projection",
        guard=None,  # the paper ignores joint limits: reproduce it without the output guard
        levels=[
            [Tracking(gain=AdaptiveGain(k=(400, 400, 0), k0=(0, 0, 1)), repulsion=repulsion)],
            [LinkAvoidance(threshold=D_PM, v_max=0.1)],
        ],
    )
