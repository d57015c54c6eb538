"""The decorator of the compiled kernels for the per-cycle arithmetic.

A control cycle works on a few dozen numbers at a time (4 links x 3 obstacles, 7 joints), where
every numpy call costs more in overhead (1-3 us here) than in arithmetic. The inner loops that
run every cycle -- pair distances, the repulsive field, point Jacobians, the output guard, the
QP's level algebra -- are therefore plain loops compiled by numba (``@kernel``), cached on disk
after the first run (``__pycache__`` beside the source, or numba's user cache). Each has a
plain numpy twin of the same formula in ``tests/kernels`` that it is held to.
``NUMBA_DISABLE_JIT=1`` runs them as ordinary Python, for a debugger. Compiling them before a
run (the warm-up) is the app's business: :mod:`taskqp.app.warmup`.

Kernels take only arrays the core made (C-ordered float64 or the integer and boolean arrays
built at set-up): what user code returns is checked and converted at the boundary
(:mod:`taskqp.checks`), so a kernel never compiles a new specialisation in the loop.

numba keys a kernel's cache on its own source file only ("Cache invalidation: changes in
symbols defined in another file are not detected", numba's notes on caching): a kernel that
calls one from another file would go on running that one's old code, linked into its cached
object code, after an edit or a ``git pull`` of an editable install. :func:`kernel` therefore
adds to each kernel's cache stamp a digest of the files its module imports from the same
package, and of theirs in turn through the modules that define kernels
(:func:`dependency_digest`): an edit of any of them compiles the kernel again.
"""

from __future__ import annotations

import functools
import hashlib
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from numba import njit

F = TypeVar("F", bound=Callable[..., Any])


def kernel(fn: F) -> F:
    """Compile ``fn`` with numba (nopython mode, cached on disk, GIL released); its cache is
    stale when its own file or one it depends on changes (module docstring)."""
    dispatcher = njit(cache=True, nogil=True)(fn)
    cache_file = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
    # (None with NUMBA_DISABLE_JIT=1, or a numba whose cache is laid out otherwise: then
    # numba's own stamp, as before)
    if cache_file is not None and hasattr(cache_file, "_source_stamp"):
        cache_file._source_stamp = (cache_file._source_stamp, dependency_digest(fn.__module__))
    # numba's Dispatcher stands in for the function; its stubs do not say so
    return dispatcher  # type: ignore[return-value]


#: ``from .x import y`` / ``from pkg.x import (y, z)`` and ``import pkg.x`` at any indentation
#: (function-level imports count too)
_FROM = re.compile(r"^[ \t]*from[ \t]+(\.*)([\w.]*)[ \t]+import[ \t]+(\([^)]*\)|[^\n]*)", re.M)
_IMPORT = re.compile(r"^[ \t]*import[ \t]+([\w.]+)", re.M)

@functools.cache
def dependency_digest(module: str) -> str:
    """A digest (hex) of the source files ``module`` depends on within its top-level package:
    its own, every package module it imports (a kernel may read their constants), and
    through each of those that defines kernels, that one's in turn (the code a kernel links).
    Read from disk once per module and process; a module not on disk gives ""."""
    files = sorted(_dependencies(module))
    top = _file_of(module.split(".")[0])  # (None: then no files either)
    h = hashlib.sha256()
    for f in files:  # (paths within the package: the same digest wherever it lies)
        rel = f.relative_to(top.parent).as_posix() if top is not None else ""
        h.update(f"{rel}\0{_file_digest(f)}\0".encode())
    return h.hexdigest() if files else ""


@functools.cache
def _file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _dependencies(module: str) -> set[Path]:
    """The files of ``module`` and of what it depends on (:func:`dependency_digest`)."""
    top = module.split(".")[0]
    seen: set[str] = set()
    files: set[Path] = set()
    todo = [module]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        path = _file_of(name)
        if path is None:
            continue
        files.add(path)
        has_kernels, deps = _imports(name, top)
        # a module without kernels is imported for its names: its imports link nothing in
        if name == module or has_kernels:
            todo.extend(deps)
    return files


@functools.cache
def _imports(name: str, top: str) -> tuple[bool, frozenset[str]]:
    """Whether module ``name`` defines kernels, and the modules of package ``top`` it imports
    (for ``from m import a, b`` also ``m.a`` and ``m.b``: submodules, where they are files)."""
    path = _file_of(name)
    if path is None:
        return False, frozenset()
    text = path.read_text(encoding="utf-8", errors="replace")
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()
    for dots, mod, names in _FROM.findall(text):
        if dots:
            base = package.split(".")
            if len(dots) > 1:
                base = base[: len(base) - (len(dots) - 1)]
            target = ".".join(base + ([mod] if mod else []))
        elif mod.split(".")[0] == top:
            target = mod
        else:
            continue
        out.add(target)
        for n in re.findall(r"[A-Za-z_]\w*", re.sub(r"#[^\n]*", "", names)):
            out.add(f"{target}.{n}")
    for mod in _IMPORT.findall(text):
        if mod.split(".")[0] == top:
            out.add(mod)
    return "@kernel" in text, frozenset(out)


@functools.cache
def _file_of(module: str) -> Path | None:
    """The source file of ``module`` (a module or a package) under its top-level package's
    directory, without importing it; None when it is not there."""
    parts = module.split(".")
    top = sys.modules.get(parts[0])
    top_file = getattr(top, "__file__", None)
    if top_file is None:
        return None
    root = Path(top_file).parent
    base = root.joinpath(*parts[1:])
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None
