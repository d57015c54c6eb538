"""Gathering the tasks of one priority level into stacked, weighted rows."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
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
    regularisers (the rows the levels below must preserve come first). ``buffers`` holds the
    stacked rows, one pair of arrays per row count, reused every cycle."""

    tasks: tuple[Task, ...]
    roots: tuple[float, ...]
    n_kept: int
    buffers: dict[int, tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]] = \
        field(default_factory=dict, compare=False, repr=False)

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
    ``feedforward=False`` b_ff is None (only the projection mode's literal eq. 25 reads it).
    The arrays of a level with several tasks are the level's buffers: valid until the next
    cycle."""
    terms = []
    kept = k_all = 0
    for i, task in enumerate(level.tasks):
        term = task.compute(state)
        k = term.A.shape[0]
        if k == 0:
            continue
        terms.append((term, level.roots[i]))
        k_all += k
        if i < level.n_kept:
            kept += k
    nv = state.robot.nv
    if not terms:
        return np.zeros((0, nv)), np.zeros(0), np.zeros(0) if feedforward else None, 0
    if len(terms) == 1:
        term, w = terms[0]
        A, b = term.A, term.b
        bff = b if term.b_ff is None else term.b_ff
        if w != 1.0:  # most tasks weigh 1: no copy for them
            A, b, bff = w * A, w * b, w * bff
        return A, b, bff if feedforward else None, kept
    buf = level.buffers.get(k_all)
    if buf is None:
        buf = level.buffers[k_all] = (np.empty((k_all, nv)), np.empty(k_all), np.empty(k_all))
    A, b, bff = buf
    r = 0
    for term, w in terms:
        k = term.A.shape[0]
        if w != 1.0:
            np.multiply(term.A, w, out=A[r : r + k])
            np.multiply(term.b, w, out=b[r : r + k])
        else:
            A[r : r + k] = term.A
            b[r : r + k] = term.b
        if feedforward:
            ff = term.b if term.b_ff is None else term.b_ff
            if w != 1.0:
                np.multiply(ff, w, out=bff[r : r + k])
            else:
                bff[r : r + k] = ff
        r += k
    return A, b, bff if feedforward else None, kept
