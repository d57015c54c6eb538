"""Tasks: least-squares objectives on the joint velocity (one module each)."""

from .base import Task, TaskTerm
from .link_avoidance import LinkAvoidance
from .posture import Damping, Posture
from .repulsion import DynamicRepulsion
from .tracking import AdaptiveGain, Tracking, constant_gain

__all__ = [
    "AdaptiveGain",
    "constant_gain",
    "Damping",
    "DynamicRepulsion",
    "LinkAvoidance",
    "Posture",
    "Task",
    "TaskTerm",
    "Tracking",
]
