"""End-effector references: paths and timing laws.

A reference maps time t [s] to the desired position x_d (3,) [m] and velocity xd_dot (3,) [m/s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .checks import numbers
from .errors import ConfigError
from .kernels import kernel

Timing = Literal["smooth", "constant"]


class Reference(Protocol):
    def __call__(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(x_d (3,) [m], xd_dot (3,) [m/s]) at time t [s]."""
        ...

    def sample(self, ts: NDArray[np.float64]) -> NDArray[np.float64]:
        """Positions (T, 3) at times ts (T,)."""
        ...


def timing_law(tau: float, kind: Timing) -> tuple[float, float]:
    """Phase s(tau) in [0, 1] and ds/dtau for tau = t / T in [0, 1].

    ``"smooth"`` is the quintic 10 tau^3 - 15 tau^4 + 6 tau^5 (zero velocity and acceleration at
    both ends); ``"constant"`` is s = tau (the path starts and stops at full speed).
    """
    tau = min(max(tau, 0.0), 1.0)
    if kind == "constant":
        return tau, 1.0 if tau < 1.0 else 0.0
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    ds = 30.0 * tau**2 * (1.0 - tau) ** 2
    return s, ds


@dataclass(frozen=True)
class Circle:
    """A circle in a plane parallel to xy, travelled once in ``period`` seconds (eq. 27).

    x_d = (O_x + R cos theta, O_y + R sin theta, O_z), theta = theta0 + 2 pi s(t / period).

    Attributes:
        center: (3,) circle centre O_rid [m].
        radius: R_rid [m].
        period: time for one turn [s].
        timing: ``"smooth"`` (default) or ``"constant"`` angular speed.
        theta0: start angle [rad]; 0 starts at center + (R, 0, 0).
    """

    center: NDArray[np.float64]
    radius: float
    period: float
    timing: Timing = "smooth"
    theta0: float = 0.0

    def __post_init__(self) -> None:
        c = numbers("reference.center", self.center, (3,), "m")
        object.__setattr__(self, "center", c)
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise ConfigError("reference.radius", self.radius, "a positive radius [m]")
        if not (math.isfinite(self.period) and self.period > 0):
            raise ConfigError("reference.period", self.period, "a positive duration [s]")
        if self.timing not in ("smooth", "constant"):
            raise ConfigError("reference.timing", self.timing, "'smooth' or 'constant'")

    def __call__(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(x_d (3,) [m], xd_dot (3,) [m/s]) at t [s]: new arrays (one kernel; the
        controller calls this every cycle)."""
        return _circle(float(t), self.center, float(self.radius), float(self.period),
                       float(self.theta0), self.timing == "constant")

    def sample(self, ts: ArrayLike) -> NDArray[np.float64]:
        return np.array([self(float(t))[0] for t in np.asarray(ts)])


@kernel
def _circle(t, center, radius, period, theta0, constant):
    """x_d, xd_dot of eq. 27 with the timing law of :func:`timing_law` (its twin)."""
    tau = min(max(t / period, 0.0), 1.0)
    if constant:
        s, ds = tau, 1.0 if tau < 1.0 else 0.0
    else:
        s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        ds = 30.0 * tau**2 * (1.0 - tau) ** 2
    th = theta0 + 2.0 * math.pi * s  # eq. 27
    w = 2.0 * math.pi * ds / period
    c, sn = math.cos(th), math.sin(th)
    x = np.empty(3)
    v = np.empty(3)
    x[0], x[1], x[2] = center[0] + radius * c, center[1] + radius * sn, center[2]
    v[0], v[1], v[2] = -radius * sn * w, radius * c * w, 0.0
    return x, v


@dataclass(frozen=True)
class Line:
    """A straight segment from ``start`` to ``goal`` in ``duration`` seconds, then held at the
    goal: x_d = start + s(t / duration) (goal - start).

    Attributes:
        start, goal: (3,) [m].
        duration: time to travel it [s].
        timing: ``"smooth"`` (default: rest to rest) or ``"constant"`` speed.
        delay: time [s] the reference holds ``start`` before it sets off.
    """

    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    duration: float
    timing: Timing = "smooth"
    delay: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", numbers("reference.start", self.start, (3,), "m"))
        object.__setattr__(self, "goal", numbers("reference.goal", self.goal, (3,), "m"))
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ConfigError("reference.duration", self.duration, "a positive duration [s]")
        if not (math.isfinite(self.delay) and self.delay >= 0):
            raise ConfigError("reference.delay", self.delay, "a duration >= 0 [s]")
        if self.timing not in ("smooth", "constant"):
            raise ConfigError("reference.timing", self.timing, "'smooth' or 'constant'")

    def __call__(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(x_d (3,) [m], xd_dot (3,) [m/s]) at t [s]: new arrays."""
        s, ds = timing_law((float(t) - self.delay) / self.duration, self.timing)
        if t < self.delay:
            ds = 0.0
        d = self.goal - self.start
        return self.start + s * d, (ds / self.duration) * d

    def sample(self, ts: ArrayLike) -> NDArray[np.float64]:
        return np.array([self(float(t))[0] for t in np.asarray(ts)])
