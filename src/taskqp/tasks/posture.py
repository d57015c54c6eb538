"""Posture and damping regularisation in joint space."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ConfigError
from ..frame import Frame
from .base import Task, TaskTerm


@dataclass
class Posture(Task):
    """Pull the joints towards a target posture: q_dot ~ gain * (q_ref - q), per joint scaled
    by 1 / range so that every joint counts alike.

    Attributes:
        target: ``"center"`` (middle of the joint range), ``"initial"`` (the run's start
            configuration, ``frame.q0``) or an explicit (nq,) posture [rad].
        gain: [1/s].
        weight: weight inside its priority level.
    """

    target: Literal["center", "initial"] | ArrayLike = "center"
    gain: float = 1.0
    weight: float = 1.0

    def __post_init__(self) -> None:
        self._frame: Frame | None = None  # what _q_ref, _scale and _A were computed for
        if isinstance(self.target, str) and self.target not in ("center", "initial"):
            raise ConfigError("Posture.target", self.target, "'center', 'initial' or a posture")

    def compute(self, frame: Frame) -> TaskTerm:
        robot = frame.robot
        if self._frame is not frame:  # once per run (a run has one frame)
            self._frame = frame
            if isinstance(self.target, str) and self.target == "center":
                lo, hi = robot.q_lower, robot.q_upper
                self._q_ref = np.where(np.isfinite(lo + hi), 0.5 * (lo + hi), 0.0)
            elif isinstance(self.target, str):
                self._q_ref = frame.q0 if frame.q0 is not None else frame.q.copy()
            else:
                self._q_ref = np.asarray(self.target, dtype=float)
            span = robot.q_upper - robot.q_lower
            self._scale = np.where(np.isfinite(span) & (span > 0), 1.0 / span, 1.0)
            self._A = np.diag(self._scale)
        b = self._scale * self.gain * (self._q_ref - frame.q)
        return TaskTerm(self._A, b)


@dataclass
class Damping(Task):
    """Small joint velocities: q_dot ~ 0, a regulariser.

    With a small weight beside other tasks it keeps their level from using large joint motions
    for tiny gains; it reserves nothing for the levels below (``regularizer = True``). Alone as
    the lowest level it selects the minimum-norm solution, as the pseudo-inverse does.
    """

    weight: float = 1.0
    regularizer: bool = True

    def __post_init__(self) -> None:
        self._term: TaskTerm | None = None

    def compute(self, frame: Frame) -> TaskTerm:
        nv = frame.robot.nv
        term = self._term
        if term is None or term.A.shape[1] != nv:  # the same rows every cycle: made once
            A, b = np.eye(nv), np.zeros(nv)
            A.flags.writeable = b.flags.writeable = False
            term = self._term = TaskTerm(A, b)
        return term
