"""Gathering the tasks of one priority level into stacked, weighted rows."""

from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ..frame import Frame
from ..tasks.base import Task


def stack_level(
    level: Sequence[Task], frame: Frame, regularizers: bool = True
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], int]:
    """(A (k, nv), b (k,), b_ff (k,), k_kept) of a level, each task's rows scaled by
    sqrt(weight). Rows of regularisers come last; the first k_kept rows are those the levels
    below must preserve. With ``regularizers=False`` regularisers are left out."""
    As, bs, bffs = [], [], []
    kept = 0
    ordered = [t for t in level if not t.regularizer]
    if regularizers:
        ordered += [t for t in level if t.regularizer]
    for task in ordered:
        term = task.compute(frame)
        if term.A.shape[0] == 0:
            continue
        w = np.sqrt(task.weight)
        As.append(w * term.A)
        bs.append(w * term.b)
        bffs.append(w * (term.b if term.b_ff is None else term.b_ff))
        if not task.regularizer:
            kept += term.A.shape[0]
    if not As:
        nv = frame.robot.nv
        return np.zeros((0, nv)), np.zeros(0), np.zeros(0), 0
    if len(As) == 1:
        return As[0], bs[0], bffs[0], kept
    return np.vstack(As), np.concatenate(bs), np.concatenate(bffs), kept
