"""``taskqp report``: the paper reproduction page (docs/reproduction.md) and its figures.

    build(out="docs", quick=False)

runs every :class:`~taskqp.report.runs.RunSpec` of the plan on a process pool, draws the
figures, judges the claims and writes ``reproduction.md``, ``reproduction.json`` (every run's
metrics, the claims with the source of each number) and ``figures/*.png`` under ``out``.
"""

from __future__ import annotations

import datetime
import subprocess
import time
import uuid
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..files import write_json, write_text
from ..pool import default_jobs, run_all
from . import figures
from .claims import Book, claims
from .page import render
from .runs import LABELS, STACKS, plan, run

FIGURES = ("overview", "arm_paths", "pseudo_distance", "tracking_error", "joint_angles",
           "repulsion", "step_size")


@dataclass
class Report:
    """What one invocation wrote."""

    page: Path
    data: Path
    figures: list[Path]
    invocation: str
    runs: int
    failed: list[str]


def error_bound(sc: Any, S_kept: float = 0.0) -> float:
    """Lower bound [m] on the max tracking error of any run that keeps the end effector at
    pseudo-distance >= ``S_kept`` from every spherical obstacle: the end effector cannot come
    closer than R_s sqrt(1 + S) to a centre (eq. 2), wherever x_d(t) passes."""
    ts = np.linspace(0.0, sc.duration, 4001)
    xd = sc.reference.sample(ts)
    r_link = float(sc.robot.radii[-1])
    best = 0.0
    for o in sc.obstacles:
        if not np.allclose(o.semi_axes, o.semi_axes[0]) or not np.all(o.exponents == 1):
            continue  # the bound below is written for spheres
        R = (float(o.semi_axes[0]) + r_link) * np.sqrt(1.0 + max(S_kept, -1.0))
        best = max(best, float(np.max(R - np.linalg.norm(xd - o.center, axis=1))))
    return best


def _git_commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, timeout=5, cwd=Path(__file__).parent)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def build(out: str | Path = "docs", quick: bool = False, jobs: int | None = None,
          progress: bool = True) -> Report:
    """Run the plan and write the page, its data and its figures under ``out``."""
    from ..config import load_scenario
    from ..plots import compare_figure
    from ..result import Result

    out = Path(out)
    t0 = time.perf_counter()
    invocation = uuid.uuid4().hex
    p = plan(quick)
    jobs = default_jobs() if jobs is None else jobs
    records = run_all(run, p.runs, jobs=jobs, what="report run", label=lambda s: s.key,
                      progress=progress)
    runs = {r["key"]: r for r in records}
    for r in runs.values():
        r["invocation"] = invocation
    failed = [k for k, r in runs.items() if "error" in r]
    sc = load_scenario("paper_iiwa14", dt=p.dt_main)
    fig_dir = out / "figures"
    main = [runs[name] for name, _ in STACKS]
    bound = error_bound(sc)
    paths = {
        "arm_paths": figures.arm_paths(sc, main, fig_dir / "arm_paths.png"),
        "pseudo_distance": figures.pseudo_distance(sc, main, fig_dir / "pseudo_distance.png"),
        "tracking_error": figures.tracking_error(sc, main, fig_dir / "tracking_error.png", bound),
        "joint_angles": figures.joint_angles(sc, main, fig_dir / "joint_angles.png"),
        "repulsion": figures.repulsion(
            sc, [r for r in main if np.any(r["series"]["repulsion"])], fig_dir / "repulsion.png"),
        "step_size": figures.step_size(
            {name: {(dt, tm): runs[p.dt_key(name, dt, tm)] for dt in p.dts
                    for tm in ("smooth", "constant")} for name, _ in STACKS},
            fig_dir / "step_size.png", bound),
    }
    # the overview is the `taskqp compare` figure of the four main runs
    from ..config import load_stack

    overview = []
    for r in main:
        st = load_stack(r["spec"]["tasks"], sc)
        s = r["series"]
        overview.append(Result(sc, st, s["t"], s["q"], s["qdot"], s["x_ee"], s["x_d"],
                               s["S_min"], s["repulsion"], np.zeros(0), np.zeros(0),
                               np.zeros(0, bool), np.zeros(0, bool), metrics=r["metrics"]))
    paths["overview"] = compare_figure(overview, fig_dir / "overview.png")

    book = Book(runs)
    table = claims(book, LABELS)
    wall = time.perf_counter() - t0
    meta = {
        "invocation": invocation,
        "quick": quick,
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "commit": _git_commit(),
        "jobs": jobs,
        "wall_time_s": wall,
        "runs": len(runs),
        "dt_main": p.dt_main,
        "error_bound": bound,
    }
    page = render(meta, p, runs, table, sc, {k: v.relative_to(out) for k, v in paths.items()},
                  error_bound)
    data = {
        **meta,
        "claims": [asdict(c) for c in table],
        "runs": {k: {kk: vv for kk, vv in r.items() if kk != "series"} for k, r in runs.items()},
    }
    write_json(out / "reproduction.json", data, indent=1)
    write_text(out / "reproduction.md", page)
    return Report(out / "reproduction.md", out / "reproduction.json",
                  [paths[k] for k in FIGURES], invocation, len(runs), failed)
