"""Eq. 25 exactly as printed (the literal reading):

    q_dot = J^+ (xd_dot + K_e e) + (J0 N)^+ (x_c - J0 J^+ xd_dot),   x_c = x0_dot + Delta x_adj

The repulsion Delta x_adj (eqs. 17-20) enters only the avoidance term, the compensation uses
the feed-forward xd_dot alone, and K_e is eq. 28. When the closest link point is the end
effector (it is, near obstacle 3), J0 N = 0 and the repulsion cannot move the end effector.
"""

from taskqp import Stack
from taskqp.tasks import AdaptiveGain, DynamicRepulsion, LinkAvoidance, Tracking

# the warning zone: the paper's d_pm read as a bound on S (S = 3 is a 0.06 m clearance
# between its spheres and links; docs/paper-notes.md). A controller setting, not the world's.
D_PM = 3.0


def stack(scenario):
    tracking = Tracking(gain=AdaptiveGain(k=(400, 400, 0), k0=(0, 0, 1)))  # eq. 28
    # the field's velocity is the tracking's nominal command xd_dot + K_e e (drive=tracking)
    repulsion = DynamicRepulsion(beta=2.0, scale=0.05, threshold=D_PM, max_speed=1.5,
                                 drive=tracking)
    return Stack(
        mode="projection",
        guard=None,  # the paper ignores joint limits: reproduce it without the output guard
        compensation="feedforward",  # J0 J^+ xd_dot, as printed
        levels=[
            [tracking],
            [LinkAvoidance(threshold=D_PM, v_max=0.1, repulsion=repulsion)],
        ],
    )
