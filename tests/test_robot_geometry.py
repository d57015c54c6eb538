"""Link capsules that cover the real links: every mesh vertex of every example-robot-data arm
inside its link's capsules; primitives kept; a guess said to be one."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from taskqp.robot import (
    DEFAULT_LOCKED,
    GeometryWarning,
    erd_arms,
    erd_robots_dir,
    load_robot,
)

ARMS = erd_arms()


def _mesh_vertices(robot):
    """{joint: (N, 3) vertices in the joint's frame} of every mesh or box (the base's too),
    read from the URDF's geometry (collision, else visual) independently of robot.py."""
    model = pin.buildModelFromUrdf(str(robot.urdf_path))
    lock = DEFAULT_LOCKED.get(robot.name, ())
    kind = pin.GeometryType.VISUAL if robot.geometry.startswith("visual") else \
        pin.GeometryType.COLLISION
    geom = pin.buildGeomFromUrdf(model, str(robot.urdf_path), kind, None,
                                 [str(erd_robots_dir().parent.parent)])
    if lock:
        _, geom = pin.buildReducedModel(model, geom, [model.getJointId(j) for j in lock],
                                        pin.neutral(model))
    out: dict[int, list[np.ndarray]] = {}
    for go in geom.geometryObjects:
        g = go.geometry
        if hasattr(g, "vertices"):
            v = np.asarray(g.vertices())
        elif hasattr(g, "halfSide"):
            h = np.asarray(g.halfSide)
            v = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
        else:
            continue
        out.setdefault(int(go.parentJoint), []).append(
            v @ np.asarray(go.placement.rotation).T + np.asarray(go.placement.translation))
    return {j: np.vstack(v) for j, v in out.items()}


def _outside(points, caps):
    """How far (N,) each point lies outside the union of capsules (<= 0: inside)."""
    best = np.full(len(points), np.inf)
    for c in caps:
        u = c.b - c.a
        uu = float(u @ u)
        lam = np.clip((points - c.a) @ u / uu, 0, 1) if uu > 0 else np.zeros(len(points))
        d = np.linalg.norm(c.a + lam[:, None] * u - points, axis=1) - c.radius
        best = np.minimum(best, d)
    return best


def test_the_arms_are_the_ones_users_bring():
    assert {"panda", "ur5_robot", "ur3_robot", "ur10_robot", "xarm7", "z1", "so101"} <= set(ARMS)


@pytest.mark.parametrize("name", ARMS)
def test_every_mesh_vertex_is_inside_its_links_capsules(name):
    robot = load_robot(name)
    assert not robot.geometry.startswith("joint origins"), robot.geometry
    if "meshes" not in robot.geometry:
        pytest.skip(f"{name}: {robot.geometry} only (kept as they are)")
    verts = _mesh_vertices(robot)
    assert verts
    for j, pts in verts.items():
        caps = [c for c in robot.capsules if c.joint == j]
        assert caps, f"{name}: joint {j} has mesh vertices but no capsule"
        worst = float(_outside(pts, caps).max())
        assert worst <= 0.0, f"{name}: a vertex of joint {j} lies {worst * 1e3:.3f} mm outside"


def test_fitted_capsules_are_tight_for_a_cylinder_mesh():
    """A densely sampled cylinder's surface (radius 4 cm, 30 cm long): the fit is that
    cylinder's axis and radius, within 0.1 mm (the capsule adds its two half-balls)."""
    from taskqp.geometry.fit import fit_capsules

    th, z = np.meshgrid(np.linspace(0, 2 * np.pi, 90, endpoint=False), np.linspace(0, 0.3, 31))
    pts = np.column_stack([0.04 * np.cos(th).ravel(), 0.04 * np.sin(th).ravel(), z.ravel()])
    (cap,) = fit_capsules(pts + [0.1, -0.2, 0.05])
    assert abs(cap.radius - 0.04) < 1e-4
    assert abs(np.linalg.norm(cap.b - cap.a) - 0.3) < 1e-4  # the rims fix the segment's ends
    assert np.all(_outside(pts + [0.1, -0.2, 0.05], [cap]) <= 0)


def test_an_l_shaped_link_gets_two_capsules():
    from taskqp.geometry.fit import fit_capsules

    rng = np.random.default_rng(0)
    arm1 = np.column_stack([rng.uniform(0, 0.4, 400), rng.normal(0, 0.01, 400),
                            rng.normal(0, 0.01, 400)])
    arm2 = np.column_stack([rng.normal(0.4, 0.01, 400), rng.uniform(0, 0.4, 400),
                            rng.normal(0, 0.01, 400)])
    pts = np.vstack([arm1, arm2])
    caps = fit_capsules(pts)
    assert len(caps) >= 2
    assert np.all(_outside(pts, caps) <= 0)
    one = fit_capsules(pts, max_capsules=1)[0]
    assert sum(c.volume for c in caps) < 0.5 * one.volume


def test_primitives_are_kept():
    iiwa = load_robot("iiwa14")
    assert iiwa.geometry == "collision primitives" and len(iiwa.capsules) == 4
    panda = load_robot("panda")
    assert panda.geometry == "collision primitives"
    assert all(c.radius > 0 for c in panda.capsules)


def test_a_robot_without_geometry_is_a_guess_said_so(tmp_path):
    urdf = tmp_path / "bare.urdf"
    links = "".join(f'<link name="l{i}"/>' for i in range(4))
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>'
        f'<limit lower="-2" upper="2" effort="1" velocity="1"/></joint>' for i in range(3))
    urdf.write_text(f'<robot name="bare">{links}{joints}</robot>')
    with pytest.warns(GeometryWarning, match="a guess"):
        robot = load_robot(str(urdf))
    assert robot.geometry == "joint origins (a guess)"
