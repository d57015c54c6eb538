"""The package's shape: the core never imports the app (also `lint-imports` in CI), no import
cycle anywhere (function-local imports counted), and the core loads without the app."""

from __future__ import annotations

import subprocess
import sys

import grimp
import pytest


@pytest.fixture(scope="module")
def graph():
    return grimp.build_graph("taskqp", cache_dir=None)


def test_no_import_cycle(graph):
    cycles = []
    for importer in sorted(graph.modules):
        for imported in sorted(graph.find_modules_directly_imported_by(importer)):
            if not imported.startswith("taskqp") or imported == "taskqp":
                continue
            back = graph.find_shortest_chain(importer=imported, imported=importer)
            if back is not None:
                cycles.append((importer, *back))
    assert not cycles, cycles[:5]


def test_the_core_never_imports_the_app(graph):
    core = [m for m in graph.modules if not m.startswith("taskqp.app") and m != "taskqp"]
    bad = [m for m in core if graph.chain_exists(importer=m, imported="taskqp.app",
                                                 as_packages=True)]
    assert not bad, bad[:5]


def test_importing_the_core_loads_nothing_of_the_app():
    code = ("import sys, taskqp, taskqp.controller, taskqp.tasks, taskqp.constraints; "
            "bad = [m for m in sys.modules if m.startswith('taskqp.app') or m in "
            "('rerun', 'matplotlib', 'tqdm')]; print(bad); assert not bad")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stdout + r.stderr
