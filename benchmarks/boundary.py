"""What a cycle pays at the Python/numba boundary, and where the rest of it goes.

    .venv/bin/python -m benchmarks.boundary [--stack qp] [--scenario paper_iiwa14] [--out DIR]

Counts, over one closed-loop run of the stack on the scenario: the taskqp kernels called
per cycle, the arrays passed to them and the arrays they return (every kernel of every taskqp
module wrapped for the second of two runs), and the Python function calls per cycle
(cProfile's count over a third run). Then times, on this machine, what numba's dispatcher
costs per array argument and per returned array (kernels that do nothing with 1 and 10 array
arguments, returning 0, 1 or 3 arrays), and DAQP's Python binding against its solver (one
``daqp.solve`` against ``daqp.Model.solve`` of the same problem set up once: the set-up and
the binding's argument handling are the difference). Writes
benchmarks/results/boundary.md.
"""

from __future__ import annotations

import argparse
import collections
import cProfile
import importlib
import pkgutil
import pstats
import timeit
from pathlib import Path

import daqp
import numba
import numpy as np

import taskqp

from .timing import run_plain

OUT = Path(__file__).resolve().parent / "results"


def _count(sc: taskqp.Scenario, stack: str) -> tuple[dict[str, list[float]], float]:
    from numba.core.registry import CPUDispatcher

    calls: collections.Counter[str] = collections.Counter()
    args: collections.Counter[str] = collections.Counter()
    rets: collections.Counter[str] = collections.Counter()

    def wrap(name: str, d: CPUDispatcher):  # type: ignore[no-untyped-def]
        def w(*a):  # type: ignore[no-untyped-def]
            r = d(*a)
            calls[name] += 1
            args[name] += sum(isinstance(x, np.ndarray) for x in a)
            rets[name] += sum(isinstance(x, np.ndarray) for x in (r if isinstance(r, tuple)
                                                                 else (r,)))
            return r
        return w

    run_plain(sc, taskqp.load_stack(stack, sc))  # compiled and warm
    saved = []
    for info in pkgutil.walk_packages(taskqp.__path__, "taskqp."):
        mod = importlib.import_module(info.name)
        for k, v in list(vars(mod).items()):
            if isinstance(v, CPUDispatcher):
                saved.append((mod, k, v))
                setattr(mod, k, wrap(f"{v.py_func.__module__.removeprefix('taskqp.')}."
                                     f"{v.py_func.__name__}", v))
    try:
        run_plain(sc, taskqp.load_stack(stack, sc))
    finally:
        for mod, k, v in saved:
            setattr(mod, k, v)
    T = sc.steps
    table = {k: [calls[k] / T, args[k] / calls[k], rets[k] / calls[k]]
             for k, _ in calls.most_common()}
    prof = cProfile.Profile()
    prof.enable()
    run_plain(sc, taskqp.load_stack(stack, sc))
    prof.disable()
    py_calls = pstats.Stats(prof).total_calls / T  # type: ignore[attr-defined]
    return table, py_calls


def _dispatch_costs(n: int = 200_000) -> dict[str, float]:
    @numba.njit
    def one(a):  # type: ignore[no-untyped-def]
        return a[0]

    @numba.njit
    def ten(a, b, c, d, e, f, g, h, i, j):  # type: ignore[no-untyped-def]
        return a[0] + j[0]

    @numba.njit
    def ret1(a):  # type: ignore[no-untyped-def]
        return a.copy()

    @numba.njit
    def ret3(a):  # type: ignore[no-untyped-def]
        return a.copy(), a.copy(), a.copy()

    x = np.zeros(7)
    X = np.zeros((7, 7))
    ten_args = [x, X] * 5
    one(x), ten(*ten_args), ret1(x), ret3(x)

    def ns(f):  # type: ignore[no-untyped-def]
        return min(timeit.repeat(f, number=n, repeat=3)) / n * 1e9

    t1, t10 = ns(lambda: one(x)), ns(lambda: ten(*ten_args))
    r1, r3 = ns(lambda: ret1(x)), ns(lambda: ret3(x))
    alloc = ns(lambda: x.copy())
    return {"call with 1 array [ns]": t1, "call with 10 arrays [ns]": t10,
            "per array argument [ns]": (t10 - t1) / 9,
            "per returned array, its copy aside [ns]": (r3 - r1) / 2 - alloc}


def _daqp_costs(n: int = 50_000) -> dict[str, float]:
    rng = np.random.default_rng(0)
    nv, m = 7, 12  # the default stack's level 1: 7 joints, a dozen rows
    M = rng.normal(size=(nv, nv))
    H, f, A = M @ M.T + np.eye(nv), rng.normal(size=nv), rng.normal(size=(m, nv))
    bu = np.concatenate([np.full(nv, 2.0), np.ones(m)])
    bl = np.concatenate([np.full(nv, -2.0), np.full(m, -1e30)])
    sense = np.zeros(nv + m, dtype=np.int32)
    model = daqp.Model()
    model.setup(H, f, A, bu, bl, sense)

    def us(g):  # type: ignore[no-untyped-def]
        return min(timeit.repeat(g, number=n, repeat=3)) / n * 1e6

    return {"daqp.solve [us]": us(lambda: daqp.solve(H, f, A, bu, bl, sense)),
            "daqp.Model.solve, set up once [us]": us(model.solve)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.boundary")
    p.add_argument("--stack", default="qp")
    p.add_argument("--scenario", default="paper_iiwa14")
    p.add_argument("--out", type=Path, default=OUT, help="directory for boundary.md")
    a = p.parse_args(argv)
    sc = taskqp.load_scenario(a.scenario)
    table, py_calls = _count(sc, a.stack)
    disp, dq = _dispatch_costs(), _daqp_costs()
    calls = sum(v[0] for v in table.values())
    n_args = sum(v[0] * v[1] for v in table.values())
    n_rets = sum(v[0] * v[2] for v in table.values())
    est = (n_args * disp["per array argument [ns]"]
           + n_rets * disp["per returned array, its copy aside [ns]"]) / 1e3
    lines = [f"# The Python/numba boundary: {a.stack} on {a.scenario}", "",
             f"`python -m benchmarks.boundary --stack {a.stack} --scenario {a.scenario}` "
             "(module docstring).", "",
             f"Per cycle: {calls:.1f} kernel calls, {n_args:.1f} array arguments, "
             f"{n_rets:.1f} returned arrays; {py_calls:.0f} Python function calls "
             "(cProfile's count). At the costs below the arrays alone come to about "
             f"{est:.1f} us a cycle.", "",
             "| kernel | calls a cycle | array arguments | returned arrays |",
             "|---|---|---|---|"]
    lines += [f"| `{k}` | {c:.2f} | {ar:.0f} | {r:.0f} |" for k, (c, ar, r) in table.items()]
    lines += ["", "| cost on this machine | |", "|---|---|"]
    lines += [f"| {k} | {v:.0f} |" for k, v in disp.items()]
    lines += [f"| {k} | {v:.2f} |" for k, v in dq.items()]
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "boundary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
