from __future__ import annotations

import numpy as np

from taskqp.tasks import LinkAvoidance


def test_tanh_profile_eq23_coherent():
    task = LinkAvoidance(threshold=3.0, v_max=0.2)
    assert np.isclose(task.speed(0.0), 0.2)
    assert task.speed(3.0) == 0.0 and task.speed(5.0) == 0.0
    s = [task.speed(x) for x in np.linspace(0, 3, 50)]
    assert all(a >= b for a, b in zip(s, s[1:], strict=False))


def test_printed_profile_is_literal():
    task = LinkAvoidance(threshold=3.0, v_max=0.2, profile="printed")
    assert task.speed(2.0) == 0.0  # zero inside the threshold, as printed
    assert np.isclose(task.speed(3.5), 0.2 * np.tanh(12 - 28))  # negative: towards the obstacle


def test_rows_drive_closest_point_away(state):
    task = LinkAvoidance(threshold=100.0, v_max=0.1)  # active at q0 whatever the distance
    term = task.compute(state)
    li, oi, S = state.closest_pair()
    g = state.pairs.grad[li, oi]
    assert term.A.shape == (3, 7)
    assert np.isclose(np.linalg.norm(term.b), task.speed(S))
    assert np.dot(term.b, g) > 0  # along +grad S: away from the obstacle
    assert LinkAvoidance(threshold=3.0).compute(state).A.shape == (0, 7)  # far: no rows
