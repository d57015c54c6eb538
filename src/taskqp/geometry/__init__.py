"""Obstacle geometry: hyperquadrics, pseudo-distance over link segments, Euclidean clearance."""

from .clearance import clearance
from .convex import capsule_clearance
from .hyperquadric import Hyperquadric
from .segment import PairField, PairState

__all__ = ["Hyperquadric", "PairField", "PairState", "capsule_clearance", "clearance"]
