"""Compiled reacting march of a banded grain model, for any rate law (imported only
with numba).

:func:`react_batch` is the sub-step loop of :func:`femhotspot.grain.reaction.react`, one
sphere at a time: the same sub-steps, stages, Newton iterations and line searches as
the numpy loop, with its per-node formulas (rate_constant, reaction_rate,
local_reacted, chain_step, step_ratio, step_factor: jitable, so there is one copy of
each).  A
sphere the kernel cannot finish returns REDO with its fields untouched, and the numpy
loop redoes it (the burn-out of a node at the smallest sub-step, a singular stage
matrix); the numpy loop therefore owns those rare paths and their error messages.

The rate law enters through three per-node functions, written for each kind of law:
the node's implicit stage root (:func:`_law_local`), its rate (:func:`_law_rate`) and
the measures the solver takes of its progress (released heat, reacted fraction, step
ratio).  The kinds (:data:`ARRHENIUS`, :data:`SEQUENTIAL`, :data:`USER`):

* ``ARRHENIUS``: k(T) (1 - lambda)^n (lambda + seed)^m, the closed-form local solves of
  :func:`femhotspot.grain.rates.local_reacted` (jitable: the numpy path's own code);
  its five numbers per sphere (``LP`` rows: lnZ, Ta, n, m, seed), so that
  :class:`~femhotspot.grain.rates.ActivationVolumeRate` runs here too, with each
  sphere's Ta + P dV / Rgas;
* ``SEQUENTIAL``: a chain of first-order steps (:class:`~femhotspot.grain.rates.SequentialRate`,
  McGuire-Tarver's), p progress variables per node, solved by forward substitution;
  ``prm`` holds lnZ_1..p, Ta_1..p, heat_1..p;
* ``USER``: a law of one's own given as compiled scalar functions
  (:class:`~femhotspot.grain.compiled.CompiledRate`): rate, d rate / dT and d rate /
  d lambda of (T, lambda, params) in one C-callable, called through a first-class
  function pointer, so that one compiled kernel (cached on disk) serves every such
  law; its local solve is a safeguarded Newton iteration on [a, 1]
  (:func:`~femhotspot.grain.compiled.user_root`, the numpy path's own).

The progress variables are always (n, p) arrays here (p = 1 but for a sequential law).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from ._band import band_solve, matvec, stage_products
from .compiled import user_root
from .enthalpy import melt_excess, melt_slope, melt_temperature
from .rate_formulas import (
    chain_rate,
    chain_ratio,
    chain_step,
    local_reacted,
    rate_constant,
    reaction_rate,
    step_ratio,
)
from .reaction import accepted, crossing_time, first_crossing, step_factor, substep
from .stage import (
    GAMMA,
    LINE_SEARCH_HALVINGS,
    NEWTON_ITERATIONS,
    ROUNDOFF_FLOOR,
    bdf2_extrapolation,
    capped_trapezoid,
    newton_diagonal,
    reacting_trapezoid_rhs,
    residual_terms,
    scale_terms,
)

#: Return codes of :func:`react_batch` per sphere.
OK, REDO = 0, 2
#: Kinds of rate law (module docstring).
ARRHENIUS, SEQUENTIAL, USER = 0, 1, 2


# ------------------------------------------------------------------ the law, per node

@njit
def _law_local(kind, lp, prm, f3, buf, a, h, T, out):
    """The node's stage root lambda - a = h rate(T, lambda) into ``out`` (p values) and
    d released / dT [1/K], as the law's ``local_solve`` forms them."""
    if kind == ARRHENIUS:
        k = rate_constant(T, lp[0], lp[1])
        li, dl = local_reacted(a[0], h * k, lp[2], lp[3], lp[4])
        out[0] = li
        return dl * h * k * lp[1] / max(T, 1.0) ** 2
    if kind == SEQUENTIAL:
        p = a.size
        prev, dprev = 1.0, 0.0
        dR = 0.0
        for j in range(p):
            xj, dxj = chain_step(a[j], prev, dprev, h, T, prm[j], prm[p + j])
            out[j] = xj
            dR = dR + prm[2 * p + j] * dxj
            prev, dprev = xj, dxj
        return dR
    li, dT = user_root(f3, prm, buf, a[0], h, T)
    out[0] = li
    return dT


@njit
def _law_rate(kind, lp, prm, f3, buf, T, lam, out):
    """The rate of every progress variable of a node into ``out``."""
    if kind == ARRHENIUS:
        out[0] = reaction_rate(T, lam[0], lp[0], lp[1], lp[2], lp[3], lp[4])
    elif kind == SEQUENTIAL:
        p = lam.size
        prev = 1.0
        for j in range(p):
            out[j] = chain_rate(T, prev, lam[j], prm[j], prm[p + j])
            prev = lam[j]
    else:
        f3(T, lam[0], prm.ctypes, prm.size, buf.ctypes)
        out[0] = buf[0]


@njit
def _released(kind, prm, lam):
    """The fraction of q set free at a node (lambda itself but for a sequential law)."""
    if kind != SEQUENTIAL:
        return lam[0]
    p = lam.size
    s = 0.0
    for j in range(p):
        s = s + lam[j] * prm[2 * p + j]
    return s


@njit
def _reacted_of(kind, lam):
    """The reacted fraction the criteria measure (the last product of a chain)."""
    return lam[lam.size - 1] if kind == SEQUENTIAL else lam[0]


@njit
def _ratio(kind, lp, prm, f3, buf, q, dl, T_lo, lam, dlnk, dlambda):
    """The node's step-control ratio, as the law's ``step_ratio`` forms it."""
    if kind == ARRHENIUS:
        return step_ratio(q, lp[1], dl[0], T_lo, dlnk, dlambda)
    if kind == SEQUENTIAL:
        p = dl.size
        top = 0.0
        big = 0.0
        dR = 0.0
        for j in range(p):
            top = max(top, prm[p + j])
            big = max(big, abs(dl[j]))
            dR = dR + dl[j] * prm[2 * p + j]
        return chain_ratio(q, dR, big, top, T_lo, dlnk, dlambda)
    # a law of one's own: RateLaw.dlnk_dT's general form, dT / rate where rate > 0
    f3(T_lo, lam[0], prm.ctypes, prm.size, buf.ctypes)
    r = buf[0]
    hint = buf[1] / r if r > 0.0 else 0.0
    heat = q * abs(dl[0]) * hint
    return max(heat / dlnk, abs(dl[0]) / dlambda)


# ------------------------------------------------------------------ stages and steps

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
def _rx_evaluate(Mab, Kab, aMab, aKab, W, c, h, b, a, theta, melting, Ts0, um, lat, q, law,
                 F, lam, jac):
    """The reacting stage's residual F (and lambda(theta), its Jacobian factor) at theta;
    returns (||F||, ||scale|| + 1e-300) as reaction._stage's ``evaluate``."""
    kind, lp, prm, f3, buf = law
    n = theta.size
    Tr = np.empty(n)
    _excess_direct(theta, Tr, melting, um, lat)
    Mu, KT, bM, bK = stage_products(Mab, Kab, aMab, aKab, theta, Tr)
    r2 = 0.0
    s2 = 0.0
    for i in range(n):
        T = Ts0 + Tr[i]
        jac[i] = _law_local(kind, lp, prm, f3, buf, a[i], h, T, lam[i])
        dR = _released(kind, prm, lam[i]) - _released(kind, prm, a[i])
        source = q * W[i] * dR
        F[i] = residual_terms(Mu[i], c, KT[i], source, b[i])
        sc = scale_terms(bM[i], c, bK[i], source, b[i])
        r2 += F[i] * F[i]
        s2 += sc * sc
    return math.sqrt(r2), math.sqrt(s2) + 1e-300


@njit
def _rx_stage(Mab, Kab, aMab, aKab, W, c, h, b, a, theta0, melting, Ts0, um, lat, q, law,
              tol, theta, lam):
    """reaction._stage for one sphere, into ``theta``, ``lam``; returns (iterations, code):
    0 converged, 1 failed (the step is retried smaller), REDO singular."""
    n = theta0.size
    theta[:] = theta0
    F = np.empty(n)
    jac = np.empty(n)
    rn, sc = _rx_evaluate(Mab, Kab, aMab, aKab, W, c, h, b, a, theta, melting, Ts0, um, lat,
                          q, law, F, lam, jac)
    done = rn <= tol * sc
    failed = False
    iters = 0
    d = np.empty(n)
    extra = np.empty(n)
    rhs = np.empty(n)
    delta = np.empty(n)
    trial = np.empty(n)
    Ft = np.empty(n)
    lt = np.empty_like(lam)
    jt = np.empty(n)
    for _ in range(NEWTON_ITERATIONS):
        if done or failed:
            break
        iters += 1
        for i in range(n):
            d[i] = melt_slope(theta[i], um, lat) if melting else 1.0
            extra[i] = newton_diagonal(q * W[i], jac[i], d[i])
            rhs[i] = -F[i]
        if band_solve(Mab, Kab, c, d, extra, rhs, delta) != 0:
            return iters, REDO
        step = 1.0
        taken = False
        for _ls in range(LINE_SEARCH_HALVINGS):
            for i in range(n):
                trial[i] = theta[i] + step * delta[i]
            rt, st = _rx_evaluate(Mab, Kab, aMab, aKab, W, c, h, b, a, trial, melting,
                                  Ts0, um, lat, q, law, Ft, lt, jt)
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
            if rn <= ROUNDOFF_FLOOR * tol * sc:
                done = True
            else:
                failed = True
    return iters, (0 if done and not failed else 1)


@njit
def _rx_one_step(Mab, Kab, aMab, aKab, W, theta, lam, h, tpt, euler, melting, Ts0, um, lat,
                 q, law, tol, un, ln):
    """reaction._one_step for one sphere into ``un``, ``ln``; (iterations, code)."""
    kind, lp, prm, f3, buf = law
    n = theta.size
    p = lam.shape[1]
    Mu = np.empty(n)
    matvec(Mab, theta, Mu)
    if euler:
        return _rx_stage(Mab, Kab, aMab, aKab, W, h, h * tpt, Mu, lam, theta, melting, Ts0,
                         um, lat, q, law, tol, un, ln)
    c = 0.5 * GAMMA * h
    cp = c * tpt
    T0 = np.empty(n)
    E = np.empty(n)
    KE = np.empty(n)
    _temperature(theta, T0, melting, Ts0, um, lat)
    _excess_direct(theta, E, melting, um, lat)
    matvec(Kab, E, KE)
    a1 = np.empty_like(lam)
    b1 = np.empty(n)
    r = np.empty(p)
    for i in range(n):
        _law_rate(kind, lp, prm, f3, buf, T0[i], lam[i], r)
        for j in range(p):
            a1[i, j] = capped_trapezoid(lam[i, j], cp, r[j])
        b1[i] = reacting_trapezoid_rhs(Mu[i], c, KE[i], q * W[i], _released(kind, prm, a1[i]),
                                       _released(kind, prm, lam[i]))
    ug = np.empty(n)
    lg = np.empty_like(lam)
    n1, c1 = _rx_stage(Mab, Kab, aMab, aKab, W, c, cp, b1, a1, theta, melting, Ts0, um, lat, q,
                       law, tol, ug, lg)
    if c1 == REDO:
        return n1, REDO
    Mg = np.empty(n)
    matvec(Mab, ug, Mg)
    a2 = np.empty_like(lam)
    b2 = np.empty(n)
    be = False
    for i in range(n):
        for j in range(p):
            a2[i, j] = bdf2_extrapolation(lg[i, j], lam[i, j])
            be = be or a2[i, j] > 1.0
            a2[i, j] = min(a2[i, j], 1.0)
        b2[i] = bdf2_extrapolation(Mg[i], Mu[i])
    n2, c2 = _rx_stage(Mab, Kab, aMab, aKab, W, c, cp, b2, a2, ug, melting, Ts0, um, lat,
                       q, law, tol, un, ln)
    if c2 == REDO:
        return n1 + n2, REDO
    code = max(c1, c2)
    if be:
        # BDF2 would extrapolate lambda past 1: backward Euler for this step (as numpy)
        n3, code = _rx_stage(Mab, Kab, aMab, aKab, W, h, h * tpt, Mu, lam, theta, melting,
                             Ts0, um, lat, q, law, tol, un, ln)
        n2 += n3
    return n1 + n2, code


@njit
def _measure(kind, crit, theta, lam, w, melting, Ts0, um, lat, T):
    """reaction.progress for one sphere (T: scratch)."""
    n = theta.size
    if crit == 0:
        best = -math.inf
        for i in range(n):
            best = max(best, _reacted_of(kind, lam[i]))
        return best
    if crit == 1:
        for i in range(n):
            T[i] = _reacted_of(kind, lam[i])
        return 3.0 * np.dot(T, w)
    _temperature(theta, T, melting, Ts0, um, lat)
    return T.max()


@njit
def _lead(kind, crit, un, ln, melting, Ts0, um, lat, T):
    """The node that leads the ignition: hottest for "runaway", else most reacted."""
    if crit == 2:
        _temperature(un, T, melting, Ts0, um, lat)
        return np.argmax(T)
    for i in range(un.size):
        T[i] = _reacted_of(kind, ln[i])
    return np.argmax(T)


@njit
def _step_ratio(law, q, lam, ln, T0, T1, dlnk, dlambda):
    """The largest node ratio of an attempted step (numpy's max: a NaN wins)."""
    kind, lp, prm, f3, buf = law
    ratio = -math.inf
    dl = np.empty(lam.shape[1])
    for i in range(lam.shape[0]):
        for j in range(dl.size):
            dl[j] = ln[i, j] - lam[i, j]
        r = _ratio(kind, lp, prm, f3, buf, q, dl, min(T0[i], T1[i]), lam[i], dlnk, dlambda)
        if math.isnan(r) or r > ratio or math.isnan(ratio):
            ratio = r
    return ratio


@njit
def _rx_sphere(Mab, Kab, aMab, aKab, W, wavg, theta, lam, total, tpt, h, thr, trbdf2, melting,
               Ts0, um, lat, q, law, dlnk, dlambda, crit, tol, stop, counts, out):
    """The sub-step loop of reaction._react_numpy for one sphere (theta, lam in place).

    Returns (code, h): OK, or REDO (theta and lam then hold a partial march: the caller
    keeps the originals).  ``counts`` receives substeps, iterations, rejected, forced;
    ``out`` cross, cross node, done (as a fraction of ``total``).
    """
    kind = law[0]
    n = theta.size
    eps = 1e-13
    done = 0.0
    cross = math.nan
    node = -1
    un = np.empty(n)
    ln = np.empty_like(lam)
    T0 = np.empty(n)
    T1 = np.empty(n)
    while True:
        if not done < total * (1.0 - eps):
            break
        if stop and math.isfinite(cross):
            break
        hh, forced = substep(h, total, done)
        it, code = _rx_one_step(Mab, Kab, aMab, aKab, W, theta, lam, hh, tpt,
                                forced or not trbdf2, melting, Ts0, um, lat, q, law, tol,
                                un, ln)
        failed = code != 0
        if code == REDO or (forced and failed):
            return REDO, h
        counts[1] += it
        _temperature(theta, T0, melting, Ts0, um, lat)
        _temperature(un, T1, melting, Ts0, um, lat)
        ratio = _step_ratio(law, q, lam, ln, T0, T1, dlnk, dlambda)
        finite = True
        for i in range(n):
            finite = finite and math.isfinite(un[i])
        ok = accepted(failed, ratio, forced, finite)
        if forced and ok:
            counts[3] += 1
        if ok:
            m0 = _measure(kind, crit, theta, lam, wavg, melting, Ts0, um, lat, T0)
            m1 = _measure(kind, crit, un, ln, wavg, melting, Ts0, um, lat, T1)
            if first_crossing(cross, m0, m1, thr):
                cross = crossing_time(m0, m1, thr, done, hh, total)
                node = _lead(kind, crit, un, ln, melting, Ts0, um, lat, T1)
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
                melting, Ts0, um, lat, q, kind, LP, prm, f3, dlnk, dlambda, crit, tol, stop,
                code, counts, cross, node, done):
    """:func:`femhotspot.grain.reaction.react` for a batch, sphere by sphere (each has
    its own sub-steps there too); U (nb, n), LAM (nb, n, p), h in place, per-sphere
    ``code`` (OK, or REDO: that sphere's row is left as it was, for the numpy loop).

    The law: ``kind`` (:data:`ARRHENIUS`, :data:`SEQUENTIAL`, :data:`USER`), ``LP``
    (nb, 5) each sphere's lnZ, Ta, n, m, seed (ARRHENIUS), ``prm`` the law's own
    numbers, ``f3`` a USER law's compiled rate and derivatives (a placeholder
    otherwise, never called)."""
    nb, n = U.shape
    out = np.empty(3)
    buf = np.empty(3)
    for b in range(nb):
        theta = U[b].copy()
        lam = LAM[b].copy()
        law = (kind, LP[b], prm, f3, buf)
        c, hb = _rx_sphere(Mab, Kab, aMab, aKab, W, wavg, theta, lam, total[b], tpt[b], h[b],
                           thr[b], trbdf2, melting, Ts0, um, lat, q, law, dlnk, dlambda,
                           crit, tol, stop, counts[b], out)
        code[b] = c
        if c == OK:
            U[b] = theta
            LAM[b] = lam
            h[b] = hb
            cross[b] = out[0]
            node[b] = int(out[1])
            done[b] = out[2]


# ------------------------------------------------- a compiled law's numpy-side calls

@njit
def user_values(f3, prm, T, lam, out):
    """out[:, i] = rate, d rate / dT, d rate / d lambda at (T[i], lam[i]) of a compiled
    law (CompiledRate's methods on the numpy path)."""
    buf = np.empty(3)
    for i in range(T.size):
        f3(T[i], lam[i], prm.ctypes, prm.size, buf.ctypes)
        out[0, i], out[1, i], out[2, i] = buf[0], buf[1], buf[2]


@njit
def user_roots(f3, prm, a, h, T, lam, dT):
    """The stage roots of a compiled law node by node (CompiledRate.local_solve)."""
    buf = np.empty(3)
    for i in range(a.size):
        lam[i], dT[i] = user_root(f3, prm, buf, a[i], h[i], T[i])


__all__ = ["react_batch", "user_values", "user_roots", "OK", "REDO", "ARRHENIUS",
           "SEQUENTIAL", "USER"]
