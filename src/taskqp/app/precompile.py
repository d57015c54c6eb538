"""The first compile on two cores: a helper process compiles the kernels from the other end.

The first run after an install compiles some fifty kernels, 12-14 s on one core (numba
compiles in the process that first calls a kernel, holding the GIL). The warm-up
(:meth:`taskqp.Controller.warm_up`) reaches them in the order a cycle first calls them; the
helper (``python -m taskqp.app.precompile``) compiles the same kernels with the same
signatures in the reverse order, from ``kernel_signatures.json``. Both write numba's on-disk
cache, and numba looks in that cache before it compiles, so each loads what the other has
already written and the two meet in the middle: the warm-up of the paper scene takes about
half as long (docs/benchmarks.md, "First-run compile time"). What the helper compiles is
what the warm-up would have compiled, to the signature, so nothing changes but the time; a
kernel it has not reached is compiled by the warm-up as before.

:func:`taskqp.app.simulate.warm_up_controller` starts the helper when its warm-up is still
running after a second (it is compiling); ``TASKQP_PRECOMPILE=0`` turns it off. The file is
written by ``python -m taskqp.app.precompile --record`` (a cold compile of the default stack
on the paper scene, in a process with an empty cache); ``tests/test_precompile.py`` fails when
the kernels or their signatures have changed since.
"""

from __future__ import annotations

import atexit
import importlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

SIGNATURES = Path(__file__).with_name("kernel_signatures.json")

#: what a kernel's argument types may be (the core's own arrays: taskqp.kernels)
_SCALARS = ("float64", "int64", "bool")

_RECORD = r"""
import json, sys
from numba.core import event
rec = event.RecordingListener()
event.register("numba:compile", rec)
from taskqp import Controller, World
from taskqp.app.config import load_scenario, load_stack
from taskqp.app.precompile import describe
from taskqp.app.simulate import simulate
sc = load_scenario("paper_iiwa14")
Controller(load_stack("qp", sc), sc.robot, World(sc.obstacles_at(0.0)), sc.dt).warm_up(
    sc.q0, sc.reference)
short = load_scenario("paper_iiwa14", duration=20 * sc.dt)
simulate(short, load_stack("qp", short))
import numba
numba.njit(lambda x: x + 1)(1)  # a compile the listener must see (record() checks)
out, seen, probe = [], set(), False
for _, ev in rec.buffer:
    d = ev.data["dispatcher"]
    name = d.py_func.__module__, d.py_func.__qualname__
    probe = probe or name == ("__main__", "<lambda>")
    if not ev.is_start or not name[0].startswith("taskqp."):
        continue
    entry = [*name, [describe(t) for t in ev.data["args"]]]
    key = json.dumps(entry)
    if key not in seen:
        seen.add(key)
        out.append(entry)
print(json.dumps([probe, out]))
"""


def describe(t: Any) -> list[Any]:
    """A numba argument type as plain JSON: ["array", dtype, ndim, layout, readonly] or
    [scalar name]."""
    from numba.core import types

    t = types.unliteral(t)  # a constant passed on by a kernel compiles as its type
    if isinstance(t, types.Array):
        return ["array", str(t.dtype), int(t.ndim), str(t.layout), not t.mutable]
    if str(t) in _SCALARS:
        return [str(t)]
    if isinstance(t, types.BaseTuple):  # the cascade's level ends: a tuple of ints
        return ["tuple", [describe(x) for x in t.types]]  # type: ignore[attr-defined]
    raise TypeError(f"a kernel argument of type {t} (taskqp kernels take arrays, float64, "
                    "int64, bool and tuples of them)")


def numba_type(desc: list[Any]) -> Any:
    """The numba type :func:`describe` described."""
    from numba.core import types

    scalar = {"float64": types.float64, "int64": types.int64, "int32": types.int32,
              "bool": types.boolean}
    if desc[0] == "tuple":
        return types.Tuple.from_types([numba_type(d) for d in desc[1]])
    if desc[0] == "array":
        _, dtype, ndim, layout, readonly = desc
        return types.Array(scalar[dtype], ndim, layout, readonly=readonly)
    return scalar[desc[0]]


def record(cache: str | None = None) -> list[list[Any]]:
    """[module, kernel, argument types] of every taskqp kernel in the order the default stack
    on the paper scene first compiles it (warm-up, then a short run with its metrics), in a
    fresh process whose numba cache is ``cache`` (None: an empty one, every kernel compiled;
    a kernel loaded from the cache is not listed)."""
    with tempfile.TemporaryDirectory() as empty:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache or empty)
        out = subprocess.run([sys.executable, "-c", _RECORD], env=env, check=True,
                             capture_output=True, text=True)
    probe, result = json.loads(out.stdout.strip().splitlines()[-1])
    if not probe:
        raise RuntimeError("numba's compile events were not seen: nothing can be recorded")
    return result


def compile_reversed(entries: list[list[Any]]) -> int:
    """Compile (or load from the cache) every entry, last first; returns how many."""
    for module, name, args in reversed(entries):
        dispatcher = getattr(importlib.import_module(module), name)
        dispatcher.compile(tuple(numba_type(a) for a in args))
    return len(entries)


_started: list[subprocess.Popen[bytes]] = []


def start() -> subprocess.Popen[bytes] | None:
    """The helper process, compiling the recorded kernels from the other end; terminated when
    this process exits. None when ``TASKQP_PRECOMPILE=0``, on one core (the two would share
    it), without the file, or when this process has started one already."""
    if (os.environ.get("TASKQP_PRECOMPILE", "1") == "0" or (os.cpu_count() or 1) < 2
            or not SIGNATURES.is_file() or _started):
        return None
    helper = subprocess.Popen([sys.executable, "-m", "taskqp.app.precompile"],
                              stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
    atexit.register(_stop, helper)
    _started.append(helper)
    return helper


def _stop(helper: subprocess.Popen[bytes]) -> None:
    if helper.poll() is None:
        helper.terminate()  # numba writes each cache file whole (a temporary, then renamed)
        try:
            helper.wait(timeout=5)
        except subprocess.TimeoutExpired:
            helper.kill()


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if args == ["--record"]:
        entries = record()
        SIGNATURES.write_text("[\n" + ",\n".join(json.dumps(e) for e in entries) + "\n]\n")
        print(f"taskqp: {len(entries)} kernel signatures written to {SIGNATURES}",
              file=sys.stderr)
        return 0
    if args:
        print("usage: python -m taskqp.app.precompile [--record]", file=sys.stderr)
        return 2
    compile_reversed(json.loads(SIGNATURES.read_text()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
