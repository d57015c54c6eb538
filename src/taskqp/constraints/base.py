"""The constraint interface: inequality rows G q_dot <= h and box bounds lb <= q_dot <= ub."""

from __future__ import annotations

from abc import ABC

import numpy as np
from numpy.typing import NDArray

from ..frame import Frame


class Constraint(ABC):
    """A hard constraint of the QP mode.

    A constraint contributes rows (:meth:`rows`) or tightens the box on q_dot (:meth:`box`), or
    both. Row counts may change from cycle to cycle but never exceed :meth:`max_rows`.
    """

    def max_rows(self, frame: Frame) -> int:
        """Upper bound on the rows this constraint returns for this robot and scene."""
        return 0

    def rows(self, frame: Frame) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(G (k, nv), h (k,)): G q_dot <= h."""
        nv = frame.robot.nv
        return np.zeros((0, nv)), np.zeros(0)

    def box(self, frame: Frame, lb: NDArray[np.float64], ub: NDArray[np.float64]) -> None:
        """Tighten lb (nv,) and ub (nv,) [rad/s] in place."""
        return None
