"""Which of a robot's capsule pairs may touch: the pairs self-collision checks.

A pair (i, j) of capsules is left out when

1. both move with the same joint: nothing moves them apart or together;
2. they are neighbours: no joint strictly between the two on the kinematic path carries a
   capsule, so the two meet where the joint between them is (the iiwa14's capsules on links
   1, 3, 5, 7: 1-3, 3-5 and 5-7 are left out, 1-5, 1-7 and 3-7 are checked);
3. the robot has an SRDF (example-robot-data ships one for the Panda, the xArm7, the UR5,
   ...) and every combination of the two capsules' links is among its ``disable_collisions``
   pairs (a capsule fitted to several links stays checked while any of them is not
   disabled). An SRDF speaks only for the links it names: a link it never mentions (the
   UR5's 1 cm ``ee_link`` cube, fitted into one capsule with ``wrist_3_link``) is left out of
   the combinations, unless all of a capsule's links are unmentioned (then the pair is
   checked);
4. they overlap at the neutral configuration (clipped into the joint limits): capsules are
   fatter than the links they cover, and a pair that overlaps at rest would hold the arm in
   an infeasible constraint from its first cycle.

Everything left out is counted in :attr:`SelfPairs.rule`, so a user sees what was decided.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .errors import ConfigError
from .geometry.capsule_pairs import evaluate


class _Capsule(Protocol):
    """What the selection reads of a capsule (robot.Capsule is one)."""

    @property
    def joint(self) -> int: ...
    @property
    def a(self) -> NDArray[np.float64]: ...
    @property
    def b(self) -> NDArray[np.float64]: ...
    @property
    def radius(self) -> float: ...
    @property
    def links(self) -> tuple[str, ...]: ...


@dataclass(frozen=True)
class SelfPairs:
    """The checked pairs of capsules.

    Attributes:
        first, second: (P,) capsule indices, first < second.
        rule: what decided them, and how many each rule left out.
    """

    first: NDArray[np.int64]
    second: NDArray[np.int64]
    rule: str

    def __len__(self) -> int:
        return int(self.first.shape[0])


def disabled_pairs(srdf: Path) -> set[frozenset[str]]:
    """The link pairs an SRDF's ``disable_collisions`` elements name."""
    try:
        root = ET.parse(srdf).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ConfigError("srdf", str(srdf), f"a readable SRDF file ({exc})") from None
    out: set[frozenset[str]] = set()
    for el in root.iter("disable_collisions"):
        l1, l2 = el.get("link1"), el.get("link2")
        if l1 and l2:
            out.add(frozenset((l1, l2)))
    return out


def _path(model: pin.Model, j: int) -> list[int]:
    """The joints from the universe to j, j included."""
    out = []
    while j > 0:
        out.append(j)
        j = model.parents[j]
    return out[::-1]


def _between(model: pin.Model, j1: int, j2: int) -> set[int]:
    """Joints strictly between j1 and j2 on the kinematic tree's path, plus the joint that
    connects them when neither is the other's ancestor (the path goes through it)."""
    p1, p2 = _path(model, j1), _path(model, j2)
    n = 0
    while n < min(len(p1), len(p2)) and p1[n] == p2[n]:
        n += 1
    inner = set(p1[n:]) | set(p2[n:])
    if n and n < len(p1) and n < len(p2):
        inner.add(p1[n - 1])  # a common ancestor below both: a joint on the path
    return inner - {j1, j2}


def select(model: pin.Model, capsules: Sequence[_Capsule], srdf: Path | None
           ) -> SelfPairs:
    """The pairs of ``capsules`` (on ``model``'s joints) that self-collision checks (module
    docstring), with an SRDF's disabled pairs when ``srdf`` is given."""
    n = len(capsules)
    disabled = disabled_pairs(srdf) if srdf is not None else None
    named = set().union(*disabled) if disabled else set()
    carrying = {c.joint for c in capsules}
    same = neighbours = by_srdf = rest = 0
    keep: list[tuple[int, int]] = []
    for i in range(n):
        for j in range(i + 1, n):
            ci, cj = capsules[i], capsules[j]
            if ci.joint == cj.joint:
                same += 1
                continue
            if not (_between(model, ci.joint, cj.joint) & carrying):
                neighbours += 1
                continue
            li_s = [n for n in ci.links if n in named]
            lj_s = [n for n in cj.links if n in named]
            if disabled and li_s and lj_s and all(
                    li == lj or frozenset((li, lj)) in disabled for li in li_s for lj in lj_s):
                by_srdf += 1
                continue
            keep.append((i, j))
    first = np.array([k[0] for k in keep], dtype=np.int64)
    second = np.array([k[1] for k in keep], dtype=np.int64)
    if len(keep):
        q = np.clip(pin.neutral(model), model.lowerPositionLimit, model.upperPositionLimit)
        data = model.createData()
        pin.forwardKinematics(model, data, q)
        a = np.array([data.oMi[c.joint].act(c.a) for c in capsules])
        b = np.array([data.oMi[c.joint].act(c.b) for c in capsules])
        radius = np.array([c.radius for c in capsules], dtype=float)
        clear = evaluate(a, b, first, second, radius).clearance
        touching = clear <= 0.0
        rest = int(touching.sum())
        first, second = first[~touching], second[~touching]
    srdf_part = (f"{by_srdf} disabled by {srdf.name}" if srdf is not None else "no SRDF")
    rule = (f"{len(first)} of {n * (n - 1) // 2} capsule pairs checked; left out: {same} on "
            f"the same joint, {neighbours} neighbours on the kinematic path, {srdf_part}, "
            f"{rest} overlapping at the neutral configuration")
    return SelfPairs(first, second, rule)
