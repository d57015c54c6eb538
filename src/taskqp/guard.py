"""The output guard: the last check on every joint-velocity command, as a robot's own command
guard would make it (KUKA FRI rejects commands beyond position or velocity limits; libfranka
rejects acceleration steps).

Whatever the controller returned, the command that leaves :func:`OutputGuard.apply`

- is finite (NaN or inf becomes the nearest admissible value to zero),
- respects the joint speed limits |q_dot| <= scale * v_max,
- changes by at most a_max * dt from the previous command,
- never drives a joint past its position limit: q + q_dot dt stays inside, and the speed
  towards a limit is one from which a_max can still stop the joint before it (a joint that
  is already beyond a limit may stay there or move back, not farther out).

Where the acceleration box and the position/speed box do not meet (a joint already moving
too fast towards a limit), position and speed win: the command is the point of that box
nearest to the acceleration box. The QP stacks enforce all of this as constraints already; on
them the guard only catches what the solver's tolerance let through. It matters for the
projection modes, which cannot enforce inequalities.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ConfigError
from .frame import Frame


@dataclass
class OutputGuard:
    """Clip every command into the admissible box of this cycle.

    Attributes:
        velocity_scale: fraction of each joint's speed limit allowed, in (0, 1].
        a_max: acceleration limit [rad/s^2], one for every joint or one per joint; None for
            no acceleration limit (then the braking bound uses none either).
        tolerance: corrections smaller than this [rad/s] are not counted as guard actions.
    """

    velocity_scale: float = 1.0
    a_max: float | ArrayLike | None = 50.0
    tolerance: float = 1e-6

    def __post_init__(self) -> None:
        self._key: tuple[int, float] | None = None  # what _constants was computed for
        if not 0 < self.velocity_scale <= 1:
            raise ConfigError("OutputGuard.velocity_scale", self.velocity_scale,
                              "a fraction of the speed limits in (0, 1]")
        if self.a_max is not None:
            a = np.asarray(self.a_max, dtype=float)
            if not np.all(np.isfinite(a)) or np.any(a <= 0):
                raise ConfigError("OutputGuard.a_max", self.a_max,
                                  "positive accelerations [rad/s^2] or None")

    def _constants(self, frame: Frame) -> tuple[Any, ...]:
        """What depends only on the robot and dt, computed once per (robot, dt)."""
        key = (id(frame.robot), frame.dt)
        if self._key != key:
            r, dt = frame.robot, frame.dt
            a = None if self.a_max is None else np.broadcast_to(
                np.asarray(self.a_max, dtype=float), (r.nv,)).copy()
            self._const = (self.velocity_scale * r.v_max, r.q_upper, r.q_lower, a,
                           None if a is None else a * dt, None if a is None else (a * dt) ** 2)
            self._key = key
        return self._const

    def bounds(self, frame: Frame) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(lb, ub) (nv,) [rad/s]: the admissible commands of this cycle."""
        v, q_hi, q_lo, a, adt, adt2 = self._constants(frame)
        q, dt = frame.q, frame.dt
        up = np.maximum(q_hi - q, 0.0)  # room to each limit [rad]; 0 at or beyond it
        down = np.maximum(q - q_lo, 0.0)
        # inside after one step; a joint already beyond a limit may stay, not go farther
        hi = np.minimum(v, up / dt)
        lo = np.maximum(-v, -down / dt)
        if a is not None:
            # fastest speed from which a_max still stops the joint at the limit, one step late
            hi = np.minimum(hi, np.sqrt(adt2 + 2.0 * a * up) - adt)
            lo = np.maximum(lo, adt - np.sqrt(adt2 + 2.0 * a * down))
            prev = frame.qdot_prev
            alo, ahi = prev - adt, prev + adt
            # intersect with the acceleration box; where they miss, the nearest safe point
            lo2, hi2 = np.maximum(lo, alo), np.minimum(hi, ahi)
            miss = lo2 > hi2
            near = np.clip(np.where(ahi < lo, lo, hi), lo, hi)
            lo = np.where(miss, near, lo2)
            hi = np.where(miss, near, hi2)
        return lo, np.maximum(lo, hi)

    def apply(self, frame: Frame, qdot: NDArray[np.float64]) -> tuple[NDArray[np.float64], float]:
        """(the guarded command (nv,) [rad/s], the size of the correction [rad/s])."""
        lo, hi = self.bounds(frame)
        safe = np.where(np.isfinite(qdot), qdot, 0.0)
        out = np.minimum(np.maximum(safe, lo), hi)
        if not np.all(np.isfinite(qdot)):
            return out, float("inf")
        d = out - qdot
        return out, float(np.sqrt(d @ d))
