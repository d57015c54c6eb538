"""A scenario: the world a stack runs in (robot, start, obstacles, reference, timing)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .errors import ConfigError
from .geometry import Hyperquadric
from .reference import Reference
from .robot import RobotModel


@dataclass
class Scenario:
    """Everything about the world, nothing about the controller.

    Attributes:
        name: label in metrics and the recording.
        robot: the robot model (with its link capsules).
        q0: (nq,) start configuration [rad].
        obstacles: the obstacles.
        reference: end-effector reference x_d(t), xd_dot(t).
        dt: control period [s].
        duration: length of the run [s].
        threshold: the paper's d_pm as a bound on S (3 = a 0.06 m clearance for the paper's
            spheres); stacks read it for their activation zones, metrics for "activation".
    """

    name: str
    robot: RobotModel
    q0: NDArray[np.float64]
    obstacles: list[Hyperquadric] = field(default_factory=list)
    reference: Reference | None = None
    dt: float = 1e-3
    duration: float = 3.0
    threshold: float = 3.0

    def __post_init__(self) -> None:
        q0 = np.asarray(self.q0, dtype=float)
        if q0.shape != (self.robot.nq,):
            raise ConfigError("q0", self.q0, f"{self.robot.nq} joint positions for "
                              f"{self.robot.name!r}")
        if not np.all(np.isfinite(q0)):
            raise ConfigError("q0", self.q0, "finite joint positions")
        self.q0 = q0
        if self.reference is None:
            raise ConfigError("reference", None, "an end-effector reference (e.g. Circle)")
        for name, v in (("dt", self.dt), ("duration", self.duration)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(name, v, "a positive number of seconds")
        if self.dt > self.duration:
            raise ConfigError("dt", self.dt, f"at most duration = {self.duration} s")
        names = [o.name for o in self.obstacles]
        if len(set(names)) != len(names):
            raise ConfigError("obstacles", names, "distinct obstacle names")

    @property
    def steps(self) -> int:
        return int(round(self.duration / self.dt))
