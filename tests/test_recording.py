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
