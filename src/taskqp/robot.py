"""Robot models: Pinocchio kinematics, link capsules and limits.

``load_robot("iiwa14")`` gives the built-in KUKA LBR iiwa 14 R820 (written from its DH table);
any arm of example-robot-data by name (``"panda"``, ``"ur5"``, ...) or any URDF path works too.
Links are capsules: a segment rigidly attached to one joint, plus a radius. They come from the
URDF's collision geometry: its cylinders and capsules as they are, its spheres where no capsule
holds them, and capsules fitted to its meshes and boxes (every vertex inside,
:mod:`taskqp.geometry.fit`). A URDF without collision geometry on its moving links uses its
visual meshes the same way. One with neither gets segments between consecutive joint origins
(and the last joint to the end-effector frame) of 5 cm radius: a guess, said by a
:class:`GeometryWarning` and by ``RobotModel.geometry``.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .acceleration import robot_limits, torque_bound
from .errors import ConfigError, FrameNotFound, RobotNotFound
from .geometry.clearance import segment_point_distance
from .geometry.fit import fit_capsules
from .self_pairs import SelfPairs
from .self_pairs import select as select_self_pairs


class GeometryWarning(UserWarning):
    """A robot's link capsules are a guess (its URDF has no geometry for its links)."""


BUILTIN = {"iiwa14": Path(__file__).parent / "robots" / "iiwa14.urdf"}
DEFAULT_EE = {"iiwa14": "iiwa_flange", "panda": "panda_hand_tcp"}
#: joint acceleration limits [rad/s^2] the maker publishes, per robot name (a URDF has none):
#: the Panda's are libfranka's kMaxJointAcceleration (include/franka/rate_limiting.h)
PUBLISHED_ACCELERATION = {"panda": (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0)}
# joints fixed at their neutral value when an example-robot-data arm is loaded
DEFAULT_LOCKED = {"panda": ("panda_finger_joint1", "panda_finger_joint2")}


@dataclass(frozen=True)
class LinkMesh:
    """One collision mesh of the URDF, as loaded by Pinocchio (for judging collisions with the
    robot's real shape, beside its capsules).

    Attributes:
        name: the geometry object's name.
        joint: Pinocchio joint index it moves with.
        placement: (4, 4) its pose in that joint's frame.
        geometry: the coal collision geometry (a BVH mesh).
    """

    name: str
    joint: int
    placement: NDArray[np.float64]
    geometry: object


@dataclass(frozen=True)
class VisualMesh:
    """One visual mesh of the URDF, in its joint's frame (for the recording).

    Attributes:
        name: the geometry object's name.
        joint: Pinocchio joint index it moves with.
        vertices: (N, 3) [m] in that joint's frame (its placement and scale applied).
        triangles: (M, 3) vertex indices.
        color: (4,) RGBA in [0, 1] (the URDF's material, else grey).
    """

    name: str
    joint: int
    vertices: NDArray[np.float64]
    triangles: NDArray[np.int64]
    color: NDArray[np.float64]


@dataclass(frozen=True)
class Capsule:
    """A link as a capsule: segment a -> b fixed in the frame of ``joint``, with a radius.

    Attributes:
        name: label (collision object or joint name).
        joint: Pinocchio joint index the segment moves with.
        a, b: (3,) endpoints in that joint's frame [m].
        radius: [m].
        links: the URDF links whose geometry the capsule covers (for an SRDF's disabled
            pairs; empty where unknown).
    """

    name: str
    joint: int
    a: NDArray[np.float64]
    b: NDArray[np.float64]
    radius: float
    links: tuple[str, ...] = ()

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


def erd_arms() -> list[str]:
    """The example-robot-data robots that are arms: one chain of 5 to 8 one-degree-of-freedom
    joints from a fixed base (after the default locked joints)."""
    out = []
    for n in erd_names():
        path = _erd_urdf(n)
        try:
            m = pin.buildModelFromUrdf(str(path))
        except Exception:  # a URDF Pinocchio cannot read is no arm load_robot accepts
            continue
        lock = DEFAULT_LOCKED.get(n, ())
        if lock:
            m = pin.buildReducedModel(m, [m.getJointId(j) for j in lock], pin.neutral(m))
        chain = all(m.parents[j] == j - 1 for j in range(1, m.njoints))
        if chain and 5 <= m.nv <= 8 and m.nq == m.nv:
            out.append(n)
    return out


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
        a_max: (nv,) the joint acceleration limits its maker publishes [rad/s^2]
            (:data:`PUBLISHED_ACCELERATION`), or None (a URDF carries none);
            :attr:`torque_acceleration` what its torques give, :meth:`acceleration_limits`
            the limits ``a_max="robot"`` reads (:mod:`taskqp.acceleration`).
        ee_frame: name of the end-effector frame; ee_joint, ee_local: its parent joint and
            position in that joint's frame [m].
        capsules: the link capsules, in chain order.
        geometry: where the capsules come from ("collision primitives", "collision meshes
            (fitted)", "visual meshes (fitted)", "joint origins (a guess)", ...).
        meshes: the URDF's collision meshes (empty where it has none).
        meshes_inside: every mesh lies inside its joint's capsules (they were fitted to it).
        srdf: the SRDF whose disabled pairs self-collision leaves out, or None
            (:mod:`taskqp.self_pairs`); :attr:`self_pairs` the pairs it checks.
        locked: the joints held at their neutral value when the URDF was loaded.
    """

    def __init__(
        self,
        name: str,
        model: pin.Model,
        capsules: Sequence[Capsule],
        ee_frame: str,
        urdf_path: Path | None = None,
        geometry: str = "given",
        meshes: Sequence[LinkMesh] = (),
        meshes_inside: bool = False,
        srdf: Path | None = None,
        locked: Sequence[str] = (),
    ) -> None:
        self.name = name
        self.srdf = srdf
        self.locked = tuple(locked)
        self._visuals: list[VisualMesh] | None = None
        self._self_pairs: SelfPairs | None = None
        self.geometry = geometry
        self.meshes = list(meshes)
        self.meshes_inside = meshes_inside
        self.model = model
        self.data = model.createData()
        self.urdf_path = urdf_path
        self.nq, self.nv = model.nq, model.nv
        self.q_lower = np.array(model.lowerPositionLimit, dtype=float)
        self.q_upper = np.array(model.upperPositionLimit, dtype=float)
        self.v_max = np.array(model.velocityLimit, dtype=float)
        self.v_max[self.v_max <= 0] = np.inf
        a = PUBLISHED_ACCELERATION.get(name)
        self.a_max = None if a is None or len(a) != self.nv else np.array(a, dtype=float)
        self._torque_acceleration: NDArray[np.float64] | None | bool = False  # not yet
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
    def torque_acceleration(self) -> NDArray[np.float64] | None:
        """(nv,) [rad/s^2] each joint's acceleration from its torque limit alone, at rest,
        against gravity, in its worst pose (:func:`taskqp.acceleration.torque_bound`, searched
        once, on first use); None without effort limits on every joint."""
        if self._torque_acceleration is False:
            self._torque_acceleration = torque_bound(self.model, self.q_lower, self.q_upper)
        return self._torque_acceleration  # type: ignore[return-value]

    def acceleration_limits(self) -> NDArray[np.float64]:
        """(nv,) [rad/s^2] what ``a_max="robot"`` reads: :attr:`a_max` where the maker
        publishes it, else :attr:`torque_acceleration` capped at 50, else 50
        (:func:`taskqp.acceleration.robot_limits`)."""
        return robot_limits(self)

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
    def self_pairs(self) -> SelfPairs:
        """The capsule pairs self-collision checks (:mod:`taskqp.self_pairs`; made once)."""
        if self._self_pairs is None:
            self._self_pairs = select_self_pairs(self.model, self.capsules, self.srdf)
        return self._self_pairs

    def visual_meshes(self) -> list[VisualMesh]:
        """The URDF's visual meshes (for pictures, not for the controller): made on first
        call (a second or two for the Panda's), empty where the URDF has none or its mesh
        files cannot be found."""
        if self._visuals is None:
            built = (None if self.urdf_path is None else
                     _geometry_model(self.urdf_path, pin.GeometryType.VISUAL, self.locked))
            self._visuals = [] if built is None else _visuals(*built)
        return self._visuals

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
        return RobotModel(self.name, self.model, caps, self.ee_frame, self.urdf_path,
                          f"{self.geometry}, radius set to {radius}", self.meshes, False,
                          self.srdf, self.locked)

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
        T = len(qs)
        joints = [c.joint for c in self.capsules] + [self.ee_joint]
        used = sorted(set(joints))
        which = np.array([used.index(j) for j in joints])
        local = np.array([c.a for c in self.capsules] + [c.b for c in self.capsules]
                         + [self.ee_local], dtype=float)  # (2L + 1, 3)
        of = np.concatenate([which[:-1], which[:-1], which[-1:]])
        R, p = np.empty((T, len(used), 3, 3)), np.empty((T, len(used), 3))
        oMi = self.data.oMi
        for t, q in enumerate(qs):  # one placement per joint, not per point
            pin.forwardKinematics(self.model, self.data, q)
            for k, j in enumerate(used):
                R[t, k] = oMi[j].rotation
                p[t, k] = oMi[j].translation
        pts = np.einsum("tpij,pj->tpi", R[:, of], local) + p[:, of]  # (T, 2L + 1, 3)
        L = len(self.capsules)
        return pts[:, :L], pts[:, L:2 * L], pts[:, 2 * L]


# -- loading -----------------------------------------------------------------------------------
def load_robot(
    name_or_path: str | Path,
    ee_frame: str | None = None,
    link_radius: float | None = None,
    locked_joints: Sequence[str] | None = None,
    srdf: str | Path | None = None,
) -> RobotModel:
    """Load a robot by built-in name, example-robot-data name or URDF path.

    Args:
        name_or_path: ``"iiwa14"``, an example-robot-data name such as ``"panda"``, or a path
            to a URDF file.
        ee_frame: end-effector frame; default: the robot's usual tool frame, else the last frame.
        link_radius: radius [m] for every capsule; default: the URDF's collision radii, or
            0.05 m for capsules built from joint origins.
        locked_joints: joints to hold at their neutral value (e.g. gripper fingers).
        srdf: an SRDF whose disabled collision pairs self-collision leaves out; default: the
            one example-robot-data ships for the robot, or ``../srdf/NAME.srdf`` beside a
            URDF file; else none (:mod:`taskqp.self_pairs` says the rule used then).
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
    lock = tuple(locked_joints) if locked_joints is not None else DEFAULT_LOCKED.get(name, ())
    if lock:
        missing = [j for j in lock if not model.existJointName(j)]
        if missing:
            raise ConfigError("locked_joints", missing[0], f"a joint of {name!r}: "
                              f"{', '.join(list(model.names)[1:])}")
        ids = [model.getJointId(j) for j in lock]
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    ee = ee_frame or DEFAULT_EE.get(name) or model.frames[len(model.frames) - 1].name
    if not model.existFrame(ee):
        raise FrameNotFound(ee, name, [f.name for f in model.frames])
    caps, source, meshes = _link_capsules(path, lock, model, ee)
    if source.startswith("joint origins"):
        warnings.warn(f"robot {name!r}: its URDF has no collision or visual geometry for its "
                      "links; their capsules are segments between joint origins (of 5 cm radius "
                      "unless link_radius is given), a guess that need not cover the real "
                      "links: use a URDF with collision geometry", GeometryWarning, stacklevel=2)
    srdf_path = _srdf_beside(path, name)
    if srdf is not None:
        srdf_path = Path(srdf)
        if not srdf_path.is_file():
            raise ConfigError("srdf", str(srdf), "an existing SRDF file")
    robot = RobotModel(name, model, caps, ee, path, source, meshes,
                       meshes_inside="collision meshes (fitted)" in source, srdf=srdf_path,
                       locked=lock)
    if link_radius is not None:
        robot = robot.with_link_radius(link_radius)
    return robot


def _srdf_beside(urdf: Path, name: str) -> Path | None:
    """``../srdf/STEM.srdf`` from a URDF's folder (how example-robot-data lays them out): STEM
    the robot's name or the URDF's stem without ``_collision``, else that name with its last
    ``_word`` parts dropped one by one (``ur5_robot`` finds ``ur5.srdf``)."""
    folder = urdf.parent.parent / "srdf"
    if not folder.is_dir():
        return None
    for stem in dict.fromkeys((name, urdf.stem.removesuffix("_collision"))):
        while stem:
            candidate = folder / f"{stem}.srdf"
            if candidate.is_file():
                return candidate
            stem = stem.rpartition("_")[0]
    return None


_CAPSULES: dict[tuple[str, int, tuple[str, ...], str],
                tuple[list[Capsule], str, list[LinkMesh]]] = {}


def _link_capsules(path: Path, lock: tuple[str, ...], model: pin.Model, ee: str
                   ) -> tuple[list[Capsule], str, list[LinkMesh]]:
    """The capsules of a URDF's links, where they come from, and its collision meshes: from
    its collision geometry, else its visual geometry, else joint origins. Fitting meshes takes
    up to a few seconds, so the result is kept for the process (keyed by the file, its
    modification time, the locked joints and the end-effector frame)."""
    key = (str(path.resolve()), path.stat().st_mtime_ns, lock, ee)
    got = _CAPSULES.get(key)
    if got is None:
        caps: list[Capsule] = []
        source = ""
        meshes: list[LinkMesh] = []
        for kind, label in ((pin.GeometryType.COLLISION, "collision"),
                            (pin.GeometryType.VISUAL, "visual")):
            built = _geometry_model(path, kind, lock)
            if built is not None:
                geom = built[1]
                caps, source = _capsules_from_geometry(built[0], geom, label)
                if label == "collision":
                    meshes = _meshes(geom)
            if caps:
                break
        if not caps:
            caps, source = _capsules_from_joints(model, ee, 0.05), "joint origins (a guess)"
        got = _CAPSULES[key] = (caps, source, meshes)
    return list(got[0]), got[1], list(got[2])


def _visuals(model: pin.Model, geom: pin.GeometryModel) -> list[VisualMesh]:
    """The triangle meshes of a visual geometry model, in their joints' frames."""
    out = []
    for go in geom.geometryObjects:
        shape = go.geometry
        n = int(getattr(shape, "num_tris", 0) or 0)
        local = _vertices(shape) if n else None
        if local is None:
            continue
        tris = np.array([[t[0], t[1], t[2]] for t in map(shape.tri_indices, range(n))],
                        dtype=np.int64)
        M = go.placement
        v = (local * np.asarray(go.meshScale, dtype=float)) @ np.asarray(M.rotation).T + \
            np.asarray(M.translation)
        out.append(VisualMesh(go.name, int(go.parentJoint), v, tris,
                              np.asarray(go.meshColor, dtype=float)))
    return out


def _meshes(geom: pin.GeometryModel) -> list[LinkMesh]:
    return [LinkMesh(go.name, int(go.parentJoint), np.array(go.placement.homogeneous),
                     go.geometry)
            for go in geom.geometryObjects if _vertices(go.geometry) is not None
            and not isinstance(go.geometry, coal.Box)]


def _build_geometry(model: pin.Model, path: Path, kind: pin.GeometryType
                    ) -> pin.GeometryModel | None:
    try:
        pkg_dirs = [str(erd_robots_dir().parent.parent)]
    except importlib.metadata.PackageNotFoundError:
        pkg_dirs = []
    try:
        return pin.buildGeomFromUrdf(model, str(path), kind, None, pkg_dirs)
    except Exception:  # meshes that cannot be found: no geometry of that kind
        return None


def _geometry_model(path: Path, kind: pin.GeometryType, locked: Sequence[str]
                    ) -> tuple[pin.Model, pin.GeometryModel] | None:
    """The URDF's geometry of ``kind`` on the (possibly reduced) model, and that model: built
    on the full model, then reduced with the same locked joints."""
    full = pin.buildModelFromUrdf(str(path))
    geom = _build_geometry(full, path, kind)
    if geom is None or not locked:
        return None if geom is None else (full, geom)
    ids = [full.getJointId(j) for j in locked]
    reduced, geom = pin.buildReducedModel(full, geom, ids, pin.neutral(full))
    return reduced, geom


def _capsules_from_geometry(model: pin.Model, geom: pin.GeometryModel, kind: str
                            ) -> tuple[list[Capsule], str]:
    """Capsules of every geometry object, and what they came from. Those on the base (joint 0)
    are kept: no joint moves them, so the barrier drops their rows, but a scene with an
    obstacle in the base is judged a collision."""
    prims: list[Capsule] = []
    spheres: list[tuple[str, int, NDArray[np.float64], float, str]] = []
    points: dict[int, list[NDArray[np.float64]]] = {}
    names: dict[int, list[str]] = {}
    links: dict[int, list[str]] = {}
    nframes = len(model.frames)
    for go in geom.geometryObjects:
        j = int(go.parentJoint)
        link = model.frames[go.parentFrame].name if 0 <= go.parentFrame < nframes else ""
        shape, M = go.geometry, go.placement
        if isinstance(shape, (coal.Cylinder, coal.Capsule)):
            hl = float(shape.halfLength)
            a = M.act(np.array([0.0, 0.0, -hl]))
            b = M.act(np.array([0.0, 0.0, hl]))
            prims.append(Capsule(go.name, j, a, b, float(shape.radius), (link,)))
        elif isinstance(shape, coal.Sphere):
            spheres.append((go.name, j, np.array(M.translation, dtype=float),
                            float(shape.radius), link))
        else:
            local = _vertices(shape)
            if local is None:
                continue
            world = local @ np.asarray(M.rotation).T + np.asarray(M.translation)
            points.setdefault(j, []).append(world)
            names.setdefault(j, []).append(go.name)
            if link not in links.setdefault(j, []):
                links[j].append(link)
    for name, j, c, r, link in spheres:  # a sphere a capsule of its joint holds adds nothing
        held = any(p.joint == j and segment_point_distance(p.a, p.b, c) + r <= p.radius + 1e-9
                   for p in prims)
        if not held:
            prims.append(Capsule(name, j, c, c.copy(), r, (link,)))
    fitted: list[Capsule] = []
    for j, pts in points.items():
        base = names[j][0] if len(names[j]) == 1 else f"{names[j][0]}+{len(names[j]) - 1}"
        fits = fit_capsules(np.vstack(pts))
        for k, fc in enumerate(fits):
            label = base if len(fits) == 1 else f"{base}#{k}"
            fitted.append(Capsule(label, j, fc.a, fc.b, fc.radius, tuple(links[j])))
    caps = sorted(prims + fitted, key=lambda c: c.joint)
    parts = ([f"{kind} primitives"] if prims else []) + (
        [f"{kind} meshes (fitted)"] if fitted else [])
    return caps, " and ".join(parts)


def _vertices(shape: object) -> NDArray[np.float64] | None:
    """The vertices (N, 3) of a mesh, convex or box shape in its own frame, else None."""
    if isinstance(shape, coal.Box):
        h = np.asarray(shape.halfSide, dtype=float)
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)],
                         dtype=float)
        return signs * h
    for attr in ("vertices", "points"):
        get = getattr(shape, attr, None)
        if callable(get):
            v = np.asarray(get(), dtype=float)
            if v.ndim == 2 and v.shape[1] == 3 and len(v):
                return v
    return None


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
