"""The QP's compiled plan (taskqp.controllers.plan) beside its Python path: the same stack on
the same scene, one controller with ``mode.compiled_plan = True`` and one without, each
warmed up, runs interleaved (plan, Python, plan, ...), each a closed-loop run from q0 with a
new controller; medians over every cycle of every run, and their ratio. Then what the plan's
kernel costs to compile: the default stack's warm-up (``Controller.warm_up``, every path a
cycle can take) in a new process with an empty numba cache (``NUMBA_CACHE_DIR`` a new folder,
no precompile helper), with the plan and without, each compiling every kernel it calls.

    python -m benchmarks.plan [--runs 5] [--steps 3000] [--no-compile] [--out FILE]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import taskqp

SCENES = (("paper_iiwa14", "qp"), ("panda_shelf", "qp"))

_FIRST = """
import time, taskqp
sc = taskqp.load_scenario("paper_iiwa14")
ctrl = taskqp.Controller(taskqp.load_stack("qp", sc), sc.robot, taskqp.World(sc.obstacles), sc.dt)
ctrl.mode.compiled_plan = {plan}
t0 = time.perf_counter()
ctrl.warm_up(sc.q0, sc.reference)
print(time.perf_counter() - t0)
"""


def run(sc: taskqp.Scenario, stack: str, plan: bool, steps: int) -> np.ndarray:
    """(steps,) cycle times [us] of a new controller, its plan on or off."""
    ctrl = taskqp.Controller(taskqp.load_stack(stack, sc), sc.robot, taskqp.World(sc.obstacles),
                             sc.dt)
    ctrl.mode.compiled_plan = plan
    ctrl.warm_up(sc.q0, sc.reference)  # (a plan runs from its controller's warm-up on)
    q = sc.q0.copy()
    out = np.zeros(steps)
    for k in range(steps):
        r = ctrl.step(q, k * sc.dt, sc.reference)
        out[k] = r.time * 1e6
        q = pin.integrate(sc.robot.model, q, r.qdot * sc.dt)
    return out


def warm_up(plan: bool) -> float:
    """Seconds of a warm-up in a new process with an empty numba cache."""
    with tempfile.TemporaryDirectory() as cache:
        out = subprocess.run([sys.executable, "-c", _FIRST.format(plan=plan)], check=True,
                             capture_output=True, text=True,
                             env=dict(os.environ, NUMBA_CACHE_DIR=cache,
                                      TASKQP_PRECOMPILE="0"))
    return float(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.plan", description=__doc__.split(
        "\n\n")[0])
    p.add_argument("--runs", type=int, default=5, help="runs of each, interleaved")
    p.add_argument("--steps", type=int, default=3000, help="cycles a run (at most the scene's)")
    p.add_argument("--no-compile", action="store_true", help="leave out the compile times")
    p.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "plan.md")
    a = p.parse_args(argv)
    if a.runs < 1 or a.steps < 1:
        print(f"benchmarks.plan: --runs {a.runs} and --steps {a.steps}: expected both >= 1",
              file=sys.stderr)
        return 2
    t_start = time.time()
    lines = ["# The QP's compiled plan beside its Python path", "",
             f"`python -m benchmarks.plan --runs {a.runs} --steps {a.steps}` (module "
             "docstring).", "",
             "| scene, stack | plan median [us] | Python path median [us] | plan / Python |",
             "|---|---|---|---|"]
    for name, stack in SCENES:
        sc = taskqp.load_scenario(name)
        steps = min(a.steps, sc.steps)
        run(sc, stack, True, 20)  # (kernels loaded)
        run(sc, stack, False, 20)
        on, off = [], []
        for i in range(a.runs):
            print(f"benchmarks.plan: {name} run {i + 1}/{a.runs}", file=sys.stderr)
            on.append(run(sc, stack, True, steps))
            off.append(run(sc, stack, False, steps))
        m_on, m_off = np.median(np.concatenate(on)), np.median(np.concatenate(off))
        lines.append(f"| {name}, {stack} | {m_on:.1f} | {m_off:.1f} | {m_on / m_off:.3f} |")
    if not a.no_compile:
        print("benchmarks.plan: two warm-ups with an empty cache (about a minute each)",
              file=sys.stderr)
        with_plan, without = warm_up(True), warm_up(False)
        lines += ["", "| warm-up, empty numba cache (default stack, paper scene) | [s] |",
                  "|---|---|", f"| plan on | {with_plan:.1f} |", f"| plan off | {without:.1f} |",
                  f"| the difference | {with_plan - without:.1f} |"]
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"benchmarks.plan: {time.time() - t_start:.0f} s, written to {a.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
