"""End-effector position tracking with feed-forward and error feedback (eqs. 12, 22, 24, 26)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..checks import real
from ..errors import ConfigError
from ..geometry.segment import (  # (kernels: the field's S at the end effector)
    _ball_bound_sq,
    _points,
)
from ..kernels import kernel
from .base import Task, TaskTerm
from .repulsion import DynamicRepulsion, _adjustment, _still

if TYPE_CHECKING:
    from ..state import CycleState


def _gain3(name: str, value: ArrayLike) -> NDArray[np.float64]:
    try:
        k = np.broadcast_to(np.asarray(value, dtype=float), (3,)).copy()
    except (TypeError, ValueError):
        raise ConfigError(name, value, "non-negative finite gains (one or three numbers)") \
            from None
    if not np.all(np.isfinite(k)) or np.any(k < 0):
        raise ConfigError(name, value, "non-negative finite gains (one or three numbers)")
    return k


@dataclass
class AdaptiveGain:
    """K_e = diag(k0 + k |e|) per axis (eq. 26 is k0 = 0; eq. 28 is k = (400, 400, 0),
    k0 = (0, 0, 1)).

    Attributes:
        k: (3,) gains on |e| [1/(m s)]: the adaptive, quadratic part K_e e = k |e| e.
        k0: (3,) constant gains [1/s].
    """

    k: NDArray[np.float64] = field(default_factory=lambda: np.array([400.0, 400.0, 0.0]))
    k0: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))

    def __post_init__(self) -> None:
        self.k = _gain3("AdaptiveGain.k", self.k)
        self.k0 = _gain3("AdaptiveGain.k0", self.k0)

    def diagonal(self, e: NDArray[np.float64]) -> NDArray[np.float64]:
        """(3,) diagonal of K_e for the error e (3,) [m]."""
        return self.k0 + self.k * np.abs(e)  # eq. 26


def constant_gain(k: float | ArrayLike) -> AdaptiveGain:
    """K_e = diag(k) [1/s]: the constant gain of classical closed-loop inverse kinematics."""
    return AdaptiveGain(k=np.zeros(3), k0=np.asarray(k, dtype=float))


@dataclass
class Tracking(Task):
    """Track the target with the end-effector position.

    Error e = x_ee - x_d (3,) [m] (the paper's eq. 24 with the opposite sign), Jacobian J_ee
    (eq. 12), and the desired end-effector velocity (eq. 22)

        x_ce = xd_dot + K_e (x_d - x_ee)  (+ Delta x_adj when ``repulsion`` is set: the coherent
        reading of eq. 25)

    Attributes:
        gain: the error gain K_e.
        repulsion: optional dynamic repulsive field added to the end-effector velocity; this
            task drives it (its nominal velocity xd_dot + K_e e is the field's v).
        max_feedback: cap on |K_e e| [m/s] (None: no cap). A large error (after going round
            an obstacle) then returns at a bounded speed instead of saturating the joints.
        weight: weight inside its priority level.
    """

    gain: AdaptiveGain = field(default_factory=lambda: constant_gain(50.0))
    repulsion: DynamicRepulsion | None = None
    max_feedback: float | None = None
    weight: float = 1.0
    trusted = True
    pair_reach = -math.inf  # never reads state.pairs

    def __post_init__(self) -> None:
        if self.max_feedback is not None:
            real("Tracking.max_feedback", self.max_feedback, "a speed > 0 [m/s] or None", gt=0.0,
                 finite=False)
        if not isinstance(self.gain, AdaptiveGain):
            raise ConfigError("Tracking.gain", self.gain, "an AdaptiveGain (or constant_gain(k))")
        if self.repulsion is not None and self.repulsion.drive is None:
            self.repulsion.drive = self
        self._nominal_key = object()  # the memo's key of this task's nominal velocity

    def compute(self, state: CycleState) -> TaskTerm:
        """The rows of the base's methods (eqs. 12, 22, 24, 26 and the field's eq. 20) in one
        kernel, :func:`_rows`: for this class itself outside a strict controller, with no
        field or a field this task drives at its nominal velocity. Anything else (a
        subclass, whose methods may differ; a field that reads the measured velocity, or that
        another task asked first this cycle) takes the base's methods, which are its twin
        (tests/tasks/test_tracking.py)."""
        rep = self.repulsion
        if type(self) is not Tracking or state.read_only:
            return super().compute(state)
        cap = math.inf if self.max_feedback is None else float(self.max_feedback)
        if rep is None:
            # b is the nominal velocity itself, as the base's rows share one array for both
            b = _rows(state.x_ee, state.x_d, state.xd_dot, self.gain.k0, self.gain.k, cap)
            state.memo(self._nominal_key, lambda s: b)
            return TaskTerm(state.J_ee, b, b_ff=state.xd_dot)
        w = state.world
        if (type(rep) is not DynamicRepulsion or rep.velocity != "command" or rep.drive is not self
                or len(w) == 0 or state.memoized(rep) is not None):
            return super().compute(state)
        f = state.field
        link = state.n_links - 1  # the end effector inflated by the last link's radius
        lin, ang = (w.linear, w.angular) if rep.relative or not w.moving else _still(len(w))
        b, nominal, adj = _rows_field(
            state.x_ee, state.x_d, state.xd_dot, self.gain.k0, self.gain.k, cap, w.center,
            w.rotation, w.aligned, f.H, f.W, f.expo, f.quadric, float(state.reach), f.ball,
            f.power, link, lin, ang, float(rep.beta), float(rep.threshold), float(rep.min_S),
            rep.cutoff == "smooth", float(rep.scale), float(rep.max_speed))
        state.memo(self._nominal_key, lambda s: nominal)
        state.memo(rep, lambda s: adj)
        return TaskTerm(state.J_ee, b, b_ff=state.xd_dot)

    def compute_error(self, state: CycleState) -> NDArray[np.float64]:
        return state.x_ee - state.x_d

    def compute_jacobian(self, state: CycleState) -> NDArray[np.float64]:
        return state.J_ee  # eq. 12: x_dot = J q_dot

    def compute_feedforward(self, state: CycleState) -> NDArray[np.float64]:
        return state.xd_dot

    def compute_feedback(self, state: CycleState, error: NDArray[np.float64]
                         ) -> NDArray[np.float64]:
        """K_e (x_d - x_ee) (3,) [m/s] (eqs. 24, 26), capped at ``max_feedback``."""
        cap = math.inf if self.max_feedback is None else float(self.max_feedback)
        return _feedback(error, self.gain.k0, self.gain.k, cap)

    def compute_adjustment(self, state: CycleState, nominal: NDArray[np.float64]
                           ) -> NDArray[np.float64] | None:
        # this cycle's nominal velocity, for whoever else asks (a field this task drives)
        state.memo(self._nominal_key, lambda s: nominal)
        if self.repulsion is None:
            return None
        return self.repulsion.adjustment(state, nominal)  # eq. 20 at the end effector

    def nominal(self, state: CycleState) -> NDArray[np.float64]:
        """xd_dot + K_e e (3,) [m/s]: the nominal end-effector velocity (eq. 22), computed
        once a cycle (by this task's rows when they were made first)."""
        return state.memo(self._nominal_key, lambda s: s.xd_dot + self.compute_feedback(
            s, self.compute_error(s)))


@kernel
def _feedback(e, k0, k, cap):
    """K_e (-e) with K_e = diag(k0 + k |e|) (eqs. 24, 26) for e = x_ee - x_d, |K_e e| capped
    at cap."""
    fb = np.empty(3)
    n2 = 0.0
    for i in range(3):
        ep = -e[i]  # eq. 24: x_d - x_ee
        fb[i] = (k0[i] + k[i] * abs(ep)) * ep  # eq. 26
        n2 += fb[i] * fb[i]
    if n2 > cap * cap:
        scale = cap / math.sqrt(n2)
        for i in range(3):
            fb[i] *= scale
    return fb


@kernel
def _rows(x_ee, x_d, xd_dot, k0, k, cap):
    """b (3,) [m/s] of Tracking without a field: the nominal velocity xd_dot + K_e (x_d -
    x_ee) (eq. 22, K_e of eq. 26, capped at cap)."""
    return xd_dot + _feedback(x_ee - x_d, k0, k, cap)


#: the obstacle count above which _rows_field leaves the far ones out; below it, searching
#: them all is cheap, and copying the near ones' rows of eleven arrays saves little (a
#: judgement, not a measured crossover)
GATHER_FROM = 32


@kernel
def _rows_field(x_ee, x_d, xd_dot, k0, k, cap, center, rotation, aligned, H, W, expo,
                quadric, reach, ball, power, link, linear, angular, beta, threshold, min_S,
                smooth, scale, max_speed):
    """(b, nominal, Delta x_adj) (3,) [m/s] of Tracking with the field it drives: nominal =
    xd_dot + K_e (x_d - x_ee) (eq. 22), the field's adjustment at the end effector at that
    velocity (eq. 20: S and dS/dx there of every obstacle inflated by link ``link``'s radius,
    as CycleState.ee_pseudo_distance, then DynamicRepulsion's _adjustment), b = their sum.

    Among more than GATHER_FROM obstacles, one whose ball bound (segment._ball_bound_sq) at the
    end effector is at least both ``reach`` and ``threshold`` is left out: its S there would
    be that bound, where the field is 0. The rest are few, and only they are searched."""
    nominal = xd_dot + _feedback(x_ee - x_d, k0, k, cap)
    x = np.empty((1, 3))
    for i in range(3):
        x[0, i] = x_ee[i]
    n_obs = center.shape[0]
    n = n_obs
    # (made before the branch: a variable numba sees defined in one branch only made this
    # loop several times slower)
    near = np.empty(n_obs, dtype=np.int64)
    if n_obs > GATHER_FROM:
        cut = max(reach, threshold)
        n = 0
        for o in range(n_obs):
            r0, r1, r2 = x_ee[0] - center[o, 0], x_ee[1] - center[o, 1], x_ee[2] - center[o, 2]
            rho = ball[link, o]
            bound = _ball_bound_sq(r0 * r0 + r1 * r1 + r2 * r2, 1.0 / (rho * rho), power[o])
            if not bound >= cut:  # (NaN kept: the field then skips it, as it would)
                near[n] = o
                n += 1
    if n == n_obs:  # every obstacle: the world's own arrays
        S, grad = _points(x, center, rotation, aligned, H[link], W[link], expo, quadric, reach,
                          ball[link], power)
        adj = _adjustment(x_ee, nominal, S[0], grad[0], center, linear, angular, beta,
                          threshold, min_S, smooth, scale, max_speed)
        return nominal + adj, nominal, adj
    if n == 0:  # no obstacle near the end effector: no field
        adj = np.zeros(3)
        return nominal + adj, nominal, adj
    # the near ones' rows of every array (loops: numba's fancy indexing is slow to compile)
    c_n, R_n, al_n = np.empty((n, 3)), np.empty((n, 3, 3)), np.empty(n, dtype=np.bool_)
    H_n, W_n, e_n = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    q_n, b_n, p_n = np.empty(n, dtype=np.bool_), np.empty(n), np.empty(n)
    lin_n, ang_n = np.empty((n, 3)), np.empty((n, 3))
    for j in range(n):
        o = near[j]
        al_n[j], q_n[j], b_n[j], p_n[j] = aligned[o], quadric[o], ball[link, o], power[o]
        for i in range(3):
            c_n[j, i], H_n[j, i], W_n[j, i] = center[o, i], H[link, o, i], W[link, o, i]
            e_n[j, i], lin_n[j, i], ang_n[j, i] = expo[o, i], linear[o, i], angular[o, i]
            for m in range(3):
                R_n[j, i, m] = rotation[o, i, m]
    S, grad = _points(x, c_n, R_n, al_n, H_n, W_n, e_n, q_n, reach, b_n, p_n)
    adj = _adjustment(x_ee, nominal, S[0], grad[0], c_n, lin_n, ang_n, beta, threshold, min_S,
                      smooth, scale, max_speed)
    return nominal + adj, nominal, adj
