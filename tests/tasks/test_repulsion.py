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


def test_force_is_minus_gradient_with_a_translating_obstacle():
    """A translating obstacle: the relative velocity does not depend on x, so F = -grad U
    still holds for the field the relative velocity drives."""
    rep = DynamicRepulsion(beta=2.0, threshold=3.0)
    rng = np.random.default_rng(7)
    lin = np.array([[0.2, -0.3, 0.1]])
    checked = 0
    while checked < 10:
        x = OBS.center + rng.uniform(-0.11, 0.11, 3)
        v = rng.normal(size=3) * 0.3
        if not (0.1 < OBS.pseudo_distance(x, 0.03) < 2.9):
            continue

        def U(y, v=v):
            S = np.atleast_1d(OBS.pseudo_distance(y, 0.03))
            return rep.field(y, v, S, OBS.gradient(y, 0.03)[None], OBS.center[None], lin,
                             np.zeros((1, 3)))

        u0, F = U(x)
        if u0[0] <= 1e-6:
            continue
        h = 1e-7
        fd = -np.array([(U(x + h * e)[0][0] - U(x - h * e)[0][0]) / (2 * h) for e in np.eye(3)])
        assert np.allclose(F[0], fd, rtol=1e-4, atol=1e-6)
        checked += 1


def test_an_obstacle_coming_at_a_still_end_effector_repels_it():
    """The end effector at rest, the obstacle coming at it: the relative velocity drives the
    field away from the obstacle; the absolute one (as printed) sees nothing. An end effector
    moving along with the obstacle feels nothing either way it is read."""
    x = OBS.center + np.array([0.09, 0.01, 0.0])
    S = np.atleast_1d(OBS.pseudo_distance(x, 0.03))
    g = OBS.gradient(x, 0.03)[None]
    towards = np.array([[0.3, 0.0, 0.0]])  # the obstacle moves along +x, at x
    rel = DynamicRepulsion(relative=True)
    U, F = rel.field(x, np.zeros(3), S, g, OBS.center[None], towards, np.zeros((1, 3)))
    assert U[0] > 0 and F[0] @ (x - OBS.center) > 0
    U_abs, _ = rel.field(x, np.zeros(3), S, g, OBS.center[None])  # still: the printed field
    assert U_abs[0] == 0
    U_with, _ = rel.field(x, towards[0], S, g, OBS.center[None], towards, np.zeros((1, 3)))
    assert U_with[0] == 0


def test_a_rotating_obstacle_drives_the_field_by_its_surface_velocity():
    """Rotation about the centre moves the obstacle's material point at x by w x (x - c):
    an end effector at rest there is approached when that points at it."""
    x = OBS.center + np.array([0.06, 0.0, 0.0])
    S = np.atleast_1d(OBS.pseudo_distance(x, 0.03))
    g = OBS.gradient(x, 0.03)[None]
    rep = DynamicRepulsion()
    spin = np.array([[0.0, 0.0, 5.0]])  # w x r = (0, 0.3, 0): tangential, cos = 0
    U, _ = rep.field(x, np.zeros(3), S, g, OBS.center[None], np.zeros((1, 3)), spin)
    assert U[0] == 0  # a tangential surface velocity does not approach
    tilted = np.array([[0.3, 0.0, 0.0]])
    U2, _ = rep.field(x, np.zeros(3), S, g, OBS.center[None], tilted, spin)
    assert U2[0] > 0


def test_link_avoidance_outruns_an_approaching_obstacle(paper):
    import taskqp
    from taskqp.tasks import LinkAvoidance

    from ..conftest import state_at

    world = taskqp.World(paper.obstacles)
    s0 = state_at(paper, paper.q0, world=world)
    li, oi, S = s0.closest_pair()
    task = LinkAvoidance(threshold=max(3.0, S + 1.0))
    still = task.compute_feedforward(s0)
    n = s0.pairs.grad[li, oi] / np.linalg.norm(s0.pairs.grad[li, oi])
    name = world.names[oi]
    world.set_pose(name, world.center[oi], linear=0.25 * n)  # the obstacle comes at the link
    s1 = state_at(paper, paper.q0, world=world)
    moving = task.compute_feedforward(s1)
    assert np.isclose(np.linalg.norm(moving), np.linalg.norm(still) + 0.25)
    away = LinkAvoidance(threshold=task.threshold)
    world.set_pose(name, world.center[oi], linear=-0.25 * n)  # receding: not followed
    assert np.allclose(away.compute_feedforward(state_at(paper, paper.q0, world=world)), still)
    printed = LinkAvoidance(threshold=task.threshold, relative=False)
    assert np.allclose(printed.compute_feedforward(s1), still)
