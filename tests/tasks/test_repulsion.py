"""Dynamic repulsive field (eqs. 17-19): force = -grad U, by finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from taskqp.geometry import Hyperquadric
from taskqp.tasks import DynamicRepulsion

OBS = Hyperquadric.sphere("s", (0.1, 0.3, 0.6), 0.03)


def U_and_F(rep, x, v, r=0.03):
    S = np.atleast_1d(OBS.pseudo_distance(x, r))
    g = OBS.gradient(x, r)[None]
    return rep.field(x, v, S, g, OBS.center[None])


@pytest.mark.parametrize("cutoff", ["smooth", "hard"])
@pytest.mark.parametrize("beta", [1.0, 2.0, 3.5])
def test_force_is_minus_gradient_of_potential(cutoff, beta):
    rep = DynamicRepulsion(beta=beta, threshold=3.0, cutoff=cutoff)
    rng = np.random.default_rng(5)
    checked = 0
    while checked < 20:
        x = OBS.center + rng.uniform(-0.11, 0.11, 3)
        v = rng.normal(size=3) * 0.3
        S = OBS.pseudo_distance(x, 0.03)
        if not (0.1 < S < 2.9):
            continue
        U, F = U_and_F(rep, x, v)
        if U[0] <= 1e-6:
            continue
        h = 1e-7
        fd = -np.array([(U_and_F(rep, x + h * e, v)[0][0] - U_and_F(rep, x - h * e, v)[0][0])
                        / (2 * h) for e in np.eye(3)])
        assert np.allclose(F[0], fd, rtol=1e-4, atol=1e-6)
        checked += 1


def test_field_vanishes_when_moving_away_or_far():
    rep = DynamicRepulsion()
    x = OBS.center + np.array([0.08, 0, 0])
    U, F = U_and_F(rep, x, np.array([0.1, 0.0, 0.0]))  # receding: theta < pi/2
    assert U[0] == 0 and np.all(F == 0)
    U, F = U_and_F(rep, x, np.array([-0.1, 0.0, 0.0]))  # approaching head on
    assert U[0] > 0 and F[0, 0] > 0  # pushed back, away from the obstacle
    far = OBS.center + np.array([0.5, 0, 0])
    U, F = U_and_F(rep, far, np.array([-0.1, 0.0, 0.0]))
    assert U[0] == 0 and np.all(F == 0)


def test_smooth_cutoff_is_continuous_at_threshold():
    rep = DynamicRepulsion(cutoff="smooth", threshold=3.0)
    hard = DynamicRepulsion(cutoff="hard", threshold=3.0)
    Rs = 0.06
    d = Rs * np.sqrt(1 + 3.0)  # S = 3 at this centre distance
    v = np.array([-0.2, 0.0, 0.0])
    inside = OBS.center + np.array([d * (1 - 1e-6), 0, 0])
    assert U_and_F(rep, inside, v)[0][0] < 1e-5
    assert U_and_F(hard, inside, v)[0][0] > 0.2 * 0.33  # the printed field jumps here
