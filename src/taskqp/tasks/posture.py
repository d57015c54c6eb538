"""Posture and damping regularisation in joint space."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..checks import real
from ..errors import ConfigError
from ..kernels import kernel
from .base import Task, TaskTerm

if TYPE_CHECKING:
    from ..state import CycleState


@dataclass
class Posture(Task):
    """Pull the joints towards a target posture: q_dot ~ gain * (q_ref - q), per joint scaled
    by 1 / range so that every joint counts alike.

    Attributes:
        target: ``"center"`` (middle of the joint range), ``"initial"`` (the run's start
            configuration, ``state.q_start``: the first one the
            controller saw) or an explicit (nq,) posture [rad].
        gain: [1/s].
        weight: weight inside its priority level.
    """

    target: Literal["center", "initial"] | ArrayLike = "center"
    gain: float = 1.0
    weight: float = 1.0

    trusted = True
    pair_reach = -math.inf  # never reads state.pairs

    def __post_init__(self) -> None:
        self._robot: object = None  # what _q_ref, _scale and _A were computed for
        if isinstance(self.target, str) and self.target not in ("center", "initial"):
            raise ConfigError("Posture.target", self.target, "'center', 'initial' or a posture")
        if not isinstance(self.target, str):
            try:
                t = np.asarray(self.target, dtype=float)
            except (TypeError, ValueError):
                raise ConfigError("Posture.target", self.target,
                                  "'center', 'initial' or joint positions [rad]") from None
            if t.ndim != 1 or not np.all(np.isfinite(t)):
                raise ConfigError("Posture.target", self.target, "finite joint positions [rad]")
        real("Posture.gain", self.gain, "a finite rate >= 0 [1/s]", ge=0.0)

    def prepare(self, state: CycleState) -> None:
        """The reference posture, the joints' scales and the rows, for the state's robot."""
        self._constants(state)

    def _constants(self, state: CycleState) -> None:
        robot = state.robot
        if self._robot is robot:  # once per robot
            return
        if isinstance(self.target, str) and self.target == "center":
            lo, hi = robot.q_lower, robot.q_upper
            self._q_ref: NDArray[np.float64] | None = np.where(np.isfinite(lo + hi),
                                                               0.5 * (lo + hi), 0.0)
        elif isinstance(self.target, str):
            self._q_ref = None  # the controller's start configuration, read every cycle
        else:
            q_ref = np.asarray(self.target, dtype=float)
            if q_ref.shape != (robot.nq,):
                raise ConfigError("Posture.target", self.target,
                                  f"{robot.nq} joint positions for {robot.name!r}")
            self._q_ref = q_ref
        span = robot.q_upper - robot.q_lower
        self._scale = np.where(np.isfinite(span) & (span > 0), 1.0 / span, 1.0)
        self._A = np.diag(self._scale)
        self._A.flags.writeable = False
        self._robot = robot

    def compute(self, state: CycleState) -> TaskTerm:
        """The base's rows, b = -gain e, in one kernel for this class itself outside a strict
        controller (a subclass's own methods take the base's path, the twin:
        tests/tasks/test_posture.py)."""
        if type(self) is not Posture or state.read_only:
            return super().compute(state)
        self._constants(state)
        q_ref = state.q_start if self._q_ref is None else self._q_ref
        return TaskTerm(self._A, _pull(state.q, q_ref, self._scale, float(self.gain)))

    def compute_error(self, state: CycleState) -> NDArray[np.float64]:
        """(q - q_ref) / range (nq,), every joint counted alike."""
        self._constants(state)
        q_ref = state.q_start if self._q_ref is None else self._q_ref
        return self._scale * (state.q - q_ref)

    def compute_jacobian(self, state: CycleState) -> NDArray[np.float64]:
        self._constants(state)
        return self._A


@dataclass
class Damping(Task):
    """Small joint velocities: q_dot ~ 0, a regulariser.

    With a small weight beside other tasks it keeps their level from using large joint motions
    for tiny gains; it reserves nothing for the levels below (``regularizer = True``). Alone as
    the lowest level it selects the minimum-norm solution, as the pseudo-inverse does.
    """

    weight: float = 1.0
    regularizer = True
    trusted = True
    pair_reach = -math.inf  # never reads state.pairs

    def __post_init__(self) -> None:
        self._eye: NDArray[np.float64] | None = None
        self._zero: NDArray[np.float64] | None = None

    def compute_error(self, state: CycleState) -> None:
        return None  # a velocity task: q_dot ~ 0

    def prepare(self, state: CycleState) -> None:
        """The rows, for the state's robot."""
        self.compute_jacobian(state)

    def compute_jacobian(self, state: CycleState) -> NDArray[np.float64]:
        nv = state.robot.nv
        A = self._eye
        if A is None or A.shape[1] != nv:  # the same rows every cycle: made once
            A = self._eye = np.eye(nv)
            A.flags.writeable = False
            self._zero = np.zeros(nv)
            self._zero.flags.writeable = False
        return A

    def compute_feedforward(self, state: CycleState) -> NDArray[np.float64] | None:
        return self._zero  # q_dot ~ 0 (made once with the Jacobian)

    def compute(self, state: CycleState) -> TaskTerm:
        """The base's rows (I, 0), made once, for this class itself outside a strict
        controller."""
        if type(self) is not Damping or state.read_only:
            return super().compute(state)
        A = self.compute_jacobian(state)
        return TaskTerm(A, self._zero)  # type: ignore[arg-type]


@kernel
def _pull(q, q_ref, scale, gain):
    """b = -gain e (n,) with e = scale (q - q_ref), Posture's error, in the base's order of
    operations (the same numbers as Task.compute's)."""
    b = np.empty(q.shape[0])
    for j in range(q.shape[0]):
        b[j] = -gain * (scale[j] * (q[j] - q_ref[j]))
    return b
