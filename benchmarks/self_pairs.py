"""What self-collision rows cost per cycle (issue 14's "self-collision pairs active"): the
Panda of scenarios/panda_self_collision.py with the default stack as shipped (rows for the
nearest 8 pairs within 8 cm), with every one of its 38 checked pairs a row every cycle
(activation 10 m, max_pairs 64), and without SelfCollision, repetitions interleaved in one
process, each the plain user loop of ``Controller.step`` (benchmarks/timing.py).

    python -m benchmarks.self_pairs [--reps 5] [--out benchmarks/results/self_pairs.md]
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

import taskqp
from taskqp.constraints import SelfCollision

from .timing import run_plain, stats_us


def _variants(sc: taskqp.Scenario) -> dict[str, taskqp.Stack]:
    base = taskqp.load_stack("qp", sc)
    others = [c for c in base.constraints if not isinstance(c, SelfCollision)]
    every = SelfCollision(margin=0.01, activation=10.0, gain=50.0, max_pairs=64)
    return {"without SelfCollision": dataclasses.replace(base, constraints=others),
            "default (nearest 8 within 8 cm)": base,
            f"every checked pair ({len(sc.robot.self_pairs)})":
                dataclasses.replace(base, constraints=[*others, every])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/self_pairs.md"))
    args = ap.parse_args()
    sc = taskqp.load_scenario("panda_self_collision")
    names = list(_variants(sc))
    for st in _variants(sc).values():  # warm-up, discarded
        taskqp.Controller(st, sc.robot, taskqp.World(sc.obstacles), sc.dt).warm_up(
            sc.q0, sc.reference)
        run_plain(sc, st)
    times: dict[str, list[np.ndarray]] = {n: [] for n in names}
    for _ in range(args.reps):
        for n, st in _variants(sc).items():
            times[n].append(run_plain(sc, st))
    base = float(np.median(np.concatenate(times[names[0]])))
    lines = ["Written by `python -m benchmarks.self_pairs`: panda_self_collision, the plain "
             f"loop's step time, {args.reps} interleaved repetitions of {sc.steps} cycles.", "",
             "| self-collision rows | median [µs] | p99 [µs] | × without |", "|---|---|---|---|"]
    for n in names:
        s = stats_us(np.concatenate(times[n]))
        lines.append(f"| {n} | {s['median']:.1f} | {s['p99']:.1f} | "
                     f"{s['median'] / (1e6 * base):.2f} |")
        print(lines[-1], flush=True)
    args.out.resolve().parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    print(f"written: {args.out}")


if __name__ == "__main__":
    main()
