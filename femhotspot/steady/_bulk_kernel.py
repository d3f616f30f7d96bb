"""The steady bulk wave's right-hand side, compiled (imported only with numba).

:func:`femhotspot.steady.bulk.rhs_terms` with the Hayes cold curve
(:func:`femhotspot.eos.hayes.hayes_cold_nd`) inlined: the same formulas as the Python
right-hand side, so the two give the same values (tests/test_bulk_kernel.py).  A call
costs ~1 us instead of ~10 us, which is most of what the stiff solver spends outside
its own bookkeeping.
"""

from __future__ import annotations

import numpy as np

from .._jit import njit
from ..eos.hayes import hayes_cold_nd
from .bulk import rhs_terms


@njit
def rhs(y, last, k, cp):
    """The right-hand side at state ``y`` (5,); ``last`` the warm start (1,), ``k`` the
    wave constants of :func:`femhotspot.steady.bulk._rhs_factory`, ``cp`` the cold curve's."""
    out = np.empty(5)
    r = rhs_terms(y[0], y[1], last, k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8],
                  k[9], k[10], k[11], hayes_cold_nd, cp)
    for i in range(5):
        out[i] = r[i]
    return out


@njit
def rates(Y, last, k, cp):
    """:func:`rhs` at every column of ``Y`` (5, n), the warm start carried along."""
    n = Y.shape[1]
    out = np.empty((5, n))
    for j in range(n):
        r = rhs_terms(Y[0, j], Y[1, j], last, k[0], k[1], k[2], k[3], k[4], k[5], k[6],
                      k[7], k[8], k[9], k[10], k[11], hayes_cold_nd, cp)
        for i in range(5):
            out[i, j] = r[i]
    return out
