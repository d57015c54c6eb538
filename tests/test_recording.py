"""The .rrd read back: entities, row counts, blueprint."""

from __future__ import annotations

import subprocess
import sys
from collections import defaultdict

import numpy as np
import rerun.chunk as rc

import taskqp
from taskqp.app.recording import ARM_EVERY, record


def test_recording_has_entities_and_rows(tmp_path):
    sc = taskqp.load_scenario("paper_iiwa14", duration=0.5)
    st = taskqp.load_stack("qp", sc)
    res = taskqp.simulate(sc, st, compute_metrics=False)
    path = record(res, tmp_path / "run.rrd")
    reader = rc.RrdReader(str(path))
    rows: dict[str, int] = defaultdict(int)
    static: set[str] = set()
    for ch in reader.stream():
        if ch.is_static:
            static.add(ch.entity_path)
        else:
            rows[ch.entity_path] += ch.num_rows
    T = sc.steps
    for e in ["/plots/tracking_error", "/plots/pseudo_distance", "/plots/joints",
              "/plots/repulsion", "/plots/cycle_time_us", "/world/ee", "/world/ee_desired",
              "/world/repulsion"]:
        assert rows[e] == T, e
    assert rows["/world/arm"] == len(range(0, T, ARM_EVERY))
    assert {"/world/obstacles", "/world/reference"} <= static
    assert reader.blueprints(), "default blueprint stored in the file"
    # values survive the round trip
    batch = next(ch for ch in reader.stream() if ch.entity_path == "/plots/joints"
                 and not ch.is_static).to_record_batch()
    col = batch.column("Scalars:scalars").to_pylist()
    assert np.allclose(col[0], res.q[0])
    verify = subprocess.run([sys.executable, "-m", "rerun", "rrd", "verify", str(path)],
                            capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr[-500:]


def test_a_moving_obstacle_moves_in_the_recording(tmp_path):
    sc = taskqp.load_scenario("moving_sphere", duration=0.5)
    res = taskqp.simulate(sc, taskqp.load_stack("qp", sc), compute_metrics=False)
    reader = rc.RrdReader(str(record(res, tmp_path / "run.rrd")))
    chunks = [ch for ch in reader.stream()
              if ch.entity_path == "/world/obstacles" and not ch.is_static]
    assert sum(ch.num_rows for ch in chunks) == len(range(0, sc.steps, ARM_EVERY))
    centers = [c for ch in chunks
               for c in ch.to_record_batch().column("Ellipsoids3D:centers").to_pylist()]
    ys = [float(np.asarray(c)[0][1]) for c in centers]
    assert ys[0] > ys[-1] + 0.1  # it moved along -y (0.3 m/s for half a second)
