"""The boundary between user input and the kernels, in one place.

:func:`numbers` checks what a user configures (a position, a rotation, gains: finite numbers
of a shape) and raises :class:`ConfigError`. :func:`matrix` and :func:`vector` check what a
task or constraint returns each cycle (shape, dtype, memory order) and convert it or raise
:class:`OutputError`, so that a kernel only ever sees C-ordered float64 arrays of the shapes it
was compiled for; finiteness is not checked there: a NaN from a task is a numerical failure
that the controller's ladder handles, not a programming error."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .acceleration import ROBOT
from .errors import ConfigError, OutputError

_F64 = np.dtype(np.float64)


def real(field: str, value: Any, expected: str, *, gt: float | None = None,
         ge: float | None = None, le: float | None = None, finite: bool = True) -> float:
    """``value`` as a float if it is a real number (not a bool, not text) within the bounds
    given (and finite unless ``finite=False``), else :class:`ConfigError` naming ``field``
    with ``expected``."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_))
    v = float(value) if ok else math.nan
    ok = ok and not math.isnan(v) and (not finite or math.isfinite(v))
    ok = ok and (gt is None or v > gt) and (ge is None or v >= ge) and (le is None or v <= le)
    if not ok:
        raise ConfigError(field, value, expected)
    return v


def accelerations(field: str, value: Any, none_ok: bool = False) -> None:
    """Check an acceleration limit: one positive finite number or one per joint [rad/s^2],
    or ``"robot"`` (the robot's own, :mod:`taskqp.acceleration`), or None if ``none_ok``;
    else :class:`ConfigError` naming ``field``."""
    if (value is None and none_ok) or (isinstance(value, str) and value == ROBOT):
        return
    try:  # other text ("50", a misspelt "robot") is not read as a number
        a = np.asarray(value, dtype=float)
        ok = not isinstance(value, str) and bool(np.all(np.isfinite(a)) and np.all(a > 0))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ConfigError(field, value, "positive accelerations [rad/s^2], 'robot'"
                          + (" or None" if none_ok else ""))


def numbers(field: str, value: Any, shape: tuple[int, ...], unit: str = "",
            what: str | None = None) -> NDArray[np.float64]:
    """``value`` as a float array of ``shape`` with finite entries, or :class:`ConfigError`
    naming ``field`` (``what``: how to say what is expected, instead of "N numbers")."""
    if what is None:
        if not shape:
            what = "a number"
        elif len(shape) == 1:
            what = f"{shape[0]} numbers"
        else:
            what = f"numbers of shape {shape}"
        if unit:
            what = f"{what} [{unit}]"
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(field, value, what) from None
    if arr.shape != shape:
        raise ConfigError(field, value, what)
    if not np.all(np.isfinite(arr)):
        raise ConfigError(field, value, f"finite {what}")
    return arr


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
