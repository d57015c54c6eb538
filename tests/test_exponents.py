"""The range of exponents the controller handles: one closed-loop run per decade up to the
bound, the margin kept against the exact clearance; beyond the bound, refused."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import taskqp
from taskqp import ConfigError, Hyperquadric, load_scenario, load_stack
from taskqp.constraints import PseudoDistance
from taskqp.geometry.hyperquadric import MAX_EXPONENT

MARGIN = 0.005
DEFICIT = 1e-5  # [m] what the discrete-time barrier may lose (benchmarks.exponents: 3 um)
FACING = {"face": np.eye(3), "edge": Rotation.from_euler("z", 45, degrees=True).as_matrix()}


@pytest.mark.parametrize("facing", sorted(FACING))
@pytest.mark.parametrize("exponent", [1.0, 10.0, 100.0, 1e3, 1e4])
def test_box_on_the_circle_keeps_the_margin(exponent, facing):
    """The paper scene with obstacle 3 (on the circle) a 60 mm cube of that exponent, its face
    or its edge towards the arm, and the default stack with a 5 mm margin: every cycle
    feasible, and the exact clearance of every link never below the margin."""
    sc = load_scenario("scenarios/paper_iiwa14.py")
    obstacles = list(sc.obstacles)
    obstacles[2] = Hyperquadric("obstacle_3", np.array([0.1, 0.3, 0.6]), np.full(3, 0.03),
                                np.full(3, exponent), FACING[facing])
    sc = dataclasses.replace(sc, obstacles=obstacles)
    stack = load_stack("tasks/qp.py")
    stack.constraints[0] = PseudoDistance(margin=MARGIN, activation=3.0, gain=50.0)
    res = taskqp.simulate(sc, stack)
    assert res.ok.all()
    clearance = min(o["min_clearance"] for o in res.metrics["obstacles"])
    assert clearance >= MARGIN - DEFICIT, clearance
    assert clearance <= MARGIN + 1e-3  # the arm does go to the box (the test can fail)


def test_exponents_beyond_the_bound_are_refused():
    Hyperquadric("ok", np.zeros(3), np.full(3, 0.1), np.full(3, MAX_EXPONENT))
    with pytest.raises(ConfigError, match=r"obstacle 'big'\.exponents.*\[1, 10000\]"):
        Hyperquadric("big", np.zeros(3), np.full(3, 0.1), np.array([1.0, 2.0, 2e4]))
