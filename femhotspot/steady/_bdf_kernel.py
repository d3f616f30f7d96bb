"""SciPy's BDF, compiled, for the steady bulk wave's five ODEs (imported only with numba).

:func:`integrate` is ``solve_ivp(rhs, (start, -1e9), y0, method="BDF", rtol, atol,
dense_output=True, events=[event])`` restated line by line in numba for the compiled
right-hand side of :mod:`._bulk_kernel`: SciPy's variable-order (1-5) BDF in its NDF
form with quasi-constant steps (``scipy/integrate/_ivp/bdf.py``: the difference array
D and ``change_D``, the Newton iteration ``solve_bdf_system``, the step and order
control), its finite-difference Jacobian (``num_jac`` with its adaptive factors), its
first step (``select_initial_step``), and solve_ivp's event handling (a sign change of
the event between steps located by Brent's method on the step's interpolant, the C
``brentq`` of SciPy, xtol = rtol = 4 eps).  The right-hand side is called in SciPy's
order (it warm-starts a density root from its last call).  What differs is only the
dense linear algebra: the 5 x 5 LU with partial pivoting (LAPACK's dgetrf/dgetrs in
SciPy) and the norms are written out, so values agree to round-off and the steps are
SciPy's (tests/test_bulk_kernel.py checks both on a set of waves).

Why: SciPy's BDF spends ~50 us of Python per step on five variables, ~80 % of a
coupled wave; compiled, a step costs a few microseconds.  The SciPy path stays the
reference (``bulk.backend = "numpy"``, or any solid but Hayes').
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate import OdeSolution

from .._jit import njit
from ..eos.hayes import hayes_cold_nd
from ..errors import IntegrationError
from .bulk import rhs_terms

MAX_ORDER = 5
NEWTON_MAXITER = 4
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
EPS = np.finfo(float).eps
NUM_JAC_DIFF_REJECT = EPS ** 0.875
NUM_JAC_DIFF_SMALL = EPS ** 0.75
NUM_JAC_DIFF_BIG = EPS ** 0.25
NUM_JAC_MIN_FACTOR = 1e3 * EPS
NUM_JAC_FACTOR_INCREASE = 10.0
NUM_JAC_FACTOR_DECREASE = 0.1

#: Return codes of :func:`integrate`.
EVENT, FAILED, BUDGET, BOUND = 1, -1, -2, 0
#: Kinds of event.
AT_END, AT_YIELD = 0, 1

_KAPPA = np.array([0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0])
_GAMMA = np.concatenate((np.zeros(1), np.cumsum(1.0 / np.arange(1, MAX_ORDER + 1))))
_ALPHA = (1.0 - _KAPPA) * _GAMMA
_ERROR_CONST = _KAPPA * _GAMMA + 1.0 / np.arange(1, MAX_ORDER + 2)


@njit
def _f(y, st):
    """The right-hand side (counted; ``st`` = (last, k, cp, counters))."""
    last, k, cp, cnt = st
    cnt[0] += 1
    r = rhs_terms(y[0], y[1], last, k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8],
                  k[9], k[10], k[11], hayes_cold_nd, cp)
    out = np.empty(5)
    for i in range(5):
        out[i] = r[i]
    return out


@njit
def _norm(x):
    """SciPy's RMS norm."""
    s = 0.0
    for v in x:
        s += v * v
    return math.sqrt(s) / math.sqrt(x.size)


@njit
def _lu(A):
    """LU with partial pivoting of a small dense matrix (dgetrf): (LU, pivots, ok)."""
    n = A.shape[0]
    LU = A.copy()
    piv = np.empty(n, np.int64)
    for j in range(n):
        p = j
        big = abs(LU[j, j])
        for i in range(j + 1, n):
            if abs(LU[i, j]) > big:
                big = abs(LU[i, j])
                p = i
        piv[j] = p
        if LU[p, j] == 0.0:
            return LU, piv, False
        if p != j:
            for c in range(n):
                t = LU[j, c]
                LU[j, c] = LU[p, c]
                LU[p, c] = t
        inv = 1.0 / LU[j, j]
        for i in range(j + 1, n):
            LU[i, j] *= inv
        for i in range(j + 1, n):
            lij = LU[i, j]
            if lij != 0.0:
                for c in range(j + 1, n):
                    LU[i, c] -= lij * LU[j, c]
    return LU, piv, True


@njit
def _lu_solve(LU, piv, b):
    n = b.size
    x = b.copy()
    for j in range(n):
        p = piv[j]
        if p != j:
            t = x[j]
            x[j] = x[p]
            x[p] = t
    for i in range(n):
        s = x[i]
        for c in range(i):
            s -= LU[i, c] * x[c]
        x[i] = s
    for i in range(n - 1, -1, -1):
        s = x[i]
        for c in range(i + 1, n):
            s -= LU[i, c] * x[c]
        x[i] = s / LU[i, i]
    return x


@njit
def _num_jac(y, f, threshold, factor, st):
    """SciPy's num_jac (dense): (J, factor), the columns evaluated in SciPy's order."""
    n = y.size
    fsign = np.empty(n)
    yscale = np.empty(n)
    h = np.empty(n)
    for i in range(n):
        fsign[i] = 1.0 if f[i] >= 0.0 else -1.0
        yscale[i] = fsign[i] * max(threshold, abs(y[i]))
        h[i] = (y[i] + factor[i] * yscale[i]) - y[i]
        while h[i] == 0.0:
            factor[i] *= 10.0
            h[i] = (y[i] + factor[i] * yscale[i]) - y[i]
    diff = np.empty((n, n))
    fnew = np.empty((n, n))
    for j in range(n):
        yj = y.copy()
        yj[j] += h[j]
        col = _f(yj, st)
        for i in range(n):
            fnew[i, j] = col[i]
            diff[i, j] = col[i] - f[i]
    max_ind = np.empty(n, np.int64)
    max_diff = np.empty(n)
    scale = np.empty(n)
    for j in range(n):
        m = 0
        best = abs(diff[0, j])
        for i in range(1, n):
            if abs(diff[i, j]) > best:     # argmax: the first of equal maxima
                best = abs(diff[i, j])
                m = i
        max_ind[j] = m
        max_diff[j] = best
        scale[j] = max(abs(f[m]), abs(fnew[m, j]))
    for j in range(n):
        if not max_diff[j] < NUM_JAC_DIFF_REJECT * scale[j]:
            continue
        new_factor = NUM_JAC_FACTOR_INCREASE * factor[j]
        h_new = (y[j] + new_factor * yscale[j]) - y[j]
        yj = y.copy()
        yj[j] += h_new
        col = _f(yj, st)
        m = 0
        best = abs(col[0] - f[0])
        for i in range(1, n):
            if abs(col[i] - f[i]) > best:
                best = abs(col[i] - f[i])
                m = i
        scale_new = max(abs(f[m]), abs(col[m]))
        if max_diff[j] * scale_new < best * scale[j]:
            factor[j] = new_factor
            h[j] = h_new
            for i in range(n):
                diff[i, j] = col[i] - f[i]
            scale[j] = scale_new
            max_diff[j] = best
    for j in range(n):
        for i in range(n):
            diff[i, j] /= h[j]
        if max_diff[j] < NUM_JAC_DIFF_SMALL * scale[j]:
            factor[j] *= NUM_JAC_FACTOR_INCREASE
        elif max_diff[j] > NUM_JAC_DIFF_BIG * scale[j]:
            factor[j] *= NUM_JAC_FACTOR_DECREASE
        factor[j] = max(factor[j], NUM_JAC_MIN_FACTOR)
    return diff, factor


@njit
def _compute_R(order, factor):
    M = np.zeros((order + 1, order + 1))
    for i in range(1, order + 1):
        for j in range(1, order + 1):
            M[i, j] = (i - 1 - factor * j) / i
    for j in range(order + 1):
        M[0, j] = 1.0
    for i in range(1, order + 1):        # cumprod along axis 0
        for j in range(order + 1):
            M[i, j] *= M[i - 1, j]
    return M


@njit
def _change_D(D, order, factor):
    R = _compute_R(order, factor)
    U = _compute_R(order, 1.0)
    RU = R @ U
    new = RU.T @ D[:order + 1]
    D[:order + 1] = new


@njit
def _event(kind, ev, y):
    if kind == AT_END:
        d = abs(ev[0] - y[0]) / ev[2]
        if ev[3] > 0.0:
            d = max(d, abs(ev[1] - y[1]) / ev[3])
        return d - ev[4]
    return y[0] - ev[0]


@njit
def _dense(t, t_new, h, order, D):
    """BdfDenseOutput at t: D_0 + sum_j D_j prod_{i<j} (t - t_shift_i) / denom_i."""
    n = D.shape[1]
    y = np.zeros(n)
    p = 1.0
    for j in range(order):
        p *= (t - (t_new - h * j)) / (h * (1 + j))
        for i in range(n):
            y[i] += D[j + 1, i] * p
    for i in range(n):
        y[i] += D[0, i]
    return y


@njit
def _brentq(kind, ev, t_old, t_new, h, order, D, xtol, rtol):
    """SciPy's C brentq on the event along the step's interpolant."""
    xpre, xcur = t_old, t_new
    xblk, fblk, spre, scur = 0.0, 0.0, 0.0, 0.0
    fpre = _event(kind, ev, _dense(xpre, t_new, h, order, D))
    fcur = _event(kind, ev, _dense(xcur, t_new, h, order, D))
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    for _ in range(100):
        if fpre != 0.0 and fcur != 0.0 and (math.copysign(1.0, fpre) !=
                                            math.copysign(1.0, fcur)):
            xblk = xpre
            fblk = fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre = scur
                scur = stry
            else:
                spre = sbis
                scur = sbis
        else:
            spre = sbis
            scur = sbis
        xpre = xcur
        fpre = fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0.0 else -delta
        fcur = _event(kind, ev, _dense(xcur, t_new, h, order, D))
    return xcur


@njit
def _newton(t_new, y_predict, c, psi, LU, piv, scale, tol, st):
    """solve_bdf_system: (converged, iterations, y, d)."""
    n = y_predict.size
    d = np.zeros(n)
    y = y_predict.copy()
    dy_norm_old = -1.0
    converged = False
    k = 0
    for k in range(NEWTON_MAXITER):
        f = _f(y, st)
        finite = True
        for v in f:
            finite = finite and math.isfinite(v)
        if not finite:
            break
        rhs = c * f - psi - d
        dy = _lu_solve(LU, piv, rhs)
        dy_norm = _norm(dy / scale)
        rate = -1.0 if dy_norm_old < 0.0 else dy_norm / dy_norm_old
        if rate >= 0.0 and (rate >= 1.0 or rate ** (NEWTON_MAXITER - k) / (1.0 - rate)
                            * dy_norm > tol):
            break
        y += dy
        d += dy
        if dy_norm == 0.0 or (rate >= 0.0 and rate / (1.0 - rate) * dy_norm < tol):
            converged = True
            break
        dy_norm_old = dy_norm
    return converged, k + 1, y, d


@njit
def _first_step(y, f, t0, t_bound, direction, rtol, atol, st):
    """select_initial_step (order 1)."""
    scale = atol + np.abs(y) * rtol
    d0 = _norm(y / scale)
    d1 = _norm(f / scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, abs(t_bound - t0))
    f1 = _f(y + h0 * direction * f, st)
    d2 = _norm((f1 - f) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** 0.5
    return min(100.0 * h0, h1, abs(t_bound - t0))


@njit
def _step(t, y, h_abs, order, n_equal, D, J, jac, t_bound, direction, rtol, atol,
          newton_tol, st):
    """BDF._step_impl: one accepted step, or a failure (the step fell below the spacing
    of t).  ``jac`` holds (LU, pivots, the Jacobian's factors, [has LU]); returns
    (ok, t_new, y_new, h_abs, n_equal, J, d, scale, error_norm, safety)."""
    LU, piv, factor_j, have = jac
    n = y.size
    min_step = 10.0 * abs(np.nextafter(t, direction * np.inf) - t)
    if h_abs < min_step:
        _change_D(D, order, min_step / h_abs)
        h_abs = min_step
        n_equal = 0
    current_jac = False
    while True:
        if h_abs < min_step:
            return False, t, y, h_abs, n_equal, J, y, y, 0.0, 0.0
        h = h_abs * direction
        t_new = t + h
        if direction * (t_new - t_bound) > 0.0:
            t_new = t_bound
            _change_D(D, order, abs(t_new - t) / h_abs)
            n_equal = 0
            have[0] = False
        h = t_new - t
        h_abs = abs(h)
        y_predict = np.zeros(n)
        for j in range(order + 1):
            y_predict += D[j]
        scale = atol + rtol * np.abs(y_predict)
        psi = np.zeros(n)
        for j in range(1, order + 1):
            psi += D[j] * _GAMMA[j]
        psi /= _ALPHA[order]
        c = h / _ALPHA[order]
        converged, n_iter, y_new, d = False, 0, y_predict, y_predict
        while not converged:
            if not have[0]:
                LU[:], piv[:], ok = _lu(np.eye(n) - c * J)
                if not ok:
                    break
                have[0] = True
            converged, n_iter, y_new, d = _newton(t_new, y_predict, c, psi, LU, piv, scale,
                                                  newton_tol, st)
            if not converged:
                if current_jac:
                    break
                J, _ = _num_jac(y_predict, _f(y_predict, st), atol, factor_j, st)
                st[3][2] += 1
                have[0] = False
                current_jac = True
        if not converged:
            h_abs *= 0.5
            _change_D(D, order, 0.5)
            n_equal = 0
            have[0] = False
            continue
        safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
        scale = atol + rtol * np.abs(y_new)
        error_norm = _norm(_ERROR_CONST[order] * d / scale)
        if error_norm <= 1.0:
            return True, t_new, y_new, h_abs, n_equal, J, d, scale, error_norm, safety
        factor = max(MIN_FACTOR, safety * error_norm ** (-1.0 / (order + 1)))
        h_abs *= factor
        _change_D(D, order, factor)
        n_equal = 0


@njit
def _new_order(D, order, d, scale, error_norm, safety, h_abs):
    """The differences after an accepted step, and SciPy's order and step choice once
    order + 1 equal steps were taken: (order, h_abs, changed)."""
    D[order + 2] = d - D[order + 1]
    D[order + 1] = d
    for i in range(order, -1, -1):
        D[i] += D[i + 1]
    em = _norm(_ERROR_CONST[order - 1] * D[order] / scale) if order > 1 else np.inf
    ep = _norm(_ERROR_CONST[order + 1] * D[order + 2] / scale) if order < MAX_ORDER else np.inf
    norms = (em, error_norm, ep)
    best, delta = -1.0, 0
    for q in range(3):
        fq = norms[q] ** (-1.0 / (order + q)) if norms[q] > 0.0 else np.inf
        if fq > best:                   # argmax: the first of equal maxima
            best, delta = fq, q - 1
    order += delta
    factor = min(MAX_FACTOR, safety * best)
    _change_D(D, order, factor)
    return order, h_abs * factor


@njit
def integrate(t0, y0, t_bound, rtol, atol, kind, ev, last, k, cp, budget, max_steps):
    """The solve (module docstring).  Returns (code, ts, ys, dense data, counters):
    ``code`` EVENT (the event ended it), BOUND (t_bound reached), FAILED (a step
    failed), BUDGET (more right-hand-side calls than ``budget``, or more steps than
    ``max_steps``); ``ts`` (m + 1,), ``ys`` (5, m + 1) with the event's root as the
    last point; dense data per step: t_old, t, h, order (m,) and D (m, 6, 5)
    (zero-padded), as SciPy's BdfDenseOutput; counters [evaluations, steps,
    Jacobians]."""
    n = y0.size
    cnt = np.zeros(3, np.int64)
    st = (last, k, cp, cnt)
    direction = 1.0 if t_bound > t0 else -1.0
    ts = np.empty(max_steps + 1)
    ys = np.empty((n, max_steps + 1))
    T_OLD, T_NEW, H = np.empty(max_steps), np.empty(max_steps), np.empty(max_steps)
    ORD = np.empty(max_steps, np.int64)
    DD = np.zeros((max_steps, MAX_ORDER + 1, n))
    ts[0] = t0
    ys[:, 0] = y0
    t = t0
    y = y0.copy()
    f = _f(y, st)
    h_abs = _first_step(y, f, t0, t_bound, direction, rtol, atol, st)
    newton_tol = max(10.0 * EPS / rtol, min(0.03, rtol ** 0.5))
    factor_j = np.full(n, EPS ** 0.5)
    J, factor_j = _num_jac(y, _f(y, st), atol, factor_j, st)   # jac_wrapped: f again
    D = np.zeros((MAX_ORDER + 3, n))
    D[0] = y
    D[1] = f * h_abs * direction
    order = 1
    n_equal = 0
    jac = (np.empty((n, n)), np.empty(n, np.int64), factor_j, np.zeros(1, np.bool_))
    g = _event(kind, ev, y)
    m = 0
    code = BOUND
    while True:
        if cnt[0] > budget or m >= max_steps:
            code = BUDGET
            break
        ok, t_new, y_new, h_abs, n_equal, J, d, scale, err, safety = _step(
            t, y, h_abs, order, n_equal, D, J, jac, t_bound, direction, rtol, atol,
            newton_tol, st)
        if not ok:
            code = FAILED
            break
        n_equal += 1
        t_old, t, y = t, t_new, y_new
        if n_equal >= order + 1:
            order, h_abs = _new_order(D, order, d, scale, err, safety, h_abs)
            n_equal = 0
            jac[3][0] = False
        else:                      # the differences only
            D[order + 2] = d - D[order + 1]
            D[order + 1] = d
            for i in range(order, -1, -1):
                D[i] += D[i + 1]
        # solve_ivp's bookkeeping: the step's interpolant, the event, the output
        T_OLD[m], T_NEW[m], H[m], ORD[m] = t_old, t, h_abs * direction, order
        DD[m, :order + 1] = D[:order + 1]
        m += 1
        cnt[1] = m
        g_new = _event(kind, ev, y)
        up = g <= 0.0 and g_new >= 0.0
        if up or (kind == AT_END and g >= 0.0 and g_new <= 0.0):
            root = _brentq(kind, ev, t_old, t, h_abs * direction, order, DD[m - 1],
                           4.0 * EPS, 4.0 * EPS)
            ts[m] = root
            ys[:, m] = _dense(root, t, h_abs * direction, order, DD[m - 1])
            code = EVENT
            break
        g = g_new
        ts[m] = t
        ys[:, m] = y
        if direction * (t - t_bound) >= 0.0:
            break
    return code, ts[:m + 1], ys[:, :m + 1], T_OLD[:m], T_NEW[:m], H[:m], ORD[:m], DD[:m], cnt


# ------------------------------------------------------- the phase, from Python

class CompiledSolve:
    """What :func:`solve_phase` returns: the fields of solve_ivp's result that
    the bulk integration reads (t, y, nfev, status, message, sol)."""

    def __init__(self, t, y, nfev, status, message, sol):
        self.t, self.y, self.nfev, self.status, self.message, self.sol = (
            t, y, nfev, status, message, sol)


def solve_phase(rhs, start, y0, event, numerics, sc, phase, budget, deadline,
                        xi_max):
    """One phase through the compiled BDF (:mod:`._bdf_kernel`, SciPy's BDF and event
    handling restated); the same results as solve_ivp to round-off.  Its evaluation
    budget is bulk.max_nfev (2e6 evaluations take ~2 s compiled); the wall-time budget
    is checked before the phase."""
    if time.monotonic() > deadline:
        raise IntegrationError(f"bulk integration stopped at its budget (bulk.max_seconds "
                               f"= {numerics.max_seconds:g} s) before the {phase} region",
                               xi=start * sc.length, message="budget exhausted")
    last, consts, cp = rhs.kernel_args
    kind, ev = event.kernel
    cap = 8192
    while True:
        out = integrate(float(start), np.asarray(y0, float), -xi_max,
                           float(numerics.rtol), float(numerics.atol), kind, ev, last,
                           consts, cp, budget[0], cap)
        code, ts, ys, t_old, t_new, H, order, DD, cnt = out
        if code == BUDGET and cnt[1] >= cap and cnt[0] <= budget[0]:
            cap *= 8                    # out of room for the steps, not of budget
            continue
        break
    budget[0] -= int(cnt[0])
    reached = float(ts[-1]) * sc.length
    if code == BUDGET:
        raise IntegrationError(
            f"bulk integration stopped at its budget (bulk.max_nfev = {numerics.max_nfev} "
            f"right-hand-side evaluations) in the {phase} region near xi = {reached:.6g} m "
            "without reaching the end state; raise it if the wave is really that long",
            xi=reached, message="budget exhausted")
    if code == FAILED or not np.all(np.isfinite(ys)):
        raise IntegrationError(
            f"bulk integration failed in the {phase} region at xi = {reached:.6g} m (phi = "
            f"{ys[0, -1]:.8f}): the step size fell below the spacing of xi",
            xi=reached, message="step size too small")
    if code == BOUND:
        raise IntegrationError(
            f"bulk integration did not reach the end state within xi = {reached:.6g} m "
            f"({phase} region, phi = {ys[0, -1]:.8f})", xi=reached,
            message="end of the interval")
    m = t_new.size
    sol = OdeSolution(ts, [None] * m)
    tshift = np.zeros((m, 5))
    den = np.ones((m, 5))
    used = np.zeros((m, 5), bool)
    for q in range(1, 6):
        k = order >= q
        tshift[k, q - 1] = t_new[k] - H[k] * (q - 1)
        den[k, q - 1] = H[k] * q
        used[k, q - 1] = True
    sol.table = (tshift, den, DD, used)
    return CompiledSolve(ts, ys, int(cnt[0]), 1, "A termination event occurred.", sol)
