"""The world the controller sees: obstacles by name, each with a pose and a twist.

A :class:`World` is made once from the obstacles' shapes and keeps their poses and twists in
arrays that the distance kernels read directly: :meth:`World.set_pose` writes into those
arrays in place, so moving an obstacle between two cycles rebuilds nothing. The shapes (semi-
axes, exponents, inflation) are fixed for the world's life; the pose of each
:class:`~taskqp.geometry.Hyperquadric` given at construction is its initial pose.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .checks import numbers
from .errors import ConfigError
from .geometry.hyperquadric import Hyperquadric

_EYE = np.eye(3)


def _rotation(field: str, value: ArrayLike) -> NDArray[np.float64]:
    R = numbers(field, value, (3, 3))
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
        raise ConfigError(field, value, "a 3x3 rotation matrix")
    return R


class World:
    """Obstacles by name; their poses and twists change between cycles, their shapes never.

    Attributes (read by the kernels; change them only through :meth:`set_pose`):
        center: (O, 3) obstacle centres in the world frame [m].
        rotation: (O, 3, 3) obstacle orientations (obstacle frame in the world frame).
        aligned: (O,) whether an obstacle's frame is the world's (the kernels skip rotations).
        linear: (O, 3) linear velocity of each centre [m/s].
        angular: (O, 3) angular velocity of each obstacle in the world frame [rad/s].
        moving: whether any obstacle has a non-zero twist (the barriers then add dS/dt).
    """

    def __init__(self, obstacles: Sequence[Hyperquadric] = ()) -> None:
        obstacles = list(obstacles)
        for i, o in enumerate(obstacles):
            if not isinstance(o, Hyperquadric):
                raise ConfigError(f"obstacles[{i}]", o, "a taskqp obstacle (sphere, ellipsoid, "
                                  "Hyperquadric)")
        names = [o.name for o in obstacles]
        if len(set(names)) != len(names):
            raise ConfigError("obstacles", names, "distinct obstacle names")
        self._shapes = obstacles
        #: the obstacles as given at construction (their initial poses); do not change
        self.shapes: list[Hyperquadric] = obstacles
        self.names: tuple[str, ...] = tuple(names)
        self._index = {n: i for i, n in enumerate(names)}
        n_obs = len(obstacles)
        self.center = np.zeros((n_obs, 3))
        self.rotation = np.tile(np.eye(3), (n_obs, 1, 1))
        self.aligned = np.ones(n_obs, dtype=np.bool_)
        self.linear = np.zeros((n_obs, 3))
        self.angular = np.zeros((n_obs, 3))
        self.moving = False  # whether any obstacle has a non-zero twist
        for i, o in enumerate(obstacles):
            self._write(i, o.center, o.rotation)

    def __len__(self) -> int:
        return len(self.names)

    def __iter__(self) -> Iterator[Hyperquadric]:
        return iter(self.obstacles)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def index(self, name: str) -> int:
        """Position of obstacle ``name`` in the arrays."""
        try:
            return self._index[name]
        except KeyError:
            raise ConfigError("obstacle", name, "one of: " + (", ".join(self.names) or
                                                               "(this world has none)")) from None


    @property
    def obstacles(self) -> list[Hyperquadric]:
        """The obstacles at their current poses (new objects; not for the per-cycle path)."""
        return [dataclasses.replace(o, center=self.center[i].copy(),
                                    rotation=self.rotation[i].copy())
                for i, o in enumerate(self._shapes)]

    def pose(self, name: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(position (3,) [m], rotation (3, 3)) of obstacle ``name``, copies."""
        i = self.index(name)
        return self.center[i].copy(), self.rotation[i].copy()

    def set_pose(
        self,
        name: str,
        position: ArrayLike,
        rotation: ArrayLike | None = None,
        *,
        linear: ArrayLike | None = None,
        angular: ArrayLike | None = None,
    ) -> None:
        """Move obstacle ``name`` to ``position`` (3,) [m] and, if given, ``rotation`` (3, 3);
        ``linear`` (3,) [m/s] and ``angular`` (3,) [rad/s] set its twist (kept as they are
        when not given). Written in place: nothing is rebuilt."""
        i = self.index(name)
        p = numbers(f"obstacle {name!r}.position", position, (3,))
        R = None if rotation is None else _rotation(f"obstacle {name!r}.rotation", rotation)
        if linear is not None:
            self.linear[i] = numbers(f"obstacle {name!r}.linear", linear, (3,))
        if angular is not None:
            self.angular[i] = numbers(f"obstacle {name!r}.angular", angular, (3,))
        if linear is not None or angular is not None:
            self.moving = bool(np.any(self.linear) or np.any(self.angular))
        self._write(i, p, R)

    def _write(self, i: int, p: NDArray[np.float64], R: NDArray[np.float64] | None) -> None:
        self.center[i] = p
        if R is not None:
            self.rotation[i] = R
            self.aligned[i] = bool(np.all(R == _EYE))
