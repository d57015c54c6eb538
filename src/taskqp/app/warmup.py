"""Compiling every kernel of the shipped stacks and scenarios after an install (``dev.py`` runs
:func:`main`); the warm-up before each run is :func:`taskqp.app.simulate.warm_up_controller`."""

from __future__ import annotations

import sys
import time

from ..controller import Controller


def main() -> int:
    """Compile every kernel the shipped stacks and scenarios use: each stack warms up on each
    scenario (every path a cycle can take, :meth:`Controller.warm_up`), and each scenario
    runs a few cycles with its metrics (the clearance judges' kernels). dev.py runs this
    after installing, so that no run compiles; the default stack's kernels are compiled from
    the other end by the helper meanwhile (:mod:`taskqp.app.precompile`)."""
    from ..world import World
    from . import precompile
    from .config import available, load_scenario, load_stack
    from .simulate import simulate

    t0 = time.perf_counter()
    precompile.start()
    for scenario in available("scenarios"):
        sc = load_scenario(scenario)
        for name in available("tasks"):
            ctrl = Controller(load_stack(name, sc), sc.robot, World(sc.obstacles_at(0.0)), sc.dt)
            ctrl.warm_up(sc.q0, sc.reference)
        short = load_scenario(scenario, duration=20 * sc.dt)
        simulate(short, load_stack("qp", short))
    print(f"taskqp: kernels ready ({time.perf_counter() - t0:.1f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
