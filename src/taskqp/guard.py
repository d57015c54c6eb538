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

import math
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
        """What depends only on the robot and dt, computed once per (robot, dt). Both sides
        are handled at once as (2, nv) arrays: row 0 the upper side, row 1 the lower side
        with its sign flipped, so that one formula serves both."""
        key = (id(frame.robot), frame.dt)
        if self._key != key:
            r, dt = frame.robot, frame.dt
            lim = np.stack([r.q_upper, r.q_lower])  # (2, nv)
            sign = np.array([[1.0], [-1.0]])  # (2, 1)
            a = None if self.a_max is None else np.broadcast_to(
                np.asarray(self.a_max, dtype=float), (r.nv,)).copy()
            self._const = (self.velocity_scale * r.v_max, lim, sign, 1.0 / dt,
                           None if a is None else 2.0 * a, None if a is None else a * dt,
                           None if a is None else (a * dt) ** 2)
            self._key = key
        return self._const

    def bounds(self, frame: Frame) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(lb, ub) (nv,) [rad/s]: the admissible commands of this cycle."""
        v, lim, sign, inv_dt, two_a, adt, adt2 = self._constants(frame)
        # room to the upper limit and to the lower one [rad], 0 at or beyond it: (2, nv)
        room = sign * (lim - frame.q)
        np.maximum(room, 0.0, out=room)
        # inside after one step; a joint already beyond a limit may stay, not go farther
        spd = np.minimum(v, room * inv_dt)  # row 0: ub, row 1: -lb
        if two_a is None:
            return -spd[1], spd[0]
        # fastest speed from which a_max still stops the joint at the limit, one step late
        np.minimum(spd, np.sqrt(adt2 + two_a * room) - adt, out=spd)
        # intersect with the acceleration box prev -+ a_max dt (same signed rows)
        box = np.minimum(spd, sign * frame.qdot_prev + adt)
        miss = box[0] + box[1] < 0.0  # the two boxes do not meet
        if not miss.any():
            return -box[1], box[0]
        # where they miss, the point of the position/speed box nearest to the other
        lo, hi = -spd[1], spd[0]
        near = np.clip(np.where(frame.qdot_prev + adt < lo, lo, hi), lo, hi)
        lo2, hi2 = np.where(miss, near, -box[1]), np.where(miss, near, box[0])
        return lo2, np.maximum(lo2, hi2)

    def apply(self, frame: Frame, qdot: NDArray[np.float64]) -> tuple[NDArray[np.float64], float]:
        """(the guarded command (nv,) [rad/s], the size of the correction [rad/s])."""
        lo, hi = self.bounds(frame)
        out = np.minimum(np.maximum(qdot, lo), hi)
        d = out - qdot
        c = float(d @ d)
        if math.isfinite(c):
            return out, math.sqrt(c)
        # NaN or inf in the command: those joints go to the admissible value nearest zero
        safe = np.where(np.isfinite(qdot), qdot, 0.0)
        return np.minimum(np.maximum(safe, lo), hi), float("inf")
