#!/usr/bin/env python3
"""Set-up and entry points for a fresh machine that has only Python 3.11.

    python3 dev.py run [taskqp run options]   # the paper scenario: recording + summary in out/
    python3 dev.py test [pytest options]      # the test suite
    python3 dev.py report [--quick]           # docs/reproduction.md and its figures
    python3 dev.py lint                       # ruff, mypy and the import contract (CI runs it)

Each creates `.venv/` on first use and installs the project into it (editable, with the test,
bench and lint extras); they reinstall when `pyproject.toml` changes.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")
STAMP = VENV / ".taskqp-installed"


def _ensure_env() -> None:
    digest = hashlib.sha256((ROOT / "pyproject.toml").read_bytes()).hexdigest()
    if STAMP.exists() and STAMP.read_text() == digest:
        return
    if not (BIN / "python").exists():
        print(f"dev.py: creating {VENV}", flush=True)
        venv.EnvBuilder(with_pip=True).create(VENV)
    print("dev.py: installing taskqp and its dependencies (first run takes about a minute)",
          flush=True)
    pip = [str(BIN / "python"), "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run([*pip, "install", "-e", f"{ROOT}[test,bench,lint]"], check=True)
    print("dev.py: compiling taskqp's per-cycle kernels (once, about half a minute)", flush=True)
    subprocess.run([str(BIN / "python"), "-c", "from taskqp.app.warmup import main; main()"],
                   check=True, cwd=ROOT)
    STAMP.write_text(digest)


def main(argv: list[str]) -> int:
    if not argv or argv[0] not in {"run", "report", "test", "lint", "shell"}:
        print(__doc__.strip())
        return 2
    _ensure_env()
    cmd, rest = argv[0], argv[1:]
    if cmd in ("run", "report"):
        return subprocess.call([str(BIN / "taskqp"), cmd, *rest], cwd=ROOT)
    if cmd == "lint":
        checks = [["ruff", "check", "src", "tests", "benchmarks", "examples", "docs",
                   "scenarios", "tasks"],
                  ["mypy"], ["lint-imports"]]
        for c in checks:
            print(f"dev.py: {' '.join(c)}", flush=True)
            rc = subprocess.call([str(BIN / c[0]), *c[1:]], cwd=ROOT)
            if rc:
                return rc
        return 0
    if cmd == "test":
        return subprocess.call([str(BIN / "python"), "-m", "pytest", *rest], cwd=ROOT)
    return subprocess.call([str(BIN / "python"), *rest], cwd=ROOT)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
