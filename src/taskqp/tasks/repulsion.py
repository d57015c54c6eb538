"""Dynamic repulsive field on the end effector (eqs. 17-20).

This is the dynamic potential of Park et al. (2008) / Hoffmann et al. (2009) with the
pseudo-distance in place of the distance:

    U = (-cos theta)^beta |v| g(S)   for theta in (pi/2, pi], else 0          # eq. 17
    F = -grad_x U                                                            # eq. 18
    cos theta = v . x / (|v| |x|),  x = x_ee - c                             # eq. 19

with g(S) = 1/S as printed (``cutoff="hard"``: the field jumps to zero at the threshold) or
g(S) = 1/S - 1/S_th (``cutoff="smooth"``, the default: continuous at the threshold, like the
classical field of eq. 15).

Among moving obstacles, v is the end effector's velocity relative to each obstacle o
(``relative=True``, the default): v_o = v - (v_c + w x (x - c)), the obstacle's own velocity at
the point x (its centre's v_c and angular w, the world's twist). The paper's v, the absolute
velocity, calls an end effector at rest "not approaching" while an obstacle runs into it, and
one that moves along with an obstacle "approaching" it; with the relative velocity, theta
of eq. 19 is the angle at which the two close in. In a still world the two are the same. In
eq. 18 the relative velocity is held fixed, as eq. 18 holds v (its dependence on x through
w x (x - c) is left out). docs/moving-obstacles.md says why.

The velocity adjustment is Delta x_adj = scale * F, summed over obstacles and capped at
``max_speed``; it is added to the end-effector reference (coherent reading) or to the avoidance
velocity x0_dot (eq. 20 as printed), by the task that owns it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from dataclasses import field as dataclass_field
from typing import TYPE_CHECKING, Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from ..checks import real
from ..errors import ConfigError
from ..kernels import kernel

if TYPE_CHECKING:
    from ..state import CycleState


class Driver(Protocol):
    """What drives the field: anything with a nominal end-effector velocity."""

    def nominal(self, state: CycleState) -> NDArray[np.float64]: ...


@dataclass
class DynamicRepulsion:
    """Velocity adjustment Delta x_adj from the dynamic repulsive field.

    Attributes:
        beta: exponent on -cos(theta) (eq. 17), >= 1.
        scale: gain [m] from F [1/s] to Delta x_adj [m/s].
        threshold: pseudo-distance S_p at and beyond which the field is zero.
        cutoff: ``"smooth"`` (g = 1/S - 1/S_th) or ``"hard"`` (g = 1/S, eq. 17 as printed).
        velocity: which v drives the field: ``"command"`` (x_d_dot + K_e e, default) or
            ``"measured"`` (the end effector's velocity under the previous command; it feeds
            Delta x_adj back on itself and chatters).
        max_speed: cap on |Delta x_adj| [m/s].
        min_S: floor on S_p in the field (keeps it finite inside an obstacle).
        relative: drive the field by the velocity relative to each obstacle (module
            docstring); False: by the end effector's own velocity, as printed.
        drive: the task whose nominal end-effector velocity is the field's ``"command"``
            velocity (a :class:`~taskqp.tasks.Tracking` sets itself when it owns the field;
            eq. 25 as printed gives its tracking task here). None: the reference velocity.
    """

    beta: float = 2.0
    scale: float = 0.05
    threshold: float = 3.0
    cutoff: Literal["smooth", "hard"] = "smooth"
    velocity: Literal["command", "measured"] = "command"
    max_speed: float = 0.5
    min_S: float = 0.05
    relative: bool = True
    drive: Driver | None = dataclass_field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        real("DynamicRepulsion.beta", self.beta, "a finite number >= 1", ge=1.0)
        real("DynamicRepulsion.threshold", self.threshold, "a positive S", gt=0.0, finite=False)
        real("DynamicRepulsion.scale", self.scale, "a finite gain >= 0 [m]", ge=0.0)
        real("DynamicRepulsion.max_speed", self.max_speed, "a speed > 0 [m/s]", gt=0.0,
             finite=False)
        real("DynamicRepulsion.min_S", self.min_S, "a finite S > 0", gt=0.0)
        if self.cutoff not in ("smooth", "hard"):
            raise ConfigError("DynamicRepulsion.cutoff", self.cutoff, "'smooth' or 'hard'")
        if self.velocity not in ("command", "measured"):
            raise ConfigError("DynamicRepulsion.velocity", self.velocity,
                              "'command' or 'measured'")
        if not isinstance(self.relative, (bool, np.bool_)):
            raise ConfigError("DynamicRepulsion.relative", self.relative, "True or False")

    def field(
        self,
        x: NDArray[np.float64],
        v: NDArray[np.float64],
        S: NDArray[np.float64],
        grad_S: NDArray[np.float64],
        centers: NDArray[np.float64],
        linear: NDArray[np.float64] | None = None,
        angular: NDArray[np.float64] | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Potential U (O,) and force F (O, 3) [1/s] per obstacle at point x (3,), velocity v
        (3,) [m/s], the obstacles moving at their twists linear, angular (O, 3) (None: still)."""
        c = np.ascontiguousarray(centers, dtype=np.float64).reshape(-1, 3)
        still = np.zeros_like(c)
        return _field(np.ascontiguousarray(x, dtype=np.float64),
                      np.ascontiguousarray(v, dtype=np.float64),
                      np.ascontiguousarray(S, dtype=np.float64),
                      np.ascontiguousarray(grad_S, dtype=np.float64).reshape(-1, 3), c,
                      still if linear is None else np.ascontiguousarray(linear, float),
                      still if angular is None else np.ascontiguousarray(angular, float),
                      float(self.beta), float(self.threshold), float(self.min_S),
                      self.cutoff == "smooth")

    def adjustment(self, state: CycleState, v_command: NDArray[np.float64] | None = None
                   ) -> NDArray[np.float64]:
        """Delta x_adj (3,) [m/s] at the state's end effector, computed once a cycle (this
        object owns it; every task that uses the field gets the same value). The field's
        velocity is the drive's nominal command (``v_command`` when the drive itself asks),
        the reference velocity when there is no drive, or the measured end-effector velocity
        with ``velocity="measured"``."""
        return state.memo(self, lambda s: self._compute(s, v_command))

    def _compute(self, state: CycleState, v_command: NDArray[np.float64] | None
                 ) -> NDArray[np.float64]:
        if state.n_obstacles == 0:
            return np.zeros(3)
        S, grad = state.ee_pseudo_distance()
        if self.velocity == "measured":
            v = state.J_ee @ state.qdot
        elif v_command is not None:
            v = v_command
        elif self.drive is not None:
            v = self.drive.nominal(state)
        else:
            v = state.xd_dot
        w = state.world
        # relative to each obstacle's twist; a still world's twists are zero already, and the
        # printed field (relative=False) among moving obstacles takes zero twists
        lin, ang = (w.linear, w.angular) if self.relative or not w.moving else _still(len(w))
        return _adjustment(state.x_ee, v, S, grad, w.center, lin, ang, float(self.beta),
                           float(self.threshold), float(self.min_S), self.cutoff == "smooth",
                           float(self.scale), float(self.max_speed))

    @property
    def activation_zone(self) -> float:
        """The S below which this field acts."""
        return float(self.threshold)


@kernel
def _field(x, v, S, grad_S, centers, linear, angular, beta, threshold, min_S, smooth):
    """U (O,), F (O, 3) of eqs. 17-19, one obstacle at a time (see DynamicRepulsion.field),
    with v relative to obstacle o: v - (linear_o + angular_o x (x - c_o))."""
    n_obs = S.shape[0]
    U = np.zeros(n_obs)
    F = np.zeros((n_obs, 3))
    for o in range(n_obs):
        s = S[o]
        if not s < threshold:
            continue  # outside the zone (or NaN): no field
        r0, r1, r2 = x[0] - centers[o, 0], x[1] - centers[o, 1], x[2] - centers[o, 2]
        w0, w1, w2 = angular[o, 0], angular[o, 1], angular[o, 2]
        u0 = v[0] - (linear[o, 0] + w1 * r2 - w2 * r1)  # relative to the obstacle's point
        u1 = v[1] - (linear[o, 1] + w2 * r0 - w0 * r2)
        u2 = v[2] - (linear[o, 2] + w0 * r1 - w1 * r0)
        speed = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
        if speed == 0.0:
            continue
        dist = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)  # eq. 19: x relative to the obstacle
        cos = (r0 * u0 + r1 * u1 + r2 * u2) / (speed * dist)  # eq. 19
        if not cos < 0.0:
            continue  # theta in [0, pi/2]: moving away
        sc = max(s, min_S)
        g = 1.0 / sc - 1.0 / threshold if smooth else 1.0 / sc
        dg = -1.0 / (sc * sc) if s > min_S else 0.0  # g'(S); constant below the floor
        mc = -cos
        mcb = mc**beta
        U[o] = mcb * speed * g  # eq. 17
        # eq. 18: F = -dU/dx = beta (-c)^(beta-1) |v| g grad(c) - (-c)^beta |v| g'(S) grad(S),
        # the relative velocity held fixed (module docstring)
        a = beta * mc ** (beta - 1.0) * speed * g
        b = mcb * speed * dg
        for i, (ri, ui) in enumerate(((r0, u0), (r1, u1), (r2, u2))):
            grad_cos = ui / (speed * dist) - cos * ri / (dist * dist)
            F[o, i] = a * grad_cos - b * grad_S[o, i]
    return U, F


_STILL: dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}


def _still(n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Zero twists (n, 3), made once per obstacle count (never written; writable, so that
    the kernel needs no read-only specialisation)."""
    got = _STILL.get(n)
    if got is None:
        z = np.zeros((n, 3))
        got = _STILL[n] = (z, z)
    return got


@kernel
def _adjustment(x, v, S, grad_S, centers, linear, angular, beta, threshold, min_S, smooth,
                scale, max_speed):
    """Delta x_adj = scale * sum of F over obstacles (3,), capped at max_speed [m/s]; v
    relative to each obstacle's twist linear, angular (O, 3)."""
    _, F = _field(x, v, S, grad_S, centers, linear, angular, beta, threshold, min_S, smooth)
    dx = np.zeros(3)
    for o in range(F.shape[0]):
        for i in range(3):
            dx[i] += scale * F[o, i]
    n = math.sqrt(dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2])
    if n > max_speed:
        for i in range(3):
            dx[i] *= max_speed / n
    return dx
