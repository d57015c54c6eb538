"""The benchmark entry point runs (quick mode) and writes its files: it cannot rot.
No timing is asserted here; speed is measured by `python -m benchmarks`, not by tests."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_quick_benchmark_writes_every_case(tmp_path):
    r = subprocess.run([sys.executable, "-m", "benchmarks", "--quick", "--out", str(tmp_path)],
                       cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    res = json.loads((tmp_path / "bench.json").read_text())
    assert res["quick"] is True
    assert {row["stack"] for row in res["stacks"]} >= {"traditional_eq14", "qp (daqp)",
                                                        "qp (proxqp)", "qp (osqp)"}
    for row in res["stacks"]:
        parts = sum(row[f"{k}_us"]["median"] for k in ("kinematics", "distances", "assembly",
                                                       "solve"))
        assert row["cycle_us"]["median"] > 0 and parts > 0
    assert res["floor"]["cycle_us"]["median"] > 0 and res["floor"]["daqp_cycle_us"]["median"] > 0
    assert res["solvers"]["level1"]["problems"] > 0
    assert res["solvers"]["level1"]["daqp_us"]["median"] > 0
    assert [row["obstacles"] for row in res["scaling"]] == [1, 10, 100, 100, 3]
    assert [row.get("broad_phase", True) for row in res["scaling"]] == [True] * 3 + [False, True]
    bp = res["broad_phase"]
    assert bp["obstacles"] == 30 and bp["on"]["cycle_us"]["median"] > 0
    assert bp["off"]["distances_us"]["median"] > 0
    assert res["recording"]["with_s"] > 0 and res["recording"]["without_s"] > 0
    assert "| qp (daqp) |" in (tmp_path / "bench.md").read_text()
    assert not list(tmp_path.glob("*.rrd"))  # the recordings it made are cleaned up


def test_against_runs_another_commit_beside_this_tree(tmp_path):
    """benchmarks.against: a worktree of HEAD and this tree, quick runs, one table. (Compared
    with itself here, so that the test needs no particular history.)"""
    r = subprocess.run([sys.executable, "-m", "benchmarks.against", "HEAD", "--rounds", "1",
                        "--quick", "--out", str(tmp_path)], cwd=ROOT, capture_output=True,
                       text=True, timeout=900, check=False)
    assert r.returncode == 0, r.stderr[-2000:]
    table = (tmp_path / "against.md").read_text()
    assert "| qp (daqp) |" in table and "this / HEAD" in table
    listed = subprocess.run(["git", "worktree", "list"], cwd=ROOT, capture_output=True,
                            text=True, check=True).stdout
    assert str(tmp_path) not in listed and "/rev" not in listed  # the worktree is gone


def test_smooth_benchmark_writes_its_table(tmp_path):
    """benchmarks.smooth: qp and qp_smooth side by side, with the second passes counted."""
    out = tmp_path / "smooth.md"
    r = subprocess.run([sys.executable, "-m", "benchmarks.smooth", "--reps", "1", "--out",
                        str(out)], cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = [line.split("|")[1:-1] for line in out.read_text().splitlines()
            if line.startswith("| paper") or line.startswith("| moving")]
    assert [(c[0].strip(), c[1].strip()) for c in rows] == [
        ("paper_iiwa14", "qp"), ("paper_iiwa14", "qp_smooth"), ("moving_sphere", "qp"),
        ("moving_sphere", "qp_smooth")]
    extra = {(c[0].strip(), c[1].strip()): int(c[5].split()[0]) for c in rows}
    assert extra[("paper_iiwa14", "qp")] == 0 and extra[("paper_iiwa14", "qp_smooth")] > 0


def test_self_pairs_benchmark_writes_its_table(tmp_path):
    """benchmarks.self_pairs: the Panda without, with the default and with every checked
    self-collision pair as a row."""
    out = tmp_path / "self_pairs.md"
    r = subprocess.run([sys.executable, "-m", "benchmarks.self_pairs", "--reps", "1", "--out",
                        str(out)], cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = [line for line in out.read_text().splitlines()
            if line.startswith("| without") or line.startswith("| default")
            or line.startswith("| every checked pair (38)")]
    assert len(rows) == 3 and rows[0].split("|")[4].strip() == "1.00"


def test_the_boundary_count_runs(tmp_path):
    """benchmarks.boundary: the kernels a cycle calls, counted by wrapping them; the default
    stack's evaluate its pairs once a cycle and solve its levels in one cascade call."""
    r = subprocess.run([sys.executable, "-m", "benchmarks.boundary", "--out", str(tmp_path)],
                       cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    text = (tmp_path / "boundary.md").read_text()
    # the pair kernels write into the cycle state's arrays: S_min alone is handed back
    assert "| `geometry.segment._pairs` | 1.00 | 17 | 1 |" in text
    assert "| `geometry.capsule_pairs._pairs` | 1.00 | 11 | 0 |" in text
    assert "| `controllers.cascade.cascade` | 1.00 |" in text


def test_the_tail_benchmark_runs(tmp_path):
    """benchmarks.tail: the paper run's cycle times by collector mode and by whether a pair is
    near, from one run each."""
    out = tmp_path / "tail.md"
    r = subprocess.run([sys.executable, "-m", "benchmarks.tail", "--runs", "1", "--out",
                        str(out)], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    text = out.read_text()
    for mode in ("collector on", "collector off", "collector frozen"):
        assert f"| {mode} |" in text
    assert "The 20 slowest cycles" in text


def test_the_first_cycle_benchmark_writes_its_table(tmp_path):
    """benchmarks.first_cycle: each shipped stack's first cycles beside its steady ones, and
    a clear error for a run too short to have a steady part."""
    out = tmp_path / "first_cycle.md"
    r = subprocess.run([sys.executable, "-m", "benchmarks.first_cycle", "--runs", "1",
                        "--steps", "12", "--out", str(out)], cwd=ROOT, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = [ln for ln in out.read_text().splitlines() if ln.startswith("| ")][1:]
    assert [ln.split(" | ")[0][2:] for ln in rows] == [
        "traditional_eq14", "paper_eq25", "paper_eq25_ee", "qp"]
    for ln in rows:
        cells = ln.strip("| ").split(" | ")[1:]
        first = [float(x) for x in cells[:5]]
        assert len(cells) == 7 and all(x > 0 for x in first)
        assert first[4] == pytest.approx(first[0] / first[3], rel=0.02)
        assert cells[5:] == ["-", "-"]  # 12 cycles: no pair comes near in them
    bad = subprocess.run([sys.executable, "-m", "benchmarks.first_cycle", "--steps", "5"],
                         cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "--steps 5 --runs 20: expected --steps > 10" in bad.stderr


def test_the_first_cycle_table_takes_the_first_near_cycle_and_the_ten_after_it():
    from benchmarks.first_cycle import table

    t = np.full(40, 10.0)
    t[0], t[25] = 50.0, 30.0  # the first cycle; the first near one (index 25)
    t[26:36] = 12.0
    runs = {"a": [(t, 25), (t, 25), (t, -1)], "b": [(t, -1)], "c": [(t, 35)]}
    rows = [ln for ln in table(runs, "h").splitlines() if ln.startswith("| ")][1:]
    assert rows[0] == "| a | 50.0 | 10.0 | 10.0 | 10.0 | 5.00 | 30.0 | 12.0 |"
    # no near cycle, or one without ten cycles after it: left out
    assert rows[1].endswith("| - | - |") and rows[2].endswith("| - | - |")


def test_the_first_run_timeline_reads_both_processes_logs(tmp_path):
    """benchmarks.first_run_timeline's reading of the compile logs: top-level compiles only
    (a nested one is inside its caller's), each process's busy time."""
    from benchmarks.first_run_timeline import timeline

    (tmp_path / "1.log").write_text("100.0 START -m run\n101.0 S m.outer\n101.5 S m.inner\n"
                                    "102.0 E m.inner\n103.0 E m.outer\n103.5 S m.b\n"
                                    "104.0 E m.b\n")
    text = timeline(tmp_path, 100.0)
    assert "m.inner" not in text
    assert "1.00 -   3.00  ( 2.00 s)  m.outer" in text
    assert "3.50 -   4.00  ( 0.50 s)  m.b" in text
    assert "compiling 2.50 s" in text


def test_the_instrumented_controller_prepares_the_inner_components():
    """The tasks and constraints inside the timing wrappers are prepared too (the stack's
    components include a wrapper's ``inner``): the instrumented runs' first cycle does the
    work of a bare controller's first cycle."""
    import taskqp
    from benchmarks.timing import Clock, instrumented_controller
    from taskqp.constraints import JointAccelerationLimits
    from taskqp.tasks import Posture

    sc = taskqp.load_scenario("paper_iiwa14")
    stack = taskqp.load_stack("qp", sc)
    instrumented_controller(sc, stack, Clock())
    comps = list(stack.components())
    assert next(c for c in comps if isinstance(c, Posture))._robot is sc.robot
    acc = next(c for c in comps if isinstance(c, JointAccelerationLimits))
    assert acc._a is not None and acc._a[0] == id(sc.robot)


def test_the_plan_benchmark_writes_its_table(tmp_path):
    """benchmarks.plan: the plan beside the Python path on each scene (their ratio the two
    medians'), and a clear error for no runs."""
    out = tmp_path / "plan.md"
    r = subprocess.run([sys.executable, "-m", "benchmarks.plan", "--runs", "1", "--steps", "30",
                        "--no-compile", "--out", str(out)], cwd=ROOT, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = [ln for ln in out.read_text().splitlines() if ln.startswith("| ")][1:]
    assert [ln.split(" | ")[0][2:] for ln in rows] == ["paper_iiwa14, qp", "panda_shelf, qp"]
    for ln in rows:
        on, off, ratio = (float(x) for x in ln.strip("| ").split(" | ")[1:])
        assert on > 0 and off > 0 and ratio == pytest.approx(on / off, abs=2e-3)
    bad = subprocess.run([sys.executable, "-m", "benchmarks.plan", "--runs", "0"], cwd=ROOT,
                         capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "--runs 0 and --steps 3000: expected both >= 1" in bad.stderr
