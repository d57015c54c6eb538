"""The boundary between user code and the kernels: what a task or constraint returns is
checked here once (shape, dtype, memory order) and converted or rejected, so that a kernel only
ever sees C-ordered float64 arrays of the shapes it was compiled for. Finiteness is not checked
here: a NaN from a task is a numerical failure that the controller's ladder handles, not a
programming error."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import OutputError

_F64 = np.dtype(np.float64)


def _fast(a: Any, ndim: int) -> bool:
    return (type(a) is np.ndarray and a.dtype == _F64 and a.ndim == ndim
            and a.flags.c_contiguous)


def matrix(owner: object, what: str, A: Any, cols: int) -> NDArray[np.float64]:
    """A (k, cols) C-ordered float64 array from ``A``, or :class:`OutputError`."""
    if not (_fast(A, 2) and A.shape[1] == cols):
        try:
            A = np.ascontiguousarray(A, dtype=np.float64)
        except (TypeError, ValueError):
            raise OutputError(type(owner).__name__, what, type(A).__name__,
                              f"an array of shape (k, {cols})") from None
        if A.ndim != 2 or A.shape[1] != cols:
            raise OutputError(type(owner).__name__, what, f"shape {A.shape}",
                              f"shape (k, {cols})")
    return A


def vector(owner: object, what: str, b: Any, k: int) -> NDArray[np.float64]:
    """A (k,) C-ordered float64 array from ``b``, or :class:`OutputError`."""
    if not (_fast(b, 1) and b.shape[0] == k):
        try:
            b = np.ascontiguousarray(b, dtype=np.float64)
        except (TypeError, ValueError):
            raise OutputError(type(owner).__name__, what, type(b).__name__,
                              f"an array of shape ({k},)") from None
        if b.shape != (k,):
            raise OutputError(type(owner).__name__, what, f"shape {b.shape}", f"shape ({k},)")
    return b
