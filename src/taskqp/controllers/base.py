"""What every controller mode is: one Protocol, one result type.

A mode turns the cycle's state into a joint-velocity command and says how each priority level
fared. :class:`~taskqp.controllers.projection.ProjectionController` and
:class:`~taskqp.controllers.qp.QPController` implement it; the user-facing
:class:`~taskqp.controller.Controller` wraps either with the output guard and the bookkeeping.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from ..state import CycleState

#: how one priority level fared this cycle:
#: "solved" as posed; "softened": level 1's inequality rows had to give (rung 1 of the
#: ladder); "braked": level 1 could not be solved at all and the command is a brake (rung 2);
#: "degraded": a lower level failed and the levels above stand; "skipped": the level was not
#: solved (no rows this cycle, no freedom left, or a level above failed)
LevelStatus = Literal["solved", "softened", "braked", "degraded", "skipped"]

#: worst first: the status of a whole cycle is the worst of its levels
SEVERITY: dict[str, int] = {"braked": 4, "softened": 3, "degraded": 2, "solved": 1,
                            "skipped": 0}


class Solution(NamedTuple):
    """A mode's answer for one cycle.

    Attributes:
        qdot: (nv,) command [rad/s], before the output guard.
        levels: one status per priority level, highest first.
        active: names of the constraints that bind at the command (empty in projection mode).
        late: the cycle ran past the mode's time limit and sent what it had (the levels
            solved so far, or the brake before level 1).
        unavoidable: level 1 could not be solved as posed because a constraint row asks for
            more than any command inside the joint limits' box can give while an obstacle
            moves: the escape is physically impossible (docs/moving-obstacles.md); the
            ladder's command is the best the limits allow.
        jerk_relaxed: the command leaves the jerk limit's box (a yielding box: QP mode with
            :class:`~taskqp.constraints.JointJerkLimits`): a barrier or a hard limit needed
            a larger change of acceleration than the limit allows.
    """

    qdot: NDArray[np.float64]
    levels: tuple[LevelStatus, ...]
    active: tuple[str, ...] = ()
    late: bool = False
    unavoidable: bool = False
    jerk_relaxed: bool = False

    @property
    def status(self) -> LevelStatus:
        """The worst level status ("solved" when every level was solved or skipped)."""
        worst: LevelStatus = "solved"
        for s in self.levels:
            if SEVERITY[s] > SEVERITY[worst]:
                worst = s
        return worst


def braked(n_levels: int) -> tuple[LevelStatus, ...]:
    """The levels of a cycle whose first level could not be solved at all."""
    out: list[LevelStatus] = ["braked"]
    out += ["skipped"] * (n_levels - 1)
    return tuple(out)


class ModeController(Protocol):
    """A controller mode: made once per stack and robot, called once a cycle."""

    def solve(self, state: CycleState) -> Solution:
        """The command of this cycle; never raises on numerical trouble (non-finite numbers,
        a solver that fails), only on programming errors in tasks or constraints."""
        ...

    def prepare(self, state: CycleState) -> None:
        """Make, once, what depends only on the robot (buffers, constants): called when the
        :class:`~taskqp.controller.Controller` is made, with its cycle state before the first
        cycle, so that the first cycle does not."""
        ...

    def rehearse(self, state: CycleState) -> None:
        """Run the mode's rarely taken paths once at ``state`` (a scratch controller's last
        cycle), so that their kernels are compiled before the loop (:mod:`taskqp.rehearsal`);
        may do nothing."""
        ...
