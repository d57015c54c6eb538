"""A kernel's numba cache goes stale with the files it depends on, not only its own
(taskqp.kernels): numba alone would keep running a callee's old code, linked into the caller's
cached object code, after the callee's file changed."""

from __future__ import annotations

import os
import subprocess
import sys

from taskqp import kernels

CALLEE = '''
from taskqp.kernels import kernel


@kernel
def f(x):
    return x * {factor}, x + 1.0
'''

CALLER = '''
from taskqp.kernels import kernel

from .a import f


@kernel
def g(x):
    a, b = f(x)
    return a[0] + b[0]
'''

RUN = '''
import sys
import numpy as np
sys.path.insert(0, {root!r})
from pkg import b
print(b.g(np.ones(3)), sum(b.g.stats.cache_hits.values()), sum(b.g.stats.cache_misses.values()))
'''


def _run(root: str) -> tuple[float, int, int]:
    """g(ones) in a new process, and how often g was loaded from the cache and compiled."""
    env = dict(os.environ)
    env.pop("NUMBA_CACHE_DIR", None)  # the cache beside the sources, as in a checkout
    env.pop("NUMBA_DISABLE_JIT", None)
    out = subprocess.run([sys.executable, "-c", RUN.format(root=root)], env=env,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    value, hits, misses = out.stdout.split()
    return float(value), int(hits), int(misses)


def test_a_caller_compiles_again_when_its_callee_in_another_file_changes(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text(CALLEE.format(factor="2.0"))
    (pkg / "b.py").write_text(CALLER)
    assert _run(str(tmp_path)) == (4.0, 0, 1)  # compiled: 2 + 2
    assert _run(str(tmp_path)) == (4.0, 1, 0)  # nothing changed: loaded from the cache
    # only a.py changes (to the same size); b.py's own stamp, all numba looks at, does not
    (pkg / "a.py").write_text(CALLEE.format(factor="3.0"))
    assert _run(str(tmp_path)) == (5.0, 0, 1)  # compiled again, with the new f: 3 + 2
    assert _run(str(tmp_path)) == (5.0, 1, 0)


def test_the_dependencies_of_the_shipped_kernels():
    """The files whose change makes a kernel compile again: its own, what it imports, and
    through the modules with kernels what those import; not the app, nor a module imported
    only through one without kernels."""
    def names(module: str) -> set[str]:
        root = kernels._file_of("taskqp").parent
        return {p.relative_to(root).as_posix() for p in kernels._dependencies(module)}

    cascade = names("taskqp.controllers.cascade")
    assert cascade == {"controllers/cascade.py", "controllers/backends.py",
                       "controllers/daqp_c.py", "dense.py", "kernels.py"}
    tracking = names("taskqp.tasks.tracking")
    assert {"tasks/tracking.py", "tasks/repulsion.py", "geometry/segment.py",
            "kernels.py"} <= tracking
    assert not any(n.startswith("app/") for n in names("taskqp.controllers.plan"))
    # qp.py imports the package itself (``from .. import checks``): its __init__ counts, but
    # what __init__ imports does not (it defines no kernel)
    qp = names("taskqp.controllers.qp")
    assert "__init__.py" in qp and "controllers/projection.py" not in qp
    assert kernels.dependency_digest("taskqp.dense") == kernels.dependency_digest("taskqp.dense")
    assert kernels.dependency_digest("taskqp.dense") != kernels.dependency_digest(
        "taskqp.controllers.cascade")
