"""The piston solver's per-cell formulas, each written once.

Every function here is a formula of one cell (or node) on floats or on numpy arrays of
cells: the numpy path (:mod:`.bed`, ``Bed``) calls it on whole arrays, the
compiled step (:mod:`._kernel`) inlines it cell by cell
(:func:`femhotspot._jit.jitable`).  A branch is written as
:func:`femhotspot._jit.select` (np.where on arrays, a plain branch when compiled) and a
clamp as :func:`femhotspot._jit.clip`, so the two paths run one formula, not two
copies; the agreement tests of tests/test_kernel.py now guard the plumbing around them
(the order of the passes, the caches of the compiled step).

The thermodynamics (the solid's EOS, h and its integral B) come from the layers below
(:mod:`femhotspot.eos`, :mod:`femhotspot.material.compaction`), the same way.
"""

from __future__ import annotations

import numpy as np

from .._jit import clip, jitable, select

__all__ = ["yield_end", "elastic_fraction", "intergranular_stress", "compaction_rate",
           "newton_update", "limiter", "viscosity", "cfl_bound", "dissipation"]


@jitable
def yield_end(fp, cf, mut, dt, p, p_n, phit_n, E, trap):
    """phit at the end of a relaxation step and d phit / d phi (end value).

    While the cell yields (f(phi) = fp + cf (phi - fp) > phit) phit relaxes toward
    f(phi) with time constant mut, exactly: with ``trap`` for phi linear over the step
    (f = f_n + a t), phit = f - a mut + (phit_n - f_n + a mut) E, exact to second order
    in dt; else for phi held at its end value, phit = f - (f - phit_n) E.  phit never
    decreases (irreversible compaction).

    Parameters
    ----------
    fp, cf : float
        The yield line's anchor [-] and slope [-] (``Compaction.fp``, ``cf``).
    mut, dt : float
        Relaxation time of phit [s] and the step [s].
    p, p_n, phit_n : float or ndarray
        phi at the end and start of the step and phit at its start [-].
    E : float
        exp(-dt / mut) [-].
    trap : bool
        The trapezoidal (True) or backward-Euler step.

    Returns
    -------
    phit, dphit : float or ndarray
        phit at the end [-] and its derivative by the end phi [-].
    """
    f1 = fp + cf * (p - fp)
    if trap:
        f0 = fp + cf * (p_n - fp)
        a_mut = (f1 - f0) * (mut / dt)
        ph = f1 - a_mut + (phit_n - f0 + a_mut) * E
        d = cf * (1.0 - (mut / dt) * (1.0 - E))
    else:
        ph = f1 - (f1 - phit_n) * E
        d = cf * (1.0 - E)
    keep = (f1 <= phit_n) | (ph < phit_n)
    return select(keep, phit_n, ph), select(keep, 0.0, d)


@jitable
def elastic_fraction(p, phit, dphit, kap_cap):
    """(phie, d phie / d phi) of a Newton iterate phi = p [-]: phie = phi - phit clipped
    to [0, kap_cap] (h is singular at kap), its slope 1 - dphit inside, 0 where clipped.
    """
    pe_raw = p - phit
    pe = clip(pe_raw, 0.0, kap_cap)
    dpe = select((pe_raw > 0.0) & (pe_raw < kap_cap), 1.0 - dphit, 0.0)
    return pe, dpe


@jitable
def intergranular_stress(sigma0, rhos0, h, v):
    """beta = sigma0 h(phie) / (rhos0 v) [Pa] (rhos phi = 1 / v)."""
    return sigma0 * h / (rhos0 * v)


@jitable
def compaction_rate(p, Ps, dPr, dPe, rhos, v, h, dh, dpe, sigma0, rhos0, muc):
    """The compaction rate g = dphi/dt = phi (1 - phi) (Ps - beta) / muc at fixed (v, e)
    [1/s], its derivative dg/dphi [1/s] and dPs/dphi [Pa].

    Parameters
    ----------
    p : float or ndarray
        phi [-].
    Ps, dPr, dPe : float or ndarray
        The solid's pressure [Pa] and its derivatives by rhos [Pa m3/kg] and by es
        [Pa kg/J] at (rhos, es = e - B(phie)).
    rhos : float or ndarray
        Solid density 1 / (v phi) [kg/m3].
    v : float or ndarray
        The bed's specific volume [m3/kg].
    h, dh, dpe : float or ndarray
        h(phie) [-], dh/dphie [-] and d phie / d phi [-] (:func:`elastic_fraction`).
    sigma0, rhos0, muc : float
        Compaction stress scale [Pa], solid reference density [kg/m3] and the
        compaction viscosity [Pa s].
    """
    k_over = sigma0 / rhos0
    beta = intergranular_stress(sigma0, rhos0, h, v)
    # rhos = 1 / (v phi) and es = e - (sigma0 / rhos0) int h: both move with phi
    dPs = dPr * (-rhos / p) + dPe * (-k_over * h * dpe)
    dbeta = sigma0 * dh * dpe / (rhos0 * v)
    g = p * (1.0 - p) * (Ps - beta) / muc
    dg = ((1.0 - 2.0 * p) * (Ps - beta) + p * (1.0 - p) * (dPs - dbeta)) / muc
    return g, dg, dPs


@jitable
def newton_update(p, p_n, g, g_n, dg, dt, trap, phit, kap_cap):
    """The next Newton iterate of the relaxation's phi at fixed (v, e) and the raw one.

    ``trap``: the trapezoidal rule phi - phi_n = dt (g_n + g) / 2; else backward Euler
    phi - phi_n = dt g.  An iterate at or beyond the elastic limit phit + kap_cap (h is
    singular there) is replaced by the midpoint towards it, and phi is kept inside
    [1e-6, 1 - 1e-12].  No floor at phit: a solid in tension relaxes below phit (the
    grains part); what the rate leaves below the tension cut-off, the separation
    removes.  Returns (phi, the iterate before the two guards) [-].
    """
    if trap:
        raw = p - (p - p_n - 0.5 * dt * (g_n + g)) / (1.0 - 0.5 * dt * dg)
    else:
        raw = p - (p - p_n - dt * g) / (1.0 - dt * dg)
    hi = phit + kap_cap
    new = select(raw >= hi, 0.5 * (p + hi), raw)
    return clip(new, 1e-6, 1.0 - 1e-12), raw


@jitable
def limiter(dl, d, dr):
    """psi in [0, 1] of the monotonic limiter (Christensen 1990) of a cell whose
    velocity jump is d (nonzero) and its neighbours' dl, dr [m/s]: 1 where the velocity
    is smooth on the grid, 0 at a shock.  The viscosity is scaled by 1 - psi."""
    rL = dl / d
    rR = dr / d
    return clip(np.minimum(np.minimum(0.5 * (rL + rR), 2.0 * rL), 2.0 * rR), 0.0, 1.0)


@jitable
def viscosity(q_quad, q_lin, v, d, lim, cs):
    """von Neumann-Richtmyer q [Pa] of a cell with velocity jump d [m/s], limiter
    factor lim = 1 - psi [-] and sound speed cs [m/s]: rho (q_quad d^2 - q_lin cs d)
    on compression (d < 0), zero on expansion."""
    comp = np.minimum(d, 0.0)
    return (1.0 / v) * (q_quad * comp * comp - q_lin * cs * comp) * lim


@jitable
def cfl_bound(dx, cs, q_quad, d):
    """A cell's stable step over the CFL number [s]: dx / (cs + 4 q_quad abs(d)) on
    compression (the quadratic viscosity's signal speed)."""
    return dx / (cs + 4.0 * q_quad * np.abs(np.minimum(d, 0.0)) + 1e-30)


@jitable
def dissipation(Pa, Pb, ba, bb, ra, rb, pa, pb, pta, ptb):
    """Compaction dissipation [J/kg] of a relaxation from (phi, phit) = (pa, pta) to
    (pb, ptb) at the fixed (v, e) where it happened, from the two states' solid
    pressures Pa, Pb [Pa], intergranular stresses ba, bb [Pa] and solid densities ra,
    rb [kg/m3]: ((Ps - beta) dphi + beta dphit) / (rhos phi) by the midpoint rule
    (second order, as the step)."""
    Psm, bm = 0.5 * (Pa + Pb), 0.5 * (ba + bb)
    rm, pm = 0.5 * (ra + rb), 0.5 * (pa + pb)
    return ((Psm - bm) * (pb - pa) + bm * (ptb - pta)) / (rm * pm)
