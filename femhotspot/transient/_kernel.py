"""The compiled bulk step of the piston solver (optional, numba).

The same scheme as the numpy path of :mod:`.lagrangian` (``_Bed``), cell by cell in one
pass instead of one numpy call per operation: at 4000 cells a step there costs ~150
array calls (~2.5 ms); here the cells stream through the cache once.  Every formula is
the jitable one the numpy path calls (:func:`femhotspot.compaction.h_scalar`,
:func:`femhotspot.eos.hayes.hayes_pc`, :func:`femhotspot.eos.base.ps_from_es`, ...); what
is written here is only the order of the operations, which is the numpy path's, and the
test ``test_kernel_matches_numpy`` holds the two to round-off.

Supported: the Hayes solid (the kernels take its constants as a tuple; other solids run
the numpy path).  Nothing here is imported unless numba is (:mod:`femhotspot._jit`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from .._jit import njit
from ..compaction import h_integral_scalar, h_scalar
from ..eos.base import dps_drhos, ps_from_es, sound_speed2, t_from_es
from ..eos.hayes import hayes_dpc, hayes_ec, hayes_pc

# kernel error codes (the Python side turns them into NumericalError)
OK, NO_CONVERGENCE, INVERTED = 0, 1, 2


@njit
def _cold(eos, rhos):
    """(Pc, dPc/drhos, ec) of the Hayes solid at rhos: one power for the three."""
    rhos0, akto, N, a3, a4 = eos[0], eos[1], eos[2], eos[3], eos[4]
    x = rhos / rhos0
    xn1 = x ** (N - 1.0)
    return hayes_pc(x, xn1, akto, N), hayes_dpc(xn1, akto, rhos0), hayes_ec(x, xn1, N, a3, a4)


@njit
def _thermo(eos, cmp, v, e, phi, phit):
    """(rhos, Ps, T, dPc/drhos) of one cell, as ``_Bed.thermo``."""
    rhos0, gov, Cv, Ts0 = eos[0], eos[5], eos[6], eos[7]
    sigma0, kap, log_kap = cmp[0], cmp[1], cmp[6]
    rhos = 1.0 / (v * phi)
    pe = max(phi - phit, 0.0)
    es = e - (sigma0 / rhos0) * h_integral_scalar(pe, kap, log_kap)
    pc, dpc, ec = _cold(eos, rhos)
    return rhos, ps_from_es(pc, ec, es, gov), t_from_es(ec, es, Ts0, Cv), dpc


@njit
def _cs(eos, rhos, T, dpc):
    return math.sqrt(sound_speed2(dpc, max(T, 1.0), rhos, eos[6], eos[5]))


@njit
def _beta(eos, cmp, v, phi, phit):
    sigma0, kap, kap_cap = cmp[0], cmp[1], cmp[2]
    pe = min(max(phi - phit, 0.0), kap_cap)
    return sigma0 * h_scalar(pe, kap)[0] / (eos[0] * v)


@njit
def _psi(du, i):
    """The monotonic limiter of ``_Bed.viscosity`` at cell i (one-sided at the ends)."""
    n = du.size
    d = du[i]
    rL = du[i - 1] / d if i > 0 else du[i + 1] / d
    rR = du[i + 1] / d if i < n - 1 else du[i - 1] / d
    psi = min(min(0.5 * (rL + rR), 2.0 * rL), 2.0 * rR)
    return min(max(psi, 0.0), 1.0)


@njit
def _q(eos, visc, v, d, lim, rhos, T, dpc):
    """von Neumann-Richtmyer q of a cell with velocity jump d and limiter factor lim
    (1 - psi, from :func:`cfl_dt`), as ``_Bed.viscosity``."""
    q_quad, q_lin = visc[0], visc[1]
    comp = min(d, 0.0)
    return (1.0 / v) * (q_quad * comp * comp - q_lin * _cs(eos, rhos, T, dpc) * comp) * lim


@njit
def _phit_end(cmp, dt, mut, p, p_n, phit_n, E, trap):
    fp, cf = cmp[4], cmp[5]
    f1 = fp + cf * (p - fp)
    if trap:
        f0 = fp + cf * (p_n - fp)
        a_mut = (f1 - f0) * (mut / dt)
        ph = f1 - a_mut + (phit_n - f0 + a_mut) * E
        d = cf * (1.0 - (mut / dt) * (1.0 - E))
    else:
        ph = f1 - (f1 - phit_n) * E
        d = cf * (1.0 - E)
    if f1 <= phit_n or ph < phit_n:
        return phit_n, 0.0
    return ph, d


@njit
def _rate(eos, cmp, p, phit, dphit, v, e):
    rhos0, gov, Cv, Ts0 = eos[0], eos[5], eos[6], eos[7]
    sigma0, kap, kap_cap, muc, log_kap = cmp[0], cmp[1], cmp[2], cmp[3], cmp[6]
    k_over = sigma0 / rhos0
    pe_raw = p - phit
    pe = min(max(pe_raw, 0.0), kap_cap)
    dpe = 1.0 - dphit if (pe_raw > 0.0 and pe_raw < kap_cap) else 0.0
    h, dh = h_scalar(pe, kap)
    rhos = 1.0 / (v * p)
    es = e - k_over * h_integral_scalar(pe, kap, log_kap)
    pc, dpc, ec = _cold(eos, rhos)
    Ps = ps_from_es(pc, ec, es, gov)
    dPr = dps_drhos(pc, dpc, rhos, gov, Cv, Ts0)
    beta = sigma0 * h / (rhos0 * v)
    dPs = dPr * (-rhos / p) + gov * (-k_over * h * dpe)
    dbeta = sigma0 * dh * dpe / (rhos0 * v)
    g = p * (1.0 - p) * (Ps - beta) / muc
    dg = ((1.0 - 2.0 * p) * (Ps - beta) + p * (1.0 - p) * (dPs - dbeta)) / muc
    return g, dg


@njit
def _relax_cell(eos, cmp, dt, mut, E, trap, v, e, pn, pt):
    """(phi, phit, converged) of one cell after a relaxation of dt, as ``_Bed.relax``."""
    kap_cap = cmp[2]
    p = pn
    phit, dphit = _phit_end(cmp, dt, mut, p, pn, pt, E, trap)
    g, dg = _rate(eos, cmp, p, phit, dphit, v, e)
    g_n = 0.0
    if trap:
        # g does not depend on dphit: where phit at the start is phit_n (a cell that
        # does not yield), the first iterate's rate is the start rate, bit for bit
        g_n = g if phit == pt else _rate(eos, cmp, pn, pt, 0.0, v, e)[0]
    ok = False
    for it in range(60):
        if it > 0:
            phit, dphit = _phit_end(cmp, dt, mut, p, pn, pt, E, trap)
            g, dg = _rate(eos, cmp, p, phit, dphit, v, e)
        if trap:
            new = p - (p - pn - 0.5 * dt * (g_n + g)) / (1.0 - 0.5 * dt * dg)
        else:
            new = p - (p - pn - dt * g) / (1.0 - dt * dg)
        hi = phit + kap_cap
        if new >= hi:
            new = 0.5 * (p + hi)
        new = min(max(new, 1e-6), 1.0 - 1e-12)
        new = max(new, pt)
        moved = abs(new - p) > 1e-15
        p = new
        if not moved:
            ok = True
            break
    return p, _phit_end(cmp, dt, mut, p, pn, pt, E, trap)[0], ok


@njit
def _dissipation(eos, cmp, v, e, pa, pta, pb, ptb):
    """Compaction dissipation [J/kg] of a relaxation, as ``_Bed.dissipation``."""
    ra, Pa, _, _ = _thermo(eos, cmp, v, e, pa, pta)
    rb, Pb, _, _ = _thermo(eos, cmp, v, e, pb, ptb)
    ba, bb = _beta(eos, cmp, v, pa, pta), _beta(eos, cmp, v, pb, ptb)
    Psm, bm = 0.5 * (Pa + Pb), 0.5 * (ba + bb)
    rm, pm = 0.5 * (ra + rb), 0.5 * (pa + pb)
    return ((Psm - bm) * (pb - pa) + bm * (ptb - pta)) / (rm * pm)


@njit(parallel=True)
def _relax_all(eos, cmp, dt, mut, E, trap, m, v, e, phi, phit, grain, dEc, flag):
    """Relax cells 0..m-1 in place (E = exp(-dt/mut)); add each cell's dissipation to
    dEc when ``grain``; a cell whose Newton iteration did not converge sets flag."""
    for i in prange(m):
        p, pt, ok = _relax_cell(eos, cmp, dt, mut, E, trap, v[i], e[i], phi[i], phit[i])
        if not ok:
            flag[i] = NO_CONVERGENCE
        if grain:
            dEc[i] += _dissipation(eos, cmp, v[i], e[i], phi[i], phit[i], p, pt)
        phi[i] = p
        phit[i] = pt


@njit(parallel=True)
def rest_state(eos, cmp, x, v, e, phi, phit, Prest, rest_cfl, rb, Tb):
    """The bed at rest before the first step: each cell's pressure (Prest), its CFL bound
    as the minimum over it and all cells after it (rest_cfl, n + 1 entries), and rhos,
    T into rb, Tb."""
    n = v.size
    for i in prange(n):
        rhos, Ps, T, dpc = _thermo(eos, cmp, v[i], e[i], phi[i], phit[i])
        Prest[i] = phi[i] * Ps
        rb[i] = rhos
        Tb[i] = T
        rest_cfl[i] = (x[i + 1] - x[i]) / (_cs(eos, rhos, T, dpc) + 1e-30)
    rest_cfl[n] = np.inf
    for i in range(n - 1, -1, -1):
        rest_cfl[i] = min(rest_cfl[i], rest_cfl[i + 1])


@njit(parallel=True)
def cfl_dt(eos, cmp, visc, act, x, u, v, e, phi, phit, du, lim, Pq, rest_cfl):
    """Largest stable dt / cfl [s]; leaves du = diff(u), the limiter factors lim and
    P + q of the cells in Pq.

    The cells after the last moving node that have never moved are at rest, exactly:
    a step moves the disturbance by at most one node (the first node at rest is pushed
    by the last moving cell, and the cell behind it is compressed), and a cell at rest
    whose two nodes are at rest feels no force and does no work.  ``act[0]`` counts the
    cells that have been touched (it never decreases); only those are computed, the
    rest keep their state, pressure and CFL bound (:func:`rest_state`).
    """
    q_quad = visc[0]
    n = v.size
    j = -1
    for k in range(n, -1, -1):
        if u[k] != 0.0:
            j = k
            break
    m = max(act[0], min(n, j + 1))
    act[0] = m
    for i in prange(m):
        du[i] = u[i + 1] - u[i]
    if m < n:
        du[m] = 0.0
    # the limiter depends on the velocities only: once per step
    for i in prange(m):
        lim[i] = 1.0 - _psi(du, i) if visc[2] > 0.0 and du[i] != 0.0 else 1.0
    best = rest_cfl[m]
    for i in prange(m):
        rhos, Ps, T, dpc = _thermo(eos, cmp, v[i], e[i], phi[i], phit[i])
        cs = _cs(eos, rhos, T, dpc)
        Pq[i] = phi[i] * Ps + _q(eos, visc, v[i], du[i], lim[i], rhos, T, dpc)
        best = min(best, (x[i + 1] - x[i]) / (cs + 4.0 * q_quad * abs(min(du[i], 0.0)) + 1e-30))
    return best


@njit
def _energies(dm, e, mnode, u, m):
    """(sum dm e, sum mnode u^2) over the first m cells and m + 1 nodes, serially: in a
    fixed order, so that the energy error does not depend on the number of threads."""
    E = 0.0
    for i in range(m):
        E += dm[i] * e[i]
    K = 0.0
    for k in range(m + 1):
        K += mnode[k] * (u[k] * u[k])
    return E, K


@njit(parallel=True)
def step(eos, cmp, visc, mut, dt, pending, strang, relax_after, trap_after, u_piston,
         right, grain, act, x, u, v, e, phi, phit, dm, mnode, du, lim, Pq, Pi, ubar, dEc, rb,
         Tb, flag, Prest):
    """One step of the scheme in place, after :func:`cfl_dt` (du, lim, Pq and act from it).

    Three passes, each over cells or nodes independently (numba's threads): relax
    (Strang's first half) + half-step pressure; node forces + velocities + positions;
    volumes + work + the relaxation after (when due) + the grains' bulk state.
    ``right``: 0 open, 1 wall, 2 free.  Returns (code, piston work [J/m2], E [J/m2])
    with E the bed's internal plus kinetic energy after the step.
    """
    n = v.size
    m = act[0]
    flag[:] = OK
    if grain:
        dEc[:] = 0.0
    E1 = math.exp(-(pending + 0.5 * dt) / mut) if mut > 0 else 0.0
    if strang:
        _relax_all(eos, cmp, pending + 0.5 * dt, mut, E1, True, m, v, e, phi, phit, grain,
                   dEc, flag)
        for i in prange(m):
            rhos, Ps, T, dpc = _thermo(eos, cmp, v[i], e[i], phi[i], phit[i])
            Pq[i] = phi[i] * Ps + _q(eos, visc, v[i], du[i], lim[i], rhos, T, dpc)
    for i in prange(m):
        # predictor: the half-step pressure
        vh = ((x[i + 1] + 0.5 * dt * u[i + 1]) - (x[i] + 0.5 * dt * u[i])) / dm[i]
        eh = e[i] - Pq[i] * (vh - v[i])
        rh, Ph, Th, dpc = _thermo(eos, cmp, vh, eh, phi[i], phit[i])
        Pi[i] = phi[i] * Ph + _q(eos, visc, vh, du[i], lim[i], rh, Th, dpc)
    if m > 0 and flag[:m].max() != OK:
        return NO_CONVERGENCE, 0.0, 0.0
    if m < n:
        Pi[m] = Prest[m]
    # corrector: forces and work with the same Pi, on the nodes of the moving cells and
    # the first node at rest
    u0 = u[0]
    for k in prange(1, m + 1):
        if k < n:
            F = Pi[k - 1] - Pi[k]
        elif right == 2:
            F = Pi[n - 1]
        else:
            F = 0.0
        un = u[k] + dt * F / mnode[k]
        if k == n and right != 2:
            un = 0.0
        ub = 0.5 * (u[k] + un)
        ubar[k] = ub
        u[k] = un
        x[k] = x[k] + dt * ub
    ubar[0] = 0.5 * (u0 + u_piston)
    u[0] = u_piston
    x[0] = x[0] + dt * ubar[0]
    # node m moved: the cell after it is compressed (its right node is still at rest)
    mm = min(m + 1, n)
    if m < n:
        ubar[m + 1] = 0.0
    dt2 = 0.5 * dt if strang else dt
    E2 = math.exp(-dt2 / mut) if mut > 0 else 0.0
    bad = 0
    for i in prange(mm):
        vn = (x[i + 1] - x[i]) / dm[i]
        v[i] = vn
        e[i] = e[i] - dt * Pi[i] * (ubar[i + 1] - ubar[i]) / dm[i]
        if not vn > 0.0:
            bad += 1
    act[0] = mm
    if bad:
        return INVERTED, 0.0, 0.0
    if relax_after:
        _relax_all(eos, cmp, dt2, mut, E2, trap_after, mm, v, e, phi, phit, grain, dEc, flag)
        if flag[:mm].max() != OK:
            return NO_CONVERGENCE, 0.0, 0.0
    if grain:
        for i in prange(mm):
            r_, _, T_, _ = _thermo(eos, cmp, v[i], e[i], phi[i], phit[i])
            rb[i] = r_
            Tb[i] = T_
    Eint, K = _energies(dm, e, mnode, u, mm)
    work = dt * Pi[0] * ubar[0] + 0.5 * mnode[0] * (u_piston ** 2 - u0 ** 2)
    return OK, work, Eint + 0.5 * K
