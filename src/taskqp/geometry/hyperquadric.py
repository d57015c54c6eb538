"""Hyperquadric obstacles and their pseudo-distance (eqs. 1-2).

A hyperquadric in its own frame (centre c, rotation R: local -> world) is

    S(x) = |u1/h1|^(2m) + |u2/h2|^(2n) + |u3/h3|^(2p) - 1,   u = R^T (x - c)      # eq. 1

S < 0 inside, S = 0 on the surface, S > 0 outside. A sphere of radius r_obs seen by a link of
radius r_i is the case m = n = p = 1, h = R_s = r_obs + r_i (eq. 2).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..checks import numbers, real
from ..errors import ConfigError

Inflation = Literal["scaled", "axes"]


def _vec3(name: str, value: ArrayLike) -> NDArray[np.float64]:
    return numbers(name, value, (3,))


@dataclass(frozen=True)
class Hyperquadric:
    """One obstacle: a hyperquadric surface (eq. 1).

    Attributes:
        name: label used in metrics and the recording.
        center: (3,) centre in the world frame [m].
        semi_axes: (3,) h1, h2, h3 [m], > 0.
        exponents: (3,) m, n, p >= 1 (1, 1, 1 is an ellipsoid; large values approach a box).
        rotation: (3, 3) orientation of the obstacle frame in the world frame.
        inflation: how a link radius r enlarges the obstacle. ``"scaled"`` (default) scales the
            shape about its centre by 1 + r / min(h): it contains the Minkowski sum with a ball
            of radius r for every convex hyperquadric, so S > 0 stays a safe test. ``"axes"``
            adds r to each semi-axis: exact for spheres (eq. 2, R_s = r_obs + r_i), but for an
            elongated ellipsoid it misses part of the Minkowski sum (see docs/paper-notes.md).
            Both are identical for spheres.
    """

    name: str
    center: NDArray[np.float64]
    semi_axes: NDArray[np.float64]
    exponents: NDArray[np.float64] = field(default_factory=lambda: np.ones(3))
    rotation: NDArray[np.float64] = field(default_factory=lambda: np.eye(3))
    inflation: Inflation = "scaled"

    def __post_init__(self) -> None:
        p = f"obstacle {self.name!r}"
        object.__setattr__(self, "center", _vec3(f"{p}.center", self.center))
        h = _vec3(f"{p}.semi_axes", self.semi_axes)
        if np.any(h <= 0):
            raise ConfigError(f"{p}.semi_axes", self.semi_axes, "positive lengths in metres")
        object.__setattr__(self, "semi_axes", h)
        e = _vec3(f"{p}.exponents", self.exponents)
        if np.any(e < 1):
            raise ConfigError(f"{p}.exponents", self.exponents, "exponents m, n, p >= 1")
        object.__setattr__(self, "exponents", e)
        rot = np.asarray(self.rotation, dtype=float)
        if rot.shape != (3, 3) or not np.allclose(rot @ rot.T, np.eye(3), atol=1e-9) or (
            np.linalg.det(rot) < 0
        ):
            raise ConfigError(f"{p}.rotation", self.rotation, "a 3x3 rotation matrix")
        object.__setattr__(self, "rotation", rot)
        if self.inflation not in ("scaled", "axes"):
            raise ConfigError(f"{p}.inflation", self.inflation, "'scaled' or 'axes'")

    @classmethod
    def sphere(cls, name: str, center: ArrayLike, radius: float) -> Hyperquadric:
        """A sphere of ``radius`` [m] (eq. 2 before inflation)."""
        r = real(f"obstacle {name!r}.radius", radius, "a positive radius in metres", gt=0.0)
        return cls(name, _vec3(f"obstacle {name!r}.center", center), np.full(3, r))

    @classmethod
    def ellipsoid(
        cls, name: str, center: ArrayLike, semi_axes: ArrayLike, rotation: ArrayLike | None = None
    ) -> Hyperquadric:
        return cls(
            name,
            np.asarray(center, float),
            np.asarray(semi_axes, float),
            rotation=np.eye(3) if rotation is None else np.asarray(rotation, float),
        )

    @property
    def is_sphere(self) -> bool:
        return bool(np.all(self.exponents == 1) and np.ptp(self.semi_axes) == 0)

    @property
    def is_quadric(self) -> bool:
        return bool(np.all(self.exponents == 1))

    def inflated_axes(self, radius: float | NDArray[np.float64]) -> NDArray[np.float64]:
        """Semi-axes (..., 3) after inflation by a link radius (eq. 2: R_s = r_obs + r_i)."""
        r = np.asarray(radius, dtype=float)[..., None]
        if self.inflation == "axes":
            return self.semi_axes + r
        return self.semi_axes * (1.0 + r / self.semi_axes.min())

    def pseudo_distance(self, x: ArrayLike, radius: float = 0.0) -> NDArray[np.float64]:
        """S at points x (..., 3) for a body of ``radius`` [m] (eq. 1); shape (...)."""
        u = (np.asarray(x, float) - self.center) @ self.rotation
        s = np.abs(u / self.inflated_axes(radius))
        return np.sum(s ** (2.0 * self.exponents), axis=-1) - 1.0

    def gradient(self, x: ArrayLike, radius: float = 0.0) -> NDArray[np.float64]:
        """dS/dx at points x (..., 3) [1/m]; shape (..., 3)."""
        u = (np.asarray(x, float) - self.center) @ self.rotation
        h = self.inflated_axes(radius)
        s = u / h
        e2 = 2.0 * self.exponents
        g_local = e2 * np.abs(s) ** (e2 - 1.0) * np.sign(s) / h
        return g_local @ self.rotation.T
