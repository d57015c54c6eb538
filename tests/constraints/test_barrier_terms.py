"""The pseudo-distance barrier's two terms beyond the first-order barrier
(constraints/pseudo_distance.py): beta, what the linear prediction of the last step missed, is
-1/2 dq^T H dq to third order (finite differences of S); the braking cap lets the arm stop before
the bound (a brute-force braking sequence); in closed loop they keep the margin that the
first-order barrier loses."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import taskqp
from taskqp import load_stack
from taskqp.app.metrics import compute_metrics
from taskqp.app.simulate import simulate
from taskqp.app.sweep.scenes import SceneSpec, make_scene
from taskqp.constraints import pseudo_distance as pd

from ..conftest import state_at


def _beta(paper, q_prev, q, pair, world=None, t_prev=0.0, t=0.01):
    """beta of ``pair`` after the step q_prev -> q (t_prev -> t), as the constraint computes
    it (no box: unscaled), and S at q."""
    s = state_at(paper, q_prev, t_prev, world=world)
    s.pairs  # noqa: B018 (evaluated, so that the cycle's S is remembered)
    s.finish()
    s.begin(np.array(q, float), t, np.zeros(7), s.q_start)
    S_last, dq, elapsed = s.last_step
    p = s.pairs
    no = np.zeros(0)
    li, oi = pair
    rate = s.pair_rates
    # the kernel's beta before clipping: S - S_last - dS/dq dq - elapsed dS/dt
    lam = p.lam[li, oi]
    row = p.grad[li, oi] @ ((1 - lam) * s.J_a[li] + lam * s.J_b[li])
    raw = p.S[li, oi] - S_last[li, oi] - row @ dq - elapsed * rate[li, oi]
    got = pd._missed(row, li, oi, p.S, S_last, rate, dq, elapsed, no, no, s.dt) * s.dt
    floor = pd.BETA_ROUNDING * (1.0 + abs(p.S[li, oi]))  # what rounding alone can leave
    assert got == pytest.approx(max(raw - floor, 0.0), abs=1e-15)
    return raw


def test_a_step_of_an_ulp_adds_no_curvature(paper):
    """The first command of a reference that starts at rest is ~1e-17 rad/s: q moves by an ulp
    in a joint or two, S by rounding. beta is then rounding, and the box's scaling (the
    fastest next step / that step, squared) must not make it a barrier no command meets: the
    sweep found it in 74 of 1000 scenes (an infeasible second cycle) when the kinematics'
    last bit changed (taskqp.chain)."""
    q = paper.q0.copy()
    s = state_at(paper, q)
    li, oi, _ = s.closest_pair()
    s.finish()
    q2 = q.copy()
    q2[[1, 3]] = np.nextafter(q2[[1, 3]], np.inf)  # one ulp
    s.begin(q2, 0.01, np.zeros(7), s.q_start)
    S_last, dq, elapsed = s.last_step
    assert 0 < np.abs(dq).max() < 1e-15
    p, rate = s.pairs, s.pair_rates
    lam = p.lam[li, oi]
    row = p.grad[li, oi] @ ((1 - lam) * s.J_a[li] + lam * s.J_b[li])
    S_noisy = p.S.copy()
    S_noisy[li, oi] = S_last[li, oi] + row @ dq + 4e-16 * (1 + abs(S_last[li, oi]))  # rounding
    lb, ub = -np.full(7, 0.5), np.full(7, 0.5)  # an acceleration box about rest at 50 rad/s^2
    assert pd._missed(row, li, oi, S_noisy, S_last, rate, dq, elapsed, lb, ub, s.dt) == 0.0


def _S(paper, q, pair, world=None, t=0.0):
    return state_at(paper, q, t, world=world).pairs.S[pair]


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_beta_is_the_second_order_term_of_the_step(paper, seed):
    """beta = S(q) - S(q - dq) - dS/dq(q) dq against -1/2 (S(q + dq) - 2 S(q) + S(q - dq)):
    they agree to third order in |dq| (halving the step cuts the gap at least fourfold)."""
    rng = np.random.default_rng(seed)
    q = paper.q0 + rng.uniform(-0.3, 0.3, 7)
    s = state_at(paper, q)
    li, oi, _ = s.closest_pair()
    pair = (li, oi)
    lam = s.pairs.lam[pair]
    if not 0.05 < lam < 0.95:  # lambda* at a link's end: S is not smooth across the cap
        return
    u = rng.normal(size=7)
    u /= np.linalg.norm(u)
    gaps, betas = [], []
    for eps in (4e-3, 2e-3):
        dq = eps * u
        beta = _beta(paper, q - dq, q, pair)
        fd = -0.5 * (_S(paper, q + dq, pair) - 2 * _S(paper, q, pair) + _S(paper, q - dq, pair))
        gaps.append(abs(beta - fd))
        betas.append(fd)
    assert gaps[1] <= gaps[0] / 4 + 1e-12, (gaps, betas)


def test_beta_carries_the_obstacles_motion_too(paper):
    """With a moving obstacle and the arm still, beta = S(t) - S(t - e) - e dS/dt(t): the
    obstacle path's second-order term, against finite differences in time."""
    q = paper.q0.copy()
    s = state_at(paper, q)
    li, oi, _ = s.closest_pair()
    o = paper.obstacles[oi]
    v, w = np.array([0.1, -0.2, 0.05]), np.array([0.0, 0.0, 0.0])

    def world_at(t):
        wd = taskqp.World(paper.obstacles)
        wd.set_pose(o.name, o.center + v * t, linear=v, angular=w)
        return wd

    # a sphere moving straight: S(t) along the path; beta against the second difference
    t, gaps = 0.5, []
    for e in (0.02, 0.01):
        beta = _beta(paper, q, q, (li, oi), world=None, t_prev=t - e, t=t)  # still world: 0
        assert beta == pytest.approx(0.0, abs=1e-12)
        s0 = state_at(paper, q, t - e, world=world_at(t - e))
        s0.pairs  # noqa: B018
        s0.finish()
        s0.world.set_pose(o.name, o.center + v * t, linear=v, angular=w)
        s0.begin(q, t, np.zeros(7), s0.q_start)
        S_last, dq, elapsed = s0.last_step
        raw = s0.pairs.S[li, oi] - S_last[li, oi] - elapsed * s0.pair_rates[li, oi]
        fd = -0.5 * (_S(paper, q, (li, oi), world_at(t + e), t + e)
                     - 2 * _S(paper, q, (li, oi), world_at(t), t)
                     + _S(paper, q, (li, oi), world_at(t - e), t - e))
        gaps.append(abs(raw - fd))
    assert gaps[1] <= gaps[0] / 4 + 1e-12, gaps


@settings(max_examples=200, deadline=None)
@given(d=st.floats(1e-3, 1e3), h=st.floats(0.0, 10.0), dt=st.floats(1e-4, 0.05),
       rate=st.floats(1.0, 1e4), frac=st.floats(0.0, 1.0), share=st.floats(0.01, 1.0))
def test_braking_lets_the_arm_stop_before_the_bound(d, h, dt, rate, frac, share):
    """Approach at the most the capped row allows, then brake by the share of the box the row
    counts on (dS/dt up by share * d a step): h never goes below 0. ``row`` (1,) with box
    [prev - d, prev + d] gives exactly d; h - 0 is the barrier."""
    row, prev = np.array([1.0]), np.array([0.0])
    lb, ub = prev - d, prev + d
    cut = pd._braking(row, h, lb, ub, prev, share, rate, dt)
    allowed = rate * h - cut  # the approach rate the row allows [1/s]
    assert 0.0 <= cut <= rate * h
    v = frac * allowed  # any approach rate the row allows
    x = h - v * dt  # this step
    while v > 0.0:  # then brake: the approach rate falls by share * d each step
        v = max(v - share * d, 0.0)
        x -= v * dt
    assert x >= -1e-9 * max(1.0, h)


SCENES = [(889, "panda"), (97, "panda"), (518, "ur5_robot")]


def _run(index, robot, bound=None, **setting):
    """(least margin slack [m], infeasible cycles) of a sweep scene at 10 ms under the default
    stack with 50 rad/s^2 on every joint (tasks/qp_a50.py: what these scenes were found with;
    the Panda's own limits are the default now, and what they do to scene 825 at this period
    is in docs/reliability.md), with its bound on S set to ``bound`` instead of the margin if
    given."""
    sc, _ = make_scene(SceneSpec(seed=0, index=index, robot=robot, dt=0.01, duration=1.5))
    stack = load_stack("tasks/qp_a50.py", sc)
    if bound is not None:
        stack.configure({"PseudoDistance.margin": None, "PseudoDistance.bound": bound})
    for k, v in setting.items():
        setattr(stack.constraints[0], k, v)
    m = compute_metrics(simulate(sc, stack, compute_metrics=False), 1e-3)
    return min(o["margin_slack"] for o in m["obstacles"]), m["infeasible_cycles"]


@pytest.mark.parametrize("index, robot", SCENES)
def test_the_two_terms_keep_the_margin_the_first_order_barrier_loses(index, robot):
    """Three sweep scenes (seed 0, the default stack with S >= 0.2 as it was when they were
    drawn) where the first-order barrier at dt = 10 ms lost 0.08 to 3.1 mm of its promised
    margin at the control samples (the first two by the second-order term;
    518 by approaching two obstacles faster than the acceleration limits can stop, 6 cycles
    infeasible): with the two terms the loss is below 20 um (docs/geometry.md) and at most one
    cycle is infeasible."""
    before, _ = _run(index, robot, bound=0.2, curvature=False, braking=False)
    after, infeasible = _run(index, robot, bound=0.2)
    assert before < -5e-5  # what the first-order barrier loses here
    assert after > -2e-5, (before, after)
    assert infeasible <= 1


@pytest.mark.parametrize("index, robot", [(825, "panda"), (415, "xarm7")])
def test_a_braking_share_leaves_room_for_a_second_row(index, robot):
    """Two sweep scenes (seed 0, the default stack's 5 mm margin) where a link slides along one
    obstacle at the bound while another comes in fast: with the whole box counted on for each
    row (share 1) the QP turned infeasible and the margin went by 0.18-1.25 mm; counting on a
    default share (0.4) of it, the margin is kept (to 20 um) and every cycle is feasible. The
    other side of the window is tests/test_moving.py: a sphere driven at the arm, where a
    smaller share (0.33) asked for retreats the box could not give (13 infeasible cycles)."""
    whole, infeasible_whole = _run(index, robot, braking_share=1.0)
    shared, infeasible = _run(index, robot)
    assert whole < -1e-4 and infeasible_whole >= 2, (whole, infeasible_whole)
    assert shared > -2e-5 and infeasible == 0, (shared, infeasible)
