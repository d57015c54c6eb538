"""The self-collision judge of the metrics: the robot's checked capsule pairs
(``robot.self_pairs``) measured by coal's capsule-capsule distance, independent of the
controller's closed form (geometry.capsule_pairs), at every control sample and, where two
capsules come close, on a grid between samples fine enough to miss no contact.

Within one cycle q moves on a straight line, so a capsule point moves by at most
reach * sum|dq| (``RobotModel.reach_bound``) and the two points of a pair by twice that
relative to each other; clearance is 1-Lipschitz in the points, so a cycle whose end clearances
add up to more than that cannot touch in between, and every other cycle is subdivided until a
sub-step moves the pair by less than the resolution. A pair whose bounding spheres (the
capsule's midpoint, half its length plus its radius) are more than ``FAR`` apart is not passed
to coal: its clearance is at least that gap, and every clearance below ``FAR`` is coal's.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

if TYPE_CHECKING:
    from ..robot import RobotModel

MAX_SUBSTEPS = 2000
FAR = 0.1  # [m] bounding spheres farther apart than this: the gap stands for the clearance


def _frames(a: NDArray[np.float64], b: NDArray[np.float64]
            ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """coal's placements (rotations (..., 3, 3), centres (..., 3)) of capsules a -> b
    (..., 3): coal's capsules lie along z, centred."""
    u = b - a
    n = np.linalg.norm(u, axis=-1, keepdims=True)
    z = np.where(n > 0, u / np.where(n > 0, n, 1.0), np.array([0.0, 0.0, 1.0]))
    helper = np.where(np.abs(z[..., :1]) < 0.9, np.array([1.0, 0.0, 0.0]),
                      np.array([0.0, 1.0, 0.0]))
    x = np.cross(helper, z)
    x /= np.linalg.norm(x, axis=-1, keepdims=True)
    return np.stack([x, np.cross(z, x), z], axis=-1), 0.5 * (a + b)


class SelfJudge:
    """coal's clearance of every checked pair of ``robot``'s capsules."""

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        pairs = robot.self_pairs
        self.first, self.second = pairs.first, pairs.second
        caps = robot.capsules
        self.shapes = [coal.Capsule(c.radius, c.length) for c in caps]
        self.bound = np.array([0.5 * c.length + c.radius for c in caps])
        self.request = coal.DistanceRequest()

    def clearance(self, qs: NDArray[np.float64]) -> NDArray[np.float64]:
        """(K, P) clearance [m] of every checked pair at configurations qs (K, nq): coal's
        distance where the bounding spheres come within ``FAR``, else the gap between them
        (a lower bound, above FAR)."""
        a, b, _ = self.robot.segments_batch(qs)
        i, j = self.first, self.second
        R, mid = _frames(a, b)
        out = np.linalg.norm(mid[:, i] - mid[:, j], axis=2) - self.bound[i] - self.bound[j]
        T = coal.Transform3s
        for k, p in zip(*np.nonzero(out <= FAR), strict=True):
            ci, cj = int(i[p]), int(j[p])
            # a new result each time: a reused one keeps the smallest distance of earlier
            # calls (coal 3.0's clear() does not reset it)
            out[k, p] = coal.distance(self.shapes[ci], T(R[k, ci], mid[k, ci]),
                                      self.shapes[cj], T(R[k, cj], mid[k, cj]),
                                      self.request, coal.DistanceResult())
        return out

    def judge(self, t: NDArray[np.float64], qs: NDArray[np.float64], resolution: float
              ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(times (K,), clearance (K, P) on the collision-safe grid, clearance (T, P) at the
        control samples alone) for the run's samples t (T,), qs (T, nq)."""
        per = self.clearance(qs)
        if not per.shape[1] or len(qs) < 2:
            return t, per, per
        dq = np.abs(np.diff(qs, axis=0)).sum(axis=1)
        delta = 2.0 * self.robot.reach_bound() * dq  # (T - 1,) the pairs' relative motion
        close = np.any(per[:-1] + per[1:] <= delta[:, None], axis=1)
        ts, cs = [t], [per]
        model = self.robot.model
        for k in np.flatnonzero(close):
            n = min(MAX_SUBSTEPS, max(2, math.ceil(float(delta[k]) / resolution)))
            s = np.arange(1, n) / n
            qk = np.array([pin.interpolate(model, qs[k], qs[k + 1], float(si)) for si in s])
            ts.append(t[k] + s * (t[k + 1] - t[k]))
            cs.append(self.clearance(qk))
        tt = np.concatenate(ts)
        order = np.argsort(tt, kind="stable")
        return tt[order], np.concatenate(cs)[order], per
