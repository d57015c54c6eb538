"""The decorator of the compiled kernels for the per-cycle arithmetic.

A control cycle works on a few dozen numbers at a time (4 links x 3 obstacles, 7 joints), where
every numpy call costs more in overhead (1-3 us here) than in arithmetic. The inner loops that
run every cycle -- pair distances, the repulsive field, point Jacobians, the output guard, the
QP's level algebra -- are therefore plain loops compiled by numba (``@kernel``), cached on disk
after the first run (``__pycache__`` beside the source, or numba's user cache). Each has a
plain numpy twin of the same formula in ``tests/kernels`` that it is held to.
``NUMBA_DISABLE_JIT=1`` runs them as ordinary Python, for a debugger. Compiling them before a
run (the warm-up) is the app's business: :mod:`taskqp.app.warmup`.

Kernels take only arrays the core made (C-ordered float64 or the integer and boolean arrays
built at set-up): what user code returns is checked and converted at the boundary
(:mod:`taskqp.checks`), so a kernel never compiles a new specialisation in the loop.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

from numba import njit

F = TypeVar("F", bound=Callable[..., Any])


def kernel(fn: F) -> F:
    """Compile ``fn`` with numba (nopython mode, cached on disk, GIL released)."""
    # numba's Dispatcher stands in for the function; its stubs do not say so
    return njit(cache=True, nogil=True)(fn)  # type: ignore[return-value]
