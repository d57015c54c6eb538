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
nearest to the acceleration box. Except within ``tolerance`` of a limit: a joint whose
measured position comes that close to the braking curve, or that far past the limit, only
by encoder noise (the braking curve is steep near the limit: 1 mrad of noise moves it by
more than a_max dt), is braked at a_max, not stopped at once (docs/reliability.md,
"Limits under encoder noise"). The QP stacks enforce all of this as constraints already; on
them the guard only catches what the solver's tolerance let through. It matters for the
projection modes, which cannot enforce inequalities.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .acceleration import per_joint
from .checks import accelerations, real
from .kernels import kernel

if TYPE_CHECKING:
    from .state import CycleState


@dataclass
class OutputGuard:
    """Clip every command into the admissible box of this cycle.

    Attributes:
        velocity_scale: fraction of each joint's speed limit allowed, in (0, 1].
        a_max: acceleration limit [rad/s^2], one for every joint or one per joint, or
            ``"robot"`` (the robot's own, :mod:`taskqp.acceleration`); None for no
            acceleration limit (then the braking bound uses none either).
        tolerance: corrections smaller than this [rad/s] are not counted as guard actions.
        position_tolerance: [rad] how far a measured joint may be from the truth (encoder
            noise): where the braking or position bound asks for more than a_max, a joint
            that would meet it with its limits this much farther away is braked at a_max
            instead (0: the bound always wins).
    """

    velocity_scale: float = 1.0
    a_max: float | ArrayLike | str | None = 50.0
    tolerance: float = 1e-6
    position_tolerance: float = 0.0

    def __post_init__(self) -> None:
        self._key: tuple[int, float] | None = None  # what _constants was computed for
        real("OutputGuard.velocity_scale", self.velocity_scale,
             "a fraction of the speed limits in (0, 1]", gt=0.0, le=1.0)
        real("OutputGuard.tolerance", self.tolerance, "a finite tolerance >= 0 [rad/s]", ge=0.0)
        real("OutputGuard.position_tolerance", self.position_tolerance,
             "a finite tolerance >= 0 [rad]", ge=0.0)
        accelerations("OutputGuard.a_max", self.a_max, none_ok=True)

    def prepare(self, state: CycleState) -> None:
        """What depends only on the robot and the control period, computed when a
        :class:`taskqp.Controller` is made (else on the first cycle)."""
        self._constants(state)

    def _constants(self, state: CycleState) -> tuple[Any, ...]:
        """What depends only on the robot and dt, computed once per (robot, dt)."""
        key = (id(state.robot), state.dt)
        if self._key != key:
            r = state.robot
            a = np.zeros(r.nv) if self.a_max is None else per_joint(self.a_max, r)
            self._const = (np.ascontiguousarray(r.q_upper, dtype=float),
                           np.ascontiguousarray(r.q_lower, dtype=float),
                           self.velocity_scale * np.asarray(r.v_max, dtype=float), a,
                           self.a_max is not None, float(state.dt),
                           float(self.position_tolerance))
            self._key = key
        return self._const

    def bounds(self, state: CycleState) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(lb, ub) (nv,) [rad/s]: the admissible commands of this cycle."""
        q_hi, q_lo, v, a, has_a, dt, tol = self._constants(state)
        lo, hi = np.empty(len(v)), np.empty(len(v))
        _bounds(np.asarray(state.q, dtype=float), np.asarray(state.qdot_prev, dtype=float),
                q_hi, q_lo, v, a, has_a, dt, tol, lo, hi)
        return lo, hi

    def apply(self, state: CycleState, qdot: NDArray[np.float64]
              ) -> tuple[NDArray[np.float64], float]:
        """(the guarded command (nv,) [rad/s], the size of the correction [rad/s])."""
        q_hi, q_lo, v, a, has_a, dt, tol = self._constants(state)
        out = np.empty(len(v))
        # (state.q and qdot_prev are the controller's own float arrays)
        corr = _apply(state.q, state.qdot_prev, np.asarray(qdot, dtype=float), q_hi, q_lo, v, a,
                      has_a, dt, tol, out)
        return out, corr


@kernel
def brake_speed(a, room, dt):
    """The fastest speed [rad/s] towards a limit ``room`` [rad] away from which deceleration
    ``a`` [rad/s^2] still stops the joint at the limit, one step of ``dt`` late; 0 at or
    beyond the limit."""
    adt = a * dt
    return math.sqrt(adt * adt + 2.0 * a * max(room, 0.0)) - adt


@kernel
def _bounds(q, prev, q_hi, q_lo, v, a, has_a, dt, tol, lo, hi):
    """The admissible box [lo, hi] (nv,) of this cycle, written in place."""
    for j in range(q.shape[0]):
        up = max(q_hi[j] - q[j], 0.0)  # room to each limit [rad]; 0 at or beyond it
        down = max(q[j] - q_lo[j], 0.0)
        # inside after one step; a joint already beyond a limit may stay, not go farther
        high = min(v[j], up / dt)
        low = max(-v[j], -down / dt)
        if has_a:
            adt = a[j] * dt
            # fastest speed from which a_max still stops the joint at the limit, one step late
            high = min(high, brake_speed(a[j], up, dt))
            low = max(low, -brake_speed(a[j], down, dt))
            alo, ahi = prev[j] - adt, prev[j] + adt
            # asks for more than a_max, but not with the limit tol farther (encoder noise):
            # brake at a_max
            if high < alo and tol > 0.0:
                up_t = q_hi[j] + tol - q[j]
                if min(v[j], max(up_t, 0.0) / dt, brake_speed(a[j], up_t, dt)) >= alo:
                    high = alo
            if low > ahi and tol > 0.0:
                down_t = q[j] - q_lo[j] + tol
                if max(-v[j], -max(down_t, 0.0) / dt, -brake_speed(a[j], down_t, dt)) <= ahi:
                    low = ahi
            # intersect with the acceleration box; where they miss, the nearest safe point
            l2, h2 = max(low, alo), min(high, ahi)
            if l2 > h2:
                near = low if ahi < low else high
                l2 = h2 = min(max(near, low), high)
            low, high = l2, h2
        lo[j] = low
        hi[j] = max(low, high)


@kernel
def _apply(q, prev, qdot, q_hi, q_lo, v, a, has_a, dt, tol, out):
    """Clip qdot into the box (NaN and inf to the admissible value nearest zero) into out;
    returns the size of the correction (inf for a non-finite command)."""
    lo = np.empty(q.shape[0])
    hi = np.empty(q.shape[0])
    _bounds(q, prev, q_hi, q_lo, v, a, has_a, dt, tol, lo, hi)
    finite = True
    d2 = 0.0
    for j in range(q.shape[0]):
        x = qdot[j]
        if not math.isfinite(x):
            finite = False
            x = 0.0
        out[j] = min(max(x, lo[j]), hi[j])
        d2 += (out[j] - x) ** 2
    return math.sqrt(d2) if finite else math.inf
