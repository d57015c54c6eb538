"""A task stack: priority levels of tasks, hard constraints, and how to solve them."""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .checks import real
from .constraints.base import Constraint
from .constraints.joint_acceleration_limit import JointAccelerationLimits
from .controllers import ProjectionController, QPController, make_backend
from .controllers.base import ModeController
from .errors import ConfigError, LimitsWarning
from .guard import OutputGuard
from .tasks.base import Task


def _fields(obj: Any) -> dict[str, Any]:
    """The configurable fields of a component: a dataclass's fields, or a plain object's
    public attributes."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}
    return {k: v for k, v in vars(obj).items() if not k.startswith("_")}


def _like(name: str, value: Any, current: Any) -> Any:
    """``value`` for a field whose value is now ``current``: text that spells a number
    ("nan", "1e-3") becomes that number where a number is expected; any other text, list or
    object for a number is refused here, with the field named. None is passed on (a field
    that may be unset, such as ``PseudoDistance.margin``; the component refuses it where not)."""
    if value is None:
        return None
    number = isinstance(current, (int, float)) and not isinstance(current, bool)
    if number and isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            raise ConfigError(name, value, f"a number (it is {current!r} now)") from None
    if number and not (isinstance(value, (int, float)) and not isinstance(value, bool)):
        raise ConfigError(name, value, f"a number (it is {current!r} now)")
    if isinstance(current, bool) and not isinstance(value, bool):
        raise ConfigError(name, value, f"True or False (it is {current!r} now)")
    return value


def _is_component(v: Any) -> bool:
    return isinstance(v, (Task, Constraint, OutputGuard)) or (
        dataclasses.is_dataclass(v) and not isinstance(v, type))


@dataclass
class Stack:
    """What the controller does each cycle.

    Attributes:
        levels: priority levels, highest first; each a list of tasks weighted inside it.
        constraints: hard constraints (QP mode only).
        mode: ``"qp"`` (prioritised QP) or ``"projection"`` (exact null-space projection).
        solver: QP solver name: ``"daqp"`` (DAQP called directly; default), ``"proxqp"``
            (persistent, warm-started proxsuite) or any solver qpsolvers has installed
            (``"osqp"``, ``"qpsolvers:daqp"``, ...).
        name: label in metrics and plots (default: the stack file's name).
        damping: projection mode: damping of the pseudo-inverse below the first level [m/s
            for the avoidance rows]; J0 N loses rank as the closest point nears the end
            effector, and without damping the joint speeds explode (docs/paper-notes.md).
        compensation: projection mode: ``"recursive"`` or ``"feedforward"`` (eq. 25 as printed).
        regularization: QP mode: eps on every level's Hessian.
        tolerance: QP mode: absolute solver tolerance.
        time_limit: QP mode: seconds a cycle's solve may take; past it no further level
            starts and the cycle sends what it has, counted as late
            (:class:`~taskqp.controllers.qp.QPController`). None (default): no limit.
        guard: the output guard every command passes (velocity, acceleration and position
            limits; :mod:`taskqp.guard`); None sends the controller's command unchecked, as
            the paper's methods do.
    """

    levels: list[list[Task]]
    constraints: list[Constraint] = field(default_factory=list)
    mode: Literal["qp", "projection"] = "qp"
    solver: str = "daqp"
    name: str = ""
    damping: float = 0.05
    compensation: Literal["recursive", "feedforward"] = "recursive"
    regularization: float = 1e-10
    tolerance: float = 1e-9
    time_limit: float | None = None
    guard: OutputGuard | None = field(default_factory=OutputGuard)

    def __post_init__(self) -> None:
        if self.mode not in ("qp", "projection"):
            raise ConfigError("Stack.mode", self.mode, "'qp' or 'projection'")
        if not isinstance(self.levels, (list, tuple)) or not self.levels:
            raise ConfigError("Stack.levels", self.levels, "a non-empty list of task lists")
        levels = []
        for i, lv in enumerate(self.levels):
            lv = [lv] if isinstance(lv, Task) else lv
            if not isinstance(lv, (list, tuple)) or not lv:
                raise ConfigError(f"Stack.levels[{i}]", lv, "a non-empty list of tasks")
            for t in lv:
                if not isinstance(t, Task):
                    raise ConfigError(f"Stack.levels[{i}]", t,
                                      "tasks (subclasses of taskqp.tasks.Task)")
                w = getattr(t, "weight", None)
                if not (isinstance(w, (int, float)) and math.isfinite(w) and w > 0):
                    raise ConfigError(f"{type(t).__name__}.weight", w, "a finite weight > 0")
            levels.append(list(lv))
        self.levels = levels
        for c in self.constraints:
            if not isinstance(c, Constraint):
                raise ConfigError("Stack.constraints", c, "taskqp.constraints objects")
        if self.mode == "projection" and self.constraints:
            raise ConfigError(
                "Stack.constraints", [type(c).__name__ for c in self.constraints],
                "none in mode='projection' (null-space projection cannot enforce inequalities; "
                "use mode='qp')",
            )
        if self.compensation not in ("recursive", "feedforward"):
            raise ConfigError("Stack.compensation", self.compensation,
                              "'recursive' or 'feedforward'")
        real("Stack.damping", self.damping, "a finite damping >= 0", ge=0.0)
        real("Stack.regularization", self.regularization, "a finite eps >= 0", ge=0.0)
        real("Stack.tolerance", self.tolerance, "a finite tolerance > 0", gt=0.0)
        if self.time_limit is not None:
            if self.mode != "qp":
                raise ConfigError("Stack.time_limit", self.time_limit,
                                  "None in mode='projection' (it has no levels to cut)")
            real("Stack.time_limit", self.time_limit, "a positive number of seconds, or None",
                 gt=0.0)
        if self.guard is not None and not isinstance(self.guard, OutputGuard):
            raise ConfigError("Stack.guard", self.guard, "a taskqp.OutputGuard or None")
        self._check_guard()

    def _check_guard(self) -> None:
        """Warn (LimitsWarning) when the guard limits accelerations the QP does not: it would
        clip commands the pseudo-distance barrier solved for, and the margin would not hold
        (docs/tuning.md: 4.8 mm of a 5 mm margin without the QP's limit, 1.4 mm with the
        posture at the middle of the ranges)."""
        if self.mode != "qp" or self.guard is None or self.guard.a_max is None:
            return
        if not any(type(c).rows is not Constraint.rows for c in self.constraints):
            return  # no rows (barriers) for the guard to undo
        g_max = self.guard.a_max
        for c in self.constraints:
            if not isinstance(c, JointAccelerationLimits):
                continue
            if isinstance(c.a_max, str) or isinstance(g_max, str):
                return  # the robot's own: the same limits, or not comparable before the
                # robot is known (as per-joint limits of other lengths, below)
            try:
                if np.all(np.asarray(c.a_max, dtype=float) <= np.asarray(g_max, dtype=float)):
                    return
            except ValueError:  # per-joint limits of other lengths: not comparable here
                return
        warnings.warn(LimitsWarning(
            f"OutputGuard.a_max = {self.guard.a_max!r} rad/s^2 limits the commands' "
            "acceleration but no JointAccelerationLimits in the QP is as tight: the guard "
            "would change commands the barriers were solved for, and their margin would not "
            f"hold; add JointAccelerationLimits(a_max={self.guard.a_max!r}) to the constraints, "
            "or set Stack(guard=OutputGuard(a_max=None))"), stacklevel=4)

    def mode_controller(self) -> ModeController:
        """A fresh mode controller (with its own persistent solver state); the user-facing
        :class:`taskqp.Controller` makes one."""
        if self.mode == "projection":
            return ProjectionController(self.levels, self.damping, self.compensation)
        backend = make_backend(self.solver, self.tolerance)
        return QPController(self.levels, self.constraints, backend, self.regularization,
                            time_limit=self.time_limit)

    def components(self) -> Iterator[Any]:
        """Every task and constraint, and the dataclasses inside them (gains, repulsion
        fields), each once, in stack order."""
        seen: set[int] = set()
        todo: list[Any] = [c for lv in self.levels for c in lv] + list(self.constraints)
        if self.guard is not None:
            todo.append(self.guard)
        todo.reverse()
        while todo:
            obj = todo.pop()
            if id(obj) in seen:
                continue
            seen.add(id(obj))
            yield obj
            todo.extend(reversed([v for v in _fields(obj).values() if _is_component(v)]))

    def parameters(self) -> dict[str, Any]:
        """``{"Class.field": value}`` of every component's fields (the first component of a
        class when several share it): the names :meth:`configure` accepts."""
        out: dict[str, Any] = {}
        for obj in self.components():
            for name, v in _fields(obj).items():
                if not _is_component(v):
                    out.setdefault(f"{type(obj).__name__}.{name}", v)
        return out

    def activation_zone(self) -> float | None:
        """The largest S at which any component starts to act (its ``activation_zone``), or
        None when none has one: where the metrics say the arm entered the warning zone."""
        zones = [float(z) for c in self.components()
                 if (z := getattr(c, "activation_zone", None)) is not None]
        return max(zones) if zones else None

    def pair_reach(self) -> float:
        """The S below which the link x obstacle pairs are evaluated exactly each cycle (the
        broad phase bounds the rest, :class:`~taskqp.geometry.PairField`): the largest
        ``pair_reach`` of the tasks and constraints and the :meth:`activation_zone`, so that
        whatever acts, and the metrics' warning zone, reads exact values. inf (every pair
        exact) when a task or constraint written outside taskqp does not say how far it
        reads (its base's default), or when nothing in the stack has a zone."""
        return reach_of(self.reach_sources())

    def reach_sources(self) -> list[Any]:
        """What :meth:`pair_reach` reads: the tasks and constraints that read the pairs
        (``pair_reach`` above -inf) and every component with an ``activation_zone``; a
        controller keeps this list and reads the reach from it each cycle (:func:`reach_of`),
        so that a zone changed in a running loop moves the broad phase with it."""
        return [c for c in self.components()
                if (isinstance(c, (Task, Constraint)) and c.pair_reach > -math.inf)
                or getattr(c, "activation_zone", None) is not None]

    def set_activation_zone(self, zone: float) -> Stack:
        """Set every component's zone (``PseudoDistance.activation``,
        ``DynamicRepulsion.threshold``, ``LinkAvoidance.threshold``) to ``zone``."""
        names = {"PseudoDistance.activation", "DynamicRepulsion.threshold",
                 "LinkAvoidance.threshold"}
        return self.configure({n: zone for n in names if n in self.parameters()})

    def configure(self, values: Mapping[str, Any]) -> Stack:
        """Set ``{"Class.field": value}`` on every component of that class (e.g.
        ``{"DynamicRepulsion.beta": 3.0}``), then validate each changed component once.

        Raises:
            ConfigError: a name no component has (the message lists the valid ones), or a
                value the component rejects.
        """
        known = self.parameters()
        changed: dict[int, Any] = {}
        old: list[tuple[Any, str, Any]] = []
        try:
            for name, value in values.items():
                if name not in known:
                    raise ConfigError("parameter", name, "one of: " + ", ".join(sorted(known)))
                value = _like(name, value, known[name])
                cls, attr = name.split(".", 1)
                for obj in self.components():
                    if type(obj).__name__ == cls:
                        old.append((obj, attr, getattr(obj, attr)))
                        setattr(obj, attr, value)
                        changed[id(obj)] = obj
            for obj in changed.values():
                post = getattr(obj, "__post_init__", None)
                if post is not None:
                    try:
                        post()
                    except (TypeError, ValueError) as exc:
                        if isinstance(exc, ConfigError):
                            raise
                        bad = [n for n in values if n.startswith(type(obj).__name__ + ".")]
                        raise ConfigError(bad[0] if bad else type(obj).__name__,
                                          values.get(bad[0]) if bad else None,
                                          f"a value {type(obj).__name__} accepts "
                                          f"({type(exc).__name__}: {exc})") from None
            self.__post_init__()  # the stack's own checks (weights) see the new values too
        except ConfigError:
            for obj, attr, v in reversed(old):  # leave the stack as it was
                setattr(obj, attr, v)
            for obj in changed.values():
                post = getattr(obj, "__post_init__", None)
                if post is not None:
                    post()
            raise
        return self


def reach_of(sources: list[Any]) -> float:
    """The broad phase's reach from :meth:`Stack.reach_sources`: the largest of their
    ``pair_reach`` and ``activation_zone``; inf when that is -inf (nothing reads the pairs,
    nothing has a zone: every pair exact)."""
    reach = -math.inf
    for c in sources:
        r = getattr(c, "pair_reach", -math.inf)
        z = getattr(c, "activation_zone", None)
        reach = max(reach, r, -math.inf if z is None else z)
    return math.inf if reach == -math.inf else float(reach)
