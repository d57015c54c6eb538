"""The warm-up before the loop: afterwards no cycle compiles a kernel or loads one from the
cache, and the caller's controller and world are as they were."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

from taskqp import Controller, World, load_stack, sphere
from taskqp.app.config import load_scenario

# In a fresh process (this one has compiled what earlier tests ran): warm up, run, and list
# every kernel that gained a specialisation during the run.
PROGRAM = r"""
import json, sys
from numba.core.registry import CPUDispatcher
from taskqp import Controller, World
from taskqp.app.config import load_scenario, load_stack
from taskqp.app.simulate import simulate

def signatures():
    out = {}
    for m in list(sys.modules.values()):
        if getattr(m, "__name__", "").startswith("taskqp"):
            for k, v in vars(m).items():
                if isinstance(v, CPUDispatcher):
                    out[m.__name__ + "." + k] = len(v.signatures)
    return out

if sys.argv[2:] == ["plan"]:  # every QP controller with its compiled plan on
    from taskqp.controllers.qp import QPController
    QPController.compiled_plan = True
report = {}
for scenario, stack in json.loads(sys.argv[1]):
    sc = load_scenario(scenario)
    st = load_stack(stack, sc)
    Controller(st, sc.robot, World(sc.obstacles_at(0.0)), sc.dt).warm_up(sc.q0, sc.reference)
    before = signatures()
    simulate(sc, st, compute_metrics=False)  # (simulate warms up its own controller too)
    after = signatures()
    report[scenario + " " + stack] = sorted(k for k in after if after[k] > before.get(k, 0))
print(json.dumps(report))
"""


def test_no_cycle_compiles_or_loads_a_kernel_after_the_warm_up():
    """Every shipped scenario with the default stack, and the paper's eq. 25 stack: the
    kernels a whole run calls are all there before its first cycle (before the rehearsal,
    the paper run loaded three in its loop at 1.3 s, 32 ms in one cycle)."""
    runs = [["paper_iiwa14", "qp"], ["panda_shelf", "qp"], ["moving_sphere", "qp"],
            ["panda_self_collision", "qp"], ["thrown_ball", "qp"], ["panda_upright", "qp_pose"],
            ["moving_sphere", "qp_smooth"],
            ["paper_iiwa14", "paper_eq25"]]
    out = subprocess.run([sys.executable, "-c", PROGRAM, json.dumps(runs)], check=True,
                         capture_output=True, text=True, timeout=900)
    report = json.loads(out.stdout.strip().splitlines()[-1])
    assert report == {f"{a} {b}": [] for a, b in runs}


def test_with_the_compiled_plan_no_cycle_compiles_a_kernel_after_the_warm_up():
    """The same with the QP's compiled plan on (taskqp.controllers.plan): its kernel, and the
    Python path's for the cycles that fall back to it, are there before the first cycle."""
    runs = [["paper_iiwa14", "qp"], ["moving_sphere", "qp"], ["thrown_ball", "qp"]]
    out = subprocess.run([sys.executable, "-c", PROGRAM, json.dumps(runs), "plan"],
                         check=True, capture_output=True, text=True, timeout=900)
    report = json.loads(out.stdout.strip().splitlines()[-1])
    assert report == {f"{a} {b}": [] for a, b in runs}


def test_the_warm_up_leaves_the_controller_and_its_world_as_they_were():
    sc = load_scenario("paper_iiwa14")
    world = World([sphere("ball", [0.5, 0.1, 0.6], 0.08)])
    world.set_pose("ball", [0.5, 0.1, 0.6], linear=[0.0, 0.1, 0.0])
    ctrl = Controller(load_stack("qp", sc), sc.robot, world, sc.dt)
    first = ctrl.step(sc.q0, 0.0, sc.reference)
    kept = (world.center.copy(), world.rotation.copy(), world.linear.copy(),
            world.angular.copy(), world.moving, ctrl._prev.copy(), ctrl.state.last_step[0].copy())
    ctrl.warm_up(sc.q0, sc.reference)
    now = (world.center, world.rotation, world.linear, world.angular, world.moving,
           ctrl._prev, ctrl.state.last_step[0])
    for a, b in zip(kept, now, strict=True):
        assert np.array_equal(a, b)
    # and the next cycle is the one it would have been without the warm-up
    again = Controller(load_stack("qp", sc), sc.robot, world, sc.dt)
    again.step(sc.q0, 0.0, sc.reference)
    q1 = sc.q0 + first.qdot * sc.dt
    assert np.array_equal(ctrl.step(q1, sc.dt, sc.reference).qdot,
                          again.step(q1, sc.dt, sc.reference).qdot)
