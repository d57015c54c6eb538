"""Joint jerk limits on the box of q_dot, from the previous command and its acceleration."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..checks import real
from ..errors import ConfigError
from ..kernels import kernel
from .base import Constraint

if TYPE_CHECKING:
    from ..state import CycleState


@dataclass
class JointJerkLimits(Constraint):
    """|a - a_prev| <= j_max * dt, a = (q_dot - q_dot_prev) / dt the command's acceleration
    and a_prev = state.accel_prev the previous one; as a box on q_dot:

        q_dot_prev + dt (a_prev - j_max dt) <= q_dot <= q_dot_prev + dt (a_prev + j_max dt).

    This is the finite-difference jerk (q_dot_k - 2 q_dot_{k-1} + q_dot_{k-2}) / dt^2 that a
    robot's controller sees (libfranka rejects more than 5000 rad/s^3 on the Panda and FR3).

    The box **yields** to the other constraints (``yields = True``): the QP mode solves the
    stack without it first, then, if that command leaves the box, again inside it (where a
    joint's jerk box misses the hard limits' box, at the point of the hard box nearest to
    it), with each joint shaped to approach the first command without overshooting it
    (:meth:`approach`: a greedy step to the edge of the box overshoots, and the loop rings
    at the limit; on the paper scene half of all cycles did). When level 1 cannot be solved
    there, nor in the bare box, the first command is sent and the cycle counted
    (``StepResult.jerk_relaxed``): smoothness gives way, a barrier never does for it. The
    barriers' braking cap reads the box without it (a_max is reached only a_max / j_max
    later: docs/smooth-commands.md).

    With ``anticipate`` the box also keeps each joint able to meet the other limits' boxes
    (speed, position, acceleration limits) without exceeding j_max: a joint approaching its
    speed limit, or a position limit's shrinking bound, starts to decelerate early enough, as
    a jerk-limited trajectory generator would (``_jerk_box``). The barrier rows of obstacles
    and self-collision are not anticipated: their cycles are counted.

    That anticipation counts on ``share`` of j_max: a bound that moves with the joint (the
    position barrier's, rate (q_upper - q)) curves as the joint accelerates, and the rest of
    j_max follows that curvature (tests/constraints/test_jerk.py drives one joint at full
    effort into every limit: with share 0.5 no approach needs more than j_max when the
    position barrier's gain times the speed limit is below 0.8 a_max; with share 1, one it
    keeps does).

    Attributes:
        j_max: one limit for every joint, or one per joint [rad/s^3].
        anticipate: approach the other limits' boxes within j_max (else only the jerk box).
        share: the fraction of j_max the anticipation counts on, in (0, 1].
    """

    j_max: float | ArrayLike = 5000.0
    anticipate: bool = True
    share: float = 0.5

    trusted = True
    pair_reach = -math.inf  # never reads state.pairs
    yields = True

    def __post_init__(self) -> None:
        j = np.asarray(self.j_max, dtype=float)
        if j.ndim > 1 or not np.all(np.isfinite(j)) or np.any(j <= 0):
            raise ConfigError("JointJerkLimits.j_max", self.j_max,
                              "positive jerks [rad/s^3], one or one per joint")
        real("JointJerkLimits.share", self.share, "a fraction of j_max in (0, 1]", gt=0.0,
             le=1.0)
        self._j: NDArray[np.float64] | None = None  # j_max per joint, made per robot

    def prepare(self, state: CycleState) -> None:
        """The jerk limit of each joint, for the state's robot (a j_max of the wrong length
        is an error here, when the controller is made)."""
        self._limits(state.robot.nv)

    def _limits(self, nv: int) -> NDArray[np.float64]:
        j = self._j
        if j is None or j.shape[0] != nv:  # per robot, once
            try:
                j = np.broadcast_to(np.asarray(self.j_max, dtype=float), (nv,))
            except ValueError:
                raise ConfigError("JointJerkLimits.j_max", self.j_max,
                                  f"one jerk or {nv} (one per joint) [rad/s^3]") from None
            j = self._j = np.ascontiguousarray(j)
        return j

    def box(self, state: CycleState, lb: NDArray[np.float64], ub: NDArray[np.float64]
            ) -> None:
        j = self._limits(state.robot.nv)
        lbs, ubs = state.qdot_boxes if self.anticipate else (_NONE, _NONE)
        lbs_last, ubs_last = state.last_qdot_boxes
        _jerk_box(state.qdot_prev, state.accel_prev, j, float(self.share), state.dt, lbs, ubs,
                  lbs_last, ubs_last, lb, ub)


    def approach(self, state: CycleState, target: NDArray[np.float64],
                 lb: NDArray[np.float64], ub: NDArray[np.float64]) -> None:
        """Each joint approaches the command ``target`` (nv,) [rad/s] the stack sends without
        the jerk limit no faster than j_max can stop its acceleration at it (a greedy step to
        the edge of the jerk box would overshoot, and the loop rings at the limit). The whole
        of j_max: the target is no hard limit, a little overshoot of a moving one is harmless.
        """
        j = self._j
        if j is None or j.shape[0] != lb.shape[0]:
            return  # (box() sets it, and runs first)
        _toward(state.qdot_prev, state.accel_prev, j, state.dt, target, lb, ub)


_NONE = np.zeros((0, 0))


@kernel
def _jerk_box(prev, acc, j, share, dt, lbs, ubs, lbs_last, ubs_last, lb, ub):
    """lb, ub (nv,) tightened in place to the commands whose acceleration is within j dt of
    the previous one ``acc`` and from which every other constraint's box (lbs, ubs (nb, nv);
    (0, nv): none) can still be met with the jerk share * j: the gap w between the previous
    command ``prev`` and a bound, closing at c = a - (the bound's rate, from last cycle's
    boxes lbs_last, ubs_last; 0 without them), needs c^2 / (2 js) + c dt <= w, js = share j,
    i.e. a <= rate - js dt + sqrt((js dt)^2 + 2 js w). (A bound that follows the command, the
    acceleration limit's, moves at a and never binds here.) Where no acceleration within j dt
    of acc gets there, the one nearest to it is kept (the box stays non-empty)."""
    nv = prev.shape[0]
    rated = lbs_last.shape[0] == lbs.shape[0]
    for n in range(nv):
        v, a = prev[n], acc[n]
        jd = j[n] * dt
        js = share * j[n]  # the jerk the approach counts on
        jsd = js * dt
        lo, hi = a - jd, a + jd  # accelerations [rad/s^2]
        for i in range(lbs.shape[0]):
            up, down = ubs[i, n], lbs[i, n]
            if abs(up) < 1e6:
                rate = (up - ubs_last[i, n]) / dt if rated and abs(ubs_last[i, n]) < 1e6 \
                    else 0.0
                w = max(up - v, 0.0)
                hi = min(hi, rate - jsd + math.sqrt(jsd * jsd + 2.0 * js * w))
            if abs(down) < 1e6:
                rate = (down - lbs_last[i, n]) / dt if rated and abs(lbs_last[i, n]) < 1e6 \
                    else 0.0
                w = max(v - down, 0.0)
                lo = max(lo, rate + jsd - math.sqrt(jsd * jsd + 2.0 * js * w))
        if hi < lo:  # no acceleration within the jerk box gets there: the nearest
            hi = max(min(hi, a + jd), a - jd)
            lo = min(max(lo, a - jd), a + jd)
            if hi < lo:
                hi = lo = 0.5 * (hi + lo)
        lb[n] = max(lb[n], v + lo * dt)
        ub[n] = min(ub[n], v + hi * dt)


@kernel
def _toward(prev, acc, j, dt, target, lb, ub):
    """lb, ub (nv,) tightened in place so that each joint's acceleration towards target
    (nv,) is one from which j can still bring it to zero at the target (gap g:
    a <= -j dt + sqrt((j dt)^2 + 2 j g)), never tighter than the jerk box's far side
    (acc -/+ j dt), and lb <= ub kept."""
    for n in range(prev.shape[0]):
        v, a = prev[n], acc[n]
        jd = j[n] * dt
        g = target[n] - v
        if g >= 0.0:
            hi = max(-jd + math.sqrt(jd * jd + 2.0 * j[n] * g), a - jd)
            ub[n] = max(min(ub[n], v + hi * dt), lb[n])
        else:
            lo = min(jd - math.sqrt(jd * jd - 2.0 * j[n] * g), a + jd)
            lb[n] = min(max(lb[n], v + lo * dt), ub[n])
