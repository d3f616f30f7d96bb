"""Compiled single-sphere marches of a banded grain model (imported only with numba).

Two kernels: :func:`march_inert` (below) and :func:`react_batch`, the sub-step loop of
:func:`femhotspot.grain.reaction.react` (conduction, melting and decomposition solved
together; see the section "reacting grain" at the end of this module).

:func:`march_inert` runs a stretch of the steady coupling's inert grain march
(:func:`femhotspot.steady.coupling.march`) for one sphere of a banded model (FE P1 and the
finite differences, tridiagonal; FE P2, bandwidth 2) in one compiled call: the source
deposit, the TR-BDF2 or backward Euler step with its semismooth Newton, backtracking
and Chernoff relaxation
(:meth:`femhotspot.grain.base.RadialModel._solve_stage`), and the per-step diagnostics.
The operations are those of the numpy path in the same order, on the same per-node
formulas (the melting law's ``melt_*`` of :mod:`.enthalpy`), so the two agree to
round-off; only the residual norms are summed in a different order (they decide
convergence, never a value).  The band solves are the algorithms of the LAPACK
routines the numpy path calls, ``dgtsv`` (tridiagonal) and ``dgbsv`` (``dgbtf2`` +
``dgbtrs``: banded LU with partial pivoting), restated here because a compiled kernel
cannot call scipy's LAPACK without losing numba's on-disk cache.

Why a kernel: the numpy path spends ~150 us per step of a 101-node sphere in Python
and numpy call overheads, ~30x the arithmetic.  A stage that does not converge returns
control to the numpy path for that step (which retries it with halved steps), so the
kernel never needs the retry logic.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from .base import GAMMA
from .enthalpy import (
    melt_excess,
    melt_linearization,
    melt_liquid_fraction,
    melt_piece,
    melt_temperature,
)
from .reaction import (
    HMIN,
    first_order_root,
    rate_constant,
    reaction_rate,
    step_factor,
    step_ratio,
)

#: Return codes of :func:`march_inert`.
OK, FAILED = 0, 1


@njit
def _gtsv(dl, d, du, b):
    """Solve the tridiagonal system in place (LAPACK dgtsv, one right-hand side).

    ``dl`` (n-1,) sub-, ``d`` (n,) main, ``du`` (n-1,) super-diagonal; ``b`` becomes
    the solution.  Returns 0, or i + 1 if the i-th pivot is exactly zero.
    """
    n = d.size
    for i in range(n - 1):
        last = i == n - 2        # the last elimination has no second superdiagonal
        if abs(d[i]) >= abs(dl[i]):
            if d[i] == 0.0:
                return i + 1
            fact = dl[i] / d[i]
            d[i + 1] = d[i + 1] - fact * du[i]
            b[i + 1] = b[i + 1] - fact * b[i]
            if not last:
                dl[i] = 0.0
        else:
            fact = d[i] / dl[i]
            d[i] = dl[i]
            temp = d[i + 1]
            d[i + 1] = du[i] - fact * temp
            if not last:
                dl[i] = du[i + 1]
                du[i + 1] = -fact * dl[i]
            du[i] = temp
            temp = b[i]
            b[i] = b[i + 1]
            b[i + 1] = temp - fact * b[i + 1]
    if d[n - 1] == 0.0:
        return n
    b[n - 1] = b[n - 1] / d[n - 1]
    if n > 1:
        b[n - 2] = (b[n - 2] - du[n - 2] * b[n - 1]) / d[n - 2]
    for i in range(n - 3, -1, -1):
        b[i] = (b[i] - du[i] * b[i + 1] - dl[i] * b[i + 2]) / d[i]
    return 0


@njit
def _matvec(ab, x, y):
    """y = A x for a banded A in LAPACK band storage, in Banded.matvec's order."""
    n = x.size
    bw = (ab.shape[0] - 1) // 2
    for i in range(n):
        y[i] = ab[bw, i] * x[i]
    for k in range(1, bw + 1):
        for i in range(n - k):
            y[i] = y[i] + ab[bw - k, i + k] * x[i + k]
        for i in range(k, n):
            y[i] = y[i] + ab[bw + k, i - k] * x[i - k]


@njit
def _gbsv(ab, kl, ku, b):
    """Solve the banded system in place (LAPACK dgbsv = dgbtf2 + dgbtrs, one right-hand
    side, for the small bandwidths where dgbtrf runs its unblocked dgbtf2).

    ``ab`` (2 kl + ku + 1, n) holds the matrix in rows kl.. (A[i, j] at
    ab[kl + ku + i - j, j]) and is overwritten by the factors; ``b`` becomes the
    solution.  Returns 0, or j + 1 if the j-th pivot is exactly zero.
    """
    n = ab.shape[1]
    kv = ku + kl
    ipiv = np.empty(n, np.int64)
    for j in range(ku + 1, min(kv, n)):
        for i in range(kv - j, kl):
            ab[i, j] = 0.0
    ju = 0
    for j in range(n):
        if j + kv < n:
            for i in range(kl):
                ab[i, j + kv] = 0.0
        km = min(kl, n - 1 - j)
        jp = 0
        best = abs(ab[kv, j])
        for i in range(1, km + 1):
            if abs(ab[kv + i, j]) > best:
                best = abs(ab[kv + i, j])
                jp = i
        ipiv[j] = jp + j
        if ab[kv + jp, j] == 0.0:
            return j + 1
        ju = max(ju, min(j + ku + jp, n - 1))
        if jp != 0:
            for c in range(ju - j + 1):
                t = ab[kv + jp - c, j + c]
                ab[kv + jp - c, j + c] = ab[kv - c, j + c]
                ab[kv - c, j + c] = t
        if km > 0:
            r = 1.0 / ab[kv, j]
            for i in range(1, km + 1):
                ab[kv + i, j] = ab[kv + i, j] * r
            for c in range(1, ju - j + 1):
                y = ab[kv - c, j + c]
                if y != 0.0:
                    t = -y
                    for i in range(1, km + 1):
                        ab[kv + i - c, j + c] = ab[kv + i - c, j + c] + ab[kv + i, j] * t
    # dgbtrs: L (row interchanges and multipliers), then U by back substitution
    for j in range(n - 1):
        lm = min(kl, n - 1 - j)
        piv = ipiv[j]
        if piv != j:
            t = b[piv]
            b[piv] = b[j]
            b[j] = t
        if b[j] != 0.0:
            t = -b[j]
            for i in range(1, lm + 1):
                b[j + i] = b[j + i] + ab[kv + i, j] * t
    for j in range(n - 1, -1, -1):
        if b[j] != 0.0:
            b[j] = b[j] / ab[kv, j]
            t = b[j]
            for i in range(j - 1, max(0, j - kv) - 1, -1):
                b[i] = b[i] - t * ab[kv + i - j, j]
    return 0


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
def _solve(Mab, Kab, c, d, rhs, x):
    """x = (M + c K diag(d))^-1 rhs, as RadialModel.banded_solve; returns info."""
    n = rhs.size
    bw = (Mab.shape[0] - 1) // 2
    if bw == 1:
        dl = np.empty(n - 1)
        dd = np.empty(n)
        du = np.empty(n - 1)
        for j in range(n):
            # column j of K diag(d) is d_j times column j of K, in band storage ab[:, j]
            dd[j] = Mab[1, j] + Kab[1, j] * c * d[j]
            if j > 0:
                du[j - 1] = Mab[0, j] + Kab[0, j] * c * d[j]
            if j < n - 1:
                dl[j] = Mab[2, j] + Kab[2, j] * c * d[j]
            x[j] = rhs[j]
        return _gtsv(dl, dd, du, x)
    work = np.zeros((3 * bw + 1, n))
    for r in range(2 * bw + 1):
        for j in range(n):
            work[bw + r, j] = Mab[r, j] + Kab[r, j] * c * d[j]
    for j in range(n):
        x[j] = rhs[j]
    return _gbsv(work, bw, bw, x)


@njit
def _residual(Mab, Kab, c, b, theta, melting, Ts0, um, lat):
    """(||M theta + c K T(theta) - b||, || |M| |theta| + c |K| |T(theta)| + |b| || + 1e-300)."""
    n = theta.size
    T = np.empty(n)
    _excess(theta, T, melting, Ts0, um, lat)
    Mu = np.empty(n)
    KT = np.empty(n)
    _matvec(Mab, theta, Mu)
    _matvec(Kab, T, KT)
    aM = np.abs(Mab)
    aK = np.abs(Kab)
    au = np.abs(theta)
    aT = np.abs(T)
    bM = np.empty(n)
    bK = np.empty(n)
    _matvec(aM, au, bM)
    _matvec(aK, aT, bK)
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
        _matvec(Mab, theta, Mu)
        _matvec(Mab, tex, Mt)
        for i in range(n):
            rhs[i] = b[i] - Mu[i] + Mt[i]
        if _solve(Mab, Kab, c, ones, rhs, x) != 0:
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
        return 1, _solve(Mab, Kab, c, ones, b, out) == 0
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
            _matvec(Kab, off, Koff)
            for i in range(n):
                rhs[i] = b[i] - c * Koff[i]
        else:
            for i in range(n):
                rhs[i] = b[i]
        if _solve(Mab, Kab, c, d, rhs, un) != 0:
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
        _matvec(Mab, theta, b)
        return _stage(Mab, Kab, dtau, b, theta, out, melting, Ts0, um, lat, tol)
    c = 0.5 * GAMMA * dtau
    Mu = np.empty(n)
    T = np.empty(n)
    KT = np.empty(n)
    _matvec(Mab, theta, Mu)
    _excess(theta, T, melting, Ts0, um, lat)
    _matvec(Kab, T, KT)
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
    _matvec(Mab, ug, Mg)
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


# ------------------------------------------------------------------ reacting grain
#
# The reacting march of :func:`femhotspot.grain.reaction.react`, one sphere at a time:
# the same sub-steps, stages, Newton iterations and line searches as the numpy loop, with
# its per-node formulas (rate_constant, reaction_rate, first_order_root, step_ratio,
# step_factor: jitable, so there is one copy of each).  A sphere the kernel cannot
# finish returns REDO with its fields untouched, and the numpy loop redoes it (the
# burn-out of a node at the smallest sub-step, a singular stage matrix); the numpy
# loop therefore owns those rare paths and their error messages.

#: Return code of a sphere the numpy loop must redo.
REDO = 2


@njit
def _reacted(a, hk, n, m, seed):
    """Scalar :func:`femhotspot.grain.reaction.local_reacted`: (lambda, d lambda / d hk)."""
    if m > 0.0:
        lo, hi = a, 1.0
        for _ in range(64):
            mid = 0.5 * (lo + hi)
            if mid - a - hk * (max(1.0 - mid, 0.0) ** n * (mid + seed) ** m) < 0.0:
                lo = mid
            else:
                hi = mid
        lam = 0.5 * (lo + hi)
        f = max(1.0 - lam, 0.0) ** n * (lam + seed) ** m
        df = ((-n * max(1.0 - lam, 1e-300) ** (n - 1.0) * (lam + seed) ** m if n else 0.0)
              + max(1.0 - lam, 0.0) ** n * m * (lam + seed) ** (m - 1.0))
        g1 = 1.0 - hk * df
        return lam, f / (g1 if abs(g1) > 1e-300 else 1e-300)
    if n == 1.0:
        return first_order_root(a, hk)
    if n == 0.0:
        raw = a + hk
        return min(raw, 1.0), (1.0 if raw < 1.0 else 0.0)
    lo, hi = a, 1.0
    for _ in range(64):
        mid = 0.5 * (lo + hi)
        if mid - a - hk * (1.0 - mid) ** n < 0.0:
            lo = mid
        else:
            hi = mid
    lam = 0.5 * (lo + hi)
    rem = max(1.0 - lam, 0.0)
    dg = 1.0 + hk * n * (rem if rem > 0 else 1e-300) ** (n - 1.0)
    return lam, rem ** n / dg


@njit
def _excess_direct(theta, out, melting, um, lat):
    """out = T(theta) - Ts0 as Enthalpy.excess forms it (never through T)."""
    for i in range(theta.size):
        out[i] = melt_excess(theta[i], um, lat) if melting else theta[i]


@njit
def _temperature(theta, out, melting, Ts0, um, lat):
    """out = T(theta) as Enthalpy.temperature forms it."""
    for i in range(theta.size):
        out[i] = melt_temperature(theta[i], Ts0, um, lat) if melting else Ts0 + theta[i]


@njit
def _rx_evaluate(Mab, Kab, aMab, aKab, W, c, h, b, a, theta, melting, Ts0, um, lat, q, lnZ,
                 Ta, order, m, seed, F, lam, jac):
    """The reacting stage's residual F (and lambda(theta), its Jacobian factor) at theta;
    returns (||F||, ||scale|| + 1e-300) as reaction._stage's ``evaluate``."""
    n = theta.size
    Tr = np.empty(n)
    _excess_direct(theta, Tr, melting, um, lat)
    Mu = np.empty(n)
    KT = np.empty(n)
    _matvec(Mab, theta, Mu)
    _matvec(Kab, Tr, KT)
    au = np.abs(theta)
    aT = np.abs(Tr)
    bM = np.empty(n)
    bK = np.empty(n)
    _matvec(aMab, au, bM)
    _matvec(aKab, aT, bK)
    r2 = 0.0
    s2 = 0.0
    for i in range(n):
        T = Ts0 + Tr[i]
        k = rate_constant(T, lnZ, Ta)
        li, dl = _reacted(a[i], h * k, order, m, seed)
        lam[i] = li
        jac[i] = dl * h * k * Ta / max(T, 1.0) ** 2
        qw = q * W[i]
        F[i] = Mu[i] + c * KT[i] - qw * (li - a[i]) - b[i]
        sc = bM[i] + c * bK[i] + qw * abs(li - a[i]) + abs(b[i])
        r2 += F[i] * F[i]
        s2 += sc * sc
    return math.sqrt(r2), math.sqrt(s2) + 1e-300


@njit
def _solve_extra(Mab, Kab, c, d, extra, rhs, x):
    """x = (M + c K diag(d) + diag(extra))^-1 rhs, as RadialModel.banded_solve."""
    n = rhs.size
    bw = (Mab.shape[0] - 1) // 2
    if bw == 1:
        dl = np.empty(n - 1)
        dd = np.empty(n)
        du = np.empty(n - 1)
        for j in range(n):
            dd[j] = Mab[1, j] + Kab[1, j] * c * d[j] + extra[j]
            if j > 0:
                du[j - 1] = Mab[0, j] + Kab[0, j] * c * d[j]
            if j < n - 1:
                dl[j] = Mab[2, j] + Kab[2, j] * c * d[j]
            x[j] = rhs[j]
        return _gtsv(dl, dd, du, x)
    work = np.zeros((3 * bw + 1, n))
    for r in range(2 * bw + 1):
        for j in range(n):
            work[bw + r, j] = Mab[r, j] + Kab[r, j] * c * d[j]
    for j in range(n):
        work[2 * bw, j] = work[2 * bw, j] + extra[j]
        x[j] = rhs[j]
    return _gbsv(work, bw, bw, x)


@njit
def _rx_stage(Mab, Kab, aMab, aKab, W, c, h, b, a, theta0, melting, Ts0, um, lat, q, lnZ, Ta,
              order, m, seed, tol, theta, lam):
    """reaction._stage for one sphere, into ``theta``, ``lam``; returns (iterations, code):
    0 converged, 1 failed (the step is retried smaller), REDO singular."""
    n = theta0.size
    theta[:] = theta0
    F = np.empty(n)
    jac = np.empty(n)
    rn, sc = _rx_evaluate(Mab, Kab, aMab, aKab, W, c, h, b, a, theta, melting, Ts0, um, lat,
                          q, lnZ, Ta, order, m, seed, F, lam, jac)
    done = rn <= tol * sc
    failed = False
    iters = 0
    d = np.empty(n)
    extra = np.empty(n)
    rhs = np.empty(n)
    delta = np.empty(n)
    trial = np.empty(n)
    Ft = np.empty(n)
    lt = np.empty(n)
    jt = np.empty(n)
    for _ in range(40):
        if done or failed:
            break
        iters += 1
        for i in range(n):
            inside = melting and theta[i] > um and theta[i] < um + lat
            d[i] = 0.0 if inside else 1.0
            extra[i] = -q * W[i] * jac[i] * d[i]
            rhs[i] = -F[i]
        if _solve_extra(Mab, Kab, c, d, extra, rhs, delta) != 0:
            return iters, REDO
        step = 1.0
        taken = False
        for _ls in range(12):
            for i in range(n):
                trial[i] = theta[i] + step * delta[i]
            rt, st = _rx_evaluate(Mab, Kab, aMab, aKab, W, c, h, b, a, trial, melting,
                                  Ts0, um, lat, q, lnZ, Ta, order, m, seed, Ft, lt, jt)
            if rt < rn:
                theta[:] = trial
                F[:] = Ft
                lam[:] = lt
                jac[:] = jt
                rn, sc = rt, st
                taken = True
                break
            step = 0.5 * step
        if rn <= tol * sc:
            done = True
        elif not taken:
            # no descent: the round-off floor if the residual is already tiny
            if rn <= 10.0 * tol * sc:
                done = True
            else:
                failed = True
    return iters, (0 if done and not failed else 1)


@njit
def _rx_one_step(Mab, Kab, aMab, aKab, W, theta, lam, h, tpt, euler, melting, Ts0, um, lat,
                 q, lnZ, Ta, order, m, seed, tol, un, ln):
    """reaction._one_step for one sphere into ``un``, ``ln``; (iterations, code)."""
    n = theta.size
    Mu = np.empty(n)
    _matvec(Mab, theta, Mu)
    if euler:
        return _rx_stage(Mab, Kab, aMab, aKab, W, h, h * tpt, Mu, lam, theta, melting, Ts0,
                         um, lat, q, lnZ, Ta, order, m, seed, tol, un, ln)
    c = 0.5 * GAMMA * h
    cp = c * tpt
    T0 = np.empty(n)
    E = np.empty(n)
    KE = np.empty(n)
    _temperature(theta, T0, melting, Ts0, um, lat)
    _excess_direct(theta, E, melting, um, lat)
    _matvec(Kab, E, KE)
    a1 = np.empty(n)
    b1 = np.empty(n)
    for i in range(n):
        a1[i] = min(lam[i] + cp * reaction_rate(T0[i], lam[i], lnZ, Ta, order, m, seed), 1.0)
        b1[i] = Mu[i] - c * KE[i] + q * W[i] * (a1[i] - lam[i])
    ug = np.empty(n)
    lg = np.empty(n)
    n1, c1 = _rx_stage(Mab, Kab, aMab, aKab, W, c, cp, b1, a1, theta, melting, Ts0, um, lat, q,
                       lnZ, Ta, order, m, seed, tol, ug, lg)
    if c1 == REDO:
        return n1, REDO
    g2 = GAMMA * (2.0 - GAMMA)
    w0 = (1.0 - GAMMA) ** 2
    Mg = np.empty(n)
    _matvec(Mab, ug, Mg)
    a2 = np.empty(n)
    b2 = np.empty(n)
    be = False
    for i in range(n):
        a2[i] = (lg[i] - w0 * lam[i]) / g2
        be = be or a2[i] > 1.0
        a2[i] = min(a2[i], 1.0)
        b2[i] = (Mg[i] - w0 * Mu[i]) / g2
    n2, c2 = _rx_stage(Mab, Kab, aMab, aKab, W, c, cp, b2, a2, ug, melting, Ts0, um, lat,
                       q, lnZ, Ta, order, m, seed, tol, un, ln)
    if c2 == REDO:
        return n1 + n2, REDO
    code = max(c1, c2)
    if be:
        # BDF2 would extrapolate lambda past 1: backward Euler for this step (as numpy)
        n3, code = _rx_stage(Mab, Kab, aMab, aKab, W, h, h * tpt, Mu, lam, theta, melting,
                             Ts0, um, lat, q, lnZ, Ta, order, m, seed, tol, un, ln)
        n2 += n3
    return n1 + n2, code


@njit
def _measure(crit, theta, lam, w, melting, Ts0, um, lat, T):
    """reaction.progress for one sphere (T: scratch)."""
    if crit == 0:
        return lam.max()
    if crit == 1:
        return 3.0 * np.dot(lam, w)
    _temperature(theta, T, melting, Ts0, um, lat)
    return T.max()


@njit
def _rx_sphere(Mab, Kab, aMab, aKab, W, wavg, theta, lam, total, tpt, h, thr, trbdf2, melting,
               Ts0, um, lat, q, lnZ, Ta, order, m, seed, dlnk, dlambda, crit, tol, stop,
               counts, out):
    """The sub-step loop of reaction._react_numpy for one sphere (theta, lam in place).

    Returns (code, h): OK, or REDO (theta and lam then hold a partial march: the caller
    keeps the originals).  ``counts`` receives substeps, iterations, rejected, forced;
    ``out`` cross, cross node, done (as a fraction of ``total``).
    """
    n = theta.size
    eps = 1e-13
    done = 0.0
    cross = math.nan
    node = -1
    un = np.empty(n)
    ln = np.empty(n)
    T0 = np.empty(n)
    T1 = np.empty(n)
    while True:
        if not done < total * (1.0 - eps):
            break
        if stop and math.isfinite(cross):
            break
        hh = min(h, total - done)
        hmin = HMIN * total
        forced = hh <= hmin
        if forced:
            hh = min(hmin, total - done)
        it, code = _rx_one_step(Mab, Kab, aMab, aKab, W, theta, lam, hh, tpt,
                                forced or not trbdf2, melting, Ts0, um, lat, q, lnZ, Ta,
                                order, m, seed, tol, un, ln)
        failed = code != 0
        if code == REDO or (forced and failed):
            return REDO, h
        counts[1] += it
        _temperature(theta, T0, melting, Ts0, um, lat)
        _temperature(un, T1, melting, Ts0, um, lat)
        ratio = -math.inf
        finite = True
        for i in range(n):
            r = step_ratio(q, Ta, ln[i] - lam[i], min(T0[i], T1[i]), dlnk, dlambda)
            # the max of numpy's reduction: nan wins
            if math.isnan(r) or r > ratio or math.isnan(ratio):
                ratio = r
            finite = finite and math.isfinite(un[i])
        ok = (not failed) and math.isfinite(ratio) and (ratio <= 1.0 or forced) and finite
        if forced and ok:
            counts[3] += 1
        if ok:
            m0 = _measure(crit, theta, lam, wavg, melting, Ts0, um, lat, T0)
            m1 = _measure(crit, un, ln, wavg, melting, Ts0, um, lat, T1)
            if math.isnan(cross) and m0 < thr and m1 >= thr:
                frac = (thr - m0) / (m1 - m0)
                cross = (done + frac * hh) / total
                if crit == 2:
                    _temperature(un, T1, melting, Ts0, um, lat)
                    node = np.argmax(T1)
                else:
                    node = np.argmax(ln)
            theta[:] = un
            lam[:] = ln
            done += hh
            counts[0] += 1
        else:
            counts[2] += 1
        h = hh * step_factor(ratio, ok, failed).item()
    out[0] = cross
    out[1] = node
    out[2] = done / total
    return OK, h


@njit
def react_batch(Mab, Kab, aMab, aKab, W, wavg, U, LAM, total, tpt, h, thr, trbdf2,
                melting, Ts0, um, lat, q, lnZ, Ta, order, m, seed, dlnk, dlambda, crit, tol,
                stop, code, counts, cross, node, done):
    """:func:`femhotspot.grain.reaction.react` for a batch, sphere by sphere (each has
    its own sub-steps there too); U, LAM, h in place, per-sphere ``code`` (OK, or REDO:
    that sphere's row is left as it was, for the numpy loop)."""
    nb, n = U.shape
    out = np.empty(3)
    for b in range(nb):
        theta = U[b].copy()
        lam = LAM[b].copy()
        c, hb = _rx_sphere(Mab, Kab, aMab, aKab, W, wavg, theta, lam, total[b], tpt[b], h[b],
                           thr[b], trbdf2, melting, Ts0, um, lat, q, lnZ, Ta, order, m,
                           seed, dlnk, dlambda, crit, tol, stop, counts[b], out)
        code[b] = c
        if c == OK:
            U[b] = theta
            LAM[b] = lam
            h[b] = hb
            cross[b] = out[0]
            node[b] = int(out[1])
            done[b] = out[2]
