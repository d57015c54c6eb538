"""The barrier constraints' early exit (no rows, no kernel, while every pair is clear of the
activation: PairState.S_low, SelfPairState.low) against their kernels run regardless, on
random states on both sides of it."""

from __future__ import annotations

import numpy as np
import pytest

import taskqp
from taskqp.constraints import PseudoDistance, SelfCollision
from taskqp.constraints import pseudo_distance as pd
from taskqp.constraints import self_collision as sc

from ..conftest import state_at


@pytest.mark.parametrize("name", ["paper_iiwa14", "panda_shelf", "panda_self_collision"])
def test_no_rows_exactly_when_the_kernel_gives_none(name):
    scen = taskqp.load_scenario(name)
    rng = np.random.default_rng(5)
    cons = [PseudoDistance(activation=3.0, margin=0.005),
            PseudoDistance(activation=0.5, margin=0.002, points=0),
            SelfCollision(margin=0.01, activation=0.08), SelfCollision(margin=0.01,
                                                                       activation=0.3)]
    exits = kept = 0
    for _ in range(40):
        q = scen.q0 + rng.uniform(-0.8, 0.8, scen.robot.nq)
        s = state_at(scen, q, 0.5)
        s.set_box(-np.ones(scen.robot.nv), np.ones(scen.robot.nv))
        for c in cons:
            G, h = c.rows(s)
            if isinstance(c, PseudoDistance):
                near, args = c._args(s)
                G2, h2 = pd._rows_near(*args) if near else pd._rows(*args)
                exited = s.pairs.S_low >= c.activation
            else:
                G2, h2 = sc._rows(*c._args(s))
                exited = s.self_pairs.low >= c.activation
            assert G.shape == G2.shape and h.shape == h2.shape
            np.testing.assert_array_equal(G, G2)
            np.testing.assert_array_equal(h, h2)
            exits += exited
            kept += not exited
    assert exits >= 10 and kept >= 10  # both sides seen
