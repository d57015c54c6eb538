"""A task stack: priority levels of tasks, hard constraints, and how to solve them."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Iterator, Literal, Mapping, Union

from .constraints.base import Constraint
from .controllers import ProjectionController, QPController, make_backend
from .errors import ConfigError
from .guard import OutputGuard
from .tasks.base import Task

Controller = Union[ProjectionController, QPController]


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
    guard: OutputGuard | None = field(default_factory=OutputGuard)

    def __post_init__(self) -> None:
        if self.mode not in ("qp", "projection"):
            raise ConfigError("Stack.mode", self.mode, "'qp' or 'projection'")
        if not isinstance(self.levels, (list, tuple)) or not self.levels:
            raise ConfigError("Stack.levels", self.levels, "a non-empty list of task lists")
        levels = []
        for i, lv in enumerate(self.levels):
            lv = [lv] if isinstance(lv, Task) else lv
            for t in lv:
                if not isinstance(t, Task):
                    raise ConfigError(f"Stack.levels[{i}]", t, "taskqp.tasks objects")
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
        if not self.damping >= 0:
            raise ConfigError("Stack.damping", self.damping, "a damping >= 0")
        if self.guard is not None and not isinstance(self.guard, OutputGuard):
            raise ConfigError("Stack.guard", self.guard, "a taskqp.OutputGuard or None")

    def controller(self) -> Controller:
        """A fresh controller (with its own persistent solver state)."""
        if self.mode == "projection":
            return ProjectionController(self.levels, self.damping, self.compensation)
        backend = make_backend(self.solver, self.tolerance)
        return QPController(self.levels, self.constraints, backend, self.regularization)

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
            inner = [getattr(obj, f.name) for f in dataclasses.fields(obj)]
            todo.extend(reversed([v for v in inner
                                  if dataclasses.is_dataclass(v) and not isinstance(v, type)]))

    def parameters(self) -> dict[str, Any]:
        """``{"Class.field": value}`` of every component's fields (the first component of a
        class when several share it): the names :meth:`configure` accepts."""
        out: dict[str, Any] = {}
        for obj in self.components():
            for f in dataclasses.fields(obj):
                v = getattr(obj, f.name)
                if not (dataclasses.is_dataclass(v) and not isinstance(v, type)):
                    out.setdefault(f"{type(obj).__name__}.{f.name}", v)
        return out

    def configure(self, values: Mapping[str, Any]) -> Stack:
        """Set ``{"Class.field": value}`` on every component of that class (e.g.
        ``{"DynamicRepulsion.beta": 3.0}``), then validate each changed component once.

        Raises:
            ConfigError: a name no component has (the message lists the valid ones), or a
                value the component rejects.
        """
        known = self.parameters()
        changed: dict[int, Any] = {}
        for name, value in values.items():
            if name not in known:
                raise ConfigError("parameter", name, "one of: " + ", ".join(sorted(known)))
            cls, attr = name.split(".", 1)
            for obj in self.components():
                if type(obj).__name__ == cls:
                    setattr(obj, attr, value)
                    changed[id(obj)] = obj
        for obj in changed.values():
            post = getattr(obj, "__post_init__", None)
            if post is not None:
                post()
        return self
