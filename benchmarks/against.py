"""This work tree's benchmarks beside another commit's, run back to back on this machine.

    .venv/bin/python -m benchmarks.against REV [--rounds 2] [--out DIR]
    .venv/bin/python -m benchmarks.against REV --simulate [--rounds 3]

REV (a commit, tag or branch) is checked out into a temporary git worktree, and
``python -m benchmarks`` runs there (its own code, scenarios and benchmarks, with this
environment's packages) and here, alternately, ``--rounds`` times each: REV, this, REV, this.
The table gives each stack's cycle median (the median over the rounds of each run's median)
and the ratio this / REV. What both commits measure must have the same name in their
``bench.json`` (a case one of them lacks is left out).

``--simulate`` measures instead what any commit's public API offers, with no instrumentation:
each shipped stack's ``taskqp.simulate`` of the paper scenario, four repetitions, the median
of its ``cycle_time`` (what each commit counts as a cycle; see docs/benchmarks.md).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from statistics import median

ROOT = Path(__file__).resolve().parent.parent


def _run(where: Path, out: Path, src: Path, quick: bool) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src))
    print(f"against: python -m benchmarks in {where}", file=sys.stderr, flush=True)
    subprocess.run([sys.executable, "-m", "benchmarks", "--out", str(out),
                    *(["--quick"] if quick else [])], cwd=where, env=env, check=True)
    return json.loads((out / "bench.json").read_text())


SIMULATE = """
import json, sys, numpy as np, taskqp
sc = taskqp.load_scenario("paper_iiwa14")
names = ["traditional_eq14", "paper_eq25", "paper_eq25_ee", "qp"]
out = {n: [] for n in names}
for n in names:
    taskqp.simulate(sc, taskqp.load_stack(n, sc), compute_metrics=False)
for rep in range(4):
    for n in names:
        out[n].append(taskqp.simulate(sc, taskqp.load_stack(n, sc),
                                      compute_metrics=False).cycle_time)
rows = [{"stack": n, "cycle_us": {"median": float(np.median(np.concatenate(v)) * 1e6)}}
        for n, v in out.items()]
open(sys.argv[1], "w").write(json.dumps({"stacks": rows}))
"""


def _simulate(where: Path, out: Path, src: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src))
    out.mkdir(parents=True, exist_ok=True)
    print(f"against: simulate in {where}", file=sys.stderr, flush=True)
    subprocess.run([sys.executable, "-c", SIMULATE, str(out / "simulate.json")], cwd=where,
                   env=env, check=True)
    return json.loads((out / "simulate.json").read_text())


def _stacks(runs: list[dict]) -> dict[str, float]:
    per: dict[str, list[float]] = {}
    for r in runs:
        for row in r["stacks"]:
            per.setdefault(row["stack"], []).append(row["cycle_us"]["median"])
    return {k: median(v) for k, v in per.items()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rev", help="the commit to compare with")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--out", default="out/against", help="where the table and runs go")
    ap.add_argument("--quick", action="store_true", help="the smoke run (numbers meaningless)")
    ap.add_argument("--simulate", action="store_true",
                    help="each commit's taskqp.simulate cycle times instead of its benchmarks")
    args = ap.parse_args(argv)
    out = Path(args.out).resolve()  # the runs happen in other working directories
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        wt = Path(tmp) / "rev"
        subprocess.run(["git", "worktree", "add", "--detach", str(wt), args.rev], cwd=ROOT,
                       check=True, capture_output=True)
        try:
            theirs, ours = [], []
            for k in range(args.rounds):
                if args.simulate:
                    theirs.append(_simulate(wt, out / f"rev_{k}", wt / "src"))
                    ours.append(_simulate(ROOT, out / f"this_{k}", ROOT / "src"))
                else:
                    theirs.append(_run(wt, out / f"rev_{k}", wt / "src", args.quick))
                    ours.append(_run(ROOT, out / f"this_{k}", ROOT / "src", args.quick))
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(wt)], cwd=ROOT,
                           check=False, capture_output=True)
    a, b = _stacks(theirs), _stacks(ours)
    what = "taskqp.simulate" if args.simulate else "python -m benchmarks"
    lines = [f"Cycle medians [us], {args.rounds} alternating runs each of `{what}`"
             f" ({args.rev} vs this work tree):", "",
             f"| stack | {args.rev} | this | this / {args.rev} |", "|---|---|---|---|"]
    for name in [n for n in b if n in a]:
        lines.append(f"| {name} | {a[name]:.1f} | {b[name]:.1f} | {b[name] / a[name]:.2f} |")
    text = "\n".join(lines) + "\n"
    (out / "against.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
