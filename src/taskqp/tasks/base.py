"""The task interface: a task states its error, its Jacobian and the velocity of its target; the
base turns them into least-squares rows A q_dot ~ b.

For a task quantity with error e(q, t) (zero when the task is met) and Jacobian J = de/dq, the
rows ask the error to decay while the target moves:

    J q_dot = v_ff + v_fb(e) (+ v_adj)

with v_ff the target's own velocity (``compute_feedforward``), v_fb the feedback on the error
(``compute_feedback``, default ``-gain * e``) and v_adj an optional adjustment (the repulsive
field of eq. 20). A task with no error of its own (a damping term, the velocity of a link point)
returns None from ``compute_error`` and states its desired velocity as the feed-forward.

One finite-difference test (``tests/tasks/test_jacobians.py``) holds every task with an error,
shipped or written by a user, to ``compute_jacobian`` = d ``compute_error`` / dq.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .. import checks

if TYPE_CHECKING:
    from ..state import CycleState


@dataclass
class TaskTerm:
    """Rows of one task for one cycle. Read-only for whoever receives them.

    Attributes:
        A: (k, nv) task Jacobian; k may be 0 when the task is inactive this cycle.
        b: (k,) desired task velocity.
        b_ff: (k,) the feed-forward part of b only, used by the projection mode's literal
            compensation term J0 J+ xd_dot of eq. 25; None means b.
    """

    A: NDArray[np.float64]
    b: NDArray[np.float64]
    b_ff: NDArray[np.float64] | None = None

    @staticmethod
    def empty(nv: int) -> TaskTerm:
        return TaskTerm(np.zeros((0, nv)), np.zeros(0))


class Task(ABC):
    """A least-squares objective on the joint velocity.

    Subclasses (dataclasses or plain classes) have a ``weight`` (relative weight inside their
    priority level) and implement :meth:`compute_jacobian` and :meth:`compute_error`; the
    others have defaults. They read the :class:`~taskqp.state.CycleState` and never write to it.
    """

    weight: float = 1.0
    #: a regulariser shapes the solution of its own level but reserves nothing: the levels
    #: below are not held to its rows (otherwise a damping task would use up every degree of
    #: freedom and leave nothing to the levels below).
    regularizer: bool = False
    #: the task's rows are checked at the boundary (shape, dtype, memory order) every cycle;
    #: the shipped tasks, whose outputs are the core's own arrays, skip it (except in a
    #: ``Controller(strict=True)``)
    trusted: bool = False
    #: the S up to which this task reads ``state.pairs`` exactly: pairs that cannot come
    #: below the largest such S in a stack are bounded, not searched (the broad phase,
    #: :class:`~taskqp.geometry.PairField`). inf, the default, for one written outside taskqp:
    #: every pair exact; -inf for one that never reads the pairs.
    pair_reach: float = math.inf

    @abstractmethod
    def compute_error(self, state: CycleState) -> NDArray[np.float64] | None:
        """e (k,): the task error at the state, zero when the task is met [task units]; None
        for a task that only prescribes a velocity. k = 0 makes the task inactive."""

    @abstractmethod
    def compute_jacobian(self, state: CycleState) -> NDArray[np.float64]:
        """J (k, nv) = de/dq (or, with no error, the map from q_dot to the task velocity)."""

    def compute_feedforward(self, state: CycleState) -> NDArray[np.float64] | None:
        """v_ff (k,): how fast the task's target moves [task units/s]; None for zero."""
        return None

    def prepare(self, state: CycleState) -> None:
        """Compute, once, what depends only on the robot, the control period and the
        obstacles' shapes: :class:`taskqp.Controller` calls it when it is made, with its
        cycle state before the first cycle (``robot``, ``dt``, ``world``, ``field`` are set;
        nothing of a cycle is, not even ``q``), so that the first cycle does not. A task must
        still work without it (computing the same when first needed, as one used outside a
        Controller does). Default: nothing."""
        return None

    def compute_feedback(self, state: CycleState, error: NDArray[np.float64]
                         ) -> NDArray[np.float64]:
        """v_fb (k,) from the error e (k,): ``-self.gain * e`` (a ``gain`` attribute in 1/s,
        0 when the task has none) unless a task says otherwise."""
        return -float(getattr(self, "gain", 0.0)) * error

    def compute_adjustment(self, state: CycleState, nominal: NDArray[np.float64]
                           ) -> NDArray[np.float64] | None:
        """v_adj (k,) added to the nominal velocity v_ff + v_fb (k,); None for none."""
        return None

    def __init_subclass__(cls, **kw: object) -> None:
        super().__init_subclass__(**kw)
        # which optional methods a class has, so that compute() calls only those
        cls._has_ff = cls.compute_feedforward is not Task.compute_feedforward
        cls._has_adj = cls.compute_adjustment is not Task.compute_adjustment

    _has_ff: bool = False
    _has_adj: bool = False

    def compute(self, state: CycleState) -> TaskTerm:
        """The rows (A, b) of this cycle, built from the methods above."""
        J = self.compute_jacobian(state)
        e = self.compute_error(state)
        ff = self.compute_feedforward(state) if self._has_ff else None
        checked = not self.trusted or state.read_only
        if checked:
            J = checks.matrix(self, "compute_jacobian", J, state.robot.nv)
            k = J.shape[0]
            if e is not None:
                e = checks.vector(self, "compute_error", e, k)
            if ff is not None:
                ff = checks.vector(self, "compute_feedforward", ff, k)
        k = J.shape[0]
        if k == 0:
            return TaskTerm(J, np.zeros(0))
        if e is None:
            b = np.zeros(k) if ff is None else ff
        else:
            b = self.compute_feedback(state, e)
            if checked:
                b = checks.vector(self, "compute_feedback", b, k)
            if ff is not None:
                b = ff + b
        adj = self.compute_adjustment(state, b) if self._has_adj else None
        if adj is not None:
            if checked:
                adj = checks.vector(self, "compute_adjustment", adj, k)
            b = b + adj
        # the feed-forward of eq. 25's literal compensation: the target's velocity of a task
        # with an error; the whole of b (None) for the others, as before the split
        return TaskTerm(J, b, b_ff=ff if e is not None else None)
