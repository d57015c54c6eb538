"""Forward kinematics of a tree of one-axis joints, and point Jacobians, in one kernel.

A cycle needs the world positions of a few points fixed in the links (the capsules' ends, the
end effector) and their Jacobians. Through Pinocchio that is ``computeJointJacobians``, then
one Python access per joint to its placement (``data.oMi[j].homogeneous``, ~0.75 us each on
this machine), then a kernel for the points: about 9 us on the iiwa14, a sixth of a projection
cycle. For the joints arms have (revolute and prismatic about any axis, continuous revolute
about x, y or z) the same numbers come from one kernel on q: each joint's world placement
oMi = oMi[parent] jointPlacement M_j(q) (Pinocchio's convention), and the Jacobian column of
joint k at point p, v = w_k x (p - o_k) for a revolute joint (w_k its world axis, o_k its
origin), v = its world axis for a prismatic one. A model with any other joint (a free flyer,
a spherical joint, a mimic) has no :class:`Chain` (``Chain.of`` returns None) and the state
keeps Pinocchio's path. ``tests/test_chain.py`` holds the kernel to Pinocchio on every shipped
robot and the example-robot-data arms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .kernels import kernel

REVOLUTE, PRISMATIC, CONTINUOUS = 0, 1, 2
_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


@dataclass(frozen=True)
class Chain:
    """A model's joints as arrays for :func:`points_and_jacobians`; nj = model.njoints.

    Attributes:
        joints: (nj, 4) int64: parent, kind (REVOLUTE, PRISMATIC, CONTINUOUS), idx_q, idx_v
            (row 0, the universe, unused).
        placements: (nj, 4, 4) each joint's placement in its parent's frame.
        axes: (nj, 3) each joint's unit axis in its own frame.
    """

    joints: NDArray[np.int64]
    placements: NDArray[np.float64]
    axes: NDArray[np.float64]

    @staticmethod
    def of(model: pin.Model) -> Chain | None:
        """The chain of ``model``, or None when a joint is not a one-axis joint."""
        nj = model.njoints
        joints = np.zeros((nj, 4), dtype=np.int64)
        placements = np.zeros((nj, 4, 4))
        placements[0] = np.eye(4)
        axes = np.zeros((nj, 3))
        for j in range(1, nj):
            jm = model.joints[j]
            name = jm.shortname().removeprefix("JointModel")
            if name in ("RX", "RY", "RZ"):
                kind, axis = REVOLUTE, _AXES[name[1]]
            elif name in ("PX", "PY", "PZ"):
                kind, axis = PRISMATIC, _AXES[name[1]]
            elif name in ("RUBX", "RUBY", "RUBZ"):
                kind, axis = CONTINUOUS, _AXES[name[3]]
            elif name == "RevoluteUnaligned":
                kind, axis = REVOLUTE, tuple(jm.extract().axis)
            elif name == "PrismaticUnaligned":
                kind, axis = PRISMATIC, tuple(jm.extract().axis)
            else:
                return None
            joints[j] = (model.parents[j], kind, jm.idx_q, jm.idx_v)
            placements[j] = model.jointPlacements[j].homogeneous
            axes[j] = axis
        return Chain(joints, placements, axes)


@kernel
def points_and_jacobians(q, joints, placements, axes, pj, local, moves):
    """World positions (P, 3) of the points ``local`` (P, 3) fixed in the frames of joints
    pj (P,), and their Jacobians (P, 3, nv), at configuration q (nq,); ``moves`` (P, nv)
    says which joints move each point (module docstring)."""
    nj = joints.shape[0]
    nv = moves.shape[1]
    M = np.empty((nj, 4, 4))  # world placement of each joint
    for i in range(4):
        for j in range(4):
            M[0, i, j] = 1.0 if i == j else 0.0
    X = np.empty((4, 4))  # the joint's own transform
    T = np.empty((4, 4))
    W = np.zeros((nv, 6))  # each velocity's world axis (linear at the origin, angular)
    for k in range(1, nj):
        parent, kind, iq, iv = joints[k, 0], joints[k, 1], joints[k, 2], joints[k, 3]
        ux, uy, uz = axes[k, 0], axes[k, 1], axes[k, 2]
        for i in range(4):
            for j in range(4):
                X[i, j] = 1.0 if i == j else 0.0
        if kind == 1:  # prismatic: a translation along the axis
            X[0, 3], X[1, 3], X[2, 3] = ux * q[iq], uy * q[iq], uz * q[iq]
        else:  # revolute (Rodrigues); continuous: (cos, sin) as given, as Pinocchio does
            if kind == 0:
                c, s = np.cos(q[iq]), np.sin(q[iq])
            else:
                c, s = q[iq], q[iq + 1]
            t = 1.0 - c
            X[0, 0], X[0, 1], X[0, 2] = t * ux * ux + c, t * ux * uy - s * uz, t * ux * uz + s * uy
            X[1, 0], X[1, 1], X[1, 2] = t * ux * uy + s * uz, t * uy * uy + c, t * uy * uz - s * ux
            X[2, 0], X[2, 1], X[2, 2] = t * ux * uz - s * uy, t * uy * uz + s * ux, t * uz * uz + c
        for i in range(4):  # T = placement X, then M = M[parent] T
            for j in range(4):
                acc = 0.0
                for m in range(4):
                    acc += placements[k, i, m] * X[m, j]
                T[i, j] = acc
        for i in range(4):
            for j in range(4):
                acc = 0.0
                for m in range(4):
                    acc += M[parent, i, m] * T[m, j]
                M[k, i, j] = acc
        wx = M[k, 0, 0] * ux + M[k, 0, 1] * uy + M[k, 0, 2] * uz  # the axis in the world
        wy = M[k, 1, 0] * ux + M[k, 1, 1] * uy + M[k, 1, 2] * uz
        wz = M[k, 2, 0] * ux + M[k, 2, 1] * uy + M[k, 2, 2] * uz
        if kind == 1:
            W[iv, 0], W[iv, 1], W[iv, 2] = wx, wy, wz
        else:  # v at the world origin = o x w
            ox, oy, oz = M[k, 0, 3], M[k, 1, 3], M[k, 2, 3]
            W[iv, 0], W[iv, 1], W[iv, 2] = oy * wz - oz * wy, oz * wx - ox * wz, ox * wy - oy * wx
            W[iv, 3], W[iv, 4], W[iv, 5] = wx, wy, wz
    P = local.shape[0]
    pts = np.empty((P, 3))
    Jp = np.zeros((P, 3, nv))
    for p in range(P):
        f = pj[p]
        for i in range(3):
            pts[p, i] = (M[f, i, 0] * local[p, 0] + M[f, i, 1] * local[p, 1]
                         + M[f, i, 2] * local[p, 2] + M[f, i, 3])
        x, y, z = pts[p, 0], pts[p, 1], pts[p, 2]
        for n in range(nv):
            if moves[p, n]:
                Jp[p, 0, n] = W[n, 0] + W[n, 4] * z - W[n, 5] * y
                Jp[p, 1, n] = W[n, 1] + W[n, 5] * x - W[n, 3] * z
                Jp[p, 2, n] = W[n, 2] + W[n, 3] * y - W[n, 4] * x
    return pts, Jp
