"""The default stack (tasks/qp.py) with the tool's orientation held: level 1 also keeps the
end-effector frame at its start orientation (an OrientationTask, log3 error at 10 1/s), so a
7-joint arm tracks the position and holds the rotation exactly, with one joint of freedom left
for the posture level. The same constraints as the default stack."""

import dataclasses

from taskqp import load_stack
from taskqp.tasks import OrientationTask


def stack(scenario):
    base = load_stack("qp", scenario)
    hold = OrientationTask(target="initial", gain=10.0)  # the frame's rotation at q0 [1/s]
    return dataclasses.replace(base, name="qp_pose",
                               levels=[[*base.levels[0], hold], *base.levels[1:]])
