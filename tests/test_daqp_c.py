"""DAQP's C solver called from a kernel (taskqp.controllers.daqp_c) against DAQP's own Python
binding, which calls the same C function: the same x and exit flag, to the last bit, on the
problems a cycle poses and on those the ladder meets (infeasible, equalities, degenerate)."""

from __future__ import annotations

import daqp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from taskqp.controllers import daqp_c
from taskqp.controllers.backends import BIG

pytestmark = pytest.mark.skipif(not daqp_c.AVAILABLE, reason="DAQP layout not known")


def _problem(rng, n, m_in, n_eq, kind):
    M = rng.standard_normal((n, n))
    H = M @ M.T + (1e-10 if kind == "degenerate" else 1e-2) * np.eye(n)
    f = rng.standard_normal(n) * 10.0 ** rng.uniform(-3, 3)
    A = rng.standard_normal((n_eq + m_in, n))
    if kind == "degenerate" and A.shape[0] >= 2:
        A[1] = A[0]  # a repeated row
    bu = np.concatenate([rng.uniform(0.01, 2, n), rng.uniform(-0.5, 1, n_eq + m_in)])
    bl = np.concatenate([-rng.uniform(0.01, 2, n), np.full(n_eq + m_in, -BIG)])
    if rng.random() < 0.3:  # some joints unbounded, as the lower levels' boxes are
        free = rng.random(n) < 0.5
        bu[:n][free], bl[:n][free] = BIG, -BIG
    sense = np.zeros(n + n_eq + m_in, dtype=np.int32)
    sense[n:n + n_eq] = 5
    bl[n:n + n_eq] = bu[n:n + n_eq]
    if kind == "infeasible" and m_in >= 2:
        A[-1] = -A[-2]  # a x <= u1 and -a x <= u2 with u1 + u2 < 0
        bu[-1] = -bu[-2] - 0.5
    return H, f, A, bu, bl, sense


@settings(max_examples=300, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 9), m_in=st.integers(0, 14),
       n_eq=st.integers(0, 3), kind=st.sampled_from(["plain", "infeasible", "degenerate"]))
def test_the_kernel_is_daqps_binding(seed, n, m_in, n_eq, kind):
    rng = np.random.default_rng(seed)
    n_eq = min(n_eq, n)
    H, f, A, bu, bl, sense = _problem(rng, n, m_in, n_eq, kind)
    setting = daqp_c.settings(1e-9, 1000)
    x_py, _, flag_py, _ = daqp.solve(H, f, A, bu.copy(), bl.copy(), sense.copy(),
                                      primal_tol=1e-9, iter_limit=1000)
    x, flag = daqp_c.quadprog(H, f, A, bu, bl, sense, setting)
    assert flag == flag_py
    if flag_py in (1, 2):
        np.testing.assert_array_equal(x, x_py)


def test_flags_and_settings_reach_the_solver():
    # an infeasible problem says so; an iteration limit of 1 stops a problem that needs more
    H, f = np.eye(2), np.array([-10.0, -10.0])
    A = np.array([[1.0, 0.0], [-1.0, 0.0]])
    sense = np.zeros(4, dtype=np.int32)
    bl = np.full(4, -BIG)
    bu = np.array([BIG, BIG, 1.0, -2.0])  # x0 <= 1 and x0 >= 2
    x, flag = daqp_c.quadprog(H, f, A, bu, bl, sense, daqp_c.settings(1e-9, 1000))
    assert flag == -1
    bu = np.array([BIG, BIG, 1.0, 1.0])
    x, flag = daqp_c.quadprog(H, f, A, bu, bl, sense, daqp_c.settings(1e-9, 1000))
    assert flag == 1 and x[0] == pytest.approx(1.0) and x[1] == pytest.approx(10.0)
    A3 = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    bu3 = np.array([BIG, BIG, 1.0, 1.0, 1.5])
    _, flag = daqp_c.quadprog(H, f, A3, bu3, np.full(5, -BIG), np.zeros(5, dtype=np.int32),
                              daqp_c.settings(1e-9, 1))
    _, _, flag_py, _ = daqp.solve(H, f, A3, bu3, np.full(5, -BIG), np.zeros(5, dtype=np.int32),
                                  primal_tol=1e-9, iter_limit=1)
    assert flag == flag_py and flag < 0


def test_a_strided_array_is_refused():
    H = np.eye(4)[:, ::2][:2]
    with pytest.raises(ValueError, match="C-contiguous"):
        daqp_c.quadprog(H, np.zeros(2), np.zeros((0, 2)), np.ones(2), -np.ones(2),
                        np.zeros(2, dtype=np.int32), daqp_c.settings(1e-9, 10))


def test_the_process_check_passes_and_the_backend_uses_the_kernel():
    from taskqp.controllers.backends import DaqpBackend

    assert daqp_c.agrees()
    assert DaqpBackend().setting is not None


def test_a_check_that_disagrees_turns_the_kernel_off(monkeypatch):
    from taskqp.controllers.backends import DaqpBackend

    monkeypatch.setattr(daqp_c, "_AGREES", [False])
    backend = DaqpBackend()
    assert backend.setting is None  # the Python binding, and the Python cascade
    x, ok = backend.solve(np.eye(2), np.array([-1.0, -1.0]), np.zeros((0, 2)), np.zeros(0),
                          np.zeros((0, 2)), np.zeros(0), -np.ones(2), np.full(2, 0.5))
    assert ok and np.allclose(x, 0.5)
