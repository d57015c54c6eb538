"""The MuJoCo plant: its model against Pinocchio's, its collision judge against exact
distances, and plant runs judged by both taskqp and MuJoCo (a disagreement fails)."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

import taskqp
from taskqp import Hyperquadric
from taskqp.app import cli
from taskqp.app.faults import Faults
from taskqp.app.plant import PLANTS, MujocoOptions, MujocoPlant, make_plant
from taskqp.errors import ConfigError
from taskqp.geometry import capsule_clearance


def _scene(robot, obstacles=(), q0=None):
    q0 = 0.5 * (robot.q_lower + robot.q_upper) if q0 is None else np.asarray(q0, float)
    return taskqp.Scenario(name="t", robot=robot, q0=q0, obstacles=list(obstacles),
                           reference=taskqp.Line(robot.ee_position(q0), robot.ee_position(q0),
                                                 1.0), dt=0.001, duration=0.01)


@pytest.mark.parametrize("name", ["iiwa14", "panda"])
def test_the_mujoco_model_is_pinocchios(name):
    """Every body where Pinocchio puts its joint, and the same gravity torques and mass matrix
    (less the rotor inertia the plant adds), at random configurations."""
    robot = taskqp.load_robot(name)
    plant = MujocoPlant(_scene(robot))
    m, d = plant._b.model, plant._b.data
    data = robot.model.createData()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(robot.q_lower, robot.q_upper)
        v = rng.normal(0, 0.5, robot.nv)
        d.qpos[:], d.qvel[:] = q, v
        mujoco.mj_forward(m, d)
        pin.forwardKinematics(robot.model, data, q)
        for i in range(1, robot.model.njoints):
            assert np.allclose(d.xpos[i], data.oMi[i].translation, atol=1e-12)
            assert np.allclose(d.xmat[i].reshape(3, 3), data.oMi[i].rotation, atol=1e-12)
        bias = pin.rnea(robot.model, data, q, v, np.zeros(robot.nv))  # gravity + Coriolis
        assert np.allclose(d.qfrc_bias, bias, atol=1e-9)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        assert np.allclose(M - plant.options.armature * np.eye(m.nv),
                           pin.crba(robot.model, data, q), atol=1e-9)


def test_the_iiwa14_has_published_inertias():
    """Not the placeholder 1 kg a link it had: 26.3 kg over links 1-7 (docs/reliability.md)."""
    model = taskqp.load_robot("iiwa14").model
    masses = [model.inertias[i].mass for i in range(1, model.njoints)]
    assert masses == pytest.approx([6.404, 7.89, 2.54, 4.82, 1.76, 2.5, 0.42])


def _judge_distances(plant, q):
    plant._b.data.qpos[:] = q
    return plant.judge(0.0)


@pytest.mark.parametrize("kind", ["sphere", "ellipsoid", "hyperquadric", "box"])
def test_mujocos_judge_measures_the_true_clearance(kind):
    """MuJoCo's distance from each obstacle to the arm's capsules equals the exact clearance
    (closed form for the sphere, certified for the rest) within the mesh error the plant
    states for the shapes it meshes: at random configurations near the obstacle."""
    rng = np.random.default_rng(7)
    robot = taskqp.load_robot("iiwa14", link_radius=0.04)
    R = Rotation.random(random_state=5).as_matrix()
    center = (0.35, 0.1, 0.55)
    o = {"sphere": Hyperquadric.sphere("o", center, 0.08),
         "ellipsoid": Hyperquadric.ellipsoid("o", center, (0.12, 0.05, 0.08), R),
         "hyperquadric": Hyperquadric("o", np.array(center), np.array([0.1, 0.06, 0.09]),
                                      np.array([2.0, 3.0, 1.5]), R),
         "box": Hyperquadric("o", np.array(center), np.array([0.1, 0.06, 0.09]),
                             np.full(3, 1e4), R)}[kind]
    plant = MujocoPlant(_scene(robot, [o]), MujocoOptions(contact_margin=0.3))
    if kind in ("sphere", "ellipsoid"):
        assert plant.mesh_error == 0.0
    else:
        assert 0.0 < plant.mesh_error < 2e-4
    checked = 0
    for _ in range(60):
        q = rng.uniform(robot.q_lower, robot.q_upper) * 0.6
        a, b = robot.segments(q)
        exact, _ = capsule_clearance(a, b, robot.radii, o)
        truth = float(exact.min())
        if truth > 0.25:
            continue
        got = float(_judge_distances(plant, q)[0])
        if truth >= 0:  # the mesh lies inside the surface: MuJoCo may see up to mesh_error more
            assert truth - 1e-6 <= got <= truth + plant.mesh_error + 1e-6, (truth, got)
        else:
            assert got < 0, (truth, got)
        checked += 1
    assert checked >= 10


def test_the_judges_broad_phase_skips_no_pair_within_its_margin():
    """The plant's judge calls MuJoCo's narrow phase only on pairs whose bounding spheres come
    within the margin: at random configurations near four obstacles its distances equal those
    of mj_geomDistance on every (obstacle, capsule) pair (brute force)."""
    import mujoco

    rng = np.random.default_rng(11)
    robot = taskqp.load_robot("iiwa14")
    obstacles = [Hyperquadric.sphere("s", (0.4, 0.0, 0.6), 0.07),
                 Hyperquadric.ellipsoid("e", (0.0, 0.45, 0.7), (0.1, 0.05, 0.08)),
                 Hyperquadric("h", np.array([0.3, -0.3, 0.4]), np.array([0.08, 0.06, 0.1]),
                              np.array([2.0, 3.0, 1.5]), np.eye(3)),
                 Hyperquadric("b", np.array([-0.3, -0.2, 0.9]), np.array([0.1, 0.05, 0.05]),
                              np.full(3, 1e4), np.eye(3))]
    plant = MujocoPlant(_scene(robot, obstacles))
    m, d, margin = plant._b.model, plant._b.data, plant.options.contact_margin
    near = 0
    for _ in range(200):
        q = rng.uniform(robot.q_lower, robot.q_upper)
        got = _judge_distances(plant, q)
        brute = np.full(len(obstacles), np.inf)
        for j, g in enumerate(plant._b.obstacle_geoms):
            for c in plant._b.robot_geoms:
                r = mujoco.mj_geomDistance(m, d, int(c), int(g), margin, None)
                if r < margin:
                    brute[j] = min(brute[j], r)
        np.testing.assert_array_equal(got, brute)
        near += int(np.isfinite(brute).sum())
    assert near >= 30  # the obstacles came within the margin often (43 with this seed)


def test_a_plant_run_is_judged_by_both_and_they_agree():
    """The default stack on the paper scene, driving MuJoCo: the arm follows the commands
    through its joint loops, and taskqp's clearance and MuJoCo's agree on every obstacle."""
    sc = taskqp.load_scenario("paper_iiwa14", duration=2.0)
    res = taskqp.simulate(sc, taskqp.load_stack("qp", sc), plant="mujoco")
    p = res.metrics["plant"]
    assert p["name"] == "mujoco" and p["substeps"] == 2
    assert p["judge"]["agrees"], p["judge"]
    assert not p["judge"]["collided"] and not res.metrics["collided"]
    near = [o for o in p["judge"]["obstacles"] if o["min_distance"] is not None]
    assert near and all(o["gap_to_taskqp"] < 1e-5 for o in near)  # spheres: no mesh error
    # the plant is not the integrator: its joints lag the commands, a little
    assert 1e-3 < p["velocity_tracking"]["max"] < 0.5
    assert not np.allclose(res.qdot_measured[1:], res.qdot)


def test_both_judges_see_a_collision():
    """A stack that goes through an obstacle (eq. 14 on the paper scene): both judges call
    it a collision, at the same depth (the judges can fail, and agree when they do)."""
    sc = taskqp.load_scenario("paper_iiwa14")
    res = taskqp.simulate(sc, taskqp.load_stack("traditional_eq14", sc), plant="mujoco")
    m = res.metrics
    assert m["collided"] and m["plant"]["judge"]["collided"]
    assert m["plant"]["judge"]["agrees"], m["plant"]["judge"]


def test_plant_options_are_checked():
    sc = taskqp.load_scenario("paper_iiwa14")
    with pytest.raises(ConfigError, match="plant.timestep"):
        MujocoPlant(sc, MujocoOptions(timestep=3e-4))
    with pytest.raises(ConfigError, match="plant.bandwidth"):
        MujocoOptions(bandwidth=-1.0)
    with pytest.raises(ConfigError, match="plant"):
        make_plant("gazebo", sc)
    assert cli.PLANTS == PLANTS


def test_two_deep_verdicts_agree_whatever_their_depths():
    """Scene 18 of the realistic-cell sweep (docs/reliability.md): a ball the arm cannot
    escape goes 72 mm into a link by taskqp's signed clearance and 58 mm by MuJoCo's
    penetration depth. Both see the collision; the depths differ by definition, not because
    a judge is wrong, and the row says the judges agree."""
    from taskqp.app.sweep import run_scene
    from taskqp.app.sweep.scenes import SceneSpec

    cell = Faults(latency=2, joint_noise=1e-3, obstacle_rate=30.0, obstacle_delay=0.03)
    row = run_scene(SceneSpec(0, 18, "iiwa14", "qp", 0.001, 1.0, None, 0.3, 0.3, 0.3,
                              "mujoco", cell))
    assert row["status"] == "ok" and row["collided"] and row["collided_plant"]
    assert not row["collided_avoidable"]  # after unavoidable cycles
    assert row["judge_gap"] > 5e-3 and row["judges_agree"]


def _at_50_and_its_own(index, robot, **spec):
    """Sweep scene ``index`` of seed 0 run with 50 rad/s^2 on every joint (tasks/qp_a50.py)
    and with the default stack's a_max="robot"; asserts what both plant tests show: at 50 the
    joint loops saturate, the arm lags its commands and collides in an avoidable cycle by
    both judges; with its own limits no loop saturates and the arm keeps clear, within every
    limit. Returns the two rows."""
    from taskqp.app.sweep import run_scene
    from taskqp.app.sweep.scenes import SceneSpec

    a50, own = (run_scene(SceneSpec(0, index, robot, tasks, dt=0.001, duration=1.0, moving=0.3,
                                    fold=0.3, pose=0.3, plant="mujoco", **spec))
                for tasks in ("qp_a50", "qp"))
    assert a50["status"] == own["status"] == "ok"
    assert a50["collided_avoidable"] and a50["collided_plant"]
    assert a50["torque_saturated_cycles"] > 100 and a50["velocity_tracking_max"] > 1.0
    assert not own["collided"] and not own["collided_plant"]
    assert own["torque_saturated_cycles"] == 0 and own["velocity_tracking_max"] < 0.5
    assert not own["limit_excess"] and own["acceleration_ratio"] <= 1 + 1e-6
    return a50, own


def test_the_pandas_published_acceleration_limits_keep_it_clear_on_the_plant():
    """Sweep scene 91 (seed 0) on MuJoCo without faults: 50 rad/s^2 on every joint
    (tasks/qp_a50.py, the default before it took the maker's limits) is more than the Panda's
    joints give within their torques (their loops saturate, the arm lags its commands by
    rad/s) and it collides in an avoidable cycle, by both judges; the default stack, with
    libfranka's limits, keeps every joint loop within its torques and the arm clear, within
    every limit per joint."""
    robot = taskqp.load_robot("panda")
    np.testing.assert_array_equal(robot.a_max, [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])
    assert taskqp.load_robot("iiwa14").a_max is None
    _, published = _at_50_and_its_own(91, "panda")
    assert published["acceleration_limit"] == 7.5  # the tightest joint's; each has its own


def test_the_torque_bound_keeps_the_xarm7_clear_in_the_realistic_cell():
    """Scene 325 of the UR5/xArm7 campaign (docs/reliability.md): with 50 rad/s^2 on every
    joint (tasks/qp_a50.py) the xArm7's joint loops sit at a torque limit for hundreds of
    cycles, the arm lags its commands by rad/s and collides in an avoidable cycle, by both
    judges; with the default's a_max="robot" (taskqp knows no maker's limits for it: what
    each joint's torque gives against gravity, at most 50) no loop reaches a torque limit
    and the arm keeps clear, within every limit."""
    cell = Faults(latency=2, joint_noise=1e-3, obstacle_rate=30.0, obstacle_delay=0.03)
    _, own = _at_50_and_its_own(325, "xarm7", faults=cell)
    assert own["acceleration_limit"] < 10.0  # its second joint's, from its torque
