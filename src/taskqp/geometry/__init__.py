"""Obstacle geometry: hyperquadrics, pseudo-distance over link segments, Euclidean clearance."""

from .clearance import clearance, surface_pitch
from .hyperquadric import Hyperquadric
from .segment import PairField, PairState

__all__ = ["Hyperquadric", "PairField", "PairState", "clearance", "surface_pitch"]
