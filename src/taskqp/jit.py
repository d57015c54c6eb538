"""Compiled kernels for the per-cycle arithmetic.

A control cycle works on a few dozen numbers at a time (4 links x 3 obstacles, 7 joints), where
every numpy call costs more in overhead (1-3 us here) than in arithmetic. The inner loops that
run every cycle -- pair distances, the repulsive field, point Jacobians, the output guard --
are therefore plain loops compiled by numba (``@kernel``), cached on disk after the first run
(``__pycache__`` beside the source, or numba's user cache). ``NUMBA_DISABLE_JIT=1`` runs them
as ordinary Python, for a debugger.
"""

from __future__ import annotations

from typing import Any, Callable, TypeVar

from numba import njit

F = TypeVar("F", bound=Callable[..., Any])


def kernel(fn: F) -> F:
    """Compile ``fn`` with numba (nopython mode, cached on disk, GIL released)."""
    return njit(cache=True, nogil=True)(fn)  # type: ignore[no-any-return]


def warm_up(scenario: Any, stack: Any, say: bool = True) -> float:
    """One control cycle of ``stack`` on ``scenario`` (a fresh frame and controller, nothing
    kept), so that every kernel that cycle uses is compiled, or loaded from numba's cache,
    before a run starts; returns the seconds it took. While it takes longer than a second
    (compiling: the first run after an install or a change of the source) it says so."""
    import sys
    import threading
    import time

    from .frame import Frame

    note = threading.Timer(1.0, lambda: print(
        "taskqp: compiling the per-cycle kernels (once after an install; later runs load "
        "them from the cache) ...", file=sys.stderr, flush=True))
    t0 = time.perf_counter()
    if say:
        note.start()
    try:
        frame = Frame(scenario.robot, scenario.obstacles, scenario.reference, scenario.dt)
        frame.update(scenario.q0, 0.0)
        qdot = stack.controller().solve(frame)
        if stack.guard is not None:
            stack.guard.apply(frame, qdot)
    finally:
        note.cancel()
    return time.perf_counter() - t0


def main() -> int:
    """Compile every kernel the shipped stacks and scenarios use: each stack runs each
    scenario once, so that paths a first cycle does not take (a lower level that needs the
    solver, the hyperquadric search) are compiled too. dev.py runs this after installing,
    so that no run compiles in the middle of its loop."""
    import sys
    import time

    from .config import available, load_scenario, load_stack
    from .simulate import simulate

    t0 = time.perf_counter()
    for scenario in available("scenarios"):
        sc = load_scenario(scenario)
        for name in available("tasks"):
            simulate(sc, load_stack(name, sc), compute_metrics=False)
    print(f"taskqp: kernels ready ({time.perf_counter() - t0:.1f} s)", file=sys.stderr)
    return 0
