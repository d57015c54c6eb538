"""Section IV end to end: what each stack does, reported honestly."""

from __future__ import annotations

import pytest

import taskqp


@pytest.fixture(scope="module")
def runs():
    sc = taskqp.load_scenario("paper_iiwa14")
    return {name: taskqp.simulate(sc, taskqp.load_stack(name, sc)).metrics
            for name in ["traditional_eq14", "paper_eq25", "qp"]}


def _hits(m):
    return {o["name"] for o in m["obstacles"] if o["collision_intervals"]}


def test_traditional_collides_with_obstacle_3_only(runs):
    assert _hits(runs["traditional_eq14"]) == {"obstacle_3"}


def test_literal_eq25_cannot_avoid_obstacle_3(runs):
    """Delta x_adj inside the null-space term cannot move the end effector (J0 N = 0)."""
    assert "obstacle_3" in _hits(runs["paper_eq25"])


def test_default_qp_avoids_everything_within_limits(runs):
    m = runs["qp"]
    assert not m["collided"]
    assert all(o["min_clearance"] > 0 for o in m["obstacles"])
    # q0 itself lies 4.9e-6 rad beyond joint 6's limit (-2.0944 < -120 deg); nothing more
    assert m["joint_limits"]["max_position_excess"] <= 5e-6
    assert m["joint_limits"]["max_velocity_ratio"] <= 1.0 + 1e-6


def test_default_qp_tracks_then_returns(runs):
    m = runs["qp"]
    assert m["activation"]["first_time"] > 0.5  # the test below is not vacuous
    assert m["tracking_error"]["max_before_activation"] < 1e-3
    assert m["tracking_error"]["final"] < 5e-3
    # obstacle 3 lies on the path: no collision-free run can track it closer than R_s
    assert m["tracking_error"]["max"] > 0.06


def test_panda_scene_with_ellipsoid_and_hyperquadric():
    """Any example-robot-data arm, non-spherical obstacles: the default QP stays clear."""
    sc = taskqp.load_scenario("panda_shelf")
    m = taskqp.simulate(sc, taskqp.load_stack("qp", sc)).metrics
    assert not m["collided"]
    assert all(o["min_clearance"] > 0 for o in m["obstacles"])
    assert m["joint_limits"]["max_position_excess"] == 0.0
    assert m["tracking_error"]["final"] < 5e-3


def test_default_qp_respects_its_acceleration_limit(runs):
    m = runs["qp"]
    assert m["infeasible_cycles"] == 0
    assert m["max_joint_acceleration"] <= 50.0 + 1e-6
