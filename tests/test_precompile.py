"""The helper of the first compile (taskqp.app.precompile): its recorded signatures are
exactly what the warm-up and a run need, so that what it compiles is never compiled twice."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading

import pytest
from numba import njit
from numba.core import types

from taskqp.app import precompile


def _cold(env: dict[str, str]) -> str:
    out = subprocess.run([sys.executable, "-c", "from taskqp.app import precompile; "
                          "print(precompile.cold())"], env=env, capture_output=True, text=True,
                         timeout=120)
    return out.stdout.strip()


def test_what_the_helper_compiles_is_what_a_run_needs(tmp_path):
    """With an empty cache, the helper compiles every recorded kernel; a warm-up and a run
    after it then compile no taskqp kernel at all (every one loaded from the cache). A kernel
    added or changed since the file was written fails here: run
    ``python -m taskqp.app.precompile --record``. The cache is cold before the helper and no
    longer after it (what ``taskqp run`` asks before it starts the helper)."""
    log = tmp_path / "helper.log"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"),
               TASKQP_PRECOMPILE_LOG=str(log))
    assert _cold(env) == "True"
    helper = subprocess.run([sys.executable, "-m", "taskqp.app.precompile"], env=env,
                            capture_output=True, text=True, timeout=600)
    assert helper.returncode == 0, helper.stderr[-2000:]
    assert _cold(env) == "False"
    # its log: every compile's start and end, the largest block's first
    lines = log.read_text().splitlines()
    assert lines[0] == "S taskqp.controllers.cascade.cascade"
    assert sum(x.startswith("S ") for x in lines) == sum(x.startswith("E ") for x in lines) > 40
    # record() raises unless it saw the compile of a probe it makes: it did listen
    again = [f"{m}.{n}" for m, n, _, _ in precompile.record(cache=str(tmp_path / "cache"))]
    assert again == [], f"compiled again after the helper (re-record the signatures): {again}"


def test_the_helper_takes_the_largest_block_first_then_the_rest_from_the_end():
    e = [["m", "a", [], 0], ["m", "b", [], 1], ["m", "c", [], 1], ["m", "d", [], 1],
         ["m", "e", [], 4], ["m", "f", [], 4]]
    assert [x[1] for x in precompile.helper_order(e)] == ["b", "f", "e", "d", "c", "a"]
    assert precompile.helper_order([]) == []
    entries = json.loads(precompile.SIGNATURES.read_text())
    order = precompile.helper_order(entries)
    assert sorted(map(json.dumps, order)) == sorted(map(json.dumps, entries))
    assert order[0][:2] == ["taskqp.controllers.cascade", "cascade"]  # the QP's, 7 s


def test_the_recorded_file_names_real_kernels():
    entries = json.loads(precompile.SIGNATURES.read_text())
    assert len(entries) >= 40
    import importlib

    for i, (module, name, args, block) in enumerate(entries):
        assert 0 <= block <= i and entries[block][3] == block, (module, name, block)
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


class _Helper:
    """A stand-in for the helper's Popen: alive until told otherwise."""

    def __init__(self) -> None:
        self.code: int | None = None

    def poll(self) -> int | None:
        return self.code


def test_a_kernel_waits_while_the_helper_compiles_it_and_only_then(tmp_path):
    log = tmp_path / "helper.log"
    log.write_text("S m.outer\nS m.inner\nE m.inner\n")
    assert precompile.compiling(str(log), "m.outer")
    assert not precompile.compiling(str(log), "m.inner")  # done: load it from the cache
    assert not precompile.compiling(str(log), "m.other")  # never started
    assert not precompile.compiling(str(tmp_path / "none.log"), "m.outer")
    helper = _Helper()
    assert precompile.wait_for(helper, str(log), "m.inner") < 0.05
    assert 0.1 <= precompile.wait_for(helper, str(log), "m.outer", timeout=0.1) < 1.0
    helper.code = -15  # the helper gone: no waiting for it
    assert precompile.wait_for(helper, str(log), "m.outer", timeout=5.0) < 0.05
    helper.code = None
    with log.open("a") as f:
        f.write("E m.outer\n")
    assert precompile.wait_for(helper, str(log), "m.outer", timeout=5.0) < 0.05


@njit(cache=True)
def _probe(x):
    return x + 1.0


def test_the_warm_up_waits_for_the_helper_before_it_compiles_a_kernel_itself(tmp_path):
    """_wait_on wraps a recorded kernel's cache lookup (what numba does before it compiles):
    while the helper's log says the helper is compiling it, the first call waits."""
    log = tmp_path / "helper.log"
    log.write_text(f"S {__name__}._probe\n")
    entry = [__name__, "_probe", [["float64"]], 0]
    precompile._wait_on(_Helper(), str(log), [entry])
    precompile._wait_on(_Helper(), str(log), [entry])  # wrapped once only
    assert _probe._cache.load_overload.waits
    done = threading.Event()
    worker = threading.Thread(target=lambda: (_probe(1.0), done.set()), daemon=True)
    worker.start()
    assert not done.wait(0.5)  # the helper is compiling it: waiting
    with log.open("a") as f:
        f.write(f"E {__name__}._probe\n")
    assert done.wait(60)
    assert _probe(2.0) == 3.0
