"""Compiled single-sphere inert march of a banded grain model (imported only with numba).

The reacting march (the sub-step loop of :func:`femhotspot.grain.reaction.react`) is
:mod:`._react_kernel`; the band algorithms both use are :mod:`._band`.

:func:`march_inert` runs a stretch of the steady coupling's inert grain march
(:func:`femhotspot.steady.coupling.march`) for one sphere of a banded model (FE P1 and the
finite differences, tridiagonal; FE P2, bandwidth 2) in one compiled call: the source
deposit, the TR-BDF2 or backward Euler step with its semismooth Newton, backtracking
and Chernoff relaxation
(:meth:`femhotspot.grain.base.RadialModel._solve_stage`), and the per-step diagnostics.
The operations are those of the numpy path in the same order, on the same per-node
formulas (the melting law's ``melt_*`` of :mod:`.enthalpy`), so the two agree to
round-off; only the residual norms are summed in a different order (they decide
convergence, never a value).  The band solves are the LAPACK algorithms the numpy path
calls (:mod:`._band`).

Why a kernel: the numpy path spends ~150 us per step of a 101-node sphere in Python
and numpy call overheads, ~30x the arithmetic.  A stage that does not converge returns
control to the numpy path for that step (which retries it with halved steps), so the
kernel never needs the retry logic.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from ._band import NO_EXTRA, band_solve, matvec, stage_products
from .base import GAMMA
from .enthalpy import (
    melt_linearization,
    melt_liquid_fraction,
    melt_piece,
    melt_temperature,
)

#: Return codes of :func:`march_inert`.
OK, FAILED = 0, 1


@njit
def _excess(theta, out, melting, Ts0, um, lat):
    """out = T(theta) - Ts0, formed as the numpy path forms it (through T)."""
    for i in range(theta.size):
        if melting:
            out[i] = melt_temperature(theta[i], Ts0, um, lat) - Ts0
        else:
            out[i] = (Ts0 + theta[i]) - Ts0


@njit
def _piece(theta, out, melting, um, lat):
    for i in range(theta.size):
        out[i] = melt_piece(theta[i], um, lat) if melting else 0


@njit
def _residual(Mab, Kab, c, b, theta, melting, Ts0, um, lat):
    """(||M theta + c K T(theta) - b||, || |M| |theta| + c |K| |T(theta)| + |b| || + 1e-300)."""
    n = theta.size
    T = np.empty(n)
    _excess(theta, T, melting, Ts0, um, lat)
    Mu, KT, bM, bK = stage_products(Mab, Kab, np.abs(Mab), np.abs(Kab), theta, T)
    r2 = 0.0
    s2 = 0.0
    for i in range(n):
        r = Mu[i] + c * KT[i] - b[i]
        s = bM[i] + c * bK[i] + abs(b[i])
        r2 += r * r
        s2 += s * s
    return math.sqrt(r2), math.sqrt(s2) + 1e-300


@njit
def _relax(Mab, Kab, c, b, theta, melting, Ts0, um, lat, tol):
    """Chernoff relaxation from theta (in place); returns (iterations, converged)."""
    n = theta.size
    tex = np.empty(n)
    Mu = np.empty(n)
    Mt = np.empty(n)
    rhs = np.empty(n)
    x = np.empty(n)
    ones = np.ones(n)
    for k in range(1, 301):
        _excess(theta, tex, melting, Ts0, um, lat)
        matvec(Mab, theta, Mu)
        matvec(Mab, tex, Mt)
        for i in range(n):
            rhs[i] = b[i] - Mu[i] + Mt[i]
        if band_solve(Mab, Kab, c, ones, NO_EXTRA, rhs, x) != 0:
            return k, False
        for i in range(n):
            theta[i] = theta[i] + x[i] - tex[i]
        rn, scale = _residual(Mab, Kab, c, b, theta, melting, Ts0, um, lat)
        if rn <= tol * scale:
            return k, True
    return 300, False


@njit
def _stage(Mab, Kab, c, b, theta0, out, melting, Ts0, um, lat, tol):
    """Solve M theta + c K T(theta) = b from theta0 into ``out``; returns (iterations,
    converged)."""
    n = b.size
    ones = np.ones(n)
    if not melting:
        return 1, band_solve(Mab, Kab, c, ones, NO_EXTRA, b, out) == 0
    theta = theta0.copy()
    piece = np.empty(n, np.int8)
    new_piece = np.empty(n, np.int8)
    _piece(theta, piece, melting, um, lat)
    d = np.empty(n)
    off = np.empty(n)
    Koff = np.empty(n)
    rhs = np.empty(n)
    un = np.empty(n)
    trial = np.empty(n)
    rn = math.inf
    iters = 0
    for it in range(1, 41):
        iters = it
        anyoff = False
        for i in range(n):
            d[i], off[i] = melt_linearization(piece[i], um, lat)
            anyoff = anyoff or off[i] != 0.0
        if anyoff:
            matvec(Kab, off, Koff)
            for i in range(n):
                rhs[i] = b[i] - c * Koff[i]
        else:
            for i in range(n):
                rhs[i] = b[i]
        if band_solve(Mab, Kab, c, d, NO_EXTRA, rhs, un) != 0:
            return iters, False
        _piece(un, new_piece, melting, um, lat)
        same = True
        for i in range(n):
            if new_piece[i] != piece[i]:
                same = False
                break
        if same:
            out[:] = un
            return iters, True
        # a node changed piece: backtrack along the step until the residual drops
        rnn, scale = _residual(Mab, Kab, c, b, un, melting, Ts0, um, lat)
        step = 1.0
        back = rnn >= rn
        while back and step > 1e-3:
            step = 0.5 * step
            for i in range(n):
                trial[i] = theta[i] + step * (un[i] - theta[i])
            rt, st = _residual(Mab, Kab, c, b, trial, melting, Ts0, um, lat)
            if rt < rn:
                un[:] = trial
                rnn = rt
                scale = st
                back = False
        if rnn <= tol * scale:
            out[:] = un
            return iters, True
        if rnn >= rn:        # stalled: relax from the last accepted iterate
            break
        theta[:] = un
        _piece(theta, piece, melting, um, lat)
        rn = rnn
    out[:] = theta
    nrel, ok = _relax(Mab, Kab, c, b, out, melting, Ts0, um, lat, tol)
    return iters + nrel, ok


@njit
def _step(Mab, Kab, theta, dtau, trbdf2, melting, Ts0, um, lat, tol, out):
    """One conduction step of RadialModel._step for one sphere; (iterations, ok)."""
    n = theta.size
    if not trbdf2:
        b = np.empty(n)
        matvec(Mab, theta, b)
        return _stage(Mab, Kab, dtau, b, theta, out, melting, Ts0, um, lat, tol)
    c = 0.5 * GAMMA * dtau
    Mu = np.empty(n)
    T = np.empty(n)
    KT = np.empty(n)
    matvec(Mab, theta, Mu)
    _excess(theta, T, melting, Ts0, um, lat)
    matvec(Kab, T, KT)
    b1 = np.empty(n)
    for i in range(n):
        b1[i] = Mu[i] - c * KT[i]
    ug = np.empty(n)
    n1, ok = _stage(Mab, Kab, c, b1, theta, ug, melting, Ts0, um, lat, tol)
    if not ok:
        return n1, False
    g2 = GAMMA * (2.0 - GAMMA)
    a2 = (1.0 - GAMMA) ** 2
    Mg = np.empty(n)
    matvec(Mab, ug, Mg)
    b2 = np.empty(n)
    for i in range(n):
        b2[i] = (Mg[i] - a2 * Mu[i]) / g2
    n2, ok = _stage(Mab, Kab, c, b2, ug, out, melting, Ts0, um, lat, tol)
    return n1 + n2, ok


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
    src = np.empty(n)
    un = np.empty(n)
    T = np.empty(n)
    iters = 0
    best_k = -1
    for k in range(k0, k1):
        row = k - chunk_at
        for i in range(n):
            src[i] = dEc[k] * chunk[row, i] + dEp[k]
        for i in range(n):
            un[i] = theta[i] + (0.5 * src[i] if strang else src[i])
        it, ok = _step(Mab, Kab, un, dtau[k], trbdf2, melting, Ts0, um, lat, tol, T)
        if not ok:
            return FAILED, k, iters, best_k
        iters += it
        if strang:
            for i in range(n):
                theta[i] = T[i] + 0.5 * src[i]
        else:
            theta[:] = T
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
