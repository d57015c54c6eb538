"""Joint acceleration limits: the maker's, or what the joint torques give.

A joint-level controller (KUKA FRI, Franka FCI, a UR's or an xArm's servo loop) follows a
velocity command only as fast as its torques allow. A QP that commands more acceleration than
that solves its barriers for a motion the arm does not make (docs/reliability.md: the Panda,
the UR5 and the xArm7 at 50 rad/s^2 on the MuJoCo plant). Where the maker publishes limits
(the Panda: libfranka's), those are the limits. Where it does not, :func:`torque_bound` gives,
per joint, the acceleration its torque limit gives it alone, at rest, against gravity, in its
worst pose::

    a_i = min over q of (tau_max_i - |g_i(q)|) / M_ii(q)

(g the gravity torques, M the joint-space inertia matrix with the model's ``armature``, the
rotor inertia, on its diagonal: zero as a URDF is loaded). It is a bound for one joint at a
time: several joints accelerating at once share their torques through M's off-diagonal terms,
and a joint in motion spends some on Coriolis terms; what that costs is measured, not assumed
(docs/reliability.md).
The minimum over poses is searched: random poses inside the position limits, then a local
search from the worst of them; ``tests/test_acceleration.py`` checks it against a brute-force
minimum over independent poses.

``a_max="robot"`` in :class:`~taskqp.constraints.JointAccelerationLimits`,
:class:`~taskqp.constraints.JointPositionLimits` and :class:`~taskqp.OutputGuard` means
:func:`robot_limits`: the maker's limits where taskqp knows them, else the torque bound capped
at :data:`DEFAULT` (for a joint whose torque allows more), else :data:`DEFAULT`.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .errors import ConfigError


class Limited(Protocol):
    """What the limits read of a robot (:class:`taskqp.RobotModel` is one)."""

    nv: int
    a_max: NDArray[np.float64] | None

    @property
    def torque_acceleration(self) -> NDArray[np.float64] | None: ...

    @property
    def joint_names(self) -> list[str]: ...

#: what ``a_max="robot"`` reads: the robot's own limits (:func:`robot_limits`)
ROBOT = "robot"
#: [rad/s^2] the limit of a joint whose maker publishes none and whose torque allows more
DEFAULT = 50.0


def torque_bound(model: pin.Model, q_lower: NDArray[np.float64], q_upper: NDArray[np.float64],
                 samples: int = 2000, starts: int = 5, steps: int = 200, seed: int = 0
                 ) -> NDArray[np.float64] | None:
    """(nv,) [rad/s^2] each joint's acceleration from its torque limit alone, at rest, against
    gravity, in its worst pose (module docstring); None when the model has no positive finite
    effort limit on every joint. Joints without position limits are searched over [-pi, pi].

    Args:
        model: a Pinocchio model with inertias, effort limits and nq == nv.
        q_lower, q_upper: (nq,) position limits [rad or m].
        samples: random poses; starts: the worst of them each local search starts from, per
            joint; steps: the local search's trials from each start.
        seed: the random generator's seed (the bound is reproducible).
    """
    tau = np.asarray(model.effortLimit, dtype=float)
    if model.nq != model.nv or not np.all(np.isfinite(tau)) or np.any(tau <= 0):
        return None
    data = model.createData()
    lo = np.where(np.isfinite(q_lower), q_lower, -np.pi)
    hi = np.where(np.isfinite(q_upper), q_upper, np.pi)

    def headroom(q: NDArray[np.float64]) -> NDArray[np.float64]:
        M = pin.crba(model, data, q)
        g = pin.computeGeneralizedGravity(model, data, q)
        return (tau - np.abs(g)) / np.diag(M)  # crba adds the armature to M's diagonal

    rng = np.random.default_rng(seed)
    poses = rng.uniform(lo, hi, (samples, model.nv))
    with np.errstate(divide="ignore"):  # a massless joint: no inertia to limit it (inf)
        ratios = np.array([headroom(q) for q in poses])
    bound = ratios.min(axis=0)
    for i in range(model.nv):
        for k in np.argsort(ratios[:, i])[:starts]:
            q, best, step = poses[k].copy(), ratios[k, i], 0.2 * (hi - lo)
            for _ in range(steps):
                trial = np.clip(q + step * rng.standard_normal(model.nv), lo, hi)
                with np.errstate(divide="ignore"):
                    r = headroom(trial)[i]
                if r < best:
                    q, best = trial, r
                else:
                    step = step * 0.97
            bound[i] = min(bound[i], best)
    return np.maximum(bound, 0.0)


def robot_limits(robot: Limited) -> NDArray[np.float64]:
    """(nv,) [rad/s^2] the robot's acceleration limits: its maker's (``robot.a_max``), else
    its torque bound (``robot.torque_acceleration``) capped at :data:`DEFAULT`, else DEFAULT."""
    if robot.a_max is not None:
        return np.array(robot.a_max, dtype=float)
    bound = robot.torque_acceleration
    if bound is None:
        return np.full(robot.nv, DEFAULT)
    weak = np.flatnonzero(bound <= 0.0)
    if weak.size:  # a limit of 0 would freeze the joint: say so instead
        names = [robot.joint_names[i] for i in weak]
        raise ConfigError("a_max", ROBOT, "a robot whose torques hold it against gravity in "
                          f"every pose (not joints {names}: give a_max in rad/s^2)")
    return np.minimum(bound, DEFAULT)


def per_joint(value: Any, robot: Limited) -> NDArray[np.float64]:
    """(nv,) [rad/s^2], a new C-ordered array of the caller's: ``value`` (one limit, one per
    joint, or ``"robot"``) for each joint of ``robot``."""
    if isinstance(value, str):  # "robot" (the checks let nothing else through)
        return robot_limits(robot)
    return np.array(np.broadcast_to(np.asarray(value, dtype=float), (robot.nv,)))
