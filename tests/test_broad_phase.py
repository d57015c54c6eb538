"""The broad phase in the loop: how far a stack reads the pairs (Stack.pair_reach), and a run
among many obstacles, still and moving, that sends the same commands with it as without."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

import taskqp
from taskqp.tasks import LinkAvoidance, Task


def _scattered(sc: taskqp.Scenario, n: int, seed: int = 0) -> list[taskqp.Hyperquadric]:
    """n spheres and ellipsoids in a 3 x 3 x 1.5 m workspace, 0.3 m or more from the arm at
    q0 and from its path; every third one rotated."""
    rng = np.random.default_rng(seed)
    a, b = sc.robot.segments(sc.q0)
    path = sc.reference.sample(np.linspace(0, sc.duration, 100))
    out: list[taskqp.Hyperquadric] = []
    while len(out) < n:
        c = rng.uniform([-1.5, -1.5, 0.0], [1.5, 1.5, 1.5])
        lam = np.clip(np.einsum("lk,lk->l", c - a, b - a)
                      / np.einsum("lk,lk->l", b - a, b - a), 0, 1)
        if (np.linalg.norm(a + lam[:, None] * (b - a) - c, axis=1).min() < 0.3
                or np.linalg.norm(path - c, axis=1).min() < 0.3):
            continue
        axes = rng.uniform(0.02, 0.08, 3) if len(out) % 2 else np.full(3, 0.04)
        R = (pin.rpy.rpyToMatrix(*rng.uniform(-3, 3, 3)) if len(out) % 3 == 0 else np.eye(3))
        out.append(taskqp.Hyperquadric(f"far{len(out)}", c, axes, np.ones(3), R))
    return out


def _run(sc: taskqp.Scenario, reach: float | None) -> tuple[np.ndarray, np.ndarray, int]:
    """The user's loop (the scenario's motions applied by hand); reach None: the stack's
    own. Returns the commands (T, nv), the S_min (T, O) and how many pairs were skipped."""
    stack = taskqp.load_stack("qp", sc)
    world = taskqp.World(sc.obstacles_at(0.0))
    ctrl = taskqp.Controller(stack, sc.robot, world, sc.dt, reach=reach)
    q, cmds, S, skipped = sc.q0.copy(), [], [], 0
    for k in range(sc.steps):
        t = k * sc.dt
        for name, m in sc.motions.items():
            p, R, v, w = m(t)
            world.set_pose(name, p, R, linear=v, angular=w)
        res = ctrl.step(q, t, sc.reference)
        skipped += ctrl.state.pairs.skipped
        cmds.append(res.qdot)
        S.append(res.S_min.copy())
        q = pin.integrate(sc.robot.model, q, res.qdot * sc.dt)
    return np.array(cmds), np.array(S), skipped


@pytest.mark.parametrize(("name", "duration"), [("paper_iiwa14", 1.4), ("moving_sphere", 1.1)])
def test_the_same_commands_with_and_without_the_broad_phase(name, duration):
    """Among 150 far obstacles (spheres, ellipsoids, rotated) beside the scenario's own, still
    or moving, the default stack sends the same commands (to the bit) whether far pairs are
    bounded or searched, and most pairs were bounded."""
    base = taskqp.load_scenario(name, duration=duration)  # past the first approach
    sc = dataclasses.replace(base, obstacles=[*base.obstacles, *_scattered(base, 150)])
    cmd_bp, S_bp, skipped = _run(sc, None)
    cmd_full, S_full, none = _run(sc, math.inf)
    assert none == 0
    assert skipped > 0.5 * sc.steps * len(sc.robot.capsules) * len(sc.obstacles)
    assert np.array_equal(cmd_bp, cmd_full)
    near = S_full < 3.0  # the stack's reach: below it S_min is exact
    assert near.any()
    assert np.array_equal(S_bp[near], S_full[near])
    assert np.all(S_bp <= S_full + 1e-9 * (1 + np.abs(S_full)))
    assert np.all(S_bp[~near] >= 3.0)


class _ReadsPairs(Task):
    """A user task that reads state.pairs and says nothing about how far."""

    weight = 1.0

    def compute_error(self, state):  # type: ignore[no-untyped-def]
        return np.zeros(0)

    def compute_jacobian(self, state):  # type: ignore[no-untyped-def]
        return np.zeros((0, state.robot.nv))


class _Near(_ReadsPairs):
    pair_reach = 0.5


class _Never(_ReadsPairs):
    pair_reach = -math.inf


def test_pair_reach_of_a_stack():
    """The shipped stacks read up to their activation zone (3.0); a task written outside
    taskqp that does not say turns the broad phase off; one that says is taken at its word;
    the printed eq. 23 profile, which acts beyond its threshold, turns it off too."""
    sc = taskqp.load_scenario("paper_iiwa14")
    qp = taskqp.load_stack("qp", sc)
    assert qp.pair_reach() == 3.0
    assert taskqp.Controller(qp, sc.robot, taskqp.World(sc.obstacles), sc.dt).state.reach == 3.0
    extra = dataclasses.replace(qp, levels=[*qp.levels, [_ReadsPairs()]])
    assert extra.pair_reach() == math.inf
    assert dataclasses.replace(qp, levels=[*qp.levels, [_Near()]]).pair_reach() == 3.0
    assert dataclasses.replace(qp, levels=[*qp.levels, [_Never()]]).pair_reach() == 3.0
    wide = dataclasses.replace(qp, levels=[*qp.levels, [_Near()]]).configure(
        {"PseudoDistance.activation": 5.0})
    assert wide.pair_reach() == 5.0
    printed = taskqp.load_stack("paper_eq25", sc)
    printed = printed.configure({"LinkAvoidance.profile": "printed"})
    assert any(isinstance(c, LinkAvoidance) for c in printed.components())
    assert printed.pair_reach() == math.inf
    # nothing with a zone, nothing that reads pairs: every pair exact (S_min for the record)
    bare = taskqp.Stack(name="bare", levels=[[_Never()]])
    assert bare.pair_reach() == math.inf


def test_a_zone_changed_in_the_loop_moves_the_reach():
    """The controller reads the reach each cycle: raising the barrier's activation in a
    running loop makes the pairs up to it exact at the next cycle. A fixed reach stays."""
    sc = taskqp.load_scenario("paper_iiwa14")
    stack = taskqp.load_stack("qp", sc)
    ctrl = taskqp.Controller(stack, sc.robot, taskqp.World(sc.obstacles), sc.dt)
    fixed = taskqp.Controller(taskqp.load_stack("qp", sc), sc.robot,
                              taskqp.World(sc.obstacles), sc.dt, reach=math.inf)
    ctrl.step(sc.q0, 0.0, sc.reference)
    assert ctrl.state.reach == 3.0
    stack.configure({"PseudoDistance.activation": 8.0})
    ctrl.step(sc.q0, sc.dt, sc.reference)
    assert ctrl.state.reach == 8.0 and ctrl.state.pairs.exact[ctrl.state.pairs.S < 8.0].all()
    fixed.step(sc.q0, 0.0, sc.reference)
    assert fixed.state.reach == math.inf and fixed.state.pairs.skipped == 0


@pytest.mark.parametrize("bad", ["far", float("nan"), [3.0]])
def test_a_bad_reach_is_one_line(bad):
    sc = taskqp.load_scenario("paper_iiwa14")
    with pytest.raises(taskqp.ConfigError, match="reach"):
        taskqp.Controller(taskqp.load_stack("qp", sc), sc.robot, reach=bad)
