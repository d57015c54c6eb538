"""What the jerk limit costs per cycle: the default stack (tasks/qp.py) and the same with
JointJerkLimits (tasks/qp_smooth.py) on the paper scene and on moving_sphere, repetitions
interleaved (qp, qp_smooth, qp, ...) in one process, each the plain user loop of
``Controller.step`` (benchmarks/timing.py). A cycle of qp_smooth solves the stack a second
time when its command leaves the jerk box, a third when that fails (docs/smooth-commands.md);
the table counts the passes beyond one a cycle.

    python -m benchmarks.smooth [--reps 5] [--out benchmarks/results/smooth.md]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pinocchio as pin

import taskqp
from taskqp.controllers.qp import QPController

from .timing import stats_us

SCENES = ("paper_iiwa14", "moving_sphere")
STACKS = ("qp", "qp_smooth")


def _run(sc: taskqp.Scenario, stack: taskqp.Stack) -> tuple[np.ndarray, int]:
    """(T,) step times [s] of the plain loop, and the passes of the stack beyond one a cycle."""
    ctrl = taskqp.Controller(stack, sc.robot, taskqp.World(sc.obstacles), sc.dt)
    mode = ctrl.mode
    passes = [0]
    if isinstance(mode, QPController):  # count the cascades, not timed separately
        cascade = mode._cascade

        def counted(*args, **kwargs):
            passes[0] += 1
            return cascade(*args, **kwargs)

        mode._cascade = counted  # type: ignore[method-assign]
    q, model, ref, dt = sc.q0.copy(), sc.robot.model, sc.reference, sc.dt
    motions = sc.motions
    out = np.zeros(sc.steps)
    for k in range(sc.steps):
        for name, motion in motions.items():
            p, R, v, w = motion(k * dt)
            ctrl.world.set_pose(name, p, R, linear=v, angular=w)
        res = ctrl.step(q, k * dt, ref)
        out[k] = res.time
        q = pin.integrate(model, q, res.qdot * dt)
    return out, passes[0] - sc.steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/smooth.md"))
    args = ap.parse_args()
    out = args.out.resolve()
    lines = ["Written by `python -m benchmarks.smooth`: the plain loop's step time, "
             f"{args.reps} interleaved repetitions of each run, medians over all cycles.", "",
             "| scene | stack | median [µs] | p99 [µs] | ratio of medians "
             "| extra passes of the stack (of each run's) |", "|---|---|---|---|---|---|"]
    for name in SCENES:
        sc = taskqp.load_scenario(name)
        times: dict[str, list[np.ndarray]] = {s: [] for s in STACKS}
        twice: dict[str, int] = {}
        for s in STACKS:  # warm-up, discarded
            st = taskqp.load_stack(s, sc)
            taskqp.Controller(st, sc.robot, taskqp.World(sc.obstacles), sc.dt).warm_up(
                sc.q0, sc.reference)
            _run(sc, st)
        for _ in range(args.reps):
            for s in STACKS:
                t, n = _run(sc, taskqp.load_stack(s, sc))
                times[s].append(t)
                twice[s] = n
        base = float(np.median(np.concatenate(times["qp"])))
        for s in STACKS:
            st_us = stats_us(np.concatenate(times[s]))
            lines.append(f"| {name} | {s} | {st_us['median']:.1f} | {st_us['p99']:.1f} | "
                         f"{st_us['median'] / (1e6 * base):.2f} | {twice[s]} of {sc.steps} |")
            print(lines[-1], flush=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    print(f"written: {out}")


if __name__ == "__main__":
    main()
