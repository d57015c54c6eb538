"""Where the paper run's slowest cycles are: the default stack's plain loop (Controller.step,
then integrate; the warm-up first), five runs, the cycles split by whether a pair is below
the barrier's activation, the 20 slowest with the smallest S of their cycle, and the same runs
with Python's garbage collector off (gc.disable) and frozen (gc.freeze), interleaved.

    python -m benchmarks.tail [--runs 5] [--out benchmarks/results/tail.md]
"""

from __future__ import annotations

import argparse
import gc
from pathlib import Path

import numpy as np
import pinocchio as pin

import taskqp

ACTIVATION = 3.0  # the default stack's PseudoDistance activation (tasks/qp.py, D_PM)


def run(sc: taskqp.Scenario, stack: taskqp.Stack) -> tuple[np.ndarray, np.ndarray]:
    """(cycle times [us], the smallest S of each cycle) of one paper run."""
    ctrl = taskqp.Controller(stack, sc.robot, taskqp.World(sc.obstacles), sc.dt)
    ctrl.warm_up(sc.q0, sc.reference)
    q = sc.q0.copy()
    ts, S = np.zeros(sc.steps), np.zeros(sc.steps)
    for k in range(sc.steps):
        r = ctrl.step(q, k * sc.dt, sc.reference)
        ts[k], S[k] = r.time * 1e6, r.S_min.min()
        q = pin.integrate(sc.robot.model, q, r.qdot * sc.dt)
    return ts, S


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/tail.md"))
    args = ap.parse_args()
    sc = taskqp.load_scenario("paper_iiwa14")
    stack = taskqp.load_stack("qp", sc)
    modes = ("collector on", "collector off", "collector frozen")
    got: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {m: [] for m in modes}
    for _ in range(args.runs):  # the three modes interleaved, run by run
        for m in modes:
            gc.enable()
            gc.unfreeze()
            gc.collect()  # what the last mode left, collected before the run
            if m == "collector off":
                gc.disable()
            elif m == "collector frozen":
                gc.freeze()
            got[m].append(run(sc, stack))
    gc.enable()
    gc.unfreeze()
    lines = ["Written by `python -m benchmarks.tail` (module docstring), "
             f"{args.runs} paper runs of the default stack per mode.", "",
             "| mode | median [us] | p99 [us] | p99.9 [us] | p99.9 / median |",
             "|---|---|---|---|---|"]
    for m in modes:
        ts = np.concatenate([t for t, _ in got[m]])
        med, p99, p999 = np.median(ts), np.percentile(ts, 99), np.percentile(ts, 99.9)
        lines.append(f"| {m} | {med:.1f} | {p99:.1f} | {p999:.1f} | {p999 / med:.2f} |")
    ts = np.concatenate([t for t, _ in got["collector on"]])
    S = np.concatenate([s for _, s in got["collector on"]])
    near = S < ACTIVATION
    lines += ["", "Collector on:", "",
              "| cycles | share | median [us] | p99 [us] |", "|---|---|---|---|"]
    for name, m in ((f"a pair below S = {ACTIVATION:g} (barrier rows)", near),
                    ("no pair below it", ~near)):
        lines.append(f"| {name} | {m.mean():.3f} | {np.median(ts[m]):.1f} | "
                     f"{np.percentile(ts[m], 99):.1f} |")
    top = np.argsort(ts)[-20:][::-1]
    lines += ["", "The 20 slowest cycles [us] and the smallest S of each: " + ", ".join(
        f"{ts[i]:.0f} ({S[i]:.2f})" for i in top) + f"; {int(np.sum(S[top] >= 5.0))} of them "
        "with no pair below S = 5."]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
