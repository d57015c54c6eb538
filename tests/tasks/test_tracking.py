from __future__ import annotations

import numpy as np

from taskqp.tasks import AdaptiveGain, Tracking, constant_gain


def test_adaptive_gain_eq26_and_eq28():
    e = np.array([0.01, -0.02, 0.03])
    g26 = AdaptiveGain(k=(400, 300, 200), k0=(0, 0, 0))
    assert np.allclose(g26.diagonal(e) * e, [400 * 0.01 * 0.01, -300 * 0.02 * 0.02,
                                              200 * 0.03 * 0.03])  # eq. 26
    g28 = AdaptiveGain()  # eq. 28: diag(400|e_x|, 400|e_y|, 1)
    assert np.allclose(g28.diagonal(e), [4.0, 8.0, 1.0])
    assert np.allclose(constant_gain(5.0).diagonal(e), 5.0)


def test_tracking_rows_are_ee_jacobian_and_eq22_command(state):
    task = Tracking(gain=constant_gain(10.0))
    state.set_target(state.x_ee + np.array([0.01, 0.0, 0.0]), np.array([0.0, 0.1, 0.0]))
    term = task.compute(state)
    assert np.array_equal(term.A, state.J_ee)
    assert np.allclose(term.b, [0.1, 0.1, 0.0])  # xd_dot + K_e e
    assert np.allclose(term.b_ff, state.xd_dot)
    assert np.allclose(task.compute_error(state), [-0.01, 0.0, 0.0])  # e = x_ee - x_d


def test_feedback_cap(state):
    t = Tracking(gain=constant_gain(100.0), max_feedback=0.5)
    state.set_target(state.x_ee + np.array([1.0, 0, 0]), np.zeros(3))
    assert np.isclose(np.linalg.norm(t.compute(state).b), 0.5)
    assert np.isclose(np.linalg.norm(t.nominal(state)), 0.5)


def test_posture_initial_is_the_controllers_start(paper):
    """The "initial" posture is the first configuration the controller saw: a stack reused for
    a second run (a new controller, or after reset) starts from that run's q0."""
    import taskqp
    from taskqp.tasks import Posture

    task = Posture(target="initial", gain=1.0)
    st = taskqp.Stack(levels=[[task]], guard=None)
    world = taskqp.World(paper.obstacles)
    ctrl = taskqp.Controller(st, paper.robot, world, paper.dt)
    assert np.allclose(ctrl.step(paper.q0, 0.0).qdot, 0.0)
    q_other = paper.q0 + 0.05
    ctrl.reset()
    assert np.allclose(ctrl.step(q_other, 0.0).qdot, 0.0)
    assert not np.allclose(ctrl.step(paper.q0, 0.0).qdot, 0.0)  # pulled back to q_other


def _twin_states(sc, rng, n, moving):
    """Pairs of fresh states at the same random (q, target, twists) near scenario sc's
    start, the target put beside an obstacle so that the field acts."""
    from taskqp.world import World

    from ..conftest import state_at

    out = []
    for _ in range(n):
        q = sc.q0 + rng.uniform(-0.3, 0.3, sc.robot.nq)
        pair = []
        for _ in range(2):
            w = World(sc.obstacles_at(0.0))
            if moving:
                for o in w.shapes:
                    w.set_pose(o.name, w.center[w.index(o.name)], linear=(0.3, -0.2, 0.1),
                               angular=(0.0, 0.5, 1.0))
            s = state_at(sc, q, 1.0, world=w)
            pair.append(s)
        x_ee = pair[0].x_ee
        c = pair[0].world.center[rng.integers(len(pair[0].world))]
        x_d = x_ee + rng.uniform(-0.05, 0.05, 3)
        xd_dot = (c - x_ee) * rng.uniform(0.5, 3.0)  # towards an obstacle: the field acts
        for s in pair:
            s.set_target(x_d.copy(), xd_dot.copy())
        out.append(pair)
    return out


def test_the_one_kernel_rows_are_the_base_methods_rows():
    """Tracking.compute's kernel (feedback, the field at the end effector, its adjustment)
    against the base's methods, Task.compute, on fresh states at the same inputs: the same
    rows, the same nominal velocity and field adjustment left for the other tasks."""
    import taskqp
    from taskqp.tasks import DynamicRepulsion
    from taskqp.tasks.base import Task

    rng = np.random.default_rng(3)
    acted = 0
    for name, moving in (("paper_iiwa14", False), ("paper_iiwa14", True),
                         ("panda_shelf", False), ("panda_shelf", True)):
        sc = taskqp.load_scenario(name)
        for cutoff, relative, cap in (("smooth", True, None), ("hard", False, 0.3)):
            rep = DynamicRepulsion(beta=2.0, scale=0.05, threshold=3.0, cutoff=cutoff,
                                   relative=relative)
            for task in (Tracking(gain=AdaptiveGain(k=(400, 400, 400), k0=(50, 50, 50)),
                                  repulsion=rep, max_feedback=cap),
                         Tracking(gain=constant_gain(20.0), max_feedback=cap)):
                for fast, base in _twin_states(sc, rng, 6, moving):
                    got, want = task.compute(fast), Task.compute(task, base)
                    assert got.A is fast.J_ee
                    np.testing.assert_allclose(got.b, want.b, rtol=0, atol=1e-12)
                    np.testing.assert_array_equal(got.b_ff, want.b_ff)
                    np.testing.assert_allclose(task.nominal(fast), task.nominal(base),
                                               rtol=0, atol=1e-12)
                    if task.repulsion is not None:
                        adj = fast.memoized(rep)
                        np.testing.assert_allclose(adj, base.memoized(rep), rtol=0,
                                                   atol=1e-12)
                        acted += bool(np.any(adj != 0.0))
    assert acted >= 10  # the field acted on enough of them to mean something


def test_the_one_kernel_field_among_many_obstacles_leaves_out_only_those_it_may():
    """Among 200 spheres strewn about the end effector, with the broad phase's reach below,
    at and above the field's threshold, and 3 m away, Tracking's kernel (which searches only
    the obstacles whose ball bound is below both) gives the base's adjustment (which takes
    every obstacle's S at the end effector, bounds included)."""
    import taskqp
    from taskqp.state import CycleState
    from taskqp.tasks import DynamicRepulsion
    from taskqp.tasks.base import Task
    from taskqp.world import World

    from ..conftest import state_at

    rng = np.random.default_rng(5)
    sc = taskqp.load_scenario("paper_iiwa14")
    x_ee = state_at(sc, sc.q0).x_ee
    acted = left_out = 0
    for reach, away in ((1.0, 0.0), (3.0, 0.0), (8.0, 0.0), (3.0, 3.0)):  # (3 m away: none)
        for moving in (False, True):
            spheres = [taskqp.sphere(f"s{i}", x_ee + away + rng.normal(0, 0.3, 3),
                                     float(rng.uniform(0.02, 0.08))) for i in range(200)]
            rep = DynamicRepulsion(beta=2.0, scale=0.05, threshold=3.0)
            task = Tracking(gain=AdaptiveGain(k=(400, 400, 400), k0=(50, 50, 50)),
                            repulsion=rep)
            q = sc.q0 + rng.uniform(-0.1, 0.1, sc.robot.nq)
            pair = []
            for _ in range(2):
                w = World(spheres)
                if moving:
                    for o in w.shapes:
                        w.set_pose(o.name, w.center[w.index(o.name)], linear=(0.3, -0.2, 0.1),
                                   angular=(0.0, 0.5, 1.0))
                s = CycleState(sc.robot, w, sc.dt, reach=reach)
                s.begin(q, 1.0, np.zeros(sc.robot.nv), q.copy(), None)
                pair.append(s)
            near = w.center[np.argsort(np.linalg.norm(w.center - pair[0].x_ee, axis=1))[0]]
            for s in pair:
                s.set_target(s.x_ee + 0.01, (near - s.x_ee) * 2.0)
            fast, base = pair
            got, want = task.compute(fast), Task.compute(task, base)
            np.testing.assert_allclose(got.b, want.b, rtol=0, atol=1e-12)
            np.testing.assert_allclose(fast.memoized(rep), base.memoized(rep), rtol=0,
                                       atol=1e-12)
            S, _ = base.ee_pseudo_distance()
            left_out += int(np.sum(S >= max(reach, 3.0)))
            acted += bool(np.any(fast.memoized(rep) != 0.0))
    assert acted >= 4 and left_out >= 300  # the field acted, and the kernel left many out
