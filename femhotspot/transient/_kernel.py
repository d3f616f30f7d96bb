"""The compiled bulk step of the piston solver (optional, numba).

The same scheme as the numpy path of :mod:`.lagrangian` (``Bed``), cell by cell in one
pass instead of one numpy call per operation: at 4000 cells a step there costs ~150
array calls (~2.5 ms); here the cells stream through the cache once.  Every formula is
the jitable one the numpy path calls (the scheme's, :mod:`.scheme`; the solid's,
:func:`femhotspot.eos.hayes.hayes_pc`, :func:`femhotspot.eos.base.ps_from_es`, ...; the
compaction law's, :func:`femhotspot.material.compaction.h_scalar`); what is written
here is only the order of the operations, which is the numpy path's, and the test
``test_kernel_matches_numpy`` holds the two to round-off.

What the compiled step does beyond the numpy path's order, none of it a change of the
scheme (each is tested):

- three passes per step (cells, nodes, cells) instead of one per operation, the last
  leaving the next step's CFL bound, limiter and pressure computed on the end state;
- no evaluation twice: the relaxation's first Newton iterate is at the start state,
  whose cold curve (and B) the last pass computed; its last iterate is the relaxed
  state, whose thermodynamics it has; the stored energy B, a function of phi - phit
  alone, is the relaxation's for the predictor and the end state;
- an early exit from the relaxation's Newton iteration when the next update would be
  below round-off (:data:`TAYLOR_DPHI`), 40-50 % of the cells of a bed;
- the cells dealt to the threads in blocks in turn (:data:`BLOCK`), for balance;
- LLVM fast-math flags that change the last bits only (:data:`FAST`).

Supported: the Hayes solid (the kernels take its constants as a tuple; other solids run
the numpy path).  Nothing here is imported unless numba is (:mod:`femhotspot._jit`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from .._jit import njit
from ..eos.base import dps_drhos, ps_from_es, sound_speed2, t_from_es
from ..eos.hayes import hayes_dpc, hayes_ec, hayes_pc
from ..material.compaction import h_integral_scalar, h_scalar
from ._contact import (
    SEPARATION_ITERATIONS,
    SEPARATION_RESIDUAL,
    SEPARATION_ULPS,
    illinois_step,
)
from .boundary import end_node, end_work, piston_face
from .scheme import (
    cfl_bound,
    compaction_rate,
    dissipation,
    elastic_fraction,
    intergranular_stress,
    limiter,
    newton_update,
    viscosity,
    yield_end,
)

# kernel error codes (the Python side turns them into NumericalError)
OK, NO_CONVERGENCE, INVERTED = 0, 1, 2

#: LLVM's fast-math flags of every kernel here: "arcp" lets a division by a value used
#: twice become one reciprocal and products, "contract" fuses a product and a sum into
#: one FMA.  Both change results in the last bit only (each is within an ulp of the
#: strict operation) and neither assumes away NaN, infinities or signed zeros, so the
#: checks ``not v > 0`` still see a NaN.  No "reassoc": the series and closed form of
#: the B integral and the clamps 1 - 1e-12 depend on the order of their operations.
#: Seen: ~10 % off the bulk step (benchmarks/bench_piston.py).
FAST = {"arcp", "contract"}


@njit(fastmath=FAST)
def cold(eos, rhos):
    """(Pc, dPc/drhos, ec) of the Hayes solid at rhos: one power for the three."""
    rhos0, akto, N, a3, a4 = eos[0], eos[1], eos[2], eos[3], eos[4]
    x = rhos / rhos0
    xn1 = x ** (N - 1.0)
    return hayes_pc(x, xn1, akto, N), hayes_dpc(xn1, akto, rhos0), hayes_ec(x, xn1, N, a3, a4)


@njit(fastmath=FAST)
def stored_energy(eos, cmp, pe):
    """The stored compaction energy B [J/kg] at elastic fraction pe (sigma0/rhos0 times
    the integral of h): es = e - B."""
    return (cmp[0] / eos[0]) * h_integral_scalar(pe, cmp[1], cmp[6])


@njit(fastmath=FAST)
def _thermo_B(eos, v, e, phi, kB):
    """(rhos, Ps, T, dPc/drhos, Pc, ec) of one cell whose stored energy B is known.

    B depends on phi - phit only, which only the relaxation changes: the predictor and
    the end of a step take it from the relaxation instead of its logarithm again."""
    gov, Cv, Ts0 = eos[5], eos[6], eos[7]
    rhos = 1.0 / (v * phi)
    es = e - kB
    pc, dpc, ec = cold(eos, rhos)
    return rhos, ps_from_es(pc, ec, es, gov), t_from_es(ec, es, Ts0, Cv), dpc, pc, ec


@njit(fastmath=FAST)
def thermo_parts(eos, cmp, v, e, phi, phit):
    """(rhos, Ps, T, dPc/drhos, Pc, ec, B) of one cell, as ``Bed.thermo``: with the
    parts that the next relaxation's first Newton iterate reuses."""
    kB = stored_energy(eos, cmp, max(phi - phit, 0.0))
    r = _thermo_B(eos, v, e, phi, kB)
    return r[0], r[1], r[2], r[3], r[4], r[5], kB


@njit(fastmath=FAST)
def _thermo(eos, cmp, v, e, phi, phit):
    """(rhos, Ps, T, dPc/drhos) of one cell, as ``Bed.thermo``."""
    r = thermo_parts(eos, cmp, v, e, phi, phit)
    return r[0], r[1], r[2], r[3]


@njit(fastmath=FAST)
def solid_sound_speed(eos, rhos, T, dpc):
    """The solid's sound speed [m/s] at (rhos, T) with its cold curve's slope dpc, as
    the solid's ``sound_speed`` (T clamped at 1 K)."""
    return math.sqrt(sound_speed2(dpc, max(T, 1.0), rhos, eos[6], eos[5]))


@njit(fastmath=FAST)
def beta(eos, cmp, v, phi, phit):
    """The intergranular stress beta [Pa] of a cell at bed volume v per solid mass, as
    ``Bed.beta``."""
    pe = min(max(phi - phit, 0.0), cmp[2])
    return intergranular_stress(cmp[0], eos[0], h_scalar(pe, cmp[1])[0], v)


@njit(fastmath=FAST)
def _lim_u(visc, u, i, n):
    """(du, 1 - psi) of cell i from the node velocities (one-sided at the ends); the
    node after the disturbance and the one after it are at rest, so their difference
    is 0.0 (as :func:`cfl_dt` sets it)."""
    d = u[i + 1] - u[i]
    if not (visc[2] > 0.0 and d != 0.0):
        return d, 1.0
    dl = u[i] - u[i - 1] if i > 0 else u[i + 2] - u[i + 1]
    dr = u[i + 2] - u[i + 1] if i < n - 1 else u[i] - u[i - 1]
    return d, 1.0 - limiter(dl, d, dr)


@njit(fastmath=FAST)
def _psi(du, i):
    """The monotonic limiter of ``Bed.viscosity`` at cell i (one-sided at the ends)."""
    n = du.size
    dl = du[i - 1] if i > 0 else du[i + 1]
    dr = du[i + 1] if i < n - 1 else du[i - 1]
    return limiter(dl, du[i], dr)


@njit(fastmath=FAST)
def _q_cs(visc, v, d, lim, cs):
    """von Neumann-Richtmyer q of a cell with velocity jump d, limiter factor lim
    (1 - psi) and sound speed cs, as ``Bed.viscosity``."""
    return viscosity(visc[0], visc[1], v, d, lim, cs)


@njit(fastmath=FAST)
def _q(eos, visc, v, d, lim, rhos, T, dpc):
    """:func:`_q_cs` with the sound speed of (rhos, T, dPc/drhos)."""
    return _q_cs(visc, v, d, lim, solid_sound_speed(eos, rhos, T, dpc))


@njit(fastmath=FAST)
def _phit_end(cmp, dt, mut, p, p_n, phit_n, E, trap):
    return yield_end(cmp[4], cmp[5], mut, dt, p, p_n, phit_n, E, trap)


@njit(fastmath=FAST)
def _pe(cmp, p, phit, dphit):
    """(phie, dphie/dphi) of a Newton iterate, phie clipped to [0, kap_cap]."""
    return elastic_fraction(p, phit, dphit, cmp[2])


@njit(fastmath=FAST)
def _rate_tail(eos, cmp, p, pe, dpe, v, rhos, pc, dpc, ec, es):
    """(g, dg/dphi, Ps, dPs/dphi, h) of :func:`_rate` from its thermodynamic parts."""
    gov = eos[5]
    h, dh = h_scalar(pe, cmp[1])
    Ps = ps_from_es(pc, ec, es, gov)
    dPr = dps_drhos(pc, dpc, rhos, gov, eos[6], eos[7])
    # the Hayes solid's dPs/des is gov, a constant
    g, dg, dPs = compaction_rate(p, Ps, dPr, gov, rhos, v, h, dh, dpe, cmp[0], eos[0],
                                 cmp[3])
    return g, dg, Ps, dPs, h


@njit(fastmath=FAST)
def _es(eos, cmp, e, pe):
    """Solid specific energy [J/kg] at elastic fraction pe: e minus the stored B."""
    return e - stored_energy(eos, cmp, pe)


@njit(fastmath=FAST)
def _rate(eos, cmp, p, phit, dphit, v, e):
    """(g, dg/dphi) of the compaction rate at phi = p, as ``Bed._rate``."""
    pe, dpe = _pe(cmp, p, phit, dphit)
    rhos = 1.0 / (v * p)
    pc, dpc, ec = cold(eos, rhos)
    g, dg, _, _, _ = _rate_tail(eos, cmp, p, pe, dpe, v, rhos, pc, dpc, ec,
                             _es(eos, cmp, e, pe))
    return g, dg


#: A Newton update of the relaxation below this [-] ends the iteration when it crosses
#: no switch (yield, the clip of phie): the next update would be below round-off.  The
#: iteration converges quadratically, d1 = K d0^2; measured on the 60, 200 and 1053 m/s
#: runs, K <= 0.15 where no switch is crossed, so that d0 = 1e-10 gives d1 ~ 1e-21,
#: five decades below the last bit of phi (1.1e-16).  Seen: 40-45 % of the cells of a
#: 200 m/s bed end there, in the plateau and ahead of the wave.
TAYLOR_DPHI = 1e-10


@njit(fastmath=FAST)
def _phie_kind(cmp, p, phit):
    """0: phie <= 0; 1: inside (0, kap_cap); 2: at or above the clip kap_cap."""
    pr = p - phit
    return 0 if pr <= 0.0 else (1 if pr < cmp[2] else 2)


@njit(fastmath=FAST)
def _separate(eos, cmp, v, e, p, pt):
    """phi of a cell whose mixture stress phi Ps is below -tension (``cmp[7]``) [Pa]:
    the grains separate at fixed (v, e) until it is -tension, as ``Bed.separate``
    (:mod:`._contact`: the same bracket and iteration, so the same bits)."""
    ten = cmp[7]
    hi = p
    fhi = p * thermo_parts(eos, cmp, v, e, p, pt)[1] + ten
    lo = max(0.8 * p, 1e-6)
    flo = lo * thermo_parts(eos, cmp, v, e, lo, pt)[1] + ten
    for _ in range(40):
        if flo >= 0.0 or lo <= 1e-6:
            break
        hi, fhi = lo, flo
        lo = max(0.8 * lo, 1e-6)
        flo = lo * thermo_parts(eos, cmp, v, e, lo, pt)[1] + ten
    side = 0
    stop = -SEPARATION_RESIDUAL * fhi
    for _ in range(SEPARATION_ITERATIONS):
        if hi - lo <= SEPARATION_ULPS * 2.220446049250313e-16 * hi or flo <= stop:
            break
        m = illinois_step(lo, flo, hi, fhi)
        fm = m * thermo_parts(eos, cmp, v, e, m, pt)[1] + ten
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
    return lo


@njit(fastmath=FAST)
def _relax_cell(eos, cmp, dt, mut, E, trap, v, e, pn, pt, pc_n, dpc_n, ec_n, kB_n, taylor):
    """:func:`_relax_cell_bound`, then the tension cut-off: a cell left with its mixture
    stress below -tension separates (:func:`_separate`) and its thermodynamics are
    those of the separated state."""
    r = _relax_cell_bound(eos, cmp, dt, mut, E, trap, v, e, pn, pt, pc_n, dpc_n, ec_n,
                          kB_n, taylor)
    if r[0] * r[4] >= -cmp[7]:
        return r
    p = _separate(eos, cmp, v, e, r[0], r[1])
    t = thermo_parts(eos, cmp, v, e, p, r[1])
    return p, r[1], r[2], t[0], t[1], t[2], t[3], t[4], t[5], t[6]


@njit(fastmath=FAST)
def _relax_cell_bound(eos, cmp, dt, mut, E, trap, v, e, pn, pt, pc_n, dpc_n, ec_n, kB_n,
                      taylor):
    """One cell's relaxation of dt, as ``Bed.relax``: (phi, phit, converged) and the
    end state's thermodynamics (rhos, Ps, T, dPc/drhos, Pc, ec, B).

    (pc_n, dpc_n, ec_n, kB_n) are :func:`thermo_parts` of the start state.  The first
    iterate evaluates the rate at phi = pn, i.e. at the start state's density, so its
    cold curve is that of the start state, bit for bit, and so is its es where phit
    has not moved (no yield) and phie is not clipped.  Where the iteration ends on the
    point of its last evaluation (bit for bit, the common case: the last update is
    below the last bit), the end state's thermodynamics is that evaluation's; else it
    is computed.  The same operations as evaluating everything afresh; under the
    fast-math flags (:data:`FAST`) a formula may round differently where it is
    inlined, so "the same" means to the last bits of x = rhos/rhos0 (see
    tests/test_kernel.py, the early-exit test, for the floor).

    With ``taylor``, an update d below :data:`TAYLOR_DPHI` that crosses no switch ends
    the iteration without the evaluation that would confirm it (the next update would
    be ~1e-21), and the end state's (rhos, Ps, T, dPc/drhos) are the last
    evaluation's carried to phi + d to first order: their second-order terms are
    ~N^2 d^2 ~ 1e-18 relative, below the last bit, and so is B's.  (Pc, ec) are then
    not returned (zeros): the caller must not keep them.
    """
    kap_cap, Ts0, Cv = cmp[2], eos[7], eos[6]
    rhos_n = 1.0 / (v * pn)
    p = pn
    g_n = 0.0
    ok = False
    rhos, pc, dpc, ec, kB, es, Ps = rhos_n, pc_n, dpc_n, ec_n, kB_n, e - kB_n, 0.0
    last, last_plain = -1.0, False
    for it in range(60):
        phit, dphit = _phit_end(cmp, dt, mut, p, pn, pt, E, trap)
        pe, dpe = _pe(cmp, p, phit, dphit)
        plain = p - phit <= kap_cap          # phie as the thermodynamics has it
        if it == 0:
            rhos, pc, dpc, ec = rhos_n, pc_n, dpc_n, ec_n
            kB = kB_n if (phit == pt and plain) else stored_energy(eos, cmp, pe)
        else:
            rhos = 1.0 / (v * p)
            pc, dpc, ec = cold(eos, rhos)
            kB = stored_energy(eos, cmp, pe)
        es = e - kB
        g, dg, Ps, dPs, h = _rate_tail(eos, cmp, p, pe, dpe, v, rhos, pc, dpc, ec, es)
        if it == 0 and trap:
            # g does not depend on dphit: where phit at the start is phit_n (a cell
            # that does not yield), the first iterate's rate is the start rate
            if phit == pt:
                g_n = g
            else:
                pe0, dpe0 = _pe(cmp, pn, pt, 0.0)
                es0 = e - (kB_n if pn - pt <= kap_cap else stored_energy(eos, cmp, pe0))
                g_n = _rate_tail(eos, cmp, pn, pe0, dpe0, v, rhos_n, pc_n, dpc_n, ec_n,
                                 es0)[0]
        last, last_plain = p, plain
        new, raw = newton_update(p, pn, g, g_n, dg, dt, trap, phit, kap_cap)
        d = new - p
        if taylor and abs(d) < TAYLOR_DPHI and d != 0.0 and new == raw:
            phit2, dphit2 = _phit_end(cmp, dt, mut, new, pn, pt, E, trap)
            kind = _phie_kind(cmp, p, phit)
            if ((dphit2 == 0.0) == (dphit == 0.0) and kind != 2
                    and _phie_kind(cmp, new, phit2) == kind):
                N, k_over = eos[2], cmp[0] / eos[0]
                r2 = 1.0 / (v * new)
                T = t_from_es(ec, es, Ts0, Cv)
                # dec/drhos = (Pc - gov Cv Ts0) / rhos^2 (as in dps_drhos), drhos/dphi
                # = -rhos / phi
                dT = (-k_over * h * dpe + (pc - eos[5] * Cv * Ts0) / (rhos * p)) / Cv
                T2 = T + d * dT
                dpc2 = dpc * (1.0 + (N - 1.0) * ((r2 - rhos) / rhos))
                return (new, phit2, True, r2, Ps + dPs * d, T2, dpc2, 0.0, 0.0,
                        kB + d * (k_over * h * dpe))
        moved = abs(d) > 1e-15
        p = new
        if not moved:
            ok = True
            break
    phit = _phit_end(cmp, dt, mut, p, pn, pt, E, trap)[0]
    if p == last and last_plain:
        return p, phit, ok, rhos, Ps, t_from_es(ec, es, Ts0, Cv), dpc, pc, ec, kB
    r = thermo_parts(eos, cmp, v, e, p, phit)
    return p, phit, ok, r[0], r[1], r[2], r[3], r[4], r[5], r[6]


@njit(fastmath=FAST)
def _dissipation(eos, cmp, v, pa, pta, pb, ptb, ra, Pa, rb, Pb):
    """Compaction dissipation [J/kg] of a relaxation from (pa, pta) to (pb, ptb), with
    the two states' rhos and Ps, as ``Bed.dissipation``."""
    return dissipation(Pa, Pb, beta(eos, cmp, v, pa, pta), beta(eos, cmp, v, pb, ptb),
                       ra, rb, pa, pb, pta, ptb)


@njit(parallel=True, fastmath=FAST)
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
        rest_cfl[i] = (x[i + 1] - x[i]) / (solid_sound_speed(eos, rhos, T, dpc) + 1e-30)
    rest_cfl[n] = np.inf
    for i in range(n - 1, -1, -1):
        rest_cfl[i] = min(rest_cfl[i], rest_cfl[i + 1])


@njit(parallel=True, fastmath=FAST)
def cfl_dt(eos, cmp, visc, act, x, u, v, e, phi, phit, du, lim, Pq, rest_cfl, cache):
    """Largest stable dt / cfl [s] of the current state; leaves du = diff(u), the
    limiter factors lim, P + q of the cells in Pq and each cell's (Pc, dPc/drhos, ec,
    es) in the rows of ``cache`` (the start state the next relaxation reuses).

    :func:`step` does the same at the end of every step, for the next one; this is the
    first step's (and any step's after the state was changed from outside).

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
        rhos, Ps, T, dpc, pc, ec, kB = thermo_parts(eos, cmp, v[i], e[i], phi[i], phit[i])
        cache[0, i], cache[1, i], cache[2, i], cache[3, i] = pc, dpc, ec, kB
        cs = solid_sound_speed(eos, rhos, T, dpc)
        Pq[i] = phi[i] * Ps + _q_cs(visc, v[i], du[i], lim[i], cs)
        best = min(best, cfl_bound(x[i + 1] - x[i], cs, q_quad, du[i]))
    return best


#: Cells per block of the two cell passes of :func:`step`.  The blocks go to the
#: threads in turn (block b to thread b mod threads): the cost of a cell varies ~3x
#: along the bed (the plateau's relaxation iterates more than the bed ahead of the
#: wave), so that halving the bed, as a static schedule does, left one thread twice
#: the other's work; 64 cells (512 bytes per array) keep the threads' writes apart.
BLOCK = 64


@njit(parallel=True, fastmath=FAST)
def _cells_before(eos, cmp, visc, mut, dt, dt1, E1, strang, grain, m, nt, x, u, v, e, phi,
                  phit, dm, du, lim, Pq, Pi, dEc, cache):
    """Pass 1 of :func:`step` over the m moving cells: relaxation over dt1 [s] (Strang's
    first half, merged with the last step's second), P + q after it, and the
    predictor's half-step pressure into Pi; returns the cells whose relaxation did not
    converge."""
    nbad1 = 0
    nblk = (m + BLOCK - 1) // BLOCK
    for t in prange(nt):
        for b in range(t, nblk, nt):
            for i in range(b * BLOCK, min(m, b * BLOCK + BLOCK)):
                vi, ei, p, pt = v[i], e[i], phi[i], phit[i]
                if strang:
                    pc, dpc, ec, kB = cache[0, i], cache[1, i], cache[2, i], cache[3, i]
                    p2, pt2, ok, rhos, Ps, T, dpc2, _, _, kB = _relax_cell(
                        eos, cmp, dt1, mut, E1, True, vi, ei, p, pt, pc, dpc, ec, kB, True)
                    if not ok:
                        nbad1 += 1
                    if grain:
                        dEc[i] += _dissipation(eos, cmp, vi, p, pt, p2, pt2, 1.0 / (vi * p),
                                               ps_from_es(pc, ec, ei - cache[3, i], eos[5]),
                                               rhos, Ps)
                    phi[i], phit[i] = p2, pt2
                    p, pt = p2, pt2
                    Pqi = p * Ps + _q(eos, visc, vi, du[i], lim[i], rhos, T, dpc2)
                    cache[3, i] = kB        # the relaxed B, for the predictor and pass 3
                else:
                    Pqi = Pq[i]
                # predictor: the half-step pressure
                vh = ((x[i + 1] + 0.5 * dt * u[i + 1]) - (x[i] + 0.5 * dt * u[i])) / dm[i]
                eh = ei - Pqi * (vh - vi)
                if strang:
                    rh, Ph, Th, dpch, _, _ = _thermo_B(eos, vh, eh, p, cache[3, i])
                else:
                    rh, Ph, Th, dpch = _thermo(eos, cmp, vh, eh, p, pt)
                Pi[i] = p * Ph + _q(eos, visc, vh, du[i], lim[i], rh, Th, dpch)
    return nbad1


@njit(parallel=True, fastmath=FAST)
def _cells_after(eos, cmp, visc, mut, dt, dt2, E2, strang, relax_after, trap_after, grain, m, mm,
                 n, nt, x, u, v, e, phi, phit, dm, mnode, du, lim, Pq, Pi, ubar, dEc, rb, Tb,
                 cache, rest_cfl, esum):
    """Pass 3 of :func:`step` over the mm cells that can have moved: volumes and work,
    the relaxation after (when due), the end state's thermodynamics (the grains' bulk
    state and the ``cache``), the next step's du, limiter, P + q and CFL bound, and each
    block's internal and kinetic energy in ``esum``.  Returns (inverted cells, cells
    whose relaxation did not converge, the next step's dt / cfl [s])."""
    q_quad = visc[0]
    bad = 0
    nbad2 = 0
    best = rest_cfl[mm]
    nblk = (mm + BLOCK - 1) // BLOCK
    for t in prange(nt):
        for b in range(t, nblk, nt):
            Eb, Kb = 0.0, 0.0
            for i in range(b * BLOCK, min(mm, b * BLOCK + BLOCK)):
                vn = (x[i + 1] - x[i]) / dm[i]
                v[i] = vn
                en = e[i] - dt * Pi[i] * (ubar[i + 1] - ubar[i]) / dm[i]
                e[i] = en
                Eb += dm[i] * en
                Kb += mnode[i] * (u[i] * u[i])
                if not vn > 0.0:
                    bad += 1
                    continue
                p, pt = phi[i], phit[i]
                if relax_after:
                    r0, P0, _, dpc0, pc0, ec0, kB0 = thermo_parts(eos, cmp, vn, en, p, pt)
                    p2, pt2, ok, rhos, Ps, T, dpc, pc, ec, kB = _relax_cell(
                        eos, cmp, dt2, mut, E2, trap_after, vn, en, p, pt, pc0, dpc0, ec0, kB0,
                        False)
                    if not ok:
                        nbad2 += 1
                    if grain:
                        dEc[i] += _dissipation(eos, cmp, vn, p, pt, p2, pt2, r0, P0, rhos, Ps)
                    phi[i], phit[i] = p2, pt2
                    p = p2
                elif strang and i < m:
                    # B from pass 1's relaxation (phi and phit have not changed since)
                    kB = cache[3, i]
                    rhos, Ps, T, dpc, pc, ec = _thermo_B(eos, vn, en, p, kB)
                else:
                    rhos, Ps, T, dpc, pc, ec, kB = thermo_parts(eos, cmp, vn, en, p, pt)
                cache[0, i], cache[1, i], cache[2, i], cache[3, i] = pc, dpc, ec, kB
                if grain:
                    rb[i] = rhos
                    Tb[i] = T
                # the next step's cfl_dt, on the state it would see
                d, li = _lim_u(visc, u, i, n)
                du[i] = d
                lim[i] = li
                cs = solid_sound_speed(eos, rhos, T, dpc)
                Pq[i] = p * Ps + _q_cs(visc, vn, d, li, cs)
                best = min(best, cfl_bound(x[i + 1] - x[i], cs, q_quad, d))
            esum[0, b], esum[1, b] = Eb, Kb
    return bad, nbad2, best


@njit(parallel=True, fastmath=FAST)
def step(eos, cmp, visc, mut, dt, pending, strang, relax_after, trap_after, u_piston,
         right, grain, act, x, u, v, e, phi, phit, dm, mnode, du, lim, Pq, Pi, ubar, dEc, rb,
         Tb, cache, Prest, rest_cfl, esum, nt, piston):
    """One step of the scheme in place, after :func:`cfl_dt` or the step before (du,
    lim, Pq, cache and act from it).

    Three passes, each over cells or nodes independently (numba's threads):

    1. cells: relaxation (Strang's first half, merged with the last step's second),
       P + q after it, and the predictor's half-step pressure;
    2. nodes: forces, velocities, positions;
    3. cells: volumes and work, the relaxation after (when due), the end state's
       thermodynamics (the grains' bulk state, and the ``cache`` for the next step's
       relaxation), and the next step's du, limiter, P + q and CFL bound.

    Pass 1 is the numpy path's relax, pressure and predictor cell by cell, pass 3 its
    volumes, relax and next :meth:`cfl_dt`: per cell the same operations in the same
    order, so the same bits as running them as separate sweeps.
    ``right`` the right end's (kind, value, impedance) of this step
    (:func:`femhotspot.transient.boundary.end_node`); ``piston`` the piston's
    (position [m], speed [m/s]), updated in place (the first node is a unilateral
    contact, :func:`femhotspot.transient.boundary.piston_face`).  Returns (code, piston
    work [J/m2], work through the right end [J/m2], E [J/m2], the next step's dt / cfl
    [s]) with E the bed's internal plus kinetic energy after the step.
    """
    n = v.size
    m = act[0]
    if grain:
        dEc[:] = 0.0
    dt1 = pending + 0.5 * dt
    E1 = math.exp(-dt1 / mut) if mut > 0 else 0.0
    nbad1 = _cells_before(eos, cmp, visc, mut, dt, dt1, E1, strang, grain, m, nt, x, u, v,
                          e, phi, phit, dm, du, lim, Pq, Pi, dEc, cache)
    if nbad1:
        return NO_CONVERGENCE, 0.0, 0.0, 0.0, 0.0
    if m < n:
        Pi[m] = Prest[m]
    # corrector: forces and work with the same Pi, on the nodes of the moving cells and
    # the first node at rest
    u0 = u[0]
    rkind, rvalue, rZ = int(right[0]), right[1], right[2]
    un_end0 = u[n]
    for k in prange(1, m + 1):
        if k < n:
            un = u[k] + dt * (Pi[k - 1] - Pi[k]) / mnode[k]
            ub = 0.5 * (u[k] + un)
        else:
            un, ub = end_node(rkind, u[k], Pi[n - 1], mnode[k], dt, rvalue, rZ)
        ubar[k] = ub
        u[k] = un
        x[k] = x[k] + dt * ub
    work_right = 0.0
    if m == n:
        work_right = end_work(rkind, un_end0, u[n], ubar[n], Pi[n - 1], mnode[n], dt,
                              rvalue, rZ)
    u1, ub0, x1, xp1 = piston_face(u0, x[0], Pi[0], mnode[0], dt, piston[0], piston[1],
                                   u_piston)
    ubar[0] = ub0
    u[0] = u1
    x[0] = x1
    piston[0] = xp1
    piston[1] = u_piston
    # node m moved: the cell after it is compressed (its right node is still at rest)
    mm = min(m + 1, n)
    if m < n:
        ubar[m + 1] = 0.0
    dt2 = 0.5 * dt if strang else dt
    E2 = math.exp(-dt2 / mut) if mut > 0 else 0.0
    bad, nbad2, best = _cells_after(eos, cmp, visc, mut, dt, dt2, E2, strang, relax_after,
                                    trap_after, grain, m, mm, n, nt, x, u, v, e, phi, phit,
                                    dm, mnode, du, lim, Pq, Pi, ubar, dEc, rb, Tb, cache,
                                    rest_cfl, esum)
    nblk = (mm + BLOCK - 1) // BLOCK
    act[0] = mm
    if bad:
        return INVERTED, 0.0, 0.0, 0.0, 0.0
    if nbad2:
        return NO_CONVERGENCE, 0.0, 0.0, 0.0, 0.0
    # the bed's energy from the blocks' sums, in block order: the same sum whatever the
    # number of threads
    Eint, K = 0.0, mnode[mm] * (u[mm] * u[mm])
    for b in range(nblk):
        Eint += esum[0, b]
        K += esum[1, b]
    work = dt * Pi[0] * ubar[0] + 0.5 * mnode[0] * (u[0] ** 2 - u0 ** 2)
    return OK, work, work_right, Eint + 0.5 * K, best
