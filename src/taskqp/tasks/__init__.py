"""Tasks: least-squares objectives on the joint velocity (one module each)."""

from .base import Task, TaskTerm
from .frame_pose import FramePoseTask, OrientationTask
from .link_avoidance import LinkAvoidance
from .posture import Damping, Posture
from .repulsion import DynamicRepulsion
from .tracking import AdaptiveGain, Tracking, constant_gain

__all__ = [
    "AdaptiveGain",
    "constant_gain",
    "Damping",
    "DynamicRepulsion",
    "FramePoseTask",
    "LinkAvoidance",
    "OrientationTask",
    "Posture",
    "Task",
    "TaskTerm",
    "Tracking",
]
