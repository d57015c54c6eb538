"""Malformed files and flags, by class (issue 11's list): each ends in one line naming the
field, the value and what was expected, exit status 2, no traceback, and nothing written."""

from __future__ import annotations

import time

import pytest

from .test_cli import taskqp


def _one_line(r, words):
    assert r.returncode == 2, r.stderr[-800:]
    assert "Traceback" not in r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("taskqp: error:"), last
    for w in words:
        assert w in last, (w, last)


@pytest.mark.parametrize("kind", ["scenario", "tasks"])
def test_a_file_that_is_not_utf8_text(tmp_path, kind):
    f = tmp_path / "binary.py"
    f.write_bytes(b"def scenario():\n    return 1  # \xff\xfe caf\xe9\n")
    args = [str(f)] if kind == "scenario" else ["--tasks", str(f)]
    _one_line(taskqp("run", *args, "--out", str(tmp_path / "o")), [kind, "UTF-8", "byte"])


@pytest.mark.parametrize("value, words", [
    ("abc", ["DynamicRepulsion.beta", "'abc'", "a number"]),
    ("[1, 2]", ["DynamicRepulsion.beta", "[1, 2]", "a number"]),
    ("nan", ["DynamicRepulsion.beta", "nan", ">= 1"]),
    ("True", ["DynamicRepulsion.beta", "True", "a number"]),
])
def test_set_values_of_the_wrong_type(tmp_path, value, words):
    _one_line(taskqp("run", "--set", f"DynamicRepulsion.beta={value}", "--out",
                     str(tmp_path / "o"), "--no-recording"), words)


@pytest.mark.parametrize("setting, words", [
    ("DynamicRepulsion.scale=-1", ["DynamicRepulsion.scale", "-1", ">= 0"]),
    ("Posture.gain=nan", ["Posture.gain", "nan"]),
    ("Tracking.weight=-1", ["Tracking.weight", "-1", "> 0"]),
    ("Damping.weight=nan", ["Damping.weight", "nan"]),
    ("JointVelocityLimits.scale=-0.5", ["JointVelocityLimits.scale", "(0, 1]"]),
    ("PseudoDistance.gain=0", ["PseudoDistance.gain", "positive"]),
    ("PseudoDistance.max_pairs=2.5", ["PseudoDistance.max_pairs", "integer"]),
    ("JointAccelerationLimits.a_max=-3", ["JointAccelerationLimits.a_max", "positive"]),
])
def test_negative_or_nan_weights_gains_and_scales(tmp_path, setting, words):
    _one_line(taskqp("run", "--set", setting, "--out", str(tmp_path / "o"), "--no-recording"),
              words)


STACKS = {
    "empty_level": ("levels=[[]]", ["Stack.levels[0]", "non-empty"]),
    "posture_length": ("levels=[[Tracking()], [Posture(target=[0.1] * 6)]]",
                       ["Posture.target", "7 joint positions"]),
    "link_sharpness": ("levels=[[Tracking()], [LinkAvoidance(sharpness=0.0)]], mode='projection'",
                       ["LinkAvoidance.sharpness", "> 0"]),
}


@pytest.mark.parametrize("case", sorted(STACKS))
def test_bad_stacks(tmp_path, case):
    body, words = STACKS[case]
    f = tmp_path / "stack.py"
    f.write_text("from taskqp import Stack\nfrom taskqp.tasks import LinkAvoidance, Posture, "
                 f"Tracking\n\ndef stack(scenario):\n    return Stack({body})\n")
    _one_line(taskqp("run", "--tasks", str(f), "--duration", "0.05", "--no-recording",
                     "--out", str(tmp_path / "o")), words)


def test_out_naming_a_file_fails_before_the_run(tmp_path):
    f = tmp_path / "taken"
    f.write_text("not a folder")
    t0 = time.perf_counter()
    r = taskqp("run", "--out", str(f))
    _one_line(r, ["--out", "a folder (it is a file)"])
    assert time.perf_counter() - t0 < 20  # refused before the 3000 cycles, not after
    assert f.read_text() == "not a folder"


def test_a_tiny_dt_is_refused_instead_of_filling_the_memory(tmp_path):
    _one_line(taskqp("run", "--dt", "1e-12", "--out", str(tmp_path / "o")),
              ["dt", "1e-12", "GiB", "a period of at least"])


FIELDS = {
    "radius_text": ("obstacles=[taskqp.sphere('s', (1, 1, 1), 'big')]",
                    ["obstacle 's'.radius", "'big'", "positive radius"]),
    "obstacles_not_a_list": ("obstacles={'s': 1}", ["obstacles", "a list of obstacles"]),
    "obstacle_not_an_obstacle": ("obstacles=[(1, 2, 3)]", ["obstacles[0]", "taskqp obstacle"]),
    "reference_not_a_reference": ("reference='circle'", ["reference", "'circle'",
                                                         "end-effector reference"]),
    "q0_text": ("q0='home'", ["q0", "'home'", "7 joint positions"]),
    "center_text": ("obstacles=[taskqp.sphere('s', 'here', 0.1)]",
                    ["obstacle 's'.center", "'here'", "3 numbers"]),
}


@pytest.mark.parametrize("case", sorted(FIELDS))
def test_wrongly_typed_fields_name_the_field(tmp_path, case):
    change, words = FIELDS[case]
    f = tmp_path / f"{case}.py"
    f.write_text("import dataclasses\nimport taskqp\n\ndef scenario():\n"
                 "    sc = taskqp.load_scenario('paper_iiwa14')\n"
                 f"    return dataclasses.replace(sc, {change})\n")
    _one_line(taskqp("run", str(f), "--out", str(tmp_path / "o")), words)
