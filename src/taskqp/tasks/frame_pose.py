"""Full frame tasks: a frame's pose (position and orientation) or its orientation alone.

For a frame with world placement T(q) and a target T*, the error is the body-frame logarithm

    e = log6(T*^-1 T(q))  (6,: linear then angular),    de/dq = Jlog6(T*^-1 T) J_local(q),

with J_local the frame's Jacobian in its own frame (Pinocchio's LOCAL: a right perturbation
T exp(J dq)). The orientation task is the rotational part alone, e = log3(R*^T R(q)),
de/dq = Jlog3(R*^T R) J_local,ω. Both decay at their own gains (feedback -K e), as Pink's and
mink's frame tasks do; tests/tasks/test_jacobians.py holds both Jacobians to finite
differences. The target is a pose (or a rotation), or ``"initial"``: the frame's pose at the
controller's start configuration, held. A loop that moves the target sets ``task.target``
between cycles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..checks import numbers, real
from ..errors import ConfigError
from .base import Task

if TYPE_CHECKING:
    from ..state import CycleState


def _target_pose(task: Any, state: CycleState) -> pin.SE3:
    """The target placement: an explicit one, or the frame's at the controller's start
    (computed once per start configuration)."""
    target = task.target
    if isinstance(target, str):
        start = state.q_start
        cached = task._start
        if cached is None or cached[0] is not start or not np.array_equal(cached[1], start):
            robot = state.robot
            data = robot.model.createData()  # its own: the cycle's data must stay as it is
            pin.framesForwardKinematics(robot.model, data, start)
            M = data.oMf[robot.frame_id(task._frame_name(state))].copy()
            task._start = (start, start.copy(), M)
            return M
        return cached[2]
    return target


@dataclass
class FramePoseTask(Task):
    """Track a frame's pose (position and orientation).

    Attributes:
        frame: a model frame's name (None: the robot's end-effector frame).
        target: a ``pinocchio.SE3`` in the world frame, or ``"initial"``.
        position_gain: feedback gain of the translation [1/s].
        orientation_gain: feedback gain of the rotation [1/s].
        weight: weight inside its priority level.
    """

    frame: str | None = None
    target: Any = "initial"
    position_gain: float = 10.0
    orientation_gain: float = 10.0
    weight: float = 1.0
    trusted = True
    pair_reach = -math.inf  # never reads state.pairs

    def __post_init__(self) -> None:
        if isinstance(self.target, str) and self.target != "initial":
            raise ConfigError("FramePoseTask.target", self.target, "'initial' or a pinocchio.SE3")
        if not isinstance(self.target, (str, pin.SE3)):
            raise ConfigError("FramePoseTask.target", self.target, "'initial' or a pinocchio.SE3")
        kp = real("FramePoseTask.position_gain", self.position_gain, "a finite gain >= 0 [1/s]",
                  ge=0.0)
        ko = real("FramePoseTask.orientation_gain", self.orientation_gain,
                  "a finite gain >= 0 [1/s]", ge=0.0)
        self._gains = np.array([kp] * 3 + [ko] * 3)
        self._start: tuple[NDArray[np.float64], NDArray[np.float64], pin.SE3] | None = None

    def _frame_name(self, state: CycleState) -> str:
        return self.frame or state.robot.ee_frame

    def _relative(self, state: CycleState) -> pin.SE3:
        """T*^-1 T, once a cycle (the error and the Jacobian both use it)."""
        return state.memo(self, lambda s: _target_pose(self, s).actInv(
            s.frame_placement(self._frame_name(s))))

    def compute_error(self, state: CycleState) -> NDArray[np.float64]:
        """log6(T*^-1 T) (6,): [m] then [rad], in the frame."""
        return np.asarray(pin.log6(self._relative(state)).vector, dtype=float)

    def compute_jacobian(self, state: CycleState) -> NDArray[np.float64]:
        J = state.frame_jacobian(self._frame_name(state), world_aligned=False)
        return np.ascontiguousarray(pin.Jlog6(self._relative(state)) @ J)

    def compute_feedback(self, state: CycleState, error: NDArray[np.float64]
                         ) -> NDArray[np.float64]:
        return -self._gains * error


@dataclass
class OrientationTask(Task):
    """Hold or track a frame's orientation, leaving its position free.

    Attributes:
        frame: a model frame's name (None: the robot's end-effector frame).
        target: a (3, 3) rotation in the world frame, or ``"initial"``.
        gain: feedback gain [1/s].
        weight: weight inside its priority level.
    """

    frame: str | None = None
    target: Any = "initial"
    gain: float = 10.0
    weight: float = 1.0
    trusted = True
    pair_reach = -math.inf  # never reads state.pairs

    def __post_init__(self) -> None:
        if isinstance(self.target, str):
            if self.target != "initial":
                raise ConfigError("OrientationTask.target", self.target,
                                  "'initial' or a 3x3 rotation")
            self._R: NDArray[np.float64] | None = None
        else:
            R = numbers("OrientationTask.target", self.target, (3, 3))
            if not np.allclose(R @ R.T, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
                raise ConfigError("OrientationTask.target", self.target, "a 3x3 rotation")
            self._R = R
        real("OrientationTask.gain", self.gain, "a finite gain >= 0 [1/s]", ge=0.0)
        self._start: tuple[NDArray[np.float64], NDArray[np.float64], pin.SE3] | None = None

    def _frame_name(self, state: CycleState) -> str:
        return self.frame or state.robot.ee_frame

    def _relative(self, state: CycleState) -> NDArray[np.float64]:
        """R*^T R, once a cycle (the error and the Jacobian both use it)."""
        return state.memo(self, self._compute_relative)

    def _compute_relative(self, state: CycleState) -> NDArray[np.float64]:
        R_t = self._R if self._R is not None else _target_pose(self, state).rotation
        return R_t.T @ state.frame_placement(self._frame_name(state)).rotation

    def compute_error(self, state: CycleState) -> NDArray[np.float64]:
        """log3(R*^T R) (3,) [rad], in the frame."""
        return np.asarray(pin.log3(self._relative(state)), dtype=float)

    def compute_jacobian(self, state: CycleState) -> NDArray[np.float64]:
        J = state.frame_jacobian(self._frame_name(state), world_aligned=False)[3:]
        return np.ascontiguousarray(pin.Jlog3(self._relative(state)) @ J)
