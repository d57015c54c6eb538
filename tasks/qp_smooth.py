"""The default stack (tasks/qp.py) with a jerk limit: no joint's commanded acceleration changes
by more than 5000 rad/s^3 (libfranka's limit on the Panda and FR3) from one cycle to the next.
The limit yields to every barrier and hard limit: where one needs a faster change, the cycle
is counted (jerk relaxed_cycles in metrics.json; docs/smooth-commands.md)."""

import dataclasses

from taskqp import load_stack
from taskqp.constraints import JointJerkLimits


def stack(scenario):
    base = load_stack("qp", scenario)
    return dataclasses.replace(base, name="qp_smooth",
                               constraints=[*base.constraints, JointJerkLimits(j_max=5000.0)])
