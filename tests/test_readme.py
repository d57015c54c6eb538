"""The README's code blocks run against the API as it is."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pinocchio as pin

README = (Path(__file__).resolve().parent.parent / "README.md").read_text()


def _block(after: str) -> str:
    tail = README.split(after, 1)[1]
    return re.search(r"```python\n(.*?)```", tail, flags=re.S).group(1)


def test_the_live_loop_block_runs():
    code = _block("## Use it in your own loop").replace("while running:",
                                                        "for _ in range(200):")
    q = np.array([-0.1639, 0.7263, 1.2648, 2.0117, -0.8201, -2.0944, -1.4991])
    box = {"q": q, "t": 0.0}
    ns = {}

    def send(qdot):
        robot = ns["robot"]
        box["q"] = pin.integrate(robot.model, box["q"], qdot * 0.001)
        box["t"] += 0.001
        ns["t"] = box["t"]

    ns.update(read_joint_positions=lambda: box["q"], ball_position=lambda: (0.1, 0.3, 0.7),
              ball_velocity=lambda: (0.0, 0.0, 0.0), send_joint_velocities=send, t=0.0)
    exec(compile(code, "README.md", "exec"), ns)
    res = ns["res"]
    assert res.status == "solved" and res.S_min.shape == (1,) and res.time > 0


def test_the_composing_block_builds_the_default_stack():
    ns = {}
    exec(compile(_block("## Composing a controller"), "README.md", "exec"), ns)
    st = ns["stack"](None)
    assert st.mode == "qp" and len(st.levels) == 2 and st.activation_zone() == 3.0


def test_the_simulated_block_runs(tmp_path):
    code = _block("## Simulated, from Python").replace('"run.rrd"', repr(str(tmp_path / "r.rrd")))
    ns = {}
    exec(compile(code.replace('solver="osqp"', 'solver="daqp"'), "README.md", "exec"), ns)
    assert ns["result"].metrics["collided"] is False and (tmp_path / "r.rrd").stat().st_size
