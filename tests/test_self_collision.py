"""Self-collision: which capsule pairs are checked, the constraint's rows against finite
differences, and a Panda folded into itself, judged by coal's capsule distance
(app/self_judge.py), independent of the controller's closed form."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import taskqp
from taskqp.app.config import load_scenario, load_stack
from taskqp.app.self_judge import SelfJudge
from taskqp.app.simulate import simulate
from taskqp.constraints import SelfCollision
from taskqp.errors import ConfigError
from taskqp.self_pairs import disabled_pairs
from taskqp.state import CycleState

from .conftest import random_q


def _names(robot):
    sp = robot.self_pairs
    return {(robot.capsules[i].name, robot.capsules[j].name)
            for i, j in zip(sp.first, sp.second, strict=True)}


def test_iiwa14_checks_the_links_that_are_not_neighbours():
    robot = taskqp.load_robot("iiwa14")
    assert robot.srdf is None
    assert _names(robot) == {("iiwa_link_1_0", "iiwa_link_5_0"),
                             ("iiwa_link_1_0", "iiwa_link_7_0"),
                             ("iiwa_link_3_0", "iiwa_link_7_0")}
    assert "no SRDF" in robot.self_pairs.rule


def test_panda_leaves_out_what_its_srdf_disables():
    robot = taskqp.load_robot("panda")
    assert robot.srdf is not None and robot.srdf.name == "panda.srdf"
    disabled = disabled_pairs(robot.srdf)
    assert frozenset(("panda_link0", "panda_link2")) in disabled  # "Never" in the SRDF
    caps = robot.capsules
    for i, j in zip(robot.self_pairs.first, robot.self_pairs.second, strict=True):
        assert caps[i].joint != caps[j].joint
        assert any(frozenset((a, b)) not in disabled
                   for a in caps[i].links for b in caps[j].links)
    links = {(caps[i].links[0], caps[j].links[0])
             for i, j in zip(robot.self_pairs.first, robot.self_pairs.second, strict=True)}
    assert ("panda_link1", "panda_rightfinger") in links  # the hand can reach the shoulder
    assert ("panda_link0", "panda_link2") not in links


def test_an_srdf_that_is_not_there_is_refused():
    with pytest.raises(ConfigError, match="srdf"):
        taskqp.load_robot("panda", srdf="/nonexistent/panda.srdf")


@pytest.mark.parametrize("field,value", [("margin", -0.01), ("activation", 0.005),
                                         ("gain", 0.0), ("max_pairs", 0),
                                         ("braking_share", 1.5), ("braking", "yes")])
def test_bad_settings_are_refused_with_the_field_named(field, value):
    with pytest.raises(ConfigError, match=f"SelfCollision.{field}"):
        SelfCollision(**{field: value})


def _state(robot, q):
    s = CycleState(robot, taskqp.World(), 1e-3)
    s.begin(q, 0.0, np.zeros(robot.nv), q.copy())
    return s


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_rows_are_the_derivative_of_the_clearance(seed):
    """dc/dq of every row against central differences of the pair's clearance."""
    robot = taskqp.load_robot("panda")
    rng = np.random.default_rng(seed)
    q = random_q(robot, rng, 1)[0]
    c = SelfCollision(margin=0.0, activation=10.0, max_pairs=1000, braking=False)
    s = _state(robot, q)
    h, J, _ = c.compute_barrier(s)
    pairs = c.active_pairs(s)
    assert len(h) == len(pairs)  # every checked pair moves: none is dropped
    eps = 1e-6
    for n in range(robot.nv):
        dq = np.zeros(robot.nv)
        dq[n] = eps
        up = _state(robot, q + dq).self_pairs.clearance[pairs]
        down = _state(robot, q - dq).self_pairs.clearance[pairs]
        fd = (up - down) / (2 * eps)
        smooth = np.abs(up + down - 2 * s.self_pairs.clearance[pairs]) < 1e-9  # no kink
        assert np.allclose(J[smooth, n], fd[smooth], atol=1e-5)
    assert np.allclose(h, s.self_pairs.clearance[pairs])


@pytest.fixture(scope="module")
def folded():
    sc = load_scenario("panda_self_collision")
    stack = load_stack("qp", sc)
    without = dataclasses.replace(
        stack, constraints=[c for c in stack.constraints if not isinstance(c, SelfCollision)])
    return sc, simulate(sc, stack), simulate(sc, without)


def test_the_fold_is_stopped_with_the_margin_kept(folded):
    sc, res, _ = folded
    m = res.metrics["self_collision"]
    assert not res.metrics["self_collided"] and m["collision_intervals"] == []
    assert m["margin"] == 0.01
    assert m["min_clearance"] > 0.01 - 1e-5, m  # coal's distance, on the collision-safe grid
    assert res.metrics["active_cycles"]["SelfCollision"] > 100
    assert res.metrics["infeasible_cycles"] == 0
    # the judge is not the controller's formula: coal agrees with it where both measure
    judge = SelfJudge(sc.robot)
    per = judge.clearance(res.q[::50])
    for k, q in enumerate(res.q[::50]):
        s = _state(sc.robot, q)
        exact = per[k] <= 0.1
        assert np.allclose(per[k][exact], s.self_pairs.clearance[exact], atol=1e-7)


def test_without_the_constraint_the_fingers_enter_the_shoulder(folded):
    _, with_it, res = folded
    print("\n| stack | least self clearance (coal) | closest pair | hand to its goal |"
          "\n|---|---|---|---|")
    for label, r in (("default (SelfCollision)", with_it), ("without SelfCollision", res)):
        m = r.metrics["self_collision"]
        print(f"| {label} | {1e3 * m['min_clearance']:.2f} mm | {' / '.join(m['closest_pair'])} "
              f"| {1e3 * r.metrics['tracking_error']['final']:.1f} mm |")
    m = res.metrics["self_collision"]
    assert res.metrics["self_collided"]
    assert m["min_clearance"] < -0.02, m
    assert set(m["closest_pair"]) == {"panda_link1_0", "panda_rightfinger_0"}


def test_an_srdf_names_only_its_own_links_and_is_found_by_the_robots_stem():
    """ur5_robot finds ur5.srdf; its wrist_3 capsule also covers ee_link, a link the SRDF
    never names, so the SRDF's wrist_1-wrist_3 pair still leaves the pair out."""
    robot = taskqp.load_robot("ur5_robot")
    assert robot.srdf is not None and robot.srdf.name == "ur5.srdf"
    caps = {c.name: c for c in robot.capsules}
    assert caps["wrist_3_link_0+1"].links == ("wrist_3_link", "ee_link")
    assert ("wrist_1_link_0", "wrist_3_link_0+1") not in _names(robot)


def test_a_start_in_self_collision_is_refused_with_the_pair_named():
    sc = load_scenario("panda_self_collision")
    robot = sc.robot
    qs = random_q(robot, np.random.default_rng(0), 3000)
    least = np.array([_state(robot, q).self_pairs.clearance.min() for q in qs])
    assert np.mean(least < 0) > 0.01  # a few per cent of the joint box is folded into itself
    bad = qs[int(np.argmin(least))]
    with pytest.raises(ConfigError, match="clear of self-collision .* overlap by"):
        dataclasses.replace(sc, q0=bad)


def test_an_obstacle_too_fast_for_the_arm_never_folds_it_into_itself():
    """Sweep scene 65 (`taskqp sweep --scenes 100 --robots iiwa14 panda --duration 1.5
    --moving 0.3 --fold 0.5 --pose 0.5`): a box-like hyperquadric at 0.44 m/s makes level 1
    infeasible for about twenty cycles. The softened rung used to spread the slack over every
    row alike, and pressed the Panda's links 2.5 mm into each other (by coal's capsule
    distance); SelfCollision's rows now give way last (soften_weight), and its 10 mm hold."""
    from taskqp.app.sweep import run_scene
    from taskqp.app.sweep.scenes import SceneSpec

    row = run_scene(SceneSpec(0, 65, "panda", duration=1.5, moving=0.3, fold=0.5, pose=0.5))
    assert row["status"] == "ok" and row["infeasible_cycles"] >= 10  # the ladder ran
    assert not row["self_collided"]
    assert row["self_min_clearance"] >= 0.01 - 1e-4
    assert not row["collided"]
