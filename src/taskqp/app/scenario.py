"""A scenario: the scene a simulation runs a stack in (robot, start, obstacles, reference,
timing). Nothing about the controller: its activation zones live in the stack."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..checks import numbers
from ..errors import ConfigError
from ..geometry import Hyperquadric, clearance
from ..geometry.capsule_pairs import evaluate as self_pair_distances
from ..motion import Motion
from ..reference import Reference
from ..robot import RobotModel
from ..world import World


def _available_memory() -> float:
    """Bytes of memory available to this process (MemAvailable on Linux; 4 GiB elsewhere)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    return 4.0 * 2**30


Q0_LIMIT_TOLERANCE = 1e-4  # [rad] the paper's q0 lies 4.9e-6 rad beyond joint 6's limit


@dataclass
class Scenario:
    """Everything about the world, nothing about the controller.

    Attributes:
        name: label in metrics and the recording.
        robot: the robot model (with its link capsules).
        q0: (nq,) start configuration [rad].
        obstacles: the obstacles.
        reference: end-effector reference x_d(t), xd_dot(t).
        dt: control period [s].
        duration: length of the run [s].
    """

    name: str
    robot: RobotModel
    q0: NDArray[np.float64]
    reference: Reference
    obstacles: list[Hyperquadric] = field(default_factory=list)
    motions: dict[str, Motion] = field(default_factory=dict)
    dt: float = 1e-3
    duration: float = 3.0

    def __post_init__(self) -> None:
        if not isinstance(self.robot, RobotModel):
            raise ConfigError("robot", self.robot, "a taskqp robot (taskqp.load_robot(...))")
        self.q0 = numbers("q0", self.q0, (self.robot.nq,),
                          what=f"{self.robot.nq} joint positions [rad] for {self.robot.name!r}")
        if not (callable(self.reference) and callable(getattr(self.reference, "sample", None))):
            raise ConfigError("reference", self.reference,
                              "an end-effector reference (e.g. taskqp.Circle(...))")
        for name, v in (("dt", self.dt), ("duration", self.duration)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(name, v, "a positive number of seconds")
        if self.dt > self.duration:
            raise ConfigError("dt", self.dt, f"at most duration = {self.duration} s")
        if not isinstance(self.obstacles, (list, tuple)):
            raise ConfigError("obstacles", self.obstacles, "a list of obstacles")
        self.obstacles = World(self.obstacles).shapes  # checks each obstacle and the names
        if not isinstance(self.motions, dict):
            raise ConfigError("motions", self.motions, "a dict {obstacle name: motion}")
        names = {o.name for o in self.obstacles}
        for name, m in self.motions.items():
            if name not in names:
                raise ConfigError("motions", name, "names of obstacles: " + ", ".join(
                    sorted(names)))
            if not callable(m):
                raise ConfigError(f"motions[{name!r}]", m, "a motion: t -> (position, "
                                  "rotation, linear, angular), e.g. taskqp.constant_velocity")
        self._check_size()
        self._check_limits()
        self._check_start_clear()
        self._check_self_clear()
        self._check_reachable()

    def _check_size(self) -> None:
        """Refuse a run whose time series would not fit: a quarter of the memory available."""
        r = self.robot
        per_step = 8 * (r.nq + r.nv + 16 + len(self.obstacles) + 6 * len(r.capsules))
        need, avail = self.steps * per_step, _available_memory()
        if need > avail / 4:
            min_dt = self.duration * per_step / (avail / 4)
            raise ConfigError("dt", self.dt, f"a period of at least {min_dt:.3g} s ({self.steps} "
                              f"cycles of {self.duration:g} s would need {need / 2**30:.1f} GiB "
                              f"for the run's time series; {avail / 2**30:.1f} GiB is available)")

    def _check_limits(self) -> None:
        r = self.robot
        bad = np.flatnonzero((self.q0 < r.q_lower - Q0_LIMIT_TOLERANCE)
                             | (self.q0 > r.q_upper + Q0_LIMIT_TOLERANCE))
        if len(bad):
            i = int(bad[0])
            raise ConfigError(f"q0[{i}]", float(self.q0[i]),
                              f"within [{r.q_lower[i]:.4f}, {r.q_upper[i]:.4f}] (limits of "
                              f"{r.joint_names[i]}, tolerance {Q0_LIMIT_TOLERANCE:g})")

    def _check_start_clear(self) -> None:
        if not self.obstacles:
            return
        a, b = self.robot.segments(self.q0)
        start = self.obstacles_at(0.0)
        c = clearance(a[None], b[None], self.robot.radii, start)[0]  # (L, O)
        li, oi = np.unravel_index(int(np.argmin(c)), c.shape)
        if c[li, oi] < 0:
            o = start[oi]
            raise ConfigError(f"obstacle {o.name!r}", tuple(float(v) for v in o.center),
                              f"clear of the arm at q0 (it overlaps "
                              f"{self.robot.capsules[li].name} by {-1e3 * c[li, oi]:.1f} mm)")

    def _check_self_clear(self) -> None:
        """Refuse a q0 at which two of the robot's checked capsules (robot.self_pairs)
        overlap: the arm would start in self-collision."""
        pairs = self.robot.self_pairs
        if not len(pairs):
            return
        a, b = self.robot.segments(self.q0)
        c = self_pair_distances(a, b, pairs.first, pairs.second, self.robot.radii).clearance
        p = int(np.argmin(c))
        if c[p] < 0:
            caps = self.robot.capsules
            raise ConfigError("q0", [round(float(v), 4) for v in self.q0],
                              f"a configuration clear of self-collision (capsules "
                              f"{caps[int(pairs.first[p])].name} and "
                              f"{caps[int(pairs.second[p])].name} overlap by "
                              f"{-1e3 * c[p]:.1f} mm there)")

    def _check_reachable(self) -> None:
        self.robot.ee_position(self.q0)  # places the joints at q0
        base = self.robot.data.oMi[1].translation
        reach = self.robot.reach_bound()
        ts = np.linspace(0.0, self.duration, 200)
        pts = self.reference.sample(ts)
        d = np.linalg.norm(pts - base, axis=1)
        k = int(np.argmax(d))
        if d[k] > reach:
            raise ConfigError("reference", f"x_d({ts[k]:.2f} s) = {np.round(pts[k], 3).tolist()}",
                              f"points within the arm's reach ({reach:.3f} m from its first "
                              f"joint, {d[k]:.3f} m here)")

    def move(self, world: World, t: float) -> None:
        """Every moving obstacle of ``world`` to its pose and twist at time t [s]."""
        for name, m in self.motions.items():
            p, R, v, w = m(t)
            world.set_pose(name, p, R, linear=v, angular=w)

    def obstacles_at(self, t: float) -> list[Hyperquadric]:
        """The obstacles at their poses at time t [s] (their motions applied)."""
        out = []
        for o in self.obstacles:
            m = self.motions.get(o.name)
            if m is None:
                out.append(o)
            else:
                p, R, _, _ = m(t)
                out.append(dataclasses.replace(o, center=np.asarray(p, float),
                                               rotation=np.asarray(R, float)))
        return out

    def poses_at(self, ts: NDArray[np.float64]
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Every obstacle's centre (K, O, 3) [m] and rotation (K, O, 3, 3) at the times ts
        (K,) [s], their motions applied (no obstacle objects built: the metrics ask for
        thousands of instants)."""
        K, n_obs = len(ts), len(self.obstacles)
        centers, rotations = np.empty((K, n_obs, 3)), np.empty((K, n_obs, 3, 3))
        for j, o in enumerate(self.obstacles):
            m = self.motions.get(o.name)
            if m is None:
                centers[:, j], rotations[:, j] = o.center, o.rotation
                continue
            for k, t in enumerate(ts):
                p, R, _, _ = m(float(t))
                centers[k, j], rotations[k, j] = p, R
        return centers, rotations

    @property
    def steps(self) -> int:
        return int(round(self.duration / self.dt))
