"""The constraint interface: inequality rows G q_dot <= h and box bounds lb <= q_dot <= ub, and
the barrier base that turns a barrier function h(q, t) >= 0 into rows.

A discrete-time barrier asks h(q_{k+1}) >= (1 - gamma) h(q_k), gamma = min(1, gain * dt): the
barrier may shrink by at most the fraction gamma a cycle and never becomes negative at a sample
(whatever dt is). Linearised, h(q_{k+1}) ~ h + dt (dh/dq q_dot + dh/dt), this is

    -dh/dq q_dot <= (gamma / dt) h + dh/dt.

:class:`Barrier` owns that rate; a barrier states h and dh/dq (and dh/dt when the world moves).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .. import checks

if TYPE_CHECKING:
    from ..state import CycleState


class Constraint(ABC):  # noqa: B024 (a constraint overrides rows(), box() or both)
    """A hard constraint of the QP mode: rows (:meth:`rows`), a tighter box on q_dot
    (:meth:`box`), or both. Row counts may change from cycle to cycle."""

    #: rows are checked at the boundary (shape, dtype, memory order) unless trusted
    trusted: bool = False
    #: a box that gives way to the other constraints where they cannot all hold (the jerk
    #: limit: :class:`~taskqp.constraints.JointJerkLimits`); the QP mode counts the cycle
    yields: bool = False
    #: how hard this constraint's rows resist when the ladder softens level 1: their slack's
    #: weight, relative to the others' (the robot's own links give way last: SelfCollision)
    soften_weight: float = 1.0
    #: the S up to which this constraint reads ``state.pairs`` exactly: pairs that cannot come
    #: below the largest such S in a stack are bounded, not searched (the broad phase,
    #: :class:`~taskqp.geometry.PairField`). inf, the default, for one written outside taskqp:
    #: every pair exact; -inf for one that never reads the pairs.
    pair_reach: float = math.inf

    def rows(self, state: CycleState) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(G (k, nv), h (k,)): G q_dot <= h."""
        nv = state.robot.nv
        return np.zeros((0, nv)), np.zeros(0)

    def box(self, state: CycleState, lb: NDArray[np.float64], ub: NDArray[np.float64]
            ) -> None:
        """Tighten lb (nv,) and ub (nv,) [rad/s] in place."""
        return None

    def approach(self, state: CycleState, target: NDArray[np.float64],
                 lb: NDArray[np.float64], ub: NDArray[np.float64]) -> None:
        """A yielding box only: tighten lb, ub (nv,) [rad/s] (its box) in place so that the
        command approaches ``target`` (nv,) [rad/s], what the stack sends without it, the way
        this constraint wants (the jerk limit: without overshooting it). Default: nothing."""
        return None

    def prepare(self, state: CycleState) -> None:
        """Compute, once, what depends only on the robot, the control period and the
        obstacles' shapes, when :class:`taskqp.Controller` is made (as
        :meth:`taskqp.tasks.Task.prepare`: the cycle state before its first cycle). A
        constraint must still work without it. Default: nothing."""
        return None

    def rehearse(self, state: CycleState) -> None:
        """Call, once, what :meth:`rows` calls only on some cycles (a kernel it skips while
        nothing is near), so that a warm-up compiles it (:mod:`taskqp.rehearsal`). Default:
        nothing."""
        return None


class Barrier(Constraint):
    """A constraint h(q, t) >= 0 kept by the discrete-time barrier of this module.

    Subclasses have a ``gain`` [1/s] and implement :meth:`compute_barrier` (rows) or use
    :meth:`rate` in their own :meth:`box` (joint-wise barriers).
    """

    gain: float = 20.0

    def rate(self, dt: float) -> float:
        """gamma / dt [1/s], gamma = min(1, gain * dt)."""
        return min(1.0, self.gain * dt) / dt

    @abstractmethod
    def compute_barrier(self, state: CycleState
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                   NDArray[np.float64] | None]:
        """(h (k,), dh/dq (k, nv), dh/dt (k,) or None) of the barriers near activation."""

    def rows(self, state: CycleState) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        h, J, h_t = self.compute_barrier(state)
        if not self.trusted or state.read_only:
            J = checks.matrix(self, "compute_barrier (dh/dq)", J, state.robot.nv)
            h = checks.vector(self, "compute_barrier (h)", h, J.shape[0])
            if h_t is not None:
                h_t = checks.vector(self, "compute_barrier (dh/dt)", h_t, J.shape[0])
        u = self.rate(state.dt) * h
        if h_t is not None:
            u += h_t
        return -J, u


_NO_ROWS: dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}


def no_rows(nv: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(G (0, nv), h (0,)), made once per nv (a barrier constraint's rows when no pair is
    active; read-only)."""
    got = _NO_ROWS.get(nv)
    if got is None:
        G, h = np.zeros((0, nv)), np.zeros(0)
        G.flags.writeable = h.flags.writeable = False
        got = _NO_ROWS[nv] = (G, h)
    return got
