"""The prioritised QP against the exact projection, and its strictness."""

from __future__ import annotations

import numpy as np
import pytest

from taskqp.constraints import Constraint, JointVelocityLimits, PseudoDistance
from taskqp.controllers import ProjectionController, QPController, make_backend
from taskqp.controllers.backends import SolverFailure
from taskqp.tasks import Damping, LinkAvoidance, Posture, Tracking, constant_gain

from ..conftest import state_at, well_conditioned_states

SOLVERS = ["daqp", "proxqp", "qpsolvers:proxqp", "qpsolvers:daqp", "osqp"]


def _frames(paper, n=6):
    return well_conditioned_states(paper, n, seed=7)


@pytest.mark.parametrize("solver", SOLVERS)
def test_two_level_qp_equals_projection_without_active_inequalities(paper, solver):
    levels = [[Tracking(gain=constant_gain(0.5))], [LinkAvoidance(threshold=1e6, v_max=0.1)]]
    proj = ProjectionController(levels, damping=0.0)
    qp = QPController(levels, [JointVelocityLimits()], make_backend(solver, 1e-10))
    checked = 0
    for f in _frames(paper, 12):
        expected = proj.solve(f).qdot
        if np.any(np.abs(expected) > 0.9 * f.robot.v_max):
            continue  # the velocity box would be active
        sol = qp.solve(f)
        got = sol.qdot
        assert sol.levels == ("solved", "solved") and sol.status == "solved"
        assert np.max(np.abs(got - expected)) < 1e-6, solver
        checked += 1
    assert checked >= 4

def test_lower_level_never_degrades_upper_level(paper):
    """Strict priorities: the posture level changes q_dot but not the tracking residual."""
    track = Tracking(gain=constant_gain(5.0))
    cons = [PseudoDistance(activation=1e6, bound=-0.5), JointVelocityLimits(scale=0.2)]
    # DAQP (the default): proxsuite's cold, iteration-capped lower-level solves can stop
    # short on these vertex optima (docs/benchmarks.md, case 2b), which is not what this tests
    one = QPController([[track]], cons, make_backend("daqp"))
    two = QPController([[track], [Posture(target="center", gain=5.0)]], cons,
                       make_backend("daqp"))
    for f in _frames(paper):
        q1, q2 = one.solve(f).qdot, two.solve(f).qdot
        r1 = np.linalg.norm(f.J_ee @ q1 - track.compute(f).b)
        r2 = np.linalg.norm(f.J_ee @ q2 - track.compute(f).b)
        assert r2 <= r1 + 1e-6
        assert np.linalg.norm(q1 - q2) > 1e-4  # the second level did something


def test_constraints_hold(paper):
    track = Tracking(gain=constant_gain(5.0))
    cons = [PseudoDistance(activation=1e6, bound=0.2), JointVelocityLimits(scale=0.3)]
    qp = QPController([[track, Damping(weight=1e-6)]], cons, make_backend("proxqp"))
    for f in _frames(paper):
        sol = qp.solve(f)
        qdot = sol.qdot
        G, h = cons[0].rows(f)
        binding = np.any(G @ qdot >= h - 1e-6)
        assert ("PseudoDistance" in sol.active) == binding
        assert np.all(G @ qdot <= h + 1e-6)
        assert np.all(np.abs(qdot) <= 0.3 * f.robot.v_max + 1e-6)


def test_unknown_solver_names_available_ones():
    from taskqp.errors import SolverNotFound

    with pytest.raises(SolverNotFound, match="available: .*osqp"):
        make_backend("gurobi_but_not_installed")


def test_infeasible_level_is_softened_not_raised(paper):
    """A pseudo-distance bound no motion can reach at once: the controller softens the rows
    (rung 1), returns a finite command inside the box, and says so."""
    track = Tracking(gain=constant_gain(5.0))
    cons = [PseudoDistance(activation=1e6, bound=50.0, gain=1000.0),
            JointVelocityLimits(scale=0.05)]
    qp = QPController([[track], [Posture()]], cons, make_backend("proxqp"))
    f = _frames(paper, 1)[0]
    G, h = cons[0].rows(f)
    sol = qp.solve(f)
    qdot = sol.qdot
    assert np.all(np.isfinite(qdot))
    assert np.all(np.abs(qdot) <= 0.05 * f.robot.v_max + 1e-9)
    assert sol.levels == ("softened", "skipped") and sol.status == "softened"
    # the softened command is closer to feasible than standing still
    def violation(x):
        return np.sum(np.maximum(G @ x - h, 0.0) ** 2)

    assert violation(qdot) < violation(np.zeros(7))


def test_solver_failure_and_nan_take_the_ladder(paper):
    class Failing:
        name = "failing"

        def solve(self, *a, **kw):
            raise SolverFailure("numerical trouble")

    f = _frames(paper, 1)[0]
    qp = QPController([[Tracking()]], [JointVelocityLimits()], Failing())
    sol = qp.solve(f)
    assert np.all(sol.qdot == 0) and sol.status == "braked"
    qp2 = QPController([[Tracking()]], [JointVelocityLimits()], make_backend("proxqp"))
    g = state_at(paper, f.q, f.t)
    g.set_target(np.array([np.nan, 0.0, 0.0]), np.zeros(3))
    sol = qp2.solve(g)
    assert np.all(np.isfinite(sol.qdot)) and sol.status == "braked"


def test_a_programming_error_in_a_solver_is_not_taken_for_infeasibility(paper):
    """Only numerical failures take the ladder: a bug surfaces as an error."""
    class Buggy:
        name = "buggy"

        def solve(self, *a, **kw):
            raise TypeError("a bug, not infeasibility")

    qp = QPController([[Tracking()]], [JointVelocityLimits()], Buggy())
    with pytest.raises(TypeError, match="a bug"):
        qp.solve(_frames(paper, 1)[0])


def test_a_middle_level_leaves_the_level_below_feasible(paper):
    """A level whose solution the shortcut accepts within relax (absolute) must leave z = 0
    feasible for the level below: the lower rows are widened by relax in the rows' own units,
    as the shortcut checks them. (Widened after normalising, rows that barely reach the null
    space were stricter than the shortcut, and 59 cycles of this run were degraded.)"""
    import dataclasses

    import taskqp
    from taskqp.constraints import JointAccelerationLimits, JointPositionLimits
    from taskqp.tasks import AdaptiveGain, OrientationTask

    sc = dataclasses.replace(paper, obstacles=paper.obstacles[:2])
    st = taskqp.Stack(
        levels=[[Tracking(gain=AdaptiveGain(k=(400, 400, 400), k0=(50, 50, 50))),
                 Damping(weight=1e-3)], [OrientationTask(gain=20.0)], [Posture(target="initial")]],
        constraints=[PseudoDistance(bound=0.2), JointPositionLimits(), JointVelocityLimits(),
                     JointAccelerationLimits(a_max=50.0)])
    m = taskqp.simulate(sc, st).metrics
    assert m["degraded_cycles"] == 0 and m["infeasible_cycles"] == 0


class _Clock:
    """A fake time source: each reading advances by ``step`` [s]."""

    def __init__(self, step):
        self.now, self.step = 0.0, step

    def __call__(self):
        self.now += self.step
        return self.now


def test_past_the_time_limit_no_level_starts_and_the_cycle_says_so(paper):
    """The QP mode reads its clock at the start, before each level and before a softened
    solve: a clock that advances 1 ms a reading with a limit of 1.5 ms lets level 1 start
    (1 ms after the start) and not level 2 (2 ms after), so the command is level 1's; a
    limit of 0.5 ms stops before level 1: the brake."""
    track = Tracking(gain=constant_gain(5.0))
    levels = [[track], [Posture(target="center", gain=5.0)]]
    cons = [PseudoDistance(activation=1e6, bound=-0.5), JointVelocityLimits(scale=0.2)]
    for f in _frames(paper, 3):
        one = QPController([[track]], cons, make_backend("daqp")).solve(f)
        free = QPController(levels, cons, make_backend("daqp")).solve(f)
        assert not free.late and free.levels == ("solved", "solved")
        cut = QPController(levels, cons, make_backend("daqp"), time_limit=1.5e-3,
                           clock=_Clock(1e-3)).solve(f)
        assert cut.late and cut.levels == ("solved", "degraded")
        assert np.allclose(cut.qdot, one.qdot, atol=1e-9)  # level 1's command, unchanged
        assert np.linalg.norm(cut.qdot - free.qdot) > 1e-4  # level 2 did not run
        brake = QPController(levels, cons, make_backend("daqp"), time_limit=0.5e-3,
                             clock=_Clock(1e-3)).solve(f)
        assert brake.late and brake.levels == ("braked", "skipped")
        lb, ub = f.qdot_box if f.qdot_box[0].size else (-np.inf, np.inf)
        assert np.array_equal(brake.qdot, np.clip(np.zeros(7), lb, ub))
        # a limit the clock never reaches changes nothing
        slow = QPController(levels, cons, make_backend("daqp"), time_limit=1.0,
                            clock=_Clock(1e-3)).solve(f)
        assert not slow.late and np.array_equal(slow.qdot, free.qdot)


def test_a_late_infeasible_level_1_brakes_instead_of_softening(paper):
    """No time for rung 1's second solve: rung 2, the brake, at once."""
    track = Tracking(gain=constant_gain(5.0))
    cons = [PseudoDistance(activation=1e6, bound=50.0, gain=1000.0),
            JointVelocityLimits(scale=0.05)]
    f = _frames(paper, 1)[0]
    # readings 1 ms apart: the start, before level 1 (1 ms in, under the limit), after its
    # failed solve (2 ms in, over it)
    sol = QPController([[track], [Posture()]], cons, make_backend("proxqp"), time_limit=1.5e-3,
                       clock=_Clock(1e-3)).solve(f)
    assert sol.late and sol.levels == ("braked", "skipped")
    assert np.all(sol.qdot == 0.0)  # inside the box: zero velocity is in it here


def test_a_time_limit_is_the_qp_modes_and_positive():
    from taskqp import ConfigError, Stack

    with pytest.raises(ConfigError, match="Stack.time_limit"):
        Stack(levels=[[Posture()]], mode="projection", time_limit=1e-3)
    with pytest.raises(ConfigError, match="Stack.time_limit"):
        Stack(levels=[[Posture()]], time_limit=0.0)
    assert Stack(levels=[[Posture()]], time_limit=1e-3).mode_controller().time_limit == 1e-3


class _Bound(Constraint):
    """sign * q_dot_0 <= limit, with a given soften_weight."""

    def __init__(self, sign: float, limit: float, weight: float) -> None:
        self.sign, self.limit, self.soften_weight = sign, limit, weight

    def rows(self, state):
        G = np.zeros((1, state.robot.nv))
        G[0, 0] = self.sign
        return G, np.array([self.limit])


def test_the_softened_rung_gives_way_where_the_weights_say(paper):
    """Two rows no command meets together (q_dot_0 <= -0.1 and q_dot_0 >= 0.1): the ladder's
    softened solve keeps the one whose constraint resists harder (soften_weight 1000, as
    SelfCollision's) to within a thousandth of the conflict, and the other gives way."""
    s = state_at(paper, paper.q0, 0.5)
    for weights, held in (((1.0, 1000.0), 1), ((1000.0, 1.0), 0)):
        cons = [_Bound(1.0, -0.1, weights[0]), _Bound(-1.0, -0.1, weights[1])]
        sol = QPController([[Tracking(gain=constant_gain(1.0))]], cons,
                           make_backend("daqp")).solve(s)
        assert sol.levels[0] == "softened"
        x = sol.qdot[0]
        if held == 1:
            assert x >= 0.1 - 2e-4  # q_dot_0 >= 0.1 kept
        else:
            assert x <= -0.1 + 2e-4
