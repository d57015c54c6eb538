"""The built-in iiwa14 model against an independent DH product; other robots by name."""

from __future__ import annotations

import numpy as np
import pytest

from taskqp import load_robot
from taskqp.errors import ConfigError, FrameNotFound, RobotNotFound

from .conftest import Q0, random_q

D = [0.36, 0.0, 0.42, 0.0, 0.40, 0.0, 0.126]
ALPHA = [-np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, 0.0]


def dh_flange(q):
    """Standard DH product, a_i = 0, written from the table in NOTES.md."""
    T = np.eye(4)
    for th, d, al in zip(q, D, ALPHA, strict=False):
        c, s, ca, sa = np.cos(th), np.sin(th), np.cos(al), np.sin(al)
        T = T @ np.array([[c, -s * ca, s * sa, 0], [s, c * ca, -c * sa, 0], [0, sa, ca, d],
                          [0, 0, 0, 1]])
    return T[:3, 3]


def test_iiwa14_flange_matches_dh_product():
    robot = load_robot("iiwa14")
    rng = np.random.default_rng(0)
    for q in random_q(robot, rng, 200):
        assert np.linalg.norm(robot.ee_position(q) - dh_flange(q)) < 1e-9


def test_iiwa14_paper_start_is_circle_start():
    robot = load_robot("iiwa14")
    assert np.allclose(robot.ee_position(Q0), [0.3, 0.3, 0.6], atol=2e-4)
    assert np.linalg.norm(robot.ee_position(Q0) - dh_flange(Q0)) < 1e-12


def test_iiwa14_limits_and_capsules():
    robot = load_robot("iiwa14", link_radius=0.03)
    deg = np.degrees
    assert np.allclose(deg(robot.q_upper), [170, 120, 170, 120, 170, 120, 175])
    assert np.allclose(deg(robot.q_lower), [-170, -120, -170, -120, -170, -120, -175])
    assert np.allclose(deg(robot.v_max), [85, 85, 100, 75, 130, 135, 135])
    assert [round(c.length, 9) for c in robot.capsules] == [0.36, 0.42, 0.40, 0.126]
    assert np.allclose(robot.radii, 0.03)
    # the capsules chain base - shoulder - elbow - wrist - flange, whatever q
    q = random_q(robot, np.random.default_rng(1), 1)[0]
    a, b = robot.segments(q)
    assert np.allclose(a[0], 0.0)
    assert np.allclose(b[:-1], a[1:], atol=1e-12)
    assert np.allclose(b[-1], robot.ee_position(q))


def test_panda_by_name_has_arm_dofs_and_collision_capsules():
    robot = load_robot("panda")
    assert robot.nq == 7  # fingers locked
    assert len(robot.capsules) >= 7
    assert all(c.radius > 0 for c in robot.capsules)


def test_urdf_without_collisions_gets_joint_origin_segments(tmp_path):
    src = load_robot("iiwa14").urdf_path.read_text()
    import re

    stripped = re.sub(r"<collision>.*?</collision>", "", src, flags=re.S)
    p = tmp_path / "bare.urdf"
    p.write_text(stripped)
    import pytest

    from taskqp.robot import GeometryWarning

    with pytest.warns(GeometryWarning, match="a guess"):
        robot = load_robot(p, ee_frame="iiwa_flange", link_radius=0.04)
    assert [round(c.length, 9) for c in robot.capsules] == [0.36, 0.42, 0.40, 0.126]
    assert np.allclose(robot.radii, 0.04)


def test_unknown_robot_and_frame_have_named_errors():
    with pytest.raises(RobotNotFound, match="iiwa14"):
        load_robot("no_such_robot")
    with pytest.raises(FrameNotFound, match="iiwa_flange"):
        load_robot("iiwa14", ee_frame="tool0")
    with pytest.raises(ConfigError, match="link_radius"):
        load_robot("iiwa14", link_radius=-1.0)
