from __future__ import annotations

import numpy as np
import pytest

import taskqp
from taskqp.state import CycleState

Q0 = np.array([-0.1639, 0.7263, 1.2648, 2.0117, -0.8201, -2.0944, -1.4991])


@pytest.fixture(scope="session")
def paper():
    return taskqp.load_scenario("paper_iiwa14")


def state_at(sc, q, t=0.0, qdot_prev=None, q_start=None, world=None, qdot=None,
             read_only=False):
    """A cycle state of scenario ``sc`` at (q, t), its target from the scenario's reference."""
    robot = sc.robot
    s = CycleState(robot, world if world is not None else taskqp.World(sc.obstacles), sc.dt,
                   read_only=read_only)
    q = np.array(q, dtype=float)
    s.begin(q, t, np.zeros(robot.nv) if qdot_prev is None else np.asarray(qdot_prev, float),
            q.copy() if q_start is None else np.asarray(q_start, float), qdot)
    x_d, xd_dot = sc.reference(t)
    s.set_target(x_d, xd_dot)
    return s


@pytest.fixture
def state(paper):
    return state_at(paper, paper.q0, 0.0)


def random_q(robot, rng, n):
    lo = np.where(np.isfinite(robot.q_lower), robot.q_lower, -np.pi)
    hi = np.where(np.isfinite(robot.q_upper), robot.q_upper, np.pi)
    return lo + (hi - lo) * rng.random((n, robot.nq))


def closest_jacobian(s):
    """J0 (3, nv) of the closest material point, lambda* fixed."""
    li, oi, _ = s.closest_pair()
    lam = s.pairs.lam[li, oi]
    return (1.0 - lam) * s.J_a[li] + lam * s.J_b[li]


def well_conditioned_states(paper, n, seed=11):
    """States whose closest link point is off the last link and whose J0 N has full rank
    (sigma_min > 0.05), so that the pseudo-inverses of eq. 14 are unambiguous."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        q = paper.q0 + rng.uniform(-0.4, 0.4, 7)
        s = state_at(paper, q, float(rng.uniform(0.2, 2.8)))
        li, oi, _ = s.closest_pair()
        J0 = closest_jacobian(s)
        N = np.eye(7) - np.linalg.pinv(s.J_ee) @ s.J_ee
        if li < 3 and np.linalg.svd(J0 @ N, compute_uv=False).min() > 0.05:
            out.append(s)
    return out
