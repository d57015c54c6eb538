"""Rerun recording of a run: 3D state and time series, logged in columns.

Entities (all under two roots, with a default blueprint stored in the file):

* ``world/obstacles`` (static ellipsoids), ``world/reference`` (static desired path),
  ``world/arm`` (link capsules), ``world/ee`` and ``world/ee_desired`` (points),
  ``world/ee_path`` (the actual path so far), ``world/force`` (the repulsive adjustment as
  an arrow at the end effector);
* ``plots/tracking_error`` (|e|, e_x, e_y, e_z [m]), ``plots/pseudo_distance`` (minimum S per
  obstacle and the threshold), ``plots/joints`` (q [rad]), ``plots/force`` ([m/s]),
  ``plots/cycle_time_us``, ``plots/infeasible`` (1 on cycles where the solver failed).

Everything is sent with ``send_columns`` in chunks, so logging costs a few microseconds per
cycle; the live viewer (``live=True``) receives the same chunks while the run goes on.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from numpy.typing import NDArray

if TYPE_CHECKING:
    from .simulate import Result

ARM_EVERY = 10  # log the 3D arm every 10 cycles (100 Hz at dt = 1 ms)
FORCE_VIS_SCALE = 0.1  # arrow length [m] per [m/s] of Delta x_adj


def _quat_z_to(d: NDArray[np.float64]) -> NDArray[np.float64]:
    """Quaternions (xyzw) turning +z onto the unit vectors d (N, 3)."""
    z = np.array([0.0, 0.0, 1.0])
    c = np.cross(np.broadcast_to(z, d.shape), d)
    w = 1.0 + d[:, 2]
    q = np.column_stack([c, w])
    flip = w < 1e-9
    q[flip] = [1.0, 0.0, 0.0, 0.0]
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def blueprint(obstacle_names: list[str]) -> rrb.Blueprint:
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="/world", name="arm and obstacles"),
            rrb.Vertical(
                rrb.TimeSeriesView(origin="/plots/tracking_error", name="tracking error [m]"),
                rrb.TimeSeriesView(origin="/plots/pseudo_distance", name="min pseudo-distance S"),
                rrb.TimeSeriesView(origin="/plots/joints", name="joint angles [rad]"),
                rrb.Tabs(
                    rrb.TimeSeriesView(origin="/plots/force", name="repulsion [m/s]"),
                    rrb.TimeSeriesView(origin="/plots/cycle_time_us", name="cycle time [us]"),
                    rrb.TimeSeriesView(origin="/plots/infeasible", name="infeasible cycles"),
                ),
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(state="collapsed"),
        collapse_panels=False,
    )


class Recorder:
    """Writes one run to ``path`` (and to a live viewer when ``live``), chunk by chunk.

    Use as ``simulate(..., on_chunk=rec.chunk)`` and call :meth:`close` at the end.
    """

    def __init__(self, path: str | Path | None, scenario_name: str, stack_name: str,
                 live: bool = False) -> None:
        self.path = Path(path) if path is not None else None
        self.rec = rr.RecordingStream("taskqp")
        self.rec.send_recording_name(f"{scenario_name} / {stack_name}")
        self._names: list[str] = []
        self._live = live
        self._stack = stack_name
        self._started = False

    def _start(self, res: Result) -> None:
        sc = res.scenario
        self._names = [o.name for o in sc.obstacles]
        bp = blueprint(self._names)
        sinks: list = []
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(str(self.path)))
        if self._live:
            rr.spawn(connect=False, recording=self.rec)
            sinks.append(rr.GrpcSink())
        rr.set_sinks(*sinks, default_blueprint=bp, recording=self.rec)
        log = self.rec.log
        if sc.obstacles:
            log("world/obstacles", rr.Ellipsoids3D(
                centers=[o.center for o in sc.obstacles],
                half_sizes=[o.semi_axes for o in sc.obstacles],
                quaternions=[_quat_from_matrix(o.rotation) for o in sc.obstacles],
                colors=[(230, 90, 60, 160)] * len(sc.obstacles),
                labels=self._names, fill_mode="solid"), static=True)
        ts = np.linspace(0.0, sc.duration, 400)
        log("world/reference", rr.LineStrips3D([sc.reference.sample(ts)], radii=0.002,
                                               colors=[(40, 40, 40)]), static=True)
        log("plots/tracking_error", rr.SeriesLines(names=["|e|", "e_x", "e_y", "e_z"]),
            static=True)
        log("plots/pseudo_distance", rr.SeriesLines(names=[*self._names, "threshold"]),
            static=True)
        log("plots/joints", rr.SeriesLines(names=sc.robot.joint_names), static=True)
        log("plots/force", rr.SeriesLines(names=["x", "y", "z"]), static=True)
        log("plots/cycle_time_us", rr.SeriesLines(names=["cycle time"]), static=True)
        log("plots/infeasible", rr.SeriesPoints(names=["infeasible"]), static=True)
        self._started = True

    def chunk(self, res: Result, start: int, stop: int) -> None:
        """Send cycles [start, stop) of ``res``."""
        if not self._started:
            self._start(res)
        sc = res.scenario
        k = np.arange(start, stop)
        t = res.t[k]
        idx = [rr.TimeColumn("step", sequence=k), rr.TimeColumn("sim_time", duration=t)]
        send = rr.send_columns
        r = self.rec
        e = res.x_d[k] - res.x_ee[k]
        send("plots/tracking_error", indexes=idx, columns=rr.Scalars.columns(
            scalars=np.column_stack([np.linalg.norm(e, axis=1), e])), recording=r)
        if sc.obstacles:
            S = np.column_stack([res.S_min[k], np.full(len(k), sc.threshold)])
            send("plots/pseudo_distance", indexes=idx, columns=rr.Scalars.columns(scalars=S),
                 recording=r)
        send("plots/joints", indexes=idx, columns=rr.Scalars.columns(scalars=res.q[k]),
             recording=r)
        send("plots/force", indexes=idx, columns=rr.Scalars.columns(scalars=res.force[k]),
             recording=r)
        send("plots/cycle_time_us", indexes=idx,
             columns=rr.Scalars.columns(scalars=res.cycle_time[k] * 1e6), recording=r)
        bad = k[~res.ok[k]]
        if len(bad):
            send("plots/infeasible", indexes=[rr.TimeColumn("step", sequence=bad),
                                              rr.TimeColumn("sim_time", duration=res.t[bad])],
                 columns=rr.Scalars.columns(scalars=np.ones(len(bad))), recording=r)
        send("world/ee", indexes=idx, columns=rr.Points3D.columns(positions=res.x_ee[k]),
             recording=r)
        send("world/ee_desired", indexes=idx,
             columns=rr.Points3D.columns(positions=res.x_d[k]), recording=r)
        send("world/force", indexes=idx, columns=rr.Arrows3D.columns(
            origins=res.x_ee[k], vectors=res.force[k] * FORCE_VIS_SCALE), recording=r)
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
                                               quaternions=quat).partition([L] * len(ka)),
                 recording=r)
            # path so far, as a growing strip
            strips = [res.x_ee[: i + 1 : ARM_EVERY] for i in ka]
            send("world/ee_path", indexes=[rr.TimeColumn("step", sequence=ka),
                                           rr.TimeColumn("sim_time", duration=res.t[ka])],
                 columns=rr.LineStrips3D.columns(strips=strips), recording=r)

    def close(self) -> None:
        """Flush and write the file's footer."""
        self.rec.flush()
        self.rec.disconnect()


def _quat_from_matrix(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """Quaternion (xyzw) of a rotation matrix (3, 3)."""
    import pinocchio as pin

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
