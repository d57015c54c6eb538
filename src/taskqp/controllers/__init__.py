"""Controllers: exact null-space projection and prioritised QP."""

from .backends import available_solvers, make_backend
from .projection import ProjectionController
from .qp import QPController

__all__ = ["ProjectionController", "QPController", "available_solvers", "make_backend"]
