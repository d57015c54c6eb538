"""Robot models: Pinocchio kinematics, link capsules and limits.

``load_robot("iiwa14")`` gives the built-in KUKA LBR iiwa 14 R820 (written from its DH table);
any arm of example-robot-data by name (``"panda"``, ``"ur5"``, ...) or any URDF path works too.
Links are capsules: a segment rigidly attached to one joint, plus a radius. They come from the
URDF's cylinder and capsule collision primitives where it has them, else from the segments
between consecutive joint origins (and the last joint to the end-effector frame).
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .errors import ConfigError, FrameNotFound, RobotNotFound

BUILTIN = {"iiwa14": Path(__file__).parent / "robots" / "iiwa14.urdf"}
DEFAULT_EE = {"iiwa14": "iiwa_flange", "panda": "panda_hand_tcp"}
# joints fixed at their neutral value when an example-robot-data arm is loaded
DEFAULT_LOCKED = {"panda": ("panda_finger_joint1", "panda_finger_joint2")}


@dataclass(frozen=True)
class Capsule:
    """A link as a capsule: segment a -> b fixed in the frame of ``joint``, with a radius.

    Attributes:
        name: label (collision object or joint name).
        joint: Pinocchio joint index the segment moves with.
        a, b: (3,) endpoints in that joint's frame [m].
        radius: [m].
    """

    name: str
    joint: int
    a: NDArray[np.float64]
    b: NDArray[np.float64]
    radius: float

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.b - self.a))


def erd_robots_dir() -> Path:
    """The robots/ folder that example-robot-data installs."""
    dist = importlib.metadata.distribution("example-robot-data")
    return Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))


def erd_names() -> list[str]:
    """Names of example-robot-data robots that have a URDF of the same name."""
    try:
        root = erd_robots_dir()
    except importlib.metadata.PackageNotFoundError:
        return []
    names = []
    for d in sorted(root.glob("*_description")):
        for urdf in sorted((d / "urdf").glob("*.urdf")):
            if not urdf.stem.endswith("_collision"):
                names.append(urdf.stem)
    return names


def _erd_urdf(name: str) -> Path | None:
    try:
        root = erd_robots_dir()
    except importlib.metadata.PackageNotFoundError:
        return None
    for d in sorted(root.glob("*_description")):
        collision = d / "urdf" / f"{name}_collision.urdf"
        plain = d / "urdf" / f"{name}.urdf"
        if collision.exists():
            return collision
        if plain.exists():
            return plain
    return None


class RobotModel:
    """Kinematic model of a serial arm.

    Attributes:
        name: robot name.
        model, data: the Pinocchio model and its data (owned by this object).
        nq, nv: sizes of q and q-dot.
        q_lower, q_upper: (nq,) joint position limits [rad or m] (+-inf where none).
        v_max: (nv,) joint velocity limits [rad/s or m/s] (inf where none).
        ee_frame: name of the end-effector frame; ee_joint, ee_local: its parent joint and
            position in that joint's frame [m].
        capsules: the link capsules, in chain order.
    """

    def __init__(
        self,
        name: str,
        model: pin.Model,
        capsules: Sequence[Capsule],
        ee_frame: str,
        urdf_path: Path | None = None,
    ) -> None:
        self.name = name
        self.model = model
        self.data = model.createData()
        self.urdf_path = urdf_path
        self.nq, self.nv = model.nq, model.nv
        self.q_lower = np.array(model.lowerPositionLimit, dtype=float)
        self.q_upper = np.array(model.upperPositionLimit, dtype=float)
        self.v_max = np.array(model.velocityLimit, dtype=float)
        self.v_max[self.v_max <= 0] = np.inf
        if not model.existFrame(ee_frame):
            raise FrameNotFound(ee_frame, name, self.frame_names())
        fid = model.getFrameId(ee_frame)
        frame = model.frames[fid]
        self.ee_frame = ee_frame
        self.ee_joint = int(frame.parentJoint)
        self.ee_local = np.array(frame.placement.translation, dtype=float)
        self.capsules = list(capsules)
        self._frame_ids: dict[str, int] = {}
        # joint-column masks: column k moves joint j's frame iff k is in j's support
        self.support = np.zeros((model.njoints, self.nv), dtype=bool)
        for j in range(1, model.njoints):
            for s in model.supports[j]:
                if s > 0:
                    jm = model.joints[s]
                    self.support[j, jm.idx_v : jm.idx_v + jm.nv] = True

    # -- queries ------------------------------------------------------------------------------
    def frame_names(self) -> list[str]:
        return [f.name for f in self.model.frames]

    def frame_id(self, name: str) -> int:
        """Pinocchio index of frame ``name``; :class:`FrameNotFound` if it has none."""
        fid = self._frame_ids.get(name)
        if fid is None:
            if not self.model.existFrame(name):
                raise FrameNotFound(name, self.name, self.frame_names())
            fid = self._frame_ids[name] = int(self.model.getFrameId(name))
        return fid

    @property
    def joint_names(self) -> list[str]:
        return list(self.model.names)[1:]

    def reach_bound(self) -> float:
        """Sum of every joint offset plus the largest capsule offset [m]: bounds the distance
        of any capsule point or the end effector from any joint axis."""
        m = self.model
        chain = sum(float(np.linalg.norm(m.jointPlacements[j].translation))
                    for j in range(1, m.njoints))
        local = [np.linalg.norm(c.a) for c in self.capsules] + [
            np.linalg.norm(c.b) for c in self.capsules] + [np.linalg.norm(self.ee_local)]
        return chain + float(max(local))

    @property
    def radii(self) -> NDArray[np.float64]:
        return np.array([c.radius for c in self.capsules])

    def with_link_radius(self, radius: float | Sequence[float]) -> RobotModel:
        """A copy whose capsules all have ``radius`` [m] (or one radius per capsule)."""
        try:
            r = np.broadcast_to(np.asarray(radius, float), (len(self.capsules),))
        except (TypeError, ValueError):
            raise ConfigError("link_radius", radius, "positive radii in metres (one, or one "
                              f"per capsule: {len(self.capsules)})") from None
        if not np.all(np.isfinite(r)) or np.any(r <= 0):
            raise ConfigError("link_radius", radius, "positive radii in metres")
        caps = [dataclasses.replace(c, radius=float(ri))
                for c, ri in zip(self.capsules, r, strict=True)]
        return RobotModel(self.name, self.model, caps, self.ee_frame, self.urdf_path)

    def ee_position(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """End-effector position (3,) [m] at q (nq,)."""
        pin.forwardKinematics(self.model, self.data, q)
        return self.data.oMi[self.ee_joint].act(self.ee_local)

    def segments(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Capsule endpoints a, b (L, 3) in the world frame at q."""
        pin.forwardKinematics(self.model, self.data, q)
        a = np.array([self.data.oMi[c.joint].act(c.a) for c in self.capsules])
        b = np.array([self.data.oMi[c.joint].act(c.b) for c in self.capsules])
        return a, b

    def segments_batch(
        self, qs: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Capsule endpoints a, b (T, L, 3) and end-effector positions (T, 3) for qs (T, nq)."""
        T, L = len(qs), len(self.capsules)
        a, b, ee = np.empty((T, L, 3)), np.empty((T, L, 3)), np.empty((T, 3))
        for t, q in enumerate(qs):
            pin.forwardKinematics(self.model, self.data, q)
            oMi = self.data.oMi
            for i, c in enumerate(self.capsules):
                a[t, i] = oMi[c.joint].act(c.a)
                b[t, i] = oMi[c.joint].act(c.b)
            ee[t] = oMi[self.ee_joint].act(self.ee_local)
        return a, b, ee


# -- loading -----------------------------------------------------------------------------------
def load_robot(
    name_or_path: str | Path,
    ee_frame: str | None = None,
    link_radius: float | None = None,
    locked_joints: Sequence[str] | None = None,
) -> RobotModel:
    """Load a robot by built-in name, example-robot-data name or URDF path.

    Args:
        name_or_path: ``"iiwa14"``, an example-robot-data name such as ``"panda"``, or a path
            to a URDF file.
        ee_frame: end-effector frame; default: the robot's usual tool frame, else the last frame.
        link_radius: radius [m] for every capsule; default: the URDF's collision radii, or
            0.05 m for capsules built from joint origins.
        locked_joints: joints to hold at their neutral value (e.g. gripper fingers).
    """
    key = str(name_or_path)
    path: Path | None
    if key in BUILTIN:
        path, name = BUILTIN[key], key
    elif key.endswith(".urdf") or Path(key).is_file():
        path, name = Path(key), Path(key).stem
        if not path.is_file():
            raise ConfigError("robot", key, "an existing, readable URDF file")
    else:
        path, name = _erd_urdf(key), key
        if path is None:
            raise RobotNotFound(key, sorted(BUILTIN) + erd_names())
    try:
        model = pin.buildModelFromUrdf(str(path))
    except Exception as exc:  # Pinocchio raises RuntimeError/ValueError with long texts
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError("robot", str(path), f"a valid URDF ({first})") from None
    geom = _collision_model(model, path)
    lock = tuple(locked_joints) if locked_joints is not None else DEFAULT_LOCKED.get(name, ())
    if lock:
        missing = [j for j in lock if not model.existJointName(j)]
        if missing:
            raise ConfigError("locked_joints", missing[0], f"a joint of {name!r}: "
                              f"{', '.join(list(model.names)[1:])}")
        ids = [model.getJointId(j) for j in lock]
        q_ref = pin.neutral(model)
        if geom is not None:
            model, geom = pin.buildReducedModel(model, geom, ids, q_ref)
        else:
            model = pin.buildReducedModel(model, ids, q_ref)
    ee = ee_frame or DEFAULT_EE.get(name) or model.frames[len(model.frames) - 1].name
    if not model.existFrame(ee):
        raise FrameNotFound(ee, name, [f.name for f in model.frames])
    caps = _capsules_from_collision(geom) if geom is not None else []
    if not caps:
        caps = _capsules_from_joints(model, ee, 0.05)
    robot = RobotModel(name, model, caps, ee, path)
    if link_radius is not None:
        robot = robot.with_link_radius(link_radius)
    return robot


def _collision_model(model: pin.Model, path: Path) -> pin.GeometryModel | None:
    try:
        pkg_dirs = [str(erd_robots_dir().parent.parent)]
    except importlib.metadata.PackageNotFoundError:
        pkg_dirs = []
    try:
        return pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.COLLISION, None, pkg_dirs)
    except Exception:  # meshes that cannot be found: fall back to joint-origin segments
        return None


def _capsules_from_collision(geom: pin.GeometryModel) -> list[Capsule]:
    caps = []
    for go in geom.geometryObjects:
        shape = go.geometry
        if isinstance(shape, (coal.Cylinder, coal.Capsule)):
            hl = float(shape.halfLength)
            a = go.placement.act(np.array([0.0, 0.0, -hl]))
            b = go.placement.act(np.array([0.0, 0.0, hl]))
            caps.append(Capsule(go.name, int(go.parentJoint), a, b, float(shape.radius)))
    return caps


def _capsules_from_joints(model: pin.Model, ee: str, radius: float) -> list[Capsule]:
    caps = []
    for j in range(2, model.njoints):
        p = model.parents[j]
        if p == 0:
            continue
        t = np.array(model.jointPlacements[j].translation, dtype=float)
        if np.linalg.norm(t) > 1e-9:
            caps.append(Capsule(model.names[j], p, np.zeros(3), t, radius))
    f = model.frames[model.getFrameId(ee)]
    t = np.array(f.placement.translation, dtype=float)
    if np.linalg.norm(t) > 1e-9:
        caps.append(Capsule(ee, int(f.parentJoint), np.zeros(3), t, radius))
    return caps
