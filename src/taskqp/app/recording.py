"""Rerun recording of a run: 3D state and time series, logged in columns.

Entities (all under two roots, with a default blueprint stored in the file):

* ``world/obstacles`` (static ellipsoids), ``world/reference`` (static desired path),
  ``world/arm`` (link capsules), ``world/ee`` and ``world/ee_desired`` (points),
  ``world/visual/<mesh>`` (the URDF's visual meshes where it has them, e.g. the Panda's,
  moved with their joints; the capsules are then drawn as wireframes around them),
  ``world/ee_path`` (the actual path so far), ``world/repulsion`` (the repulsive adjustment as
  an arrow at the end effector), ``world/ee_frame`` (the end-effector frame's axes, x y z in
  red, green, blue), ``world/self_pairs`` (a segment between the closest points of every
  checked capsule pair of the robot within the stack's ``SelfCollision`` activation: orange,
  red where the pair is within 1 mm of its margin or closer);
* ``plots/tracking_error`` (|e|, e_x, e_y, e_z [m]), ``plots/pseudo_distance`` (minimum S per
  obstacle and the threshold), ``plots/joints`` (q [rad]), ``plots/repulsion`` ([m/s]),
  ``plots/cycle_time_us`` (whole cycle and the solve alone), ``plots/infeasible`` (1 on
  cycles where the solver failed), ``plots/guard`` (the output guard's correction [rad/s] on
  the cycles where it changed the command; 1000 where the command was not finite),
  ``plots/self_clearance`` (the least clearance between the robot's own checked capsule
  pairs [m], and the stack's self-collision margin), ``plots/qdot/command`` (the joint
  velocities commanded [rad/s]); for a physics plant (``--plant mujoco``) also
  ``plots/qdot/measured`` (the plant's joint velocities at the end of each cycle),
  ``plots/qdot_tracking`` (measured minus commanded, per joint [rad/s]) and
  ``plots/plant_distance`` (MuJoCo's least distance per obstacle over each cycle [m], NaN
  beyond its contact margin).

The 3D view opens on the whole scene: the camera looks at the centre of what the run covers
(the arm over the run, the obstacles, the reference) from a distance that frames it.

Everything is sent with ``send_columns`` in chunks, so logging costs a few microseconds per
cycle; the live viewer (``live=True``) receives the same chunks while the run goes on.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
import rerun as rr
import rerun.blueprint as rrb
from numpy.typing import NDArray

from ..geometry.capsule_pairs import evaluate as self_pair_distances

if TYPE_CHECKING:
    from ..robot import VisualMesh
    from .result import Result

ARM_EVERY = 10  # log the 3D arm every 10 cycles (100 Hz at dt = 1 ms)
PATH_EVERY = 100  # the end-effector path so far, every 100 cycles (its strip grows each time)
FORCE_VIS_SCALE = 0.1  # arrow length [m] per [m/s] of Delta x_adj
EE_AXIS = 0.08  # [m] the end-effector frame's axes
AXIS_COLORS = np.array([[230, 40, 40], [40, 200, 40], [40, 80, 230]], dtype=np.uint8)


def _quat_z_to(d: NDArray[np.float64]) -> NDArray[np.float64]:
    """Quaternions (xyzw) turning +z onto the unit vectors d (N, 3)."""
    z = np.array([0.0, 0.0, 1.0])
    c = np.cross(np.broadcast_to(z, d.shape), d)
    w = 1.0 + d[:, 2]
    q = np.column_stack([c, w])
    flip = w < 1e-9
    q[flip] = [1.0, 0.0, 0.0, 0.0]
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def framing(points: NDArray[np.float64]) -> rrb.EyeControls3D:
    """A camera on the points (N, 3) [m]: looking at the centre of their bounding box, from
    the front right and above (+x, -y, +z), far enough (1.6 times the box's diagonal, at
    least 1.2 m) for all of it to be in view."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lo + hi)
    reach = max(1.2, 1.6 * float(np.linalg.norm(hi - lo)))
    direction = np.array([1.0, -0.8, 0.6])
    position = centre + reach * direction / np.linalg.norm(direction)
    return rrb.EyeControls3D(position=position, look_target=centre, eye_up=(0.0, 0.0, 1.0))


def blueprint(eye: rrb.EyeControls3D | None = None, plant: bool = False) -> rrb.Blueprint:
    """The default layout: the 3D scene (seen from ``eye``, else the viewer's own choice)
    beside the time series (with the plant's tabs when ``plant``)."""
    plant_views = [
        rrb.TimeSeriesView(origin="/plots/qdot_tracking",
                           name="plant: measured - commanded q_dot [rad/s]"),
        rrb.TimeSeriesView(origin="/plots/plant_distance", name="MuJoCo's distance [m]"),
    ] if plant else []
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="/world", name="arm and obstacles", eye_controls=eye),
            rrb.Vertical(
                rrb.TimeSeriesView(origin="/plots/tracking_error", name="tracking error [m]"),
                rrb.TimeSeriesView(origin="/plots/pseudo_distance", name="min pseudo-distance S"),
                rrb.TimeSeriesView(origin="/plots/joints", name="joint angles [rad]"),
                rrb.Tabs(
                    rrb.TimeSeriesView(origin="/plots/force", name="repulsion [m/s]"),
                    rrb.TimeSeriesView(origin="/plots/cycle_time_us", name="cycle time [us]"),
                    rrb.TimeSeriesView(origin="/plots/infeasible", name="infeasible cycles"),
                    rrb.TimeSeriesView(origin="/plots/guard", name="guard corrections [rad/s]"),
                    rrb.TimeSeriesView(origin="/plots/self_clearance",
                                       name="self-collision clearance [m]"),
                    rrb.TimeSeriesView(origin="/plots/qdot", name="joint velocities [rad/s]"),
                    *plant_views,
                ),
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(state="collapsed"),
        collapse_panels=False,
    )


class Recorder:
    """Writes one run to ``path`` (and to a live viewer when ``live``), chunk by chunk.

    Use as ``simulate(..., on_chunk=rec.chunk)`` and call :meth:`close` at the end. The file and
    the live viewer are separate recording streams: a viewer that cannot be reached (no viewer
    binary, no display) costs a one-line warning and never the file.
    """

    def __init__(self, path: str | Path | None, scenario_name: str, stack_name: str,
                 live: bool = False) -> None:
        self.path = Path(path) if path is not None else None
        self._name = f"{scenario_name} / {stack_name}"
        self._live = live
        self._streams: list[rr.RecordingStream] = []
        self._live_stream: rr.RecordingStream | None = None
        self._started = False
        self._self: tuple[float, float] | None = None  # the stack's SelfCollision zone, margin
        self._visuals: list[VisualMesh] = []  # the robot's visual meshes (its URDF's)

    def _start(self, res: Result, stop: int) -> None:
        sc = res.scenario
        names = [o.name for o in sc.obstacles]
        self._self = _self_collision(res)
        self._visuals = sc.robot.visual_meshes()
        bp = blueprint(framing(_scene_points(res, stop)), plant=res.plant == "mujoco")
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            rec = rr.RecordingStream("taskqp")
            rr.set_sinks(rr.FileSink(str(self.path)), default_blueprint=bp, recording=rec)
            self._streams.append(rec)
        if self._live:
            rec = rr.RecordingStream("taskqp")
            try:
                rr.spawn(connect=False, recording=rec, executable_path=_viewer_path())
                rr.set_sinks(rr.GrpcSink(), default_blueprint=bp, recording=rec)
                self._streams.append(rec)
                self._live_stream = rec
            except Exception as exc:  # no viewer binary: keep the file, say so
                self._warn(exc)
        for rec in self._streams:
            rec.send_recording_name(self._name)
        self._send_static(sc, names)
        self._started = True

    @staticmethod
    def _warn(exc: BaseException) -> None:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else repr(exc)
        print(f"taskqp: warning: live viewer unavailable ({first}); the file is still written",
              file=sys.stderr)

    def _send_static(self, sc, names: list[str]) -> None:
        ts = np.linspace(0.0, sc.duration, 400)
        items: list[tuple[str, rr.AsComponents]] = []
        if sc.obstacles:
            items.append(("world/obstacles", rr.Ellipsoids3D(
                centers=[o.center for o in sc.obstacles],
                half_sizes=[o.semi_axes for o in sc.obstacles],
                quaternions=[_quat_from_matrix(o.rotation) for o in sc.obstacles],
                colors=[(230, 90, 60, 160)] * len(sc.obstacles),
                labels=names, fill_mode="solid")))
        items += [
            ("world/reference", rr.LineStrips3D([sc.reference.sample(ts)], radii=0.002,
                                                colors=[(40, 40, 40)])),
            ("plots/tracking_error", rr.SeriesLines(names=["|e|", "e_x", "e_y", "e_z"])),
            ("plots/pseudo_distance", rr.SeriesLines(names=[*names, "threshold"])),
            ("plots/joints", rr.SeriesLines(names=sc.robot.joint_names)),
            ("plots/repulsion", rr.SeriesLines(names=["x", "y", "z"])),
            ("plots/cycle_time_us", rr.SeriesLines(names=["cycle (frame + solve)", "solve"])),
            ("plots/infeasible", rr.SeriesPoints(names=["infeasible"])),
            ("plots/guard", rr.SeriesPoints(names=["guard correction"])),
            ("plots/self_clearance", rr.SeriesLines(names=["least clearance", "margin"])),
            ("plots/qdot/command", rr.SeriesLines(
                names=[f"{j} command" for j in sc.robot.joint_names])),
            ("plots/qdot/measured", rr.SeriesLines(
                names=[f"{j} measured" for j in sc.robot.joint_names])),
            ("plots/qdot_tracking", rr.SeriesLines(names=sc.robot.joint_names)),
            ("plots/plant_distance", rr.SeriesLines(names=names)),
        ]
        visuals = self._visuals
        for m in visuals:  # the URDF's visual meshes, in their joints' frames
            items.append((f"world/visual/{m.name}", rr.Mesh3D(
                vertex_positions=m.vertices, triangle_indices=m.triangles,
                vertex_normals=_vertex_normals(m.vertices, m.triangles),
                albedo_factor=np.round(255 * np.clip(m.color, 0, 1)).astype(np.uint8))))
        if visuals:  # the controller's capsules around them, as wireframes
            items.append(("world/arm", rr.Capsules3D.from_fields(
                fill_mode="MajorWireframe", colors=[(60, 120, 220, 255)])))
        for rec in self._streams:
            for entity, archetype in items:
                rec.log(entity, archetype, static=True)

    def _send(self, entity: str, indexes: list, columns) -> None:
        for rec in list(self._streams):
            try:
                rr.send_columns(entity, indexes=indexes, columns=columns, recording=rec)
            except Exception as exc:
                if rec is not self._live_stream:
                    raise
                self._warn(exc)
                self._streams.remove(rec)
                self._live_stream = None

    def _send_plant(self, res: Result, k: NDArray[np.int64]) -> None:
        """A physics plant's columns for cycles k: the velocity measured at the end of each
        cycle (sample k + 1) against the command held during it, and MuJoCo's distances."""
        k1 = k + 1
        idx = [rr.TimeColumn("step", sequence=k1), rr.TimeColumn("sim_time", duration=res.t[k1])]
        self._send("plots/qdot/measured", indexes=idx,
                   columns=rr.Scalars.columns(scalars=res.qdot_measured[k1]))
        self._send("plots/qdot_tracking", indexes=idx, columns=rr.Scalars.columns(
            scalars=res.qdot_measured[k1] - res.qdot[k]))
        if res.plant_distance.size:
            d = res.plant_distance[k]
            self._send("plots/plant_distance", indexes=[
                rr.TimeColumn("step", sequence=k), rr.TimeColumn("sim_time", duration=res.t[k])],
                columns=rr.Scalars.columns(scalars=np.where(np.isfinite(d), d, np.nan)))

    def chunk(self, res: Result, start: int, stop: int) -> None:
        """Send cycles [start, stop) of ``res``."""
        if not self._started:
            self._start(res, stop)
        sc = res.scenario
        k = np.arange(start, stop)
        t = res.t[k]
        idx = [rr.TimeColumn("step", sequence=k), rr.TimeColumn("sim_time", duration=t)]
        send = self._send
        e = res.x_d[k] - res.x_ee[k]
        send("plots/tracking_error", indexes=idx, columns=rr.Scalars.columns(
            scalars=np.column_stack([np.linalg.norm(e, axis=1), e])))
        if sc.obstacles:
            zone = res.stack.activation_zone()
            S = np.column_stack([res.S_min[k], np.full(len(k), np.nan if zone is None else zone)])
            send("plots/pseudo_distance", indexes=idx, columns=rr.Scalars.columns(scalars=S))
        send("plots/joints", indexes=idx, columns=rr.Scalars.columns(scalars=res.q[k]))
        send("plots/repulsion", indexes=idx, columns=rr.Scalars.columns(scalars=res.repulsion[k]))
        send("plots/cycle_time_us", indexes=idx, columns=rr.Scalars.columns(
            scalars=np.column_stack([res.cycle_time[k], res.solve_time[k]]) * 1e6))
        bad = k[~res.ok[k]]
        if len(bad):
            send("plots/infeasible", indexes=[rr.TimeColumn("step", sequence=bad),
                                              rr.TimeColumn("sim_time", duration=res.t[bad])],
                 columns=rr.Scalars.columns(scalars=np.ones(len(bad))))
        if res.stack.guard is not None and len(res.guard_correction):
            corr = res.guard_correction[k]
            hit = corr > res.stack.guard.tolerance
            if np.any(hit):
                kg = k[hit]
                send("plots/guard", indexes=[rr.TimeColumn("step", sequence=kg),
                                             rr.TimeColumn("sim_time", duration=res.t[kg])],
                     columns=rr.Scalars.columns(scalars=np.minimum(corr[hit], 1e3)))
        send("plots/qdot/command", indexes=idx, columns=rr.Scalars.columns(scalars=res.qdot[k]))
        if res.plant == "mujoco":
            self._send_plant(res, k)
        send("world/ee", indexes=idx, columns=rr.Points3D.columns(positions=res.x_ee[k]))
        send("world/ee_desired", indexes=idx,
             columns=rr.Points3D.columns(positions=res.x_d[k]))
        send("world/repulsion", indexes=idx, columns=rr.Arrows3D.columns(
            origins=res.x_ee[k], vectors=res.repulsion[k] * FORCE_VIS_SCALE))
        # the 3D arm, every ARM_EVERY cycles
        ka = k[k % ARM_EVERY == 0]
        if len(ka):
            a, b, _ = sc.robot.segments_batch(res.q[ka])
            L = a.shape[1]
            d = (b - a).reshape(-1, 3)
            ln = np.linalg.norm(d, axis=1)
            quat = _quat_z_to(d / np.maximum(ln, 1e-12)[:, None])
            radii = np.tile(sc.robot.radii, len(ka))
            send("world/arm", indexes=[rr.TimeColumn("step", sequence=ka),
                                       rr.TimeColumn("sim_time", duration=res.t[ka])],
                 columns=rr.Capsules3D.columns(lengths=ln, radii=radii,
                                               translations=a.reshape(-1, 3),
                                               quaternions=quat).partition([L] * len(ka)))
            self._send_frames_and_pairs(res, ka, a, b, [
                rr.TimeColumn("step", sequence=ka), rr.TimeColumn("sim_time", duration=res.t[ka])])
            if sc.motions:  # moving obstacles: their poses at the same instants
                n_obs = len(sc.obstacles)
                cen = res.obstacle_center[ka].reshape(-1, 3)
                q_o = [_quat_from_matrix(R) for R in res.obstacle_rotation[ka].reshape(-1, 3, 3)]
                send("world/obstacles", indexes=[rr.TimeColumn("step", sequence=ka),
                                                 rr.TimeColumn("sim_time", duration=res.t[ka])],
                     columns=rr.Ellipsoids3D.columns(centers=cen, quaternions=q_o)
                     .partition([n_obs] * len(ka)))
        # path so far, as a growing strip
        kp = k[k % PATH_EVERY == 0]
        if len(kp):
            strips = [res.x_ee[: i + 1 : ARM_EVERY] for i in kp]
            send("world/ee_path", indexes=[rr.TimeColumn("step", sequence=kp),
                                           rr.TimeColumn("sim_time", duration=res.t[kp])],
                 columns=rr.LineStrips3D.columns(strips=strips))

    def _send_frames_and_pairs(self, res: Result, ka: NDArray[np.int64],
                               a: NDArray[np.float64], b: NDArray[np.float64],
                               idx: list) -> None:
        """The end-effector frame's axes and the close self-collision pairs at the samples
        ka, whose capsule endpoints are a, b (K, L, 3)."""
        robot = res.scenario.robot
        model, data = robot.model, robot.data
        fid = robot.frame_id(robot.ee_frame)
        origins, vectors = [], []
        moving = [m for m in self._visuals if m.joint > 0]  # (those on the base stay put)
        joints = sorted({m.joint for m in moving})
        place = {j: (np.empty((len(ka), 3)), np.empty((len(ka), 3, 3))) for j in joints}
        for n, q in enumerate(res.q[ka]):
            pin.framesForwardKinematics(model, data, q)
            M = data.oMf[fid]
            origins.append(np.repeat(M.translation[None], 3, axis=0))
            vectors.append(EE_AXIS * np.asarray(M.rotation).T)  # rows: the x, y, z axes
            for j in joints:
                place[j][0][n] = data.oMi[j].translation
                place[j][1][n] = data.oMi[j].rotation
        for m in moving:
            self._send(f"world/visual/{m.name}", indexes=idx, columns=rr.Transform3D.columns(
                translation=place[m.joint][0], mat3x3=place[m.joint][1]))
        self._send("world/ee_frame", indexes=idx, columns=rr.Arrows3D.columns(
            origins=np.concatenate(origins), vectors=np.concatenate(vectors),
            colors=np.tile(AXIS_COLORS, (len(ka), 1))).partition([3] * len(ka)))
        pairs = robot.self_pairs
        if self._self is None or not len(pairs):
            return
        activation, margin = self._self
        least = np.empty(len(ka))
        strips, colors, counts = [], [], []
        # C-ordered, as the cycle's: a strided view would be a second compile of the kernel
        a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
        for n in range(len(ka)):
            st = self_pair_distances(a[n], b[n], pairs.first, pairs.second, robot.radii)
            least[n] = st.clearance.min()
            near = np.flatnonzero(st.clearance < activation)
            counts.append(len(near))
            for p in near:
                strips.append(np.array([st.p[p], st.q[p]]))
                colors.append((220, 30, 30) if st.clearance[p] <= margin + 1e-3
                              else (240, 150, 30))
        self._send("plots/self_clearance", indexes=idx, columns=rr.Scalars.columns(
            scalars=np.column_stack([least, np.full(len(ka), margin)])))
        if strips:
            self._send("world/self_pairs", indexes=idx, columns=rr.LineStrips3D.columns(
                strips=strips, colors=colors, radii=[0.003] * len(strips)).partition(counts))
        else:
            self._send("world/self_pairs", indexes=idx, columns=rr.LineStrips3D.columns(
                strips=[]).partition([0] * len(ka)))

    def close(self) -> None:
        """Flush and write the file's footer (a live viewer that stopped answering is dropped)."""
        for rec in self._streams:
            try:
                rec.flush()
                rec.disconnect()
            except Exception as exc:
                if rec is not self._live_stream:
                    raise
                self._warn(exc)
        self._streams = []


def _vertex_normals(v: NDArray[np.float64], tris: NDArray[np.int64]) -> NDArray[np.float32]:
    """(N, 3) unit normals of a triangle mesh's vertices (its faces' normals, area-weighted,
    summed at each vertex), for the viewer's shading."""
    face = np.cross(v[tris[:, 1]] - v[tris[:, 0]], v[tris[:, 2]] - v[tris[:, 0]])
    out = np.zeros_like(v)
    for k in range(3):
        np.add.at(out, tris[:, k], face)
    norm = np.linalg.norm(out, axis=1, keepdims=True)
    return (out / np.where(norm > 0, norm, 1.0)).astype(np.float32)


def _self_collision(res: Result) -> tuple[float, float] | None:
    """(activation, margin) [m] of the stack's SelfCollision constraint, or None."""
    from ..constraints import SelfCollision

    cons = [c for c in res.stack.constraints if isinstance(c, SelfCollision)]
    if not cons:
        return None
    return max(float(c.activation) for c in cons), max(float(c.margin) for c in cons)


def _scene_points(res: Result, stop: int) -> NDArray[np.float64]:
    """Points the 3D view should show: the capsule ends at the start and over the samples
    recorded so far (every 50th, up to ``stop``), the obstacles' boxes, the whole reference
    and the robot's base."""
    sc = res.scenario
    a, b, _ = sc.robot.segments_batch(np.vstack([sc.q0[None], res.q[:stop:50]]))
    pts = [a.reshape(-1, 3), b.reshape(-1, 3), np.zeros((1, 3)),
           sc.reference.sample(np.linspace(0.0, sc.duration, 50))]
    for o in sc.obstacles:
        pts.append(o.center + np.array([[-1.0], [1.0]]) * o.semi_axes)
    return np.concatenate(pts)


def _viewer_path() -> str | None:
    """The ``rerun`` viewer next to this interpreter (a venv's bin/), else the one on PATH."""
    here = Path(sys.executable).with_name("rerun")
    if here.exists():
        return str(here)
    return shutil.which("rerun")


def _quat_from_matrix(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """Quaternion (xyzw) of a rotation matrix (3, 3)."""
    q = pin.Quaternion(np.asarray(R, dtype=float))
    return np.array([q.x, q.y, q.z, q.w])


def record(res: Result, path: str | Path, live: bool = False) -> Path:
    """Write a finished run to ``path`` (.rrd)."""
    rec = Recorder(path, res.scenario.name, res.stack.name, live=live)
    T = len(res.qdot)
    step = 1000
    for s in range(0, T, step):
        rec.chunk(res, s, min(s + step, T))
    rec.close()
    return Path(path)
