"""Who compiles what, and when, in a first run: the warm-up's process and the helper's.

    python -m benchmarks.first_run_timeline [--python .venv/bin/python] [--out FILE]

Runs ``taskqp run`` with an empty numba cache (a temporary ``NUMBA_CACHE_DIR``, so the
project's own cache is left alone) and a ``sitecustomize`` that logs numba's compile events
in every Python process it starts (the run and the helper of :mod:`taskqp.app.precompile`);
prints each process's top-level compiles with their start and end [s from the command's
start], and the wall time. A kernel that appears in both processes was compiled twice.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SITECUSTOMIZE = r'''
import os, sys, time
_log = os.environ.get("TIMELINE_DIR")
if _log:
    _f = open(os.path.join(_log, f"{os.getpid()}.log"), "w", buffering=1)
    _f.write(f"{time.time():.4f} START {' '.join(sys.argv)}\n")
    import numba.core.event as _ev

    class _Log(_ev.Listener):
        def _w(self, tag, e):
            f = e.data["dispatcher"].py_func
            _f.write(f"{time.time():.4f} {tag} {f.__module__}.{f.__qualname__}\n")

        def on_start(self, e):
            self._w("S", e)

        def on_end(self, e):
            self._w("E", e)

    _ev.register("numba:compile", _Log())
'''


def timeline(log_dir: Path, t0: float) -> str:
    lines = []
    for path in sorted(log_dir.glob("*.log"), key=lambda p: p.stat().st_mtime):
        rows = [r.split(" ", 2) for r in path.read_text().splitlines()]
        start = float(rows[0][0]) - t0
        lines.append(f"process {path.stem}: {rows[0][2]} (started at {start:.2f} s)")
        depth, top, busy = 0, None, 0.0
        for stamp, tag, name in rows[1:]:
            t = float(stamp) - t0
            if tag == "S":
                if depth == 0:
                    top = (t, name)
                depth += 1
            else:
                depth -= 1
                if depth == 0 and top is not None:
                    busy += t - top[0]
                    lines.append(f"  {top[0]:6.2f} - {t:6.2f}  ({t - top[0]:5.2f} s)  {top[1]}")
        lines.append(f"  compiling {busy:.2f} s")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--python", default=sys.executable, help="the environment's Python")
    ap.add_argument("--out", default=None, help="also write the timeline here")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        (tmp_path / "site").mkdir()
        (tmp_path / "site" / "sitecustomize.py").write_text(SITECUSTOMIZE)
        (tmp_path / "log").mkdir()
        env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"),
                   TIMELINE_DIR=str(tmp_path / "log"),
                   PYTHONPATH=os.pathsep.join([str(tmp_path / "site"),
                                               os.environ.get("PYTHONPATH", "")]))
        print("a first run from an empty cache (about 15-25 s) ...", file=sys.stderr)
        t0 = time.time()
        subprocess.run([args.python, "-m", "taskqp.app.cli", "run", "--out",
                        str(tmp_path / "out")], env=env, check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wall = time.time() - t0
        text = timeline(tmp_path / "log", t0) + f"\nwall {wall:.1f} s\n"
    print(text)
    if args.out:
        Path(args.out).write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
