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


def well_conditioned_frames(paper, n, seed=11):
    """Frames whose closest link point is off the last link and whose J0 N has full rank
    (sigma_min > 0.05), so that the pseudo-inverses of eq. 14 are unambiguous."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        f = Frame(paper.robot, paper.obstacles, paper.reference, paper.dt)
        q = paper.q0 + rng.uniform(-0.4, 0.4, 7)
        f.update(q, float(rng.uniform(0.2, 2.8)))
        li, oi, _ = f.closest_pair()
        J0 = f.pair_jacobian(np.array([li]), np.array([oi]))[0]
        N = np.eye(7) - np.linalg.pinv(f.J_ee) @ f.J_ee
        if li < 3 and np.linalg.svd(J0 @ N, compute_uv=False).min() > 0.05:
            out.append(f)
    return out
