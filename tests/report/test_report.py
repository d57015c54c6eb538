"""`taskqp report --quick`, run as a user would: every figure and the page are written, and
every number in the claims table comes from a run of this invocation."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from taskqp.app.report import FIGURES
from taskqp.app.report.claims import lookup
from taskqp.app.report.runs import LABELS, plan

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    start = time.time()
    r = subprocess.run([sys.executable, "-m", "taskqp.app.cli", "report", "--quick", "--out",
                        str(out)], capture_output=True, text=True, cwd=ROOT, timeout=1200)
    assert r.returncode == 0, r.stderr
    return out, start, r


def test_every_figure_and_the_page_are_written(report):
    out, start, r = report
    for name in FIGURES:
        png = out / "figures" / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert png.stat().st_size > 20_000 and png.stat().st_mtime >= start - 1, name
        assert f"](figures/{name}.png)" in (out / "reproduction.md").read_text()
    assert not list(out.rglob(".*.tmp*")), "temporary files left behind"
    assert "report run" in r.stderr  # progress was shown


def test_every_planned_run_ran_in_this_invocation(report):
    out, _, _ = report
    data = json.loads((out / "reproduction.json").read_text())
    page = (out / "reproduction.md").read_text()
    assert data["quick"] is True
    inv = data["invocation"]
    assert f"`{inv}`" in page
    committed = ROOT / "docs" / "reproduction.json"
    if committed.exists():
        assert json.loads(committed.read_text())["invocation"] != inv
    keys = {s.key for s in plan(quick=True).runs}
    assert set(data["runs"]) == keys
    for key, run in data["runs"].items():
        assert run["invocation"] == inv, key
        assert "error" not in run, (key, run.get("error"))
        assert run["metrics"]["steps"] == run["metrics"]["planned_steps"]


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def test_every_number_in_the_claims_table_comes_from_a_run(report):
    out, _, _ = report
    data = json.loads((out / "reproduction.json").read_text())
    page = (out / "reproduction.md").read_text()
    runs = data["runs"]
    assert len(data["claims"]) >= 8
    for c in data["claims"]:
        assert c["values"], c["claim"]
        measured = "<br>".join(c["measured"])
        row = f"| {_cell(c['claim'])} | {_cell(c['where'])} | {_cell(measured)} | "
        assert row in page, c["claim"]
        assert f"**{c['verdict']}**" in page
        rest = measured
        for v in c["values"]:
            assert lookup(runs[v["run"]], v["path"]) == v["value"], (v["run"], v["path"])
            assert v["text"] in rest, (v["text"], rest)
            rest = rest.replace(v["text"], " ", 1)
        for label in sorted(LABELS.values(), key=len, reverse=True):
            rest = rest.replace(label, " ")
        rest = re.sub(r"obstacle_\d|obstacle \d|d_pm\^2", " ", rest)
        for quoted in re.findall(r"\d+(?:\.\d+)?", c["claim"]):  # the paper's own numbers
            rest = rest.replace(quoted, " ")
        assert not re.search(r"\d", rest), f"a number not read from a run: {rest!r}"
