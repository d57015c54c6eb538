"""A new controller's first cycles against its steady ones: each shipped stack on the paper
scene, a new Controller (new tasks from the stack file) per run, its first cycles' times beside
the median of its cycles after the tenth, interleaved stack by stack; and its first cycle with
a pair inside the activation zone (S_min below ZONE, the shipped stacks' d_pm) beside the
median of the ten after it. The process warms up once first (numba's kernels loaded), as a
user's does; what is left in these cycles is set-up done lazily and caches that are cold.
``python -m benchmarks`` makes a new controller for each of its repetitions, so these cycles
are among the ones its p99.9 counts.

    python -m benchmarks.first_cycle [--runs 20] [--steps 1200] [--out FILE]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pinocchio as pin

import taskqp

STACKS = ("traditional_eq14", "paper_eq25", "paper_eq25_ee", "qp")
SHOWN = 3  # first cycles shown one by one
ZONE = 3.0  # the shipped stacks' activation (d_pm, tasks/*.py)


def run(sc: taskqp.Scenario, name: str, steps: int) -> tuple[np.ndarray, int]:
    """((steps,) cycle times [us], the index of the first cycle with S_min below ZONE, or -1)
    of one new controller of stack ``name`` on scene ``sc``."""
    ctrl = taskqp.Controller(taskqp.load_stack(name, sc), sc.robot, taskqp.World(sc.obstacles),
                             sc.dt)
    q = sc.q0.copy()
    out = np.zeros(steps)
    near = -1
    for k in range(steps):
        r = ctrl.step(q, k * sc.dt, sc.reference)
        out[k] = r.time * 1e6
        if near < 0 and r.S_min.size and float(r.S_min.min()) < ZONE:
            near = k
        q = pin.integrate(sc.robot.model, q, r.qdot * sc.dt)
    return out, near


def table(times: dict[str, list[tuple[np.ndarray, int]]], header: str) -> str:
    """The markdown table of :func:`main`: per stack, the median over runs of each of the
    first cycles, the median of every run's cycles after the tenth, and their ratio; the
    median over runs of the first near cycle and of the ten after it (runs without one left
    out; "-" when none has one)."""
    lines = [header, "", "| stack | " + " | ".join(f"cycle {k + 1} [us]" for k in range(SHOWN))
             + " | after the tenth [us] | cycle 1 / after | first near cycle [us] "
             "| the ten after it [us] |", "|---|" + "---|" * (SHOWN + 4)]
    for name, runs in times.items():
        t = np.array([r[0] for r in runs])
        first = [float(np.median(t[:, k])) for k in range(SHOWN)]
        steady = float(np.median(t[:, 10:]))
        hits = [(r[0][r[1]], np.median(r[0][r[1] + 1:r[1] + 11])) for r in runs
                if 0 <= r[1] < len(r[0]) - 10]
        near = (f"{np.median([h[0] for h in hits]):.1f} | {np.median([h[1] for h in hits]):.1f}"
                if hits else "- | -")
        lines.append(f"| {name} | " + " | ".join(f"{x:.1f}" for x in first)
                     + f" | {steady:.1f} | {first[0] / steady:.2f} | {near} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20, help="new controllers per stack")
    ap.add_argument("--steps", type=int, default=1200, help="cycles per controller (> 10)")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/first_cycle.md"))
    args = ap.parse_args(argv)
    if args.steps <= 10 or args.runs < 1:
        ap.error(f"--steps {args.steps} --runs {args.runs}: expected --steps > 10, --runs >= 1")
    sc = taskqp.load_scenario("paper_iiwa14")
    for name in STACKS:  # the kernels loaded (or compiled) once, as a user's warm-up does
        taskqp.Controller(taskqp.load_stack(name, sc), sc.robot, taskqp.World(sc.obstacles),
                          sc.dt).warm_up(sc.q0, sc.reference)
    times: dict[str, list[tuple[np.ndarray, int]]] = {n: [] for n in STACKS}
    for i in range(args.runs):
        for name in STACKS:  # interleaved, stack by stack
            times[name].append(run(sc, name, args.steps))
        print(f"first_cycle: run {i + 1} of {args.runs}", flush=True)
    text = table(times, f"Written by `python -m benchmarks.first_cycle --runs {args.runs} "
                        f"--steps {args.steps}` (module docstring); medians over the runs.")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
