"""The first compile on two cores: a helper process compiles the kernels the warm-up will need.

The first run after an install compiles some fifty kernels, 20-25 s of work on one core (numba
compiles in the process that first calls a kernel, holding the GIL). The warm-up
(:meth:`taskqp.Controller.warm_up`) reaches them in the order a cycle first calls them; the
helper (``python -m taskqp.app.precompile``) compiles the same kernels with the same
signatures, from ``kernel_signatures.json``: first the largest block -- the kernel whose first
compile compiles the most others under it (the QP's cascade: about 7-8 s, reached by the warm-up
at its first solve, some 9 s in) -- then the rest from the other end. Both write numba's
on-disk cache, and numba looks in that cache before it compiles, so each loads what the other
has already written, and a kernel the warm-up meets while the helper is compiling it waits
for the helper's (:func:`wait_for`; docs/benchmarks.md, "A first run that compiles nothing
twice"). What the helper compiles is what the warm-up would have compiled, to the signature,
so nothing changes but the time; a kernel it has not reached is compiled by the warm-up as
before.

:func:`start_if_cold` starts the helper at once when the cache lacks the recorded kernels
(``taskqp run`` calls it before it loads the scenario);
:func:`taskqp.app.simulate.warm_up_controller` starts it, if not started yet, when its
warm-up is still running after a second (compiling: a source changed since the cache was
written). ``TASKQP_PRECOMPILE=0`` turns it off. The file is written by
``python -m taskqp.app.precompile --record`` (a cold compile of the default stack on the paper
scene, in a process with an empty cache); ``tests/test_precompile.py`` fails when the kernels
or their signatures have changed since.
"""

from __future__ import annotations

import atexit
import contextlib
import importlib
import json
import os
import subprocess
import sys
import tempfile
import time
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
out, seen, probe, depth, block = [], set(), False, 0, 0
for _, ev in rec.buffer:
    d = ev.data["dispatcher"]
    name = d.py_func.__module__, d.py_func.__qualname__
    probe = probe or name == ("__main__", "<lambda>")
    depth += 1 if ev.is_start else -1
    if not ev.is_start or not name[0].startswith("taskqp."):
        continue
    entry = [*name, [describe(t) for t in ev.data["args"]]]
    key = json.dumps(entry)
    if key not in seen:
        seen.add(key)
        if depth == 1:  # a compile the warm-up starts itself: a block of its own
            block = len(out)
        out.append([*entry, block])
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
    """[module, kernel, argument types, block] of every taskqp kernel in the order the default
    stack on the paper scene first compiles it (warm-up, then a short run with its metrics), in
    a fresh process whose numba cache is ``cache`` (None: an empty one, every kernel compiled;
    a kernel loaded from the cache is not listed). ``block`` is the index of the entry whose
    compile first compiled this one (its own index when the warm-up called it directly)."""
    with tempfile.TemporaryDirectory() as empty:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache or empty)
        out = subprocess.run([sys.executable, "-c", _RECORD], env=env, check=True,
                             capture_output=True, text=True)
    probe, result = json.loads(out.stdout.strip().splitlines()[-1])
    if not probe:
        raise RuntimeError("numba's compile events were not seen: nothing can be recorded")
    return result


def _dispatcher(module: str, name: str) -> Any:
    """The numba dispatcher of a recorded kernel ("module", "qualname")."""
    return getattr(importlib.import_module(module), name)


def helper_order(entries: list[list[Any]]) -> list[list[Any]]:
    """The entries in the helper's order: the first entry of the largest block (compiling it
    compiles the block's others under it, as in the warm-up), then every other entry last
    first (the warm-up reaches the first ones first; the block's others are then compiled
    already, and cost nothing)."""
    if not entries:
        return []
    size: dict[int, int] = {}
    for e in entries:
        size[e[3]] = size.get(e[3], 0) + 1
    top = max(size, key=lambda b: (size[b], -b))
    return [entries[top]] + [e for i, e in reversed(list(enumerate(entries))) if i != top]


def compile_all(entries: list[list[Any]]) -> int:
    """Compile (or load from the cache) every entry, in the order given; returns how many."""
    for module, name, args, _ in entries:
        dispatcher = _dispatcher(module, name)
        dispatcher.compile(tuple(numba_type(a) for a in args))
    return len(entries)


def cold() -> bool | None:
    """Whether numba's cache lacks the recorded kernels: True when the first entry of the
    largest block (the longest compile) has no valid entry in it (an empty cache, or a source
    changed since), False when it has one, None when that cannot be told (the file missing,
    or a numba whose cache is laid out otherwise: numba's cache internals, read only)."""
    try:
        entries = json.loads(SIGNATURES.read_text())
        module, name, _, _ = helper_order(entries)[0]
        dispatcher = _dispatcher(module, name)
        return not dispatcher._cache._cache_file._load_index()
    except Exception:  # noqa: BLE001 (any failure: unknown, the warm-up's timer decides)
        return None


_started: list[subprocess.Popen[bytes]] = []

#: where the helper logs its compiles (start() sets it for the helper)
_LOG_ENV = "TASKQP_PRECOMPILE_LOG"


def start() -> subprocess.Popen[bytes] | None:
    """The helper process, compiling the recorded kernels (:func:`helper_order`); terminated
    when this process exits. None when ``TASKQP_PRECOMPILE=0``, on one core (the two would
    share it), without the file, or when this process has started one already.

    The helper logs each compile's start and end; a recorded kernel this process is about to
    compile while the helper is compiling it waits for the helper's, then loads it from the
    cache (:func:`wait_for`): the same kernel compiled in both processes at once is the
    other's time lost."""
    if (os.environ.get("TASKQP_PRECOMPILE", "1") == "0" or (os.cpu_count() or 1) < 2
            or not SIGNATURES.is_file() or _started):
        return None
    fd, log = tempfile.mkstemp(prefix="taskqp-precompile-", suffix=".log")
    os.close(fd)
    helper = subprocess.Popen([sys.executable, "-m", "taskqp.app.precompile"],
                              stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, env=dict(os.environ, **{_LOG_ENV: log}))
    atexit.register(_stop, helper, log)
    _started.append(helper)
    try:
        _wait_on(helper, log, json.loads(SIGNATURES.read_text()))
    except Exception:  # noqa: BLE001 (numba's cache laid out otherwise: compile, don't wait)
        pass
    return helper


def compiling(log: str, name: str) -> bool:
    """Whether the helper's log ``log`` says it is compiling the kernel ``name``
    ("module.qualname") now: more starts than ends logged."""
    try:
        lines = Path(log).read_text().splitlines()
    except OSError:
        return False
    depth = 0
    for line in lines:
        tag, _, kernel = line.partition(" ")
        if kernel == name:
            depth += 1 if tag == "S" else -1
    return depth > 0


def wait_for(helper: subprocess.Popen[bytes], log: str, name: str, timeout: float = 60.0,
             poll: float = 0.01) -> float:
    """Wait while the helper is alive and compiling ``name``, at most ``timeout`` [s]; returns
    the seconds waited."""
    t0 = time.monotonic()
    while (helper.poll() is None and compiling(log, name)
           and time.monotonic() - t0 < timeout):
        time.sleep(poll)
    return time.monotonic() - t0


def _wait_on(helper: subprocess.Popen[bytes], log: str, entries: list[list[Any]]) -> None:
    """Each recorded kernel, before it looks in numba's cache (what it does before it
    compiles, and only then), waits for the helper's compile of it (numba's cache object,
    wrapped: one attribute of each of our own dispatchers)."""
    for module, name, _, _ in entries:
        cache = _dispatcher(module, name)._cache
        load = cache.load_overload
        if getattr(load, "waits", False):
            continue

        def load_overload(sig: Any, target_context: Any, load: Any = load,
                          full: str = f"{module}.{name}") -> Any:
            wait_for(helper, log, full)
            return load(sig, target_context)

        load_overload.waits = True  # type: ignore[attr-defined]
        cache.load_overload = load_overload


def _log_compiles(log: str, entries: list[list[Any]]) -> None:
    """In the helper: one line per start ("S module.qualname") and end ("E ...") of each
    compile, written at once; a recorded kernel's end is logged once numba has saved it to
    the cache (numba saves after its compile event has ended)."""
    from numba.core import event

    out = open(log, "a", buffering=1)  # noqa: SIM115 (open for the process's life)
    wrapped: set[int] = set()  # the recorded dispatchers, whose end is logged once saved
    for module, name, _, _ in entries:
        dispatcher = _dispatcher(module, name)
        if id(dispatcher) in wrapped:
            continue
        wrapped.add(id(dispatcher))
        cache = dispatcher._cache

        def save_overload(sig: Any, cres: Any, save: Any = cache.save_overload,
                          full: str = f"{module}.{name}") -> Any:
            try:
                return save(sig, cres)
            finally:
                out.write(f"E {full}\n")

        cache.save_overload = save_overload

    class Log(event.Listener):
        def on_start(self, ev: Any) -> None:
            f = ev.data["dispatcher"].py_func
            out.write(f"S {f.__module__}.{f.__qualname__}\n")

        def on_end(self, ev: Any) -> None:
            if id(ev.data["dispatcher"]) not in wrapped:  # (else logged once saved)
                f = ev.data["dispatcher"].py_func
                out.write(f"E {f.__module__}.{f.__qualname__}\n")

    event.register("numba:compile", Log())


def start_if_cold() -> subprocess.Popen[bytes] | None:
    """:func:`start` when :func:`cold` says the cache lacks the kernels (the first run after
    an install): at once, before the scenario is loaded, rather than a second into the
    warm-up (the helper then began to compile 3-4 s after the command started; now 1.5 s)."""
    return start() if cold() else None


def _stop(helper: subprocess.Popen[bytes], log: str) -> None:
    if helper.poll() is None:
        helper.terminate()  # numba writes each cache file whole (a temporary, then renamed)
        try:
            helper.wait(timeout=5)
        except subprocess.TimeoutExpired:
            helper.kill()
    with contextlib.suppress(OSError):
        os.remove(log)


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
    entries = json.loads(SIGNATURES.read_text())
    log = os.environ.get(_LOG_ENV)
    if log:
        _log_compiles(log, entries)
    compile_all(helper_order(entries))
    return 0


if __name__ == "__main__":
    sys.exit(main())
