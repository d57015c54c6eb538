"""Gathering the tasks of one priority level into stacked, weighted rows."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ..frame import Frame
from ..tasks.base import Task


def stack_level(
    level: Sequence[Task], frame: Frame, regularizers: bool = True, feedforward: bool = True
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None, int]:
    """(A (k, nv), b (k,), b_ff (k,), k_kept) of a level, each task's rows scaled by
    sqrt(weight). Rows of regularisers come last; the first k_kept rows are those the levels
    below must preserve. With ``regularizers=False`` regularisers are left out; with
    ``feedforward=False`` b_ff is None (only the projection mode's literal eq. 25 reads it)."""
    As, bs, bffs = [], [], []
    kept = 0
    ordered = [t for t in level if not t.regularizer]
    if regularizers:
        ordered += [t for t in level if t.regularizer]
    for task in ordered:
        term = task.compute(frame)
        k = term.A.shape[0]
        if k == 0:
            continue
        A, b = term.A, term.b
        bff = b if term.b_ff is None else term.b_ff
        if task.weight != 1.0:  # most tasks weigh 1: no copy for them
            w = math.sqrt(task.weight)
            A, b = w * A, w * b
            if feedforward:
                bff = w * bff
        As.append(A)
        bs.append(b)
        bffs.append(bff)
        if not task.regularizer:
            kept += k
    if not As:
        nv = frame.robot.nv
        return np.zeros((0, nv)), np.zeros(0), np.zeros(0) if feedforward else None, 0
    if len(As) == 1:
        return As[0], bs[0], bffs[0] if feedforward else None, kept
    return (np.vstack(As), np.concatenate(bs),
            np.concatenate(bffs) if feedforward else None, kept)
