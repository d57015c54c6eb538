from __future__ import annotations

import numpy as np
import pytest

import taskqp
from taskqp.frame import Frame

Q0 = np.array([-0.1639, 0.7263, 1.2648, 2.0117, -0.8201, -2.0944, -1.4991])


@pytest.fixture(scope="session")
def paper():
    return taskqp.load_scenario("paper_iiwa14")


@pytest.fixture
def frame(paper):
    f = Frame(paper.robot, paper.obstacles, paper.reference, paper.dt)
    return f.update(paper.q0, 0.0)


def random_q(robot, rng, n):
    lo = np.where(np.isfinite(robot.q_lower), robot.q_lower, -np.pi)
    hi = np.where(np.isfinite(robot.q_upper), robot.q_upper, np.pi)
    return lo + (hi - lo) * rng.random((n, robot.nq))
