"""How an obstacle moves: a motion maps time to a pose and a twist.

A motion is any callable ``m(t) -> (position (3,) [m], rotation (3, 3), linear (3,) [m/s],
angular (3,) [rad/s])``, world frame. A user's loop sets poses itself (``World.set_pose``);
a scenario names a motion per obstacle and the simulation sets it every cycle.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .checks import numbers
from .errors import ConfigError

Pose = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


class Motion(Protocol):
    def __call__(self, t: float) -> Pose:
        """(position, rotation, linear, angular) at time t [s]."""
        ...


@dataclass(frozen=True)
class ConstantVelocity:
    """Start at ``start`` with ``rotation`` and move at ``velocity`` [m/s], turning at
    ``angular`` [rad/s] (both constant, world frame) from ``t0`` [s] until ``t1`` [s] (still
    before t0 and, where it stopped, after t1)."""

    start: NDArray[np.float64]
    velocity: NDArray[np.float64]
    rotation: NDArray[np.float64] = field(default_factory=lambda: np.eye(3))
    angular: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    t0: float = 0.0
    t1: float = float("inf")

    def __post_init__(self) -> None:
        if not (isinstance(self.t1, (int, float)) and self.t1 >= self.t0):
            raise ConfigError("ConstantVelocity.t1", self.t1, f"a time >= t0 = {self.t0} [s]")
        for name, shape in (("start", (3,)), ("velocity", (3,)), ("rotation", (3, 3)),
                            ("angular", (3,))):
            unit = {"start": "m", "velocity": "m/s", "angular": "rad/s"}.get(name, "")
            object.__setattr__(self, name, numbers(f"ConstantVelocity.{name}",
                                                   getattr(self, name), shape, unit))

    def __call__(self, t: float) -> Pose:
        s = min(max(t - self.t0, 0.0), self.t1 - self.t0)
        moving = self.t0 <= t < self.t1
        R = pin.exp3(self.angular * s) @ self.rotation
        v = self.velocity if moving else np.zeros(3)
        w = self.angular if moving else np.zeros(3)
        return self.start + self.velocity * s, R, v.copy(), w.copy()


def constant_velocity(start: ArrayLike, velocity: ArrayLike, **kw: object) -> ConstantVelocity:
    """A :class:`ConstantVelocity` motion."""
    return ConstantVelocity(np.asarray(start, float), np.asarray(velocity, float), **kw)  # type: ignore[arg-type]
