"""The helper of the first compile (taskqp.app.precompile): its recorded signatures are
exactly what the warm-up and a run need, so that what it compiles is never compiled twice."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from numba.core import types

from taskqp.app import precompile


def test_what_the_helper_compiles_is_what_a_run_needs(tmp_path):
    """With an empty cache, the helper compiles every recorded kernel; a warm-up and a run
    after it then compile no taskqp kernel at all (every one loaded from the cache). A kernel
    added or changed since the file was written fails here: run
    ``python -m taskqp.app.precompile --record``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    helper = subprocess.run([sys.executable, "-m", "taskqp.app.precompile"], env=env,
                            capture_output=True, text=True, timeout=600)
    assert helper.returncode == 0, helper.stderr[-2000:]
    # record() raises unless it saw the compile of a probe it makes: it did listen
    again = [f"{m}.{n}" for m, n, _ in precompile.record(cache=str(tmp_path))]
    assert again == [], f"compiled again after the helper (re-record the signatures): {again}"


def test_the_recorded_file_names_real_kernels():
    entries = json.loads(precompile.SIGNATURES.read_text())
    assert len(entries) >= 40
    import importlib

    for module, name, args in entries:
        dispatcher = getattr(importlib.import_module(module), name)
        assert hasattr(dispatcher, "compile"), (module, name)
        assert [precompile.describe(precompile.numba_type(a)) for a in args] == args


def test_types_round_trip_and_others_are_refused():
    for t in (types.float64, types.int64, types.boolean,
              types.Array(types.float64, 2, "C"), types.Array(types.float64, 2, "F"),
              types.Array(types.boolean, 1, "C"), types.Array(types.int64, 1, "C"),
              types.Array(types.float64, 2, "C", readonly=True),
              types.Array(types.int32, 1, "C"), types.UniTuple(types.int64, 2),
              types.Tuple((types.int64, types.float64))):
        assert precompile.numba_type(precompile.describe(t)) == t
    with pytest.raises(TypeError, match="float64, int64, bool and tuples of them"):
        precompile.describe(types.complex128)


def test_off_by_environment(monkeypatch):
    monkeypatch.setenv("TASKQP_PRECOMPILE", "0")
    assert precompile.start() is None
