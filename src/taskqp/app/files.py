"""Writing outputs: every file the app writes (JSON, markdown, figures, recordings) goes to a
temporary sibling first and is renamed into place when complete, so that a reader never sees
half a file; JSON without NaN."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError


def temporary(path: str | Path) -> Path:
    """The hidden sibling of ``path`` to write to first (same suffix, for tools that read the
    format from it); its folder is made."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return path.with_name(f".{path.stem}.tmp{path.suffix}")


def commit(tmp: str | Path, path: str | Path) -> Path:
    """Move the finished ``tmp`` onto ``path`` (one rename)."""
    os.replace(tmp, path)
    return Path(path)


@contextmanager
def atomic(path: str | Path) -> Iterator[Path]:
    """``with atomic(p) as tmp:`` write to tmp; p appears whole when the block ends, and not
    at all if it raises."""
    tmp = temporary(path)
    try:
        yield tmp
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    commit(tmp, path)


def writable_dir(field: str, path: str | Path) -> Path:
    """``path`` as a folder that exists and can be written to (made if missing), or a
    :class:`ConfigError` naming ``field``; checked before a run, not after it."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(field, str(path), "a folder (it is a file)")
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".taskqp-write-probe-{os.getpid()}"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise ConfigError(field, str(path), f"a folder taskqp can write ({exc.strerror})") \
            from None
    return path


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` so that a reader never sees half a file."""
    with atomic(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def json_safe(value: Any) -> Any:
    """A copy JSON can hold: arrays become lists, NaN and infinities None."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def write_json(path: str | Path, data: Any, indent: int = 2) -> Path:
    return write_text(path, json.dumps(json_safe(data), indent=indent) + "\n")
