"""Pseudo-distance constraint -S(q) + d^2 <= 0 for every link-obstacle pair (eq. 11).

Each cycle the constraint is linearised as a discrete-time barrier on h = S - d^2: requiring
h(q_{k+1}) >= (1 - gamma) h(q_k) with h(q_{k+1}) ~ h(q_k) + dt dS/dq q_dot gives

    -dS/dq q_dot <= (gamma / dt) (S - d^2),    gamma = min(1, gain * dt),

one row per pair whose S is below ``activation`` (the nearest ``max_pairs`` of them).
dS/dq = grad S^T J_p at the pair's closest point (envelope theorem, see geometry.segment).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from ..frame import Frame
from .base import Constraint


@dataclass
class PseudoDistance(Constraint):
    """Keep every link at pseudo-distance S >= ``bound`` from every obstacle (eq. 11).

    Attributes:
        bound: d^2 of eq. 11, the smallest S allowed (0 is contact).
        activation: pairs with S below this get a row; farther pairs never reach the QP.
        gain: barrier rate [1/s]; gamma = min(1, gain * dt).
        max_pairs: most rows per cycle (the nearest pairs).
    """

    bound: float = 0.2
    activation: float = 3.0
    gain: float = 50.0
    max_pairs: int = 8

    def __post_init__(self) -> None:
        if not np.isfinite(self.bound):
            raise ConfigError("PseudoDistance.bound", self.bound, "a finite S")
        if not self.activation > self.bound:
            raise ConfigError("PseudoDistance.activation", self.activation,
                              f"an S above bound = {self.bound}")
        if not self.gain > 0:
            raise ConfigError("PseudoDistance.gain", self.gain, "a positive rate [1/s]")
        if not self.max_pairs >= 1:
            raise ConfigError("PseudoDistance.max_pairs", self.max_pairs, "an integer >= 1")

    def max_rows(self, frame: Frame) -> int:
        return min(self.max_pairs, frame.n_links * frame.n_obstacles)

    def rows(self, frame: Frame) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        S = frame.pairs.S
        links, obs = np.nonzero(S < self.activation)
        if len(links) > self.max_pairs:
            keep = np.argpartition(S[links, obs], self.max_pairs - 1)[: self.max_pairs]
            links, obs = links[keep], obs[keep]
        if len(links) == 0:
            return np.zeros((0, frame.robot.nv)), np.zeros(0)
        gamma = min(1.0, self.gain * frame.dt)
        G = -frame.pair_gradient_rows(links, obs)  # -dS/dq
        h = gamma / frame.dt * (S[links, obs] - self.bound)  # eq. 11 as a barrier
        # a link no joint moves (a robot's base) cannot change its S: its row would only
        # make the QP infeasible
        moving = np.einsum("ij,ij->i", G, G) > 1e-24
        if not np.all(moving):
            G, h = G[moving], h[moving]
        return G, h
