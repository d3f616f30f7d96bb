"""Compiled single-sphere inert march of a banded grain model (imported only with numba).

The reacting march (the sub-step loop of :func:`femhotspot.grain.reaction.react`) is
:mod:`._react_kernel`; the band algorithms both use are :mod:`._band`.

:func:`march_inert` runs a stretch of the steady coupling's inert grain march
(:func:`femhotspot.steady.coupling.march`) for one sphere of a banded model (FE P1 and the
finite differences, tridiagonal; FE P2, bandwidth 2) in one compiled call: the source
deposit, the TR-BDF2 or backward Euler step with its semismooth Newton, backtracking
and Chernoff relaxation, and the per-step diagnostics.  The step is the numpy path's own
code, :func:`femhotspot.grain.stage.step`, compiled on a batch of one sphere with the
constant-Cv melting law's per-node formulas (``melt_*`` of :mod:`.enthalpy`) and the
LAPACK algorithms restated (:mod:`._band`), so the two agree to round-off; only the
residual norms are summed in a different order (they decide convergence, never a
value).

Why a kernel: the numpy path spends ~150 us per step of a 101-node sphere in Python
and numpy call overheads, ~30x the arithmetic.  A stage that does not converge returns
control to the numpy path for that step (which retries it with halved steps), so the
kernel never needs the retry logic.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from .enthalpy import melt_liquid_fraction, melt_temperature
from .stage import step

#: Return codes of :func:`march_inert`.
OK, FAILED = 0, 1


@njit
def march_inert(theta, k0, k1, chunk, chunk_at, dEc, dEp, dtau, E_bulk, Mab, Kab, w,
                strang, trbdf2, melting, Ts0, um, lat, tol, slot, stored, T_max, lam_avg,
                err, best_T, best_theta):
    """Steps k0 <= k < k1 of the inert march, in place; returns (code, k, iterations,
    best step).

    ``theta`` is the field at step k0 and is advanced in place; on ``FAILED`` it holds the
    field at the start of step k (the numpy path redoes that step).  ``chunk`` holds
    the deposit profiles of steps chunk_at.., ``slot[k]`` the row of ``stored`` that
    receives the field after step k - 1 (or -1), ``best_T``/``best_theta`` the hottest
    state so far (its step is returned, -1 if not improved here).
    """
    n = theta.size
    ops = (Mab, Kab, np.abs(Mab), np.abs(Kab))
    law = (melting, Ts0, um, lat)
    src = np.empty(n)
    un = np.empty((1, n))
    T = np.empty(n)
    iters = 0
    best_k = -1
    for k in range(k0, k1):
        row = k - chunk_at
        for i in range(n):
            src[i] = dEc[k] * chunk[row, i] + dEp[k]
        for i in range(n):
            un[0, i] = theta[i] + (0.5 * src[i] if strang else src[i])
        new, it, failed = step(ops, law, un, dtau[k:k + 1], trbdf2, tol)
        if failed[0]:
            return FAILED, k, iters, best_k
        iters += it
        if strang:
            for i in range(n):
                theta[i] = new[0, i] + 0.5 * src[i]
        else:
            theta[:] = new[0]
        tm = -math.inf
        e = 0.0
        lam = 0.0
        for i in range(n):
            tm = max(tm, melt_temperature(theta[i], Ts0, um, lat) if melting else
                     Ts0 + theta[i])
        e = 3.0 * np.dot(theta, w)
        if melting:
            for i in range(n):
                T[i] = melt_liquid_fraction(theta[i], um, lat)
            lam = 3.0 * np.dot(T, w)
        T_max[k + 1] = tm
        lam_avg[k + 1] = lam
        eb = E_bulk[k + 1]
        err[k + 1] = abs(e - eb) / max(abs(eb), 1e-300)
        if tm > best_T[0]:
            best_T[0] = tm
            best_theta[:] = theta
            best_k = k + 1
        if slot[k + 1] >= 0:
            stored[slot[k + 1]] = theta
    return OK, k1, iters, best_k
