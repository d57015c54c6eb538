"""The task interface: every task turns the shared frame into least-squares rows A q_dot ~ b."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..frame import Frame


@dataclass
class TaskTerm:
    """Rows of one task for one cycle. Read-only for whoever receives them: a task may hand
    out arrays it keeps (a constant Jacobian) or the frame's own (``frame.J_ee``).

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

    Subclasses are dataclasses with a ``weight`` (relative weight inside a priority level) and
    implement :meth:`compute`.
    """

    weight: float = 1.0
    #: a regulariser shapes the solution of its own level but reserves nothing: the levels
    #: below are not held to its rows (otherwise a damping task would use up every degree of
    #: freedom and leave nothing to the levels below).
    regularizer: bool = False

    @abstractmethod
    def compute(self, frame: Frame) -> TaskTerm:
        """Rows (A, b) of this task at the frame's state."""
