"""Hyperquadric obstacles and their pseudo-distance (eqs. 1-2).

A hyperquadric in its own frame (centre c, rotation R: local -> world) is the set F(u) <= 1 with

    F(u) = |u1/h1|^(2m) + |u2/h2|^(2n) + |u3/h3|^(2p),   u = R^T (x - c)            # eq. 1

and its pseudo-distance is

    S(x) = F(u)^(1 / max(m, n, p)) - 1,

S < 0 inside, S = 0 on the surface, S > 0 outside. For spheres and ellipsoids (m = n = p = 1)
this is eq. 1 exactly: S = F - 1, and a sphere of radius r_obs seen by a link of radius r_i is
h = R_s = r_obs + r_i (eq. 2). For higher exponents eq. 1's F - 1 grows like |u|^(2m): with
m = 50 a point 10 % outside the surface has F - 1 = 1.4e4, a barrier on it lets the arm close in
at a speed that its linearisation cannot stop within a cycle, and far points overflow. The root
F^(1/m) grows like |u|^2 whatever m, as a sphere's S does; it is what the controller's barrier,
thresholds and repulsive field read, so that "S >= 0.2" means the same scaling margin for a box
as for a sphere (docs/geometry.md). The level sets, the minimiser along a segment and the
direction of the gradient are those of eq. 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..checks import numbers, real
from ..errors import ConfigError

Inflation = Literal["scaled", "axes"]

# The largest exponent accepted: the controller keeps its margin up to it, one test per decade
# (tests/test_exponents.py). A box's corner is then rounded by 1 - 3^(-1/(2m)) = 5e-5 of its
# half-size; larger exponents would change nothing a user can see.
MAX_EXPONENT = 1e4


def _vec3(name: str, value: ArrayLike) -> NDArray[np.float64]:
    return numbers(name, value, (3,))


@dataclass(frozen=True)
class Hyperquadric:
    """One obstacle: a hyperquadric surface (eq. 1).

    Attributes:
        name: label used in metrics and the recording.
        center: (3,) centre in the world frame [m].
        semi_axes: (3,) h1, h2, h3 [m], > 0.
        exponents: (3,) m, n, p in [1, 1e4] (1, 1, 1 is an ellipsoid; large values approach a
            box).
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
        if np.any(e < 1) or np.any(e > MAX_EXPONENT):
            raise ConfigError(f"{p}.exponents", self.exponents,
                              f"exponents m, n, p in [1, {MAX_EXPONENT:g}] (1: an ellipsoid; "
                              f"{MAX_EXPONENT:g}: a box to 5e-5 of its size)")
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
        """S at points x (..., 3) for a body of ``radius`` [m]; shape (...)."""
        return self._log_terms(x, radius)[0]

    def gradient(self, x: ArrayLike, radius: float = 0.0) -> NDArray[np.float64]:
        """dS/dx at points x (..., 3) [1/m]; shape (..., 3)."""
        _, log_f, log_a, h, u = self._log_terms(x, radius)
        emax = float(self.exponents.max())
        e2 = 2.0 * self.exponents
        with np.errstate(divide="ignore", invalid="ignore"):
            g = (e2 / emax) * np.exp(log_f[..., None] * (1.0 / emax - 1.0)
                                     + (e2 - 1.0) * log_a) * np.sign(u) / h
        g = np.where(np.isfinite(log_a), g, 0.0)
        return np.where(np.isfinite(log_f)[..., None], g, 0.0) @ self.rotation.T

    def _log_terms(self, x: ArrayLike, radius: float
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                              NDArray[np.float64], NDArray[np.float64]]:
        """S, log F, log |u/h| (..., 3), the inflated axes and u = R^T (x - c) (..., 3),
        through logarithms (no overflow for steep shapes and far points)."""
        u = (np.asarray(x, float) - self.center) @ self.rotation
        h = self.inflated_axes(radius)
        with np.errstate(divide="ignore"):
            log_a = np.log(np.abs(u / h))
        terms = 2.0 * self.exponents * log_a
        top = terms.max(axis=-1)
        safe = np.where(np.isfinite(top), top, 0.0)
        with np.errstate(divide="ignore"):
            log_f = safe + np.log(np.exp(terms - safe[..., None]).sum(axis=-1))
        log_f = np.where(np.isfinite(top), log_f, -np.inf)
        S = np.exp(log_f / float(self.exponents.max())) - 1.0
        return S, log_f, log_a, h, u
