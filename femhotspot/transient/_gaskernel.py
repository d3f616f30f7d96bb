"""The compiled bulk step of the piston solver with a gas in its pores (optional, numba).

The numpy path's gas step (:class:`.steppers.NumpyStepper` on a :class:`.bed.Bed` with
a gas phase, :mod:`.gas`) cell by cell in compiled loops: three kernels, each one pass,
which :class:`.steppers.GasJitStepper` calls in the numpy step's order,

- :func:`start`: the state's thermodynamics, sound speed, viscosity and CFL bound (the
  numpy step's ``cfl_dt``, and the thermodynamics after a relaxation; the solid's
  density and temperature at the end of a step, for the grains, :func:`solid_end`);
- :func:`relax`: the relaxation of every cell that has solid (``Bed.relax``, with the
  compaction's work on the gas and the tension cut-off, ``Bed.separate``) and its
  dissipation for the grains (``Bed.dissipation``);
- :func:`hydro`: the predictor and the corrector (forces, velocities, positions,
  volumes and the two phases' shares of the work).

The surface burn stays on the numpy path (``Bed.burn``, 3 % of a gas run's time),
around each relaxation as there.  Every formula is the jitable one the numpy path calls:
the scheme's (:mod:`.scheme`), the solid's through :mod:`._kernel` (the Hayes solid),
the gas's (:func:`femhotspot.eos.products.mg_pressure`, :func:`~femhotspot.eos.products.
jwl_reference`, the isentropes, :func:`.gas.compaction_slope`); what is written here is
the order of the operations, the numpy path's, and tests/test_kernel.py holds the two
to round-off.  Supported: the Hayes solid with :class:`~femhotspot.eos.products.
JWLProducts` or :class:`~femhotspot.eos.products.StiffenedGas` in the pores (their
``kernel_params``); a fluid of one's own runs the numpy path.

As in the gas-free kernel (:func:`._kernel.cfl_dt`), the cells after the last moving
node that have never moved are at rest, and only the cells the disturbance has touched
are computed (``act``): a step moves the disturbance by one node at most, and a cell at
rest whose nodes are at rest keeps its state, its pressure and its CFL bound, computed
once (:func:`start` with every cell).  The numpy path computes them every step, and
carries the round-off of their balance (the bed's volume from its nodes against 1 /
rho0, a gas's pressure against the solid's): ~1e-3 Pa, within the agreement tests'
floor of 1e-12 of the range.
"""

from __future__ import annotations

import math

from numba import prange

from .._jit import njit
from ..eos.base import dps_drhos, ps_from_es
from ..eos.products import (
    JWL_KIND,
    jwl_isentrope,
    jwl_reference,
    mg_pressure,
    mg_sound2,
    stiffened_isentrope,
)
from ..material.compaction import h_scalar
from ._contact import (
    SEPARATION_ITERATIONS,
    SEPARATION_RESIDUAL,
    SEPARATION_ULPS,
    illinois_step,
)
from ._kernel import FAST, beta, cold, solid_sound_speed, stored_energy, thermo_parts
from .boundary import end_node, end_work, piston_face
from .gas import compaction_slope
from .scheme import (
    cfl_bound,
    compaction_rate,
    dissipation,
    elastic_fraction,
    limiter,
    newton_update,
    viscosity,
    yield_end,
)

# kernel error codes (the Python side turns them into NumericalError)
OK, NO_CONVERGENCE, INVERTED, OUTSIDE = 0, 1, 2, 3


@njit(fastmath=FAST)
def reference(fl, rho):
    """(P_r, dP_r/drho, e_r, de_r/drho) of the pore fluid ``fl`` (its
    ``kernel_params``) at rho [kg/m3], as its ``reference``."""
    if fl[0] == JWL_KIND:
        pr, dpr = jwl_reference(fl[1], fl[2], fl[3], fl[4], fl[5], fl[6], rho)
        return pr, dpr, -fl[7], 0.0
    return 0.0 - fl[8] * fl[9], 0.0, 0.0 - fl[10], 0.0


@njit(fastmath=FAST)
def fluid_pressure(fl, rho, eg):
    """The fluid's pressure [Pa] at (rho [kg/m3], eg [J/kg])."""
    pr, _, er, _ = reference(fl, rho)
    return mg_pressure(pr, er, fl[5], rho, eg)


@njit(fastmath=FAST)
def isentrope(fl, rho0, e0, rho):
    """The fluid's energy [J/kg] at rho on its isentrope through (rho0, e0)."""
    if fl[0] == JWL_KIND:
        return jwl_isentrope(fl[1], fl[2], fl[3], fl[4], fl[5], fl[6], fl[7], rho0, e0, rho)
    return stiffened_isentrope(fl[8], fl[9], fl[10], rho0, e0, rho)


@njit(fastmath=FAST)
def pore_pressure(fl, Y, v, phi, eg):
    """The pore gas's pressure [Pa] of a cell (0 in a vacuum, Y = 0), as
    :func:`.gas.gas_pressure`."""
    if Y > 0.0:
        return fluid_pressure(fl, Y / ((1.0 - phi) * v), eg)
    return 0.0


@njit(fastmath=FAST)
def solid_state(eos, cmp, v, e, phi, phit, Y, rg, Tg):
    """(rhos, Ps, T, dPc/drhos) of one cell's solid, as ``Bed.thermo``: a cell whose
    solid has burnt (Y = 1) reports its last density and temperature (rg, Tg), Ps = 0."""
    if Y < 1.0:
        rhos, Ps, T, dpc, _, _, _ = thermo_parts(eos, cmp, v / (1.0 - Y), e, phi, phit)
        return rhos, Ps, T, dpc
    return rg, 0.0, Tg, cold(eos, rg)[1]


@njit(fastmath=FAST)
def cell_state(eos, cmp, fl, v, e, phi, phit, eg, Y, rg, Tg):
    """(rhos, Ps, T, P, c) of one cell, as ``Bed.thermo`` and ``Bed.sound_speed``: the
    mixture's pressure P = phi Ps + (1 - phi) Pg and its frozen sound speed c [m/s],
    c^2 = (1 - Y) cs^2 + Y cg^2 (NaN where the gas is outside its equation of state),
    the gas's reference curve evaluated once for both."""
    rhos, Ps, T, dpc = solid_state(eos, cmp, v, e, phi, phit, Y, rg, Tg)
    cs = solid_sound_speed(eos, rhos, T, dpc)
    Psol = phi * Ps if Y < 1.0 else 0.0
    if not Y > 0.0:
        return rhos, Ps, T, Psol + (1.0 - phi) * 0.0, cs
    rho = Y / ((1.0 - phi) * v)
    pr, dpr, er, der = reference(fl, rho)
    Pg = mg_pressure(pr, er, fl[5], rho, eg)
    c2 = mg_sound2(pr, dpr, er, der, fl[5], rho, eg)
    if not c2 > 0.0:
        return rhos, Ps, T, Psol + (1.0 - phi) * Pg, math.nan
    cg = math.sqrt(c2)
    return rhos, Ps, T, Psol + (1.0 - phi) * Pg, math.sqrt((1.0 - Y) * cs * cs + Y * cg * cg)


@njit(fastmath=FAST)
def shares(e, eg, Y, P, Ps, q, w, dx, dm, phi):
    """The solid's and the gas's energies [J/kg] after the mixture's volume changed by
    w dx / dm, as ``NumpyStepper._shares``."""
    Pss = phi * Ps
    e1 = e - w * (Pss + (1.0 - Y) * q) * dx / dm / (1.0 - Y) if Y < 1.0 else e
    eg1 = eg - w * ((P - Pss) + Y * q) * dx / dm / Y if Y > 0.0 else eg
    return e1, eg1


@njit(fastmath=FAST)
def moved(fl, Y, v, phi_n, eg_n, Pg_n, e_n, p):
    """The cell at phi = p after a compaction from phi_n at fixed v, as ``Bed._moved``:
    (e, eg, Pg, de/dphi, dPg/dphi)."""
    if Y > 0.0:
        rho = Y / ((1.0 - p) * v)
        eg = isentrope(fl, Y / ((1.0 - phi_n) * v), eg_n, rho)
        pr, dpr, er, der = reference(fl, rho)
        Pg = mg_pressure(pr, er, fl[5], rho, eg)
        deg = Pg * v / Y
        dPg = compaction_slope(dpr, er, der, fl[5], rho, p, eg, deg)
    else:
        eg, Pg, deg, dPg = eg_n, 0.0, 0.0, 0.0
    r = Y / (1.0 - Y)
    return e_n - r * (eg - eg_n), eg, Pg, -r * deg, dPg


@njit(fastmath=FAST)
def gas_rate(eos, cmp, p, phit, dphit, vs, e, Pg, de, dPg):
    """(g, dg/dphi) of the compaction rate against the gas, as ``Bed._rate``."""
    pe, dpe = elastic_fraction(p, phit, dphit, cmp[2])
    rhos = 1.0 / (vs * p)
    pc, dpc, ec = cold(eos, rhos)
    es = e - stored_energy(eos, cmp, pe)
    gov = eos[5]
    Ps = ps_from_es(pc, ec, es, gov)
    dPr = dps_drhos(pc, dpc, rhos, gov, eos[6], eos[7])
    h, dh = h_scalar(pe, cmp[1])
    g, dg, _ = compaction_rate(p, Ps - Pg, dPr, gov, rhos, vs, h, dh, dpe, cmp[0], eos[0],
                               cmp[3])
    return g, dg + p * (1.0 - p) * (gov * de - dPg) / cmp[3]


@njit(fastmath=FAST)
def _stress(eos, cmp, fl, ten, vs, Y, v, phi_n, eg_n, Pg_n, e_n, p, pt):
    """p Ps + tension [Pa] of a separating cell at phi = p, the gas taking the work."""
    e = moved(fl, Y, v, phi_n, eg_n, Pg_n, e_n, p)[0]
    return p * thermo_parts(eos, cmp, vs, e, p, pt)[1] + ten


@njit(fastmath=FAST)
def separate(eos, cmp, fl, v, e, p, pt, eg, Y):
    """(phi, e, eg) of a cell after the tension cut-off, as ``Bed.separate``: the same
    bracket and iteration (:mod:`._contact`)."""
    ten = cmp[7]
    vs = v / (1.0 - Y)
    if not p * thermo_parts(eos, cmp, vs, e, p, pt)[1] < -ten:
        return p, e, eg
    Pg_n = pore_pressure(fl, Y, v, p, eg)
    hi = p
    fhi = _stress(eos, cmp, fl, ten, vs, Y, v, p, eg, Pg_n, e, hi, pt)
    lo = max(0.8 * hi, 1e-6)
    flo = _stress(eos, cmp, fl, ten, vs, Y, v, p, eg, Pg_n, e, lo, pt)
    for _ in range(40):
        if flo >= 0.0 or lo <= 1e-6:
            break
        hi, fhi = lo, flo
        lo = max(0.8 * lo, 1e-6)
        flo = _stress(eos, cmp, fl, ten, vs, Y, v, p, eg, Pg_n, e, lo, pt)
    side = 0
    stop = -SEPARATION_RESIDUAL * fhi
    for _ in range(SEPARATION_ITERATIONS):
        if hi - lo <= SEPARATION_ULPS * 2.220446049250313e-16 * hi or flo <= stop:
            break
        m = illinois_step(lo, flo, hi, fhi)
        fm = _stress(eos, cmp, fl, ten, vs, Y, v, p, eg, Pg_n, e, m, pt)
        if fm < 0.0:
            hi, fhi = m, fm
            if side == -1:
                flo *= 0.5
            side = -1
        else:
            lo, flo = m, fm
            if side == 1:
                fhi *= 0.5
            side = 1
    r = moved(fl, Y, v, p, eg, Pg_n, e, lo)
    return lo, r[0], r[1]


@njit(fastmath=FAST)
def relax_cell(eos, cmp, fl, dt, mut, E, trap, v, e, pn, pt, eg, Y):
    """One cell's relaxation of dt at fixed v, as ``Bed._relax``: (converged, phi,
    phit, e, eg) at its end, after the tension cut-off."""
    vs = v / (1.0 - Y)
    Pg_n = pore_pressure(fl, Y, v, pn, eg)
    g_n = 0.0
    if trap:
        _, _, Pg0, de0, dPg0 = moved(fl, Y, v, pn, eg, Pg_n, e, pn)
        g_n = gas_rate(eos, cmp, pn, pt, 0.0, vs, e, Pg0, de0, dPg0)[0]
    p = pn
    ok = False
    for _ in range(60):
        phit, dphit = yield_end(cmp[4], cmp[5], mut, dt, p, pn, pt, E, trap)
        ee, _, Pg, de, dPg = moved(fl, Y, v, pn, eg, Pg_n, e, p)
        g, dg = gas_rate(eos, cmp, p, phit, dphit, vs, ee, Pg, de, dPg)
        new, _ = newton_update(p, pn, g, g_n, dg, dt, trap, phit, cmp[2])
        going = abs(new - p) > 1e-15
        p = new
        if not going:
            ok = True
            break
    phit = yield_end(cmp[4], cmp[5], mut, dt, p, pn, pt, E, trap)[0]
    r = moved(fl, Y, v, pn, eg, Pg_n, e, p)
    p2, e2, eg2 = separate(eos, cmp, fl, v, r[0], p, phit, r[1], Y)
    return ok, p2, phit, e2, eg2


@njit(fastmath=FAST)
def _dissipation(eos, cmp, fl, v, Y, ea, pa, pta, ega, eb, pb, ptb, egb):
    """The compaction dissipation [J/kg] of one cell's relaxation, as
    ``Bed.dissipation``."""
    vs = v / (1.0 - Y)
    ta = thermo_parts(eos, cmp, vs, ea, pa, pta)
    tb = thermo_parts(eos, cmp, vs, eb, pb, ptb)
    ra, Pa = ta[0], ta[1] - pore_pressure(fl, Y, v, pa, ega)
    rb, Pb = tb[0], tb[1] - pore_pressure(fl, Y, v, pb, egb)
    return dissipation(Pa, Pb, beta(eos, cmp, vs, pa, pta), beta(eos, cmp, vs, pb, ptb),
                       ra, rb, pa, pb, pta, ptb)


@njit(parallel=True, fastmath=FAST)
def relax(eos, cmp, fl, dt, mut, trap, grain, m, v, e, phi, phit, eg, Y, dEc):
    """Relax the first m cells (those that have solid) by dt [s] in place
    (``Bed.relax_cells``); the dissipation per cell [J/kg] into dEc when ``grain`` (0
    in burnt cells and in the cells at rest).  Returns the number of cells whose
    iteration did not converge."""
    E = math.exp(-dt / mut) if mut > 0 else 0.0
    bad = 0
    if grain:
        dEc[m:] = 0.0
    for i in prange(m):
        if not Y[i] < 1.0:
            if grain:
                dEc[i] = 0.0
            continue
        ok, p, pt, e2, eg2 = relax_cell(eos, cmp, fl, dt, mut, E, trap, v[i], e[i], phi[i],
                                        phit[i], eg[i], Y[i])
        if not ok:
            bad += 1
        if grain:
            dEc[i] = _dissipation(eos, cmp, fl, v[i], Y[i], e[i], phi[i], phit[i], eg[i], e2,
                                  p, pt, eg2)
        phi[i], phit[i], e[i], eg[i] = p, pt, e2, eg2
    return bad


@njit(fastmath=FAST)
def _limiter_factor(visc, du, i):
    """1 - psi of cell i (one-sided at the ends), as ``Bed.limiter``; 1 without the
    limiter or where du = 0."""
    n = du.size
    if not (visc[2] > 0.0 and du[i] != 0.0):
        return 1.0
    dl = du[i - 1] if i > 0 else du[i + 1]
    dr = du[i + 1] if i < n - 1 else du[i - 1]
    return 1.0 - limiter(dl, du[i], dr)


@njit(parallel=True, fastmath=FAST)
def start(eos, cmp, fl, visc, act, x, u, v, e, phi, phit, eg, Y, rg, Tg, du, lim, P, q, Ps,
          rb, Tb, bound, rest_cfl):
    """The state's du, limiter factors, pressure P, viscosity q, solid pressure Ps and
    CFL bound dt / cfl (``bound``) per cell (the numpy step's ``cfl_dt``), with rhos and
    T into rb, Tb, in the cells the disturbance has touched: ``act[0]`` of them, raised
    to the cell after the last moving node (the others keep their values, and
    ``rest_cfl[i]`` is the smallest bound of the cells from i on at rest, inf at n:
    :func:`rest_cfl_bounds`).  Returns (the first cell whose gas is outside its
    equation of state or -1, the CFL bound dt / cfl [s] of the bed)."""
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
    for i in prange(m):
        lim[i] = _limiter_factor(visc, du, i)
    best = rest_cfl[m]
    bad = n
    for i in prange(m):
        rhos, Psi, T, Pi, c = cell_state(eos, cmp, fl, v[i], e[i], phi[i], phit[i], eg[i],
                                         Y[i], rg[i], Tg[i])
        if not c == c:
            bad = min(bad, i)
        rb[i], Tb[i], P[i], Ps[i] = rhos, T, Pi, Psi
        q[i] = viscosity(visc[0], visc[1], v[i], du[i], lim[i], c)
        bound[i] = cfl_bound(x[i + 1] - x[i], c, visc[0], du[i])
        best = min(best, bound[i])
    return (bad if bad < n else -1), best


@njit(parallel=True, fastmath=FAST)
def solid_end(eos, cmp, m, v, e, phi, phit, Y, rg, Tg, rb, Tb):
    """The solid's density and temperature of the first m cells into rb, Tb (the
    grains' bulk state after a step; the cells at rest keep theirs)."""
    for i in prange(m):
        rhos, _, T, _ = solid_state(eos, cmp, v[i], e[i], phi[i], phit[i], Y[i], rg[i], Tg[i])
        rb[i], Tb[i] = rhos, T


@njit(fastmath=FAST)
def rest_cfl_bounds(bound, rest_cfl):
    """rest_cfl[i]: the smallest of the cells' CFL bounds from i on, inf at n (the
    bounds of the bed at rest)."""
    n = bound.size
    rest_cfl[n] = math.inf
    for i in range(n - 1, -1, -1):
        rest_cfl[i] = min(bound[i], rest_cfl[i + 1])


@njit(parallel=True, fastmath=FAST)
def hydro(eos, cmp, fl, visc, dt, act, x, u, v, e, phi, phit, eg, Y, rg, Tg, dm, mnode, du,
          lim, P, q, Ps, Pi, Ph, Psh, qh, ubar, piston, u_piston, right):
    """The hydrodynamic part of the step in place (the numpy step's predictor and
    corrector) from the start state's P, q, Ps (:func:`start`), on the ``act[0]`` = m
    cells the disturbance has touched: their nodes, the first node at rest (pushed by
    the last moving cell against the cell at rest after it, whose pressure is its
    P[m], q = 0) and the cell after it (compressed); ``act[0]`` rises by one.
    ``right`` the right end's (kind, value, impedance), ``piston`` the piston's
    (position, speed), updated.  Returns (code, cell, piston work [J/m2], work through
    the right end [J/m2])."""
    n = v.size
    m = act[0]
    bad = n
    for i in prange(m):
        vh = ((x[i + 1] + 0.5 * dt * u[i + 1]) - (x[i] + 0.5 * dt * u[i])) / dm[i]
        eh, egh = shares(e[i], eg[i], Y[i], P[i], Ps[i], q[i], 1.0, vh - v[i], 1.0, phi[i])
        _, Ps_h, _, P_h, c = cell_state(eos, cmp, fl, vh, eh, phi[i], phit[i], egh, Y[i],
                                        rg[i], Tg[i])
        if not c == c:
            bad = min(bad, i)
        q_h = viscosity(visc[0], visc[1], vh, du[i], lim[i], c)
        Ph[i], Psh[i], qh[i] = P_h, Ps_h, q_h
        Pi[i] = P_h + q_h
    if bad < n:
        return OUTSIDE, bad, 0.0, 0.0
    if m < n:
        # the first cell at rest: its pressure at rest, no viscosity (du = 0)
        Ph[m], Psh[m], qh[m] = P[m], Ps[m], 0.0
        Pi[m] = P[m]
    rkind, rvalue, rZ = int(right[0]), right[1], right[2]
    u0, un_end0 = u[0], u[n]
    for k in prange(1, min(m + 1, n)):
        un = u[k] + dt * (Pi[k - 1] - Pi[k]) / mnode[k]
        ubar[k] = 0.5 * (u[k] + un)
        u[k] = un
    if m == n:
        u[n], ubar[n] = end_node(rkind, un_end0, Pi[n - 1], mnode[n], dt, rvalue, rZ)
    u1, ub0, x1, xp1 = piston_face(u0, x[0], Pi[0], mnode[0], dt, piston[0], piston[1],
                                   u_piston)
    u[0], ubar[0] = u1, ub0
    piston[0], piston[1] = xp1, u_piston
    mm = min(m + 1, n)
    if m < n:
        ubar[m + 1] = 0.0
    for k in prange(1, mm + 1):
        x[k] = x[k] + dt * ubar[k]
    x[0] = x1
    for i in prange(mm):
        v[i] = (x[i + 1] - x[i]) / dm[i]
        e[i], eg[i] = shares(e[i], eg[i], Y[i], Ph[i], Psh[i], qh[i], dt, ubar[i + 1] - ubar[i],
                             dm[i], phi[i])
        if not v[i] > 0.0:
            bad = min(bad, i)
    act[0] = mm
    work = dt * Pi[0] * ub0 + 0.5 * mnode[0] * (u1 ** 2 - u0 ** 2)
    work_right = 0.0
    if m == n:
        work_right = end_work(rkind, un_end0, u[n], ubar[n], Pi[n - 1], mnode[n], dt, rvalue,
                              rZ)
    if bad < n:
        return INVERTED, bad, work, work_right
    return OK, -1, work, work_right
