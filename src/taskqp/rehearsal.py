"""A rehearsal before the loop: every path a cycle can take, run once on scratch copies.

numba compiles a kernel the first time it is called (or loads it from its cache: a few to a few
tens of milliseconds each), and a control cycle calls some kernels only in some situations: the
barrier's extra points when a link comes near an obstacle, the lower levels' constrained solve
when a barrier binds below level 1, the moving-obstacle terms when something moves. A loop that
meets such a situation for the first time at 1.3 s pays for it in that cycle (32 ms on the
paper scene, 30 periods of a 1 kHz loop). :func:`rehearse` meets them all before the loop:
a scratch controller of the same stack and robot runs a few cycles in a scratch copy of the
world, first as it is, then with one obstacle brought in along a line towards a link, from
20 cm down to inside it, still and moving, and the mode rehearses its own rare paths (a
constrained lower level, a softened level 1) with rows added to the stack's own. Nothing of
the caller's controller or world changes.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .geometry.hyperquadric import Hyperquadric
from .world import World

#: clearances [m] of the rehearsal's obstacle to the link (beyond the link's radius): far, the
#: activation zones of the shipped barriers and fields, touching and inside
GAPS = (0.2, 0.05, 0.02, 0.008, 0.003, 0.001, 0.0, -0.01)
APPROACH = 0.3  # [m/s] the obstacle's speed towards the link on the second cycle of each gap


def rehearse(ctrl: Any, q: NDArray[np.float64], target: Any = None) -> float:
    """Run ``ctrl``'s (a :class:`taskqp.Controller`; not imported here, since it imports this
    module) stack through the situations of :data:`GAPS` (two cycles each, the second
    with the obstacle approaching) at configuration q (nq,) [rad] towards ``target`` (as
    :meth:`Controller.step` takes it); returns the seconds it took."""
    t0 = time.perf_counter()
    world = World(ctrl.world.obstacles)  # at the caller's poses, with its twists
    world.linear[:], world.angular[:] = ctrl.world.linear, ctrl.world.angular
    world.moving = ctrl.world.moving
    scratch = type(ctrl)(ctrl.stack, ctrl.robot, world, ctrl.dt)  # (no import: no cycle)
    plan: Any = getattr(ctrl.mode, "plan", None)
    planned = plan is not None and bool(ctrl.mode.compiled_plan)
    # the Python path first, all of it, then a QP's compiled plan (taskqp.controllers.plan),
    # whose kernel links the Python path's: once, in a process whose cache held entries of
    # several edits of the same files, the plan's kernel loaded first left a kernel it links
    # failing at its first call from Python ("'descr' is NULL"; not seen again from a clean
    # cache; likely a stale cache, which taskqp.kernels now rules out), and the Python path
    # is what a cycle the plan does not cover runs
    passes = (False, True) if planned else (False,)
    for plan_on in passes:
        if plan_on:
            scratch.mode.compiled_plan = True
            scratch.mode.plan.ready = True
        _gaps(ctrl, scratch, world, q, target)
        if not plan_on:
            scratch.mode.rehearse(scratch.state)  # what the mode takes only now and then
    if planned:
        plan.ready = True  # the caller's controller: its plan may run now
    return time.perf_counter() - t0


def _gaps(ctrl: Any, scratch: Any, world: World, q: NDArray[np.float64], target: Any) -> None:
    """``scratch``'s cycles at q: one, then two at each of :data:`GAPS` (still, approaching)
    with the world's first obstacle brought in towards ``ctrl``'s longest link."""
    dt = ctrl.dt
    scratch.reset()
    scratch.step(q, 0.0, target)
    k = 1  # cycles run
    if len(world) and len(ctrl.robot.capsules):
        a, b = scratch.state.a.copy(), scratch.state.b.copy()
        link = int(np.argmax(np.linalg.norm(b - a, axis=1)))  # the longest link
        mid = 0.5 * (a[link] + b[link])
        n = _across(b[link] - a[link])
        name = world.names[0]
        shape = world.shapes[0]
        R = world.rotation[0].copy()
        c0, lin0, ang0 = world.center[0].copy(), world.linear[0].copy(), world.angular[0].copy()
        reach = _reach(shape, R, -n)  # centre to surface, towards the link
        r = float(ctrl.robot.radii[link])
        for gap in GAPS:
            c = mid + n * (r + reach + gap)
            for v in (0.0, APPROACH):
                world.set_pose(name, c, R, linear=-v * n, angular=np.zeros(3))
                scratch.step(q, k * dt, target)
                k += 1
        world.set_pose(name, c0, R, linear=lin0, angular=ang0)  # (as the next pass found it)


def _across(u: NDArray[np.float64]) -> NDArray[np.float64]:
    """A unit vector perpendicular to u (3,) (any, if u is zero)."""
    for e in np.eye(3)[[2, 0, 1]]:
        n = np.cross(u, e)
        if np.linalg.norm(n) > 1e-9 * max(1.0, float(np.linalg.norm(u))):
            return n / np.linalg.norm(n)
    return np.array([1.0, 0.0, 0.0])


def _reach(shape: Hyperquadric, R: NDArray[np.float64], d: NDArray[np.float64]) -> float:
    """How far from its centre the obstacle's surface is along the unit direction d (3,)
    (world frame, the obstacle at rotation R), by bisection on its pseudo-distance."""
    at_rest = dataclasses.replace(shape, center=np.zeros(3), rotation=R)
    lo, hi = 0.0, float(2.0 * np.linalg.norm(shape.semi_axes))
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if float(at_rest.pseudo_distance(mid * d)) < 0.0:
            lo = mid
        else:
            hi = mid
    return hi
