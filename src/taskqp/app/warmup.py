"""Compiling (or loading from numba's cache) the per-cycle kernels before a run."""

from __future__ import annotations

import sys
import threading
import time

from ..controller import Controller
from ..stack import Stack
from ..world import World
from .config import available, load_scenario, load_stack
from .scenario import Scenario
from .simulate import simulate


def warm_up(scenario: Scenario, stack: Stack, say: bool = True) -> float:
    """One control cycle of ``stack`` on ``scenario`` (a fresh controller, nothing kept), so
    that every kernel that cycle uses is compiled, or loaded from numba's cache, before a run
    starts; returns the seconds it took. While it takes longer than a second (compiling: the
    first run after an install or a change of the source) it says so."""
    note = threading.Timer(1.0, lambda: print(
        "taskqp: compiling the per-cycle kernels (once after an install; later runs load "
        "them from the cache) ...", file=sys.stderr, flush=True))
    t0 = time.perf_counter()
    if say:
        note.start()
    try:
        ctrl = Controller(stack, scenario.robot, World(scenario.obstacles), scenario.dt)
        ctrl.step(scenario.q0, 0.0, scenario.reference)
    finally:
        note.cancel()
    return time.perf_counter() - t0


def main() -> int:
    """Compile every kernel the shipped stacks and scenarios use: each stack runs each
    scenario once, so that paths a first cycle does not take (a lower level that needs the
    solver, the hyperquadric search) are compiled too. dev.py runs this after installing,
    so that no run compiles in the middle of its loop."""
    t0 = time.perf_counter()
    for scenario in available("scenarios"):
        sc = load_scenario(scenario)
        for name in available("tasks"):
            simulate(sc, load_stack(name, sc), compute_metrics=False)
    print(f"taskqp: kernels ready ({time.perf_counter() - t0:.1f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
