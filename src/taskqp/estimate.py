"""Obstacle twists estimated from successive poses, for a loop that sees obstacles but not
their velocities (a camera, a motion-capture system).

    est = TwistEstimator(window=0.1)                 # made once
    # whenever a pose arrives (any rate, e.g. 30 Hz), with the time it was taken:
    est.observe("ball", t_seen, position, rotation)
    # every control cycle, before Controller.step:
    est.apply(world, t)                              # pose and twist at t, into the world

The twist is the slope of a least-squares line through the poses of the last ``window``
seconds: for the position, of p against t; for the rotation, of the rotation vectors
log(R_i R_last^T) (world frame) against t, which for a constant angular velocity ω lie on the
line ω (t_i - t_last). A constant twist is recovered exactly. Noise on the poses averages out
over the window: for N poses equally spaced by h with independent noise of standard deviation
σ on each coordinate, the slope's standard deviation is σ sqrt(12 / (N (N^2 - 1))) / h
(:func:`slope_noise`). An acceleration shows up late: the slope of a window is the velocity of
its middle, ``window / 2`` ago. :meth:`apply` predicts each pose from the last one seen to the
control time t at the estimated twist, so a pose seen late (a camera's delay) is carried to
where the obstacle is now. docs/moving-obstacles.md, "Twists from poses".
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .checks import numbers, real
from .errors import ConfigError
from .world import World, _rotation


@dataclass
class _Track:
    """The poses of one obstacle within the window: times (N,), positions, rotations; and
    the twist fitted to them (refitted when a pose arrives, not every control cycle)."""

    t: deque[float] = field(default_factory=deque)
    p: deque[NDArray[np.float64]] = field(default_factory=deque)
    R: deque[NDArray[np.float64]] = field(default_factory=deque)
    v: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    w: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))


class TwistEstimator:
    """Each obstacle's linear and angular velocity from its last poses (module docstring).

    Args:
        window: [s] the poses of the last ``window`` seconds (the newest included) enter the
            fit; longer averages more noise and lags more.
        max_age: [s] a pose older than this at :meth:`apply` is not extrapolated further: the
            obstacle is held where it was last seen with its twist (None: no limit).
    """

    def __init__(self, window: float = 0.1, max_age: float | None = 0.5) -> None:
        real("TwistEstimator.window", window, "a positive time window [s]", gt=0.0)
        if max_age is not None:
            real("TwistEstimator.max_age", max_age, "a positive age [s] or None", gt=0.0)
        self.window = float(window)
        self.max_age = None if max_age is None else float(max_age)
        self._tracks: dict[str, _Track] = {}

    def observe(self, name: str, t: float, position: ArrayLike,
                rotation: ArrayLike | None = None) -> None:
        """A pose of obstacle ``name`` taken at time t [s]: position (3,) [m], rotation (3, 3)
        (None: the identity). Times must increase per obstacle."""
        p = numbers(f"obstacle {name!r}.position", position, (3,))
        R = np.eye(3) if rotation is None else _rotation(f"obstacle {name!r}.rotation",
                                                          rotation)
        t = real(f"obstacle {name!r}.t", t, "a finite time [s]")
        tr = self._tracks.setdefault(name, _Track())
        if tr.t and t <= tr.t[-1]:
            raise ConfigError(f"obstacle {name!r}.t", t,
                              f"a time after the last pose's ({tr.t[-1]!r} s)")
        tr.t.append(float(t))
        tr.p.append(p)
        tr.R.append(R)
        while tr.t[0] < t - self.window - 1e-12:  # keep the window (the newest always)
            tr.t.popleft()
            tr.p.popleft()
            tr.R.popleft()
        tr.v, tr.w = _fit(tr)

    def twist(self, name: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(linear (3,) [m/s], angular (3,) [rad/s], world frame) of obstacle ``name`` from the
        poses in its window; zero from a single pose."""
        tr = self._track(name)
        return tr.v.copy(), tr.w.copy()

    def estimate(self, name: str, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                     NDArray[np.float64], NDArray[np.float64]]:
        """(position (3,), rotation (3, 3), linear (3,), angular (3,)) of obstacle ``name`` at
        time t [s]: the last pose seen, carried to t at the estimated twist (no further than
        ``max_age`` past the pose)."""
        tr = self._track(name)
        v, w = tr.v, tr.w
        age = t - tr.t[-1]
        if self.max_age is not None:
            age = min(age, self.max_age)
        age = max(age, 0.0)
        return (tr.p[-1] + v * age, pin.exp3(w * age) @ tr.R[-1], v.copy(), w.copy())

    def apply(self, world: World, t: float) -> None:
        """Every observed obstacle's :meth:`estimate` at time t into ``world``
        (:meth:`World.set_pose` with its twist)."""
        for name in self._tracks:
            p, R, v, w = self.estimate(name, t)
            world.set_pose(name, p, R, linear=v, angular=w)

    def _track(self, name: str) -> _Track:
        tr = self._tracks.get(name)
        if tr is None or not tr.t:
            raise ConfigError("obstacle", name, "an obstacle observed at least once ("
                              + (", ".join(self._tracks) or "none yet") + ")")
        return tr


def _fit(tr: _Track) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The least-squares slopes of a track's positions and rotation vectors
    log(R_i R_last^T) against time (module docstring); zero from a single pose."""
    if len(tr.t) < 2:
        return np.zeros(3), np.zeros(3)
    t = np.fromiter(tr.t, float, len(tr.t))
    dt = t - t.mean()
    den = float(dt @ dt)
    P = np.array(tr.p)
    R_last = tr.R[-1]
    phi = np.array([pin.log3(R @ R_last.T) for R in tr.R])  # (N, 3), world frame
    return dt @ (P - P.mean(axis=0)) / den, dt @ (phi - phi.mean(axis=0)) / den


def slope_noise(sigma: float, n: int, spacing: float) -> float:
    """The standard deviation of a least-squares slope through n >= 2 points equally spaced
    by ``spacing`` [s], each with independent noise of standard deviation sigma:
    sigma sqrt(12 / (n (n^2 - 1))) / spacing (the estimated velocity's noise per coordinate)."""
    return sigma * math.sqrt(12.0 / (n * (n * n - 1))) / spacing
