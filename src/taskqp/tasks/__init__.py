"""Tasks: least-squares objectives on the joint velocity (one module each)."""

from .base import Task, TaskTerm
from .link_avoidance import LinkAvoidance
from .posture import Damping, Posture
from .repulsion import DynamicRepulsion
from .tracking import AdaptiveGain, ConstantGain, Tracking

__all__ = [
    "AdaptiveGain",
    "ConstantGain",
    "Damping",
    "DynamicRepulsion",
    "LinkAvoidance",
    "Posture",
    "Task",
    "TaskTerm",
    "Tracking",
]
