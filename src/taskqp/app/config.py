"""Loading scenario files (``scenario() -> Scenario``) and task-stack files
(``stack(scenario) -> Stack``).

A name is looked up as a path first, then as ``scenarios/NAME.py`` / ``tasks/NAME.py`` in the
current directory, in the repository this package was installed from, and in the copies
shipped inside the package.
"""

from __future__ import annotations

import importlib.util
import sys
import traceback
from pathlib import Path
from types import ModuleType
from typing import Any

from ..errors import ConfigError, TaskqpError
from ..stack import Stack
from .scenario import Scenario

_PKG = Path(__file__).resolve().parent.parent  # the taskqp package


def _search_dirs(kind: str) -> list[Path]:
    dirs = [Path.cwd() / kind, _PKG.parent.parent / kind, _PKG / "_configs" / kind]
    out: list[Path] = []
    for d in dirs:
        if d.is_dir() and d.resolve() not in [o.resolve() for o in out]:
            out.append(d)
    return out


def available(kind: str) -> list[str]:
    """Names of the scenario (kind="scenarios") or stack (kind="tasks") files found."""
    names: set[str] = set()
    for d in _search_dirs(kind):
        names.update(p.stem for p in d.glob("*.py") if not p.stem.startswith("_"))
    return sorted(names)


def resolve(kind: str, name: str | Path) -> Path:
    p = Path(name)
    if p.suffix == ".py" or p.exists():
        if not p.is_file():
            raise ConfigError(kind[:-1] if kind != "tasks" else "tasks", str(name),
                              "an existing Python file")
        return p
    for d in _search_dirs(kind):
        cand = d / f"{name}.py"
        if cand.is_file():
            return cand
    field = "scenario" if kind == "scenarios" else "tasks"
    raise ConfigError(field, str(name), f"a file path or one of: {', '.join(available(kind))}")


def _import(path: Path, field: str) -> ModuleType:
    mod_name = f"taskqp_config_{path.stem}_{abs(hash(str(path.resolve())))}"
    spec = importlib.util.spec_from_file_location(mod_name, path)
    if spec is None or spec.loader is None:
        raise ConfigError(field, str(path), "a Python file")
    module = importlib.util.module_from_spec(spec)
    try:
        source = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(field, str(path), f"a readable file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(field, str(path), f"a UTF-8 text file (byte {exc.start} is "
                          f"{exc.object[exc.start:exc.start + 1]!r})") from None
    try:
        code = compile(source, str(path), "exec")
    except SyntaxError as exc:
        raise ConfigError(field, str(path),
                          f"valid Python (syntax error at line {exc.lineno}: {exc.msg})") from None
    sys.modules[mod_name] = module
    try:
        exec(code, module.__dict__)
    except TaskqpError:
        raise
    except Exception as exc:
        raise ConfigError(field, str(path), f"a file that runs ({_where(exc, path)})") from None
    return module


def _where(exc: Exception, path: Path) -> str:
    line = ""
    for fr in traceback.extract_tb(exc.__traceback__):
        if Path(fr.filename) == path:
            line = f" at line {fr.lineno}"
    return f"{type(exc).__name__}{line}: {exc}"


def _call(module: ModuleType, fn: str, field: str, path: Path, *args: Any) -> Any:
    f = getattr(module, fn, None)
    if not callable(f):
        raise ConfigError(field, str(path), f"a file that defines {fn}()")
    try:
        return f(*args)
    except TaskqpError:
        raise
    except Exception as exc:
        raise ConfigError(field, str(path), f"{fn}() that runs ({_where(exc, path)})") from None


def load_scenario(name: str | Path = "paper_iiwa14", **overrides: Any) -> Scenario:
    """Load a scenario file; keyword overrides replace its fields (e.g. dt=0.01)."""
    path = resolve("scenarios", name)
    sc = _call(_import(path, "scenario"), "scenario", "scenario", path)
    if not isinstance(sc, Scenario):
        raise ConfigError("scenario", str(path), "scenario() returning a taskqp.Scenario")
    if overrides:
        import dataclasses

        sc = dataclasses.replace(sc, **{k: v for k, v in overrides.items() if v is not None})
    return sc


def load_stack(name: str | Path, scenario: Scenario | None = None, **overrides: Any) -> Stack:
    """Load a task-stack file and build its stack for ``scenario`` (None for a stack file that
    does not read it, as the shipped ones do not)."""
    path = resolve("tasks", name)
    st = _call(_import(path, "tasks"), "stack", "tasks", path, scenario)
    if not isinstance(st, Stack):
        raise ConfigError("tasks", str(path), "stack(scenario) returning a taskqp.Stack")
    if not st.name:
        st.name = path.stem
    for k, v in overrides.items():
        if v is not None:
            setattr(st, k, v)
    if overrides:
        st.__post_init__()
    return st
