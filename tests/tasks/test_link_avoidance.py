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


def test_the_one_kernel_rows_are_the_base_methods_rows():
    """LinkAvoidance.compute's kernel (J0 at lambda*, x0_dot with the moving surface's
    approach, the field's adjustment) against the base's methods, Task.compute, on fresh
    states at the same random configurations and twists: the same rows."""
    import taskqp
    from taskqp.tasks import DynamicRepulsion
    from taskqp.tasks.base import Task

    from .test_tracking import _twin_states

    rng = np.random.default_rng(7)
    acted = 0
    for name, moving in (("paper_iiwa14", False), ("paper_iiwa14", True),
                         ("panda_shelf", False), ("panda_shelf", True)):
        sc = taskqp.load_scenario(name)
        for task in (LinkAvoidance(threshold=8.0, v_max=0.2),
                     LinkAvoidance(threshold=8.0, v_max=0.2, relative=False),
                     LinkAvoidance(threshold=8.0, v_max=0.3, profile="printed"),
                     LinkAvoidance(threshold=8.0, repulsion=DynamicRepulsion(
                         beta=2.0, scale=0.05, threshold=3.0))):
            for fast, base in _twin_states(sc, rng, 6, moving):
                got, want = task.compute(fast), Task.compute(task, base)
                assert got.A.shape == want.A.shape and got.b.shape == want.b.shape
                np.testing.assert_allclose(got.A, want.A, rtol=0, atol=1e-14)
                np.testing.assert_allclose(got.b, want.b, rtol=0, atol=1e-14)
                assert got.b_ff is None and want.b_ff is None
                acted += got.A.shape[0] > 0
    assert acted >= 40  # active on most of them (a wide threshold)
