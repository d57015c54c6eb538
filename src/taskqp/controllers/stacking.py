"""Gathering the tasks of one priority level into stacked, weighted rows."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..tasks.base import Task

if TYPE_CHECKING:
    from ..state import CycleState


@dataclass(frozen=True)
class Level:
    """A priority level as the controllers see it, fixed when they are made: its tasks in
    stacking order (regularisers last), each with sqrt(weight), and how many of them are not
    regularisers (the rows the levels below must preserve come first)."""

    tasks: tuple[Task, ...]
    roots: tuple[float, ...]
    n_kept: int

    @staticmethod
    def of(level: Sequence[Task], regularizers: bool = True) -> Level:
        kept = [t for t in level if not t.regularizer]
        tasks = kept + ([t for t in level if t.regularizer] if regularizers else [])
        return Level(tuple(tasks), tuple(math.sqrt(float(t.weight)) for t in tasks),
                     len(kept))


def stack_level(
    level: Level, state: CycleState, feedforward: bool = True
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None, int]:
    """(A (k, nv), b (k,), b_ff (k,), k_kept) of a level, each task's rows scaled by
    sqrt(weight); the first k_kept rows are those the levels below must preserve. With
    ``feedforward=False`` b_ff is None (only the projection mode's literal eq. 25 reads it)."""
    As, bs, bffs = [], [], []
    kept = 0
    for i, (task, w) in enumerate(zip(level.tasks, level.roots, strict=False)):
        term = task.compute(state)
        k = term.A.shape[0]
        if k == 0:
            continue
        A, b = term.A, term.b
        bff = b if term.b_ff is None else term.b_ff
        if w != 1.0:  # most tasks weigh 1: no copy for them
            A, b = w * A, w * b
            if feedforward:
                bff = w * bff
        As.append(A)
        bs.append(b)
        bffs.append(bff)
        if i < level.n_kept:
            kept += k
    if not As:
        nv = state.robot.nv
        return np.zeros((0, nv)), np.zeros(0), np.zeros(0) if feedforward else None, 0
    if len(As) == 1:
        return As[0], bs[0], bffs[0] if feedforward else None, kept
    return (np.vstack(As), np.concatenate(bs),
            np.concatenate(bffs) if feedforward else None, kept)
