"""Posture's and Damping's one-kernel rows against the base's methods (Task.compute), on
random states: the same numbers, to the last bit."""

from __future__ import annotations

import numpy as np
import pytest

import taskqp
from taskqp.tasks import Damping, Posture
from taskqp.tasks.base import Task

from ..conftest import random_q, state_at


@pytest.mark.parametrize("name", ["paper_iiwa14", "panda_shelf"])
def test_the_fast_rows_are_the_base_methods_rows(name):
    sc = taskqp.load_scenario(name)
    rng = np.random.default_rng(9)
    tasks = [Posture(target="center", gain=2.0), Posture(target="initial", gain=1.0),
             Posture(target=sc.q0 + 0.1, gain=0.5, weight=3.0), Damping(weight=1e-3)]
    for q in random_q(sc.robot, rng, 10):
        s = state_at(sc, q, 0.3, q_start=sc.q0 + rng.uniform(-0.2, 0.2, sc.robot.nq))
        for task in tasks:
            got, want = task.compute(s), Task.compute(task, s)
            np.testing.assert_array_equal(got.A, want.A)
            np.testing.assert_array_equal(got.b, want.b)
            assert got.b_ff is None and want.b_ff is None
    assert np.any(Posture(target="initial").compute(s).b != 0.0)


def test_a_subclass_keeps_its_own_methods(paper):
    class Scaled(Posture):
        def compute_error(self, state):
            return 2.0 * super().compute_error(state)

    s = state_at(paper, paper.q0 + 0.1, 0.0, q_start=paper.q0)
    plain, scaled = Posture(target="initial"), Scaled(target="initial")
    np.testing.assert_allclose(scaled.compute(s).b, 2.0 * plain.compute(s).b)
