"""DAQP's C solver called from compiled code, without its Python binding.

``daqp.solve`` costs 4.4 us a call on a cycle's 7-variable problems, about 3 of them in the
binding (arguments parsed, result arrays made; ``python -m benchmarks.boundary``). The
binding's own extension module exports DAQP's C API, so the solver itself,
``daqp_quadprog(DAQPResult*, DAQPProblem*, DAQPSettings*)``, is called here from a kernel: the
symbol is given to LLVM by name (``llvmlite.binding.add_symbol``, at import), so that the
kernels that call it are cached on disk like any other (a ctypes function pointer would embed
this process's address and could not be).

The structs are filled as words in int64 buffers, by the layout of DAQP 0.11:

    DAQPProblem:  int n, m, ms; double *H, *f, *A, *bupper, *blower; int *sense; ...
    DAQPResult:   double *x, *lam; double fval, soft_slack; int exitflag; ...
    DAQPSettings: double primal_tol, dual_tol, zero_tol, pivot_tol, progress_tol;
                  int cycle_tol, iter_limit; ...

(the fields after these are left zero: no hierarchy, a plain QP). Another DAQP version may lay
them out otherwise, so :data:`AVAILABLE` is False unless the installed one is 0.11, and the
back-end checks once a process that the kernel and ``daqp.solve`` agree on three small
problems (:func:`agrees`); otherwise the callers use the Python binding.
``tests/test_daqp_c.py`` holds :func:`quadprog` to ``daqp.solve`` (the same C code: equal to
the last bit) on random feasible, infeasible and degenerate problems.
"""

from __future__ import annotations

import ctypes
from importlib.metadata import version
from typing import Any

import daqp
import llvmlite.binding
import numpy as np
from numba import types
from numpy.typing import NDArray

from ..kernels import kernel

#: the DAQP releases whose struct layout this module was written for
LAYOUT_VERSIONS = ("0.11.",)

#: whether the C solver can be called from kernels (else the Python binding is used); see also
#: :func:`agrees`, which the back-end asks once a process
AVAILABLE = version("daqp").startswith(LAYOUT_VERSIONS)

_WORDS = 32  # 256 bytes per struct buffer: more than DAQP 0.11's largest (settings, 136)

if AVAILABLE:
    _lib = ctypes.CDLL(daqp.__file__)
    for _name in ("daqp_quadprog", "daqp_default_settings"):
        llvmlite.binding.add_symbol(
            _name, ctypes.cast(getattr(_lib, _name), ctypes.c_void_p).value)
    _lib.daqp_default_settings.argtypes = [ctypes.c_void_p]
    _lib.daqp_default_settings.restype = None

# pointers pass as 64-bit integers (the same registers in the C calling convention)
_quadprog: Any = types.ExternalFunction(
    "daqp_quadprog", types.void(types.intp, types.intp, types.intp))


def settings(primal_tol: float, iter_limit: int) -> NDArray[np.int64]:
    """A DAQPSettings (as int64 words): DAQP's defaults with the primal tolerance and the
    iteration limit given; made once per back-end."""
    if not AVAILABLE:
        raise RuntimeError(f"DAQP {version('daqp')} is not one of {LAYOUT_VERSIONS}: "
                           "use daqp.solve")
    buf = np.zeros(_WORDS, dtype=np.int64)
    _lib.daqp_default_settings(buf.ctypes.data)
    buf.view(np.float64)[0] = primal_tol
    buf.view(np.int32)[11] = iter_limit  # after five doubles and cycle_tol
    return buf


@kernel
def quadprog(H, f, A, bupper, blower, sense, setting):
    """min 1/2 x^T H x + f^T x  s.t.  blower <= [x; A x] <= bupper, DAQP's dual active set.

    H (n, n), f (n,), A (m - n, n), bupper and blower (m,) (the first n: the simple bounds of
    x), sense (m,) int32 (0: an inequality, 5: an equality), all C-contiguous; ``setting``
    from :func:`settings`. Returns (x (n,), exitflag): 1 optimal, 2 optimal with soft
    constraints, < 0 failed (-1 infeasible, ...).
    """
    n, m = H.shape[0], bupper.shape[0]
    if not (H.flags.c_contiguous and A.flags.c_contiguous and f.flags.c_contiguous
            and bupper.flags.c_contiguous and blower.flags.c_contiguous
            and sense.flags.c_contiguous):
        raise ValueError("daqp_c.quadprog: arrays must be C-contiguous")
    problem = np.zeros(_WORDS, dtype=np.int64)
    counts = problem.view(np.int32)
    counts[0], counts[1], counts[2] = n, m, n
    problem[2] = H.ctypes.data
    problem[3] = f.ctypes.data
    problem[4] = A.ctypes.data
    problem[5] = bupper.ctypes.data
    problem[6] = blower.ctypes.data
    problem[7] = sense.ctypes.data
    out = np.empty(n + m)  # x, then the multipliers
    result = np.zeros(_WORDS, dtype=np.int64)
    result[0] = out.ctypes.data
    result[1] = out.ctypes.data + 8 * n
    _quadprog(result.ctypes.data, problem.ctypes.data, setting.ctypes.data)
    flag = result.view(np.int32)[8]
    if counts[0] != n:  # (reads problem after the call: it lives until the solver is done)
        flag = -100
    return out[:n], flag


_AGREES: list[bool] = []


def agrees() -> bool:
    """Whether :func:`quadprog` gives what ``daqp.solve`` gives (x to the last bit, the same
    exit flag) on three small problems, one with an active bound and an active row, one with
    an equality, one infeasible: the struct layout checked on this process's DAQP, once (a
    0.11 release laid out otherwise would show here rather than in a command). False also
    when the layout is not known (:data:`AVAILABLE`)."""
    if _AGREES:
        return _AGREES[0]
    ok = AVAILABLE
    if ok:
        setting = settings(1e-9, 1000)
        H = np.array([[2.0, 0.5, 0.0], [0.5, 1.0, 0.2], [0.0, 0.2, 3.0]])
        f = np.array([-4.0, 1.0, -2.0])
        A = np.array([[1.0, 1.0, 0.0], [0.0, -1.0, 1.0]])
        for bu, bl, sense in (
                ([0.8, 2.0, 2.0, 1.0, 0.5], [-2.0, -2.0, -2.0, -1e20, -1e20], [0, 0, 0, 0, 0]),
                ([2.0, 2.0, 2.0, 0.3, 0.5], [-2.0, -2.0, -2.0, 0.3, -1e20], [0, 0, 0, 5, 0]),
                ([2.0, 2.0, 2.0, -5.0, 0.5], [-2.0, -2.0, -2.0, -1e20, -1e20], [0, 0, 0, 0, 0])):
            u, lo = np.array(bu), np.array(bl)
            sn = np.array(sense, dtype=np.int32)
            x_py, _, flag_py, _ = daqp.solve(H, f, A, u.copy(), lo.copy(), sn.copy(),
                                              primal_tol=1e-9, iter_limit=1000)
            x, flag = quadprog(H, f, A, u, lo, sn, setting)
            ok = ok and flag == flag_py and (flag < 1 or bool(np.array_equal(x, x_py)))
    _AGREES.append(ok)
    return ok
