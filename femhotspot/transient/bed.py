"""The piston solver's state: the bed of Lagrangian cells on a staggered grid (positions
and velocities on the nodes; v, e, phi, phit in the cells), its thermodynamics, its
relaxation and its grains' separation (see :mod:`.lagrangian` for the scheme).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import NumericalError
from ..material import compaction as cmp
from ..material.params import Material
from . import scheme
from ._contact import SEPARATION_ITERATIONS, SEPARATION_RESIDUAL, SEPARATION_ULPS


def illinois_steps(lo, flo, hi, fhi):
    """:func:`._contact.illinois_step` on arrays (the same operations)."""
    m = (lo * fhi - hi * flo) / (fhi - flo)
    return np.where((lo < m) & (m < hi), m, 0.5 * (lo + hi))


class Bed:
    """State arrays and the constitutive evaluations of the bed."""

    def __init__(self, material: Material, phi0: float, ncells: int, length: float,
                 mut: float, q_quad: float, q_lin: float, q_limiter: bool = True,
                 tension: float = 0.0):
        s, c = material.solid, material.compaction
        self.s, self.c = s, c
        self.rho0 = phi0 * s.rhos0
        self.dm = np.full(ncells, self.rho0 * length / ncells)
        self.mnode = np.empty(ncells + 1)
        self.mnode[1:-1] = 0.5 * (self.dm[1:] + self.dm[:-1])
        self.mnode[0], self.mnode[-1] = 0.5 * self.dm[0], 0.5 * self.dm[-1]
        self.x = np.linspace(0.0, length, ncells + 1)
        self.u = np.zeros(ncells + 1)
        self.v = np.full(ncells, 1.0 / self.rho0)
        self.e = np.zeros(ncells)
        self.phi = np.full(ncells, phi0)
        self.phit = np.full(ncells, phi0)
        self.mut = mut
        self.q_quad, self.q_lin, self.q_limiter = q_quad, q_lin, bool(q_limiter)
        self.kap_cap = c.kap * (1.0 - 1e-6)
        self.tension = float(tension)

    def beta(self, v, phi, phit):
        """Intergranular stress sigma0 h(phie) / (rhos0 v) [Pa] (rhos phi = 1/v)."""
        c = self.c
        pe = np.clip(phi - phit, 0.0, self.kap_cap)
        return scheme.intergranular_stress(c.sigma0, self.s.rhos0, cmp.h(pe, c.kap), v)

    def thermo(self, v, e, phi, phit):
        """(rhos, es, Ps, T, P) of cell states (vectorised)."""
        s, c = self.s, self.c
        rhos = 1.0 / (v * phi)
        pe = np.maximum(phi - phit, 0.0)
        es = e - cmp.B(pe, c, s.rhos0)
        Ps = s.pressure_from_energy(rhos, es)
        return rhos, es, Ps, s.temperature(rhos, es), phi * Ps

    def viscosity(self, v, du, rhos, T):
        """von Neumann-Richtmyer q [Pa] on compressing cells (du < 0).

        With the limiter (default) q is scaled by 1 - psi, psi in [0, 1] from the
        ratios of the cell's velocity jump to its neighbours' (the monotonic limiter of
        Christensen 1990, as in ALE codes): psi -> 1 where the velocity is smooth on
        the grid, so the O(h) viscous pressure of the linear term vanishes from a
        dispersed compaction wave, and psi -> 0 at a shock, which keeps its capture.
        """
        cs = self.s.sound_speed(rhos, np.maximum(T, 1.0))
        lim = self.limiter(du) if self.q_limiter else 1.0
        return scheme.viscosity(self.q_quad, self.q_lin, v, du, lim, cs)

    @staticmethod
    def limiter(du):
        """The viscosity's factor 1 - psi per cell from the cells' velocity jumps du
        (:func:`.scheme.limiter`, one-sided at the two ends; 1 where du = 0)."""
        nonzero = du != 0.0
        safe = np.where(nonzero, du, 1.0)
        dl, dr = np.empty_like(du), np.empty_like(du)
        dl[1:], dr[:-1] = du[:-1], du[1:]
        dl[0], dr[-1] = du[1], du[-2]          # one-sided at the two ends
        return 1.0 - np.where(nonzero, scheme.limiter(dl, safe, dr), 0.0)

    def dissipation(self, v, e, phi_a, phit_a, phi_b, phit_b):
        """Compaction dissipation [J/kg] of a relaxation from (phi_a, phit_a) to
        (phi_b, phit_b) at the fixed (v, e) where it happened: (Ps - beta) dphi +
        beta dphit over rhos phi, by the midpoint rule (second order, as the step)."""
        ra, _, Pa, _, _ = self.thermo(v, e, phi_a, phit_a)
        rb, _, Pb, _, _ = self.thermo(v, e, phi_b, phit_b)
        ba, bb = self.beta(v, phi_a, phit_a), self.beta(v, phi_b, phit_b)
        return scheme.dissipation(Pa, Pb, ba, bb, ra, rb, phi_a, phi_b, phit_a, phit_b)

    def _rate(self, p, phit, dphit, v, e):
        """g = dphi/dt = phi (1 - phi) (Ps - beta) / muc at fixed (v, e) [1/s] and its
        derivative dg/dphi, with phit(phi) of slope ``dphit`` (vectorised)."""
        s, c = self.s, self.c
        pe, dpe = scheme.elastic_fraction(p, phit, dphit, self.kap_cap)
        rhos = 1.0 / (v * p)
        es = e - (c.sigma0 / s.rhos0) * cmp.h_integral(pe, c.kap)
        Ps = s.pressure_from_energy(rhos, es)
        dPr, dPe = s.pressure_derivatives(rhos, es)
        g, dg, _ = scheme.compaction_rate(p, Ps, dPr, dPe, rhos, v, cmp.h(pe, c.kap),
                                          cmp.dh(pe, c.kap), dpe, c.sigma0, s.rhos0, c.muc)
        return g, dg

    def _phit_end(self, dt, p, p_n, phit_n, E, kind):
        """phit at the end of the step and d phit / d phi (end value), vectorised
        (:func:`.scheme.yield_end`; ``kind`` "trapezoid" or "euler")."""
        c = self.c
        return scheme.yield_end(c.fp, c.cf, self.mut, dt, p, p_n, phit_n, E,
                                kind != "euler")

    def relax(self, dt: float, v, e, phi_n, phit_n, kind: str = "trapezoid"):
        """phi, phit at the end of a relaxation step of dt at fixed (v, e).

        ``"trapezoid"``: phi by the trapezoidal rule (second order, A-stable; phi's own
        relaxation is only mildly stiff: dt |dg/dphi| = 0.035-0.089 measured in the wave at
        the default resolution), phit
        exactly for phi linear over the step.  ``"euler"``: backward Euler for phi,
        phit exactly for phi held at its end value (first order, L-stable).  Newton runs
        only on the cells that have not converged.
        """
        E = math.exp(-dt / self.mut) if self.mut > 0 else 0.0
        trap = kind == "trapezoid"
        if trap:
            g_n, _ = self._rate(phi_n, phit_n, np.zeros_like(phi_n), v, e)
        phi = phi_n.copy()
        idx = np.arange(phi.size)
        for _ in range(60):
            p, pn, pt, vv, ee = phi[idx], phi_n[idx], phit_n[idx], v[idx], e[idx]
            phit, dphit = self._phit_end(dt, p, pn, pt, E, kind)
            g, dg = self._rate(p, phit, dphit, vv, ee)
            new, _ = scheme.newton_update(p, pn, g, g_n[idx] if trap else 0.0, dg, dt,
                                          trap, phit, self.kap_cap)
            moved = np.abs(new - p) > 1e-15
            phi[idx] = new
            idx = idx[moved]
            if idx.size == 0:
                break
        else:
            raise NumericalError("the compaction relaxation did not converge in 60 Newton "
                                 "iterations (a time step far above the relaxation time "
                                 "of a cell near the elastic limit?)")
        phit, _ = self._phit_end(dt, phi, phi_n, phit_n, E, kind)
        return self.separate(v, e, phi, phit), phit

    def separate(self, v, e, phi, phit):
        """The tension cut-off: cells whose mixture stress phi Ps is below -tension
        [Pa] separate at fixed (v, e), phi falling (below phit: the grains part, phie =
        0) until it is -tension (:mod:`._contact`; ``_kernel._separate`` runs the same
        iteration cell by cell)."""
        ten = self.tension

        def f(p, i):
            return p * self.thermo(v[i], e[i], p, phit[i])[2] + ten

        P = self.thermo(v, e, phi, phit)[4]
        bad = np.nonzero(P < -ten)[0]
        if bad.size == 0:
            return phi
        hi = phi[bad].copy()
        fhi = f(hi, bad)
        lo = np.maximum(0.8 * hi, 1e-6)
        flo = f(lo, bad)
        for _ in range(40):
            widen = (flo < 0.0) & (lo > 1e-6)
            if not widen.any():
                break
            w = np.nonzero(widen)[0]
            hi[w], fhi[w] = lo[w], flo[w]
            lo[w] = np.maximum(0.8 * lo[w], 1e-6)
            flo[w] = f(lo[w], bad[w])
        side = np.zeros(bad.size, dtype=int)
        go = np.arange(bad.size)
        stop = -SEPARATION_RESIDUAL * fhi
        for _ in range(SEPARATION_ITERATIONS):
            go = go[(hi[go] - lo[go] > SEPARATION_ULPS * 2.220446049250313e-16 * hi[go])
                    & (flo[go] > stop[go])]
            if go.size == 0:
                break
            m = illinois_steps(lo[go], flo[go], hi[go], fhi[go])
            fm = f(m, bad[go])
            neg = fm < 0.0
            g, k = go[neg], go[~neg]
            hi[g], fhi[g] = m[neg], fm[neg]
            flo[g] = np.where(side[g] == -1, 0.5 * flo[g], flo[g])
            side[g] = -1
            lo[k], flo[k] = m[~neg], fm[~neg]
            fhi[k] = np.where(side[k] == 1, 0.5 * fhi[k], fhi[k])
            side[k] = 1
        out = phi.copy()
        out[bad] = lo
        return out
