"""taskqp: reactive control of redundant manipulators by null-space projection or by QP.

Quick use::

    import taskqp
    sc = taskqp.load_scenario("paper_iiwa14")
    stack = taskqp.load_stack("qp", sc)
    result = taskqp.simulate(sc, stack)
    print(result.metrics["tracking_error"])
"""

from __future__ import annotations

from typing import Any

from numpy.typing import ArrayLike

from . import constraints, tasks
from .errors import ConfigError, FrameNotFound, RobotNotFound, SolverNotFound, TaskqpError
from .geometry import Hyperquadric
from .guard import OutputGuard
from .reference import Circle
from .robot import RobotModel, load_robot
from .scenario import Scenario
from .simulate import Result, simulate
from .stack import Stack


def Sphere(name: str, center: ArrayLike, radius: float) -> Hyperquadric:
    """A spherical obstacle of ``radius`` [m] (eq. 2)."""
    return Hyperquadric.sphere(name, center, radius)


def Ellipsoid(name: str, center: ArrayLike, semi_axes: ArrayLike, **kw: Any) -> Hyperquadric:
    """An ellipsoidal obstacle (eq. 1 with m = n = p = 1)."""
    return Hyperquadric(name, center, semi_axes, **kw)


from .config import load_scenario, load_stack  # noqa: E402

__all__ = [
    "Circle",
    "ConfigError",
    "Ellipsoid",
    "FrameNotFound",
    "Hyperquadric",
    "OutputGuard",
    "Result",
    "RobotModel",
    "RobotNotFound",
    "Scenario",
    "SolverNotFound",
    "Sphere",
    "Stack",
    "TaskqpError",
    "constraints",
    "load_robot",
    "load_scenario",
    "load_stack",
    "simulate",
    "tasks",
]
__version__ = "0.1.0"
