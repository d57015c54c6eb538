"""Constraints of the QP mode (one module each)."""

from .base import Barrier, Constraint
from .joint_acceleration_limit import JointAccelerationLimits
from .joint_jerk_limit import JointJerkLimits
from .joint_position_limit import JointPositionLimits
from .joint_velocity_limit import JointVelocityLimits
from .pseudo_distance import PseudoDistance
from .self_collision import SelfCollision

__all__ = ["Barrier", "Constraint", "JointAccelerationLimits", "JointJerkLimits",
           "JointPositionLimits", "JointVelocityLimits", "PseudoDistance", "SelfCollision"]
