"""A task written here, not in taskqp, used in a stack: keep the elbow high.

A task states its error e(q), the Jacobian de/dq and (optionally) how fast its target moves;
taskqp's base class turns them into rows and either controller mode solves them. This one asks
the elbow (the frame ``iiwa_link_4``) to stay at a height, below the tracking, and reads
what it needs from the cycle's state (``frame_placement``, ``frame_jacobian``): nothing in the
package had to change for it.

    .venv/bin/python examples/custom_task.py
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

import taskqp
from taskqp.tasks import Task


@dataclass
class ElbowHeight(Task):
    """z of a frame at ``height`` [m], with feedback ``gain`` [1/s]."""

    height: float = 0.75
    frame: str = "iiwa_link_4"
    gain: float = 5.0
    weight: float = 1.0
    # it never reads state.pairs, so the broad phase may bound far pairs (a task that does
    # read them gives the S up to which it needs them exact; unsaid, every pair is searched)
    pair_reach = -math.inf

    def compute_error(self, state: taskqp.CycleState) -> np.ndarray:
        return np.array([state.frame_placement(self.frame).translation[2] - self.height])

    def compute_jacobian(self, state: taskqp.CycleState) -> np.ndarray:
        return state.frame_jacobian(self.frame)[2:3]  # the z row, world-aligned


def main() -> None:
    sc = taskqp.load_scenario("paper_iiwa14")
    default = taskqp.load_stack("qp", sc)
    # a level of its own between tracking and posture (the posture's 7 rows would leave no
    # freedom to a level below it)
    elbow = dataclasses.replace(default, name="qp + ElbowHeight", levels=[
        default.levels[0], [ElbowHeight(height=0.75)], *default.levels[1:]])
    for st in (default, elbow):
        res = taskqp.simulate(sc, st)
        z = [state_z(sc, q) for q in res.q]
        m = res.metrics
        print(f"{st.name:18s} elbow height {min(z):.3f}-{max(z):.3f} m, max tracking error "
              f"{1e3 * m['tracking_error']['max']:.1f} mm, min S "
              f"{min(o['min_pseudo_distance'] for o in m['obstacles']):.2f}, "
              f"collided {m['collided']}")


def state_z(sc: taskqp.Scenario, q: np.ndarray) -> float:
    robot = sc.robot
    s = taskqp.CycleState(robot, taskqp.World(), sc.dt)
    s.begin(q, 0.0, np.zeros(robot.nv), q)
    return float(s.frame_placement("iiwa_link_4").translation[2])


if __name__ == "__main__":
    main()
