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
from . import gas as gp
from . import scheme
from ._contact import SEPARATION_ITERATIONS, SEPARATION_RESIDUAL, SEPARATION_ULPS


def illinois_steps(lo, flo, hi, fhi):
    """:func:`._contact.illinois_step` on arrays (the same operations)."""
    m = (lo * fhi - hi * flo) / (fhi - flo)
    return np.where((lo < m) & (m < hi), m, 0.5 * (lo + hi))


class Bed:
    """State arrays and the constitutive evaluations of the bed.

    With a gas phase (``gas``, :mod:`.gas`) every cell also carries its gas's mass
    fraction ``Y`` [-] and energy ``eg`` [J/kg]; ``e`` is then the solid's energy per
    unit solid mass, ``dm`` and ``v`` the mixture's.  Without one (``gas`` None),
    ``Y`` and ``eg`` are None and every evaluation is the gas-free bed's.
    """

    def __init__(self, material: Material, phi0: float, ncells: int, length: float,
                 mut: float, q_quad: float, q_lin: float, q_limiter: bool = True,
                 tension: float = 0.0, gas: gp.GasPhase | None = None):
        s, c = material.solid, material.compaction
        self.s, self.c = s, c
        self.gas = gas
        self.Y = self.eg = None
        e0 = 0.0
        if gas is None:
            self.rho0 = phi0 * s.rhos0
        else:
            self.rho0, Y0, e0, eg0 = gp.pore_start(gas, s, phi0)
            self.Y, self.eg = np.full(ncells, Y0), np.full(ncells, eg0)
            self.Y0 = Y0
            self.burnt = np.zeros(ncells)       # b: the burnt fraction of the solid
            self.reacted = np.zeros(ncells)     # the hot spots' part of b
            # a cell whose solid has burnt keeps its last density and temperature
            self.ghost = (np.full(ncells, np.nan), np.full(ncells, np.nan))
            # the burning grains' radius: the Sauter mean of a size distribution (the
            # radius of the same surface per volume)
            sizes = material.grain.sizes
            self.R_burn = (float(material.grain.R0) if sizes is None else
                           1.0 / sum(f / r for f, r in zip(sizes.mass_fractions, sizes.radii)))
            self.ignited = np.zeros(ncells, bool)   # the cells whose grains burn
            self.mass_burnt = 0.0       # [kg/m2], summed over the run
            self.energy_carried = 0.0   # the energy the burnt mass took to the gas [J/m2]
        self.dm = np.full(ncells, self.rho0 * length / ncells)
        self.mnode = np.empty(ncells + 1)
        self.mnode[1:-1] = 0.5 * (self.dm[1:] + self.dm[:-1])
        self.mnode[0], self.mnode[-1] = 0.5 * self.dm[0], 0.5 * self.dm[-1]
        self.x = np.linspace(0.0, length, ncells + 1)
        self.u = np.zeros(ncells + 1)
        self.v = np.full(ncells, 1.0 / self.rho0)
        self.e = np.full(ncells, e0)
        self.phi = np.full(ncells, phi0)
        self.phit = np.full(ncells, phi0)
        self.mut = mut
        self.q_quad, self.q_lin, self.q_limiter = q_quad, q_lin, bool(q_limiter)
        self.kap_cap = c.kap * (1.0 - 1e-6)
        self.tension = float(tension)

    def internal_energy(self) -> float:
        """The bed's internal energy [J/m2]: sum of dm ((1 - Y) e + Y eg), dm e without
        a gas phase."""
        if self.gas is None:
            return float(self.dm @ self.e)
        return float(self.dm @ ((1.0 - self.Y) * self.e + self.Y * self.eg))

    def beta(self, v, phi, phit):
        """Intergranular stress sigma0 h(phie) / (rhos0 v) [Pa] (rhos phi = 1/v)."""
        c = self.c
        pe = np.clip(phi - phit, 0.0, self.kap_cap)
        return scheme.intergranular_stress(c.sigma0, self.s.rhos0, cmp.h(pe, c.kap), v)

    def solid_volume(self, v, Y=None):
        """The bed's volume per unit solid mass, v / (1 - Y) [m3/kg] (= 1 / (phi rhos));
        ``v`` itself without a gas phase.  ``Y`` defaults to the bed's own."""
        if self.gas is None:
            return v
        return v / (1.0 - (self.Y if Y is None else Y))

    def thermo(self, v, e, phi, phit, eg=None):
        """(rhos, es, Ps, T, P) of the bed's cells in states (v, e, phi, phit, eg)
        (vectorised): P the mixture's pressure phi Ps + (1 - phi) Pg (phi Ps without
        gas; ``eg`` the gas's energy [J/kg]).  A cell whose solid has burnt has Ps = 0
        and reports its solid's last density and temperature (:mod:`.gas`)."""
        if self.gas is None:
            return self._solid(v, e, phi, phit)
        Y = self.Y
        solid = Y < 1.0
        # burnt cells are evaluated at harmless stand-in values, then replaced
        Ys, ph, pt = np.where(solid, Y, 0.0), np.where(solid, phi, 1.0), np.where(solid, phit, 1.0)
        rhos, es, Ps, T, P = self._solid(v / (1.0 - Ys), e, ph, pt)
        Pg, _ = gp.gas_pressure(self.gas.eos, Y, v, phi, eg)
        rg, Tg = self.ghost
        return (np.where(solid, rhos, rg), es, np.where(solid, Ps, 0.0),
                np.where(solid, T, Tg), np.where(solid, P, 0.0) + (1.0 - phi) * Pg)

    def burn(self, dt: float, reacted: np.ndarray | None, ignited: np.ndarray | None) -> None:
        """Move mass from the solid to the gas over a step dt [s] (:mod:`.gas`): the hot
        spots' ``reacted`` mass (their mass-averaged reacted fraction, of each cell's
        initial solid [-]) and, in the ``ignited`` cells, the surface burn of
        ``gas.burn``.  Mass and energy of the mixture are unchanged.

        The surface burn is the explicit midpoint rule in the gas pressure (second
        order in dt): the regression at the state that half the step's burn at the
        start's rate leaves (:meth:`_midpoint_pressure`), held over dt; a rate
        independent of the pressure (n = 0) is exact.  With ``ignited`` None only the
        reacted mass moves."""
        b = self.burnt.copy()
        if reacted is not None:
            b = b + np.maximum(reacted - self.reacted, 0.0)
            self.reacted = np.maximum(self.reacted, reacted)
        law = self.gas.burn
        if law is not None and ignited is not None:
            self.ignited = ignited
            on = np.flatnonzero(ignited & (b < 1.0))
            if on.size:
                Pg = self.gas_pressure(self.v[on], self.phi[on], self.eg[on], self.Y[on])
                r = law.regression(Pg)
                if law.n != 0.0:
                    bh = gp.surface_burn(b[on], r, 0.5 * dt, self.R_burn)
                    r = law.regression(self._midpoint_pressure(on, bh))
                b[on] = gp.surface_burn(b[on], r, dt, self.R_burn)
        # the last BURN_OUT of a cell's solid burns at once: a sliver of solid would
        # take the gas's work per unit of its own mass, Y / (1 - Y) times amplified
        b = np.where(b >= 1.0 - self.BURN_OUT, 1.0, b)
        k = np.flatnonzero(b > self.burnt)
        if k.size == 0:
            return
        Y, e, eg, phi, phit = (a[k] for a in (self.Y, self.e, self.eg, self.phi, self.phit))
        Y1 = np.where(b[k] >= 1.0, 1.0, self.Y0 + (1.0 - self.Y0) * b[k])
        if np.any(Y1 == 1.0):
            # the solid's last state, which a burnt-out cell reports
            rhos, _, _, T, _ = self.thermo(self.v, self.e, self.phi, self.phit, self.eg)
        dY = Y1 - Y
        self.eg[k] = (Y * eg + dY * e) / Y1
        # the solid keeps its density (phi falls with its mass) and its elastic fraction
        phi1 = phi * (1.0 - Y1) / (1.0 - Y)
        self.phit[k] = phi1 - np.minimum(phi - phit, phi1)
        self.phi[k] = phi1
        self.Y[k] = Y1
        self.burnt[k] = b[k]
        gone = k[Y1 == 1.0]
        if gone.size:
            self.phi[gone] = self.phit[gone] = 0.0
            self.ghost[0][gone], self.ghost[1][gone] = rhos[gone], T[gone]
        dmk = self.dm[k]
        self.mass_burnt += float(dmk @ dY)
        self.energy_carried += float(dmk @ (dY * e))

    def _midpoint_pressure(self, k, b):
        """The gas pressure [Pa] of cells ``k`` had their burnt fraction been ``b``: the
        mass moved as :meth:`burn` moves it (with its energy; the solid's density
        kept), the state not changed."""
        Y, e, eg, phi = (a[k] for a in (self.Y, self.e, self.eg, self.phi))
        Yh = self.Y0 + (1.0 - self.Y0) * b
        egh = (Y * eg + (Yh - Y) * e) / Yh
        phih = phi * (1.0 - Yh) / (1.0 - Y)
        return gp.gas_pressure(self.gas.eos, Yh, self.v[k], phih, egh)[0]

    #: The largest burnt fraction of a cell's solid in one step [-] (the burn's step
    #: limit: the gas the burn sets free raises Pg and the rate with it, which the
    #: step's midpoint rule follows only while a step burns little).
    BURN_STEP = 0.01
    #: The remaining fraction of a cell's initial solid below which it burns out [-].
    BURN_OUT = 1e-3

    def burn_dt(self) -> float:
        """The largest step [s] the surface burn allows: the burnt fraction b of no
        burning cell grows by more than :data:`BURN_STEP`, db = 3 (1 - b)^(2/3) r dt /
        R0 (inf without a burn)."""
        law = self.gas.burn
        on = np.flatnonzero(self.ignited & (self.burnt < 1.0))
        if law is None or on.size == 0:
            return math.inf
        r = law.regression(self.gas_pressure(self.v[on], self.phi[on], self.eg[on],
                                             self.Y[on]))
        rate = float(np.max(3.0 * np.cbrt(1.0 - self.burnt[on]) ** 2 * r / self.R_burn))
        return math.inf if rate <= 0.0 else self.BURN_STEP / rate

    def _solid_cells(self):
        """The indices of the cells that still have solid, or None when all do."""
        if self.gas is None:
            return None
        solid = self.Y < 1.0
        return None if solid.all() else np.flatnonzero(solid)

    def _solid(self, vs, e, phi, phit):
        """(rhos, es, Ps, T, phi Ps) of the solid at bed volume ``vs`` per solid mass."""
        s, c = self.s, self.c
        rhos = 1.0 / (vs * phi)
        pe = np.maximum(phi - phit, 0.0)
        es = e - cmp.B(pe, c, s.rhos0)
        Ps = s.pressure_from_energy(rhos, es)
        return rhos, es, Ps, s.temperature(rhos, es), phi * Ps

    def gas_pressure(self, v, phi, eg, Y=None):
        """The pore gas's pressure [Pa] (zeros without a gas phase)."""
        if self.gas is None:
            return np.zeros_like(phi)
        return gp.gas_pressure(self.gas.eos, self.Y if Y is None else Y, v, phi, eg)[0]

    def sound_speed(self, rhos, T, v=None, phi=None, eg=None):
        """The sound speed of the cells [m/s]: the solid's, or with a gas phase the
        mixture's frozen speed (:func:`.gas.mixture_sound_speed`)."""
        cs = self.s.sound_speed(rhos, np.maximum(T, 1.0))
        if self.gas is None:
            return cs
        cg = gp.gas_sound_speed(self.gas.eos, self.Y, v, phi, eg)
        return gp.mixture_sound_speed(cs, cg, self.Y)

    def viscosity(self, v, du, rhos, T, phi=None, eg=None):
        """von Neumann-Richtmyer q [Pa] on compressing cells (du < 0).

        With the limiter (default) q is scaled by 1 - psi, psi in [0, 1] from the
        ratios of the cell's velocity jump to its neighbours' (the monotonic limiter of
        Christensen 1990, as in ALE codes): psi -> 1 where the velocity is smooth on
        the grid, so the O(h) viscous pressure of the linear term vanishes from a
        dispersed compaction wave, and psi -> 0 at a shock, which keeps its capture.
        With a gas phase the sound speed is the mixture's (``phi``, ``eg`` needed).
        """
        cs = self.sound_speed(rhos, T, v, phi, eg)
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

    def dissipation(self, v, e_a, phi_a, phit_a, e_b, phi_b, phit_b, eg_a=None, eg_b=None):
        """Compaction dissipation [J/kg] of a relaxation from (phi_a, phit_a) to
        (phi_b, phit_b) at the fixed v where it happened, the solid's energy going from
        e_a to e_b (equal without gas): ((Ps - Pg - beta) dphi + beta dphit) over rhos
        phi, by the midpoint rule (second order, as the step); 0 in burnt cells."""
        k = self._solid_cells()
        if k is not None:
            out = np.zeros_like(v)
            out[k] = self._dissipation(v[k], e_a[k], phi_a[k], phit_a[k], e_b[k], phi_b[k],
                                       phit_b[k], eg_a[k], eg_b[k], self.Y[k])
            return out
        return self._dissipation(v, e_a, phi_a, phit_a, e_b, phi_b, phit_b, eg_a, eg_b,
                                 self.Y)

    def _dissipation(self, v, e_a, phi_a, phit_a, e_b, phi_b, phit_b, eg_a, eg_b, Y):
        vs = self.solid_volume(v, Y)
        ra, _, Pa, _, _ = self._solid(vs, e_a, phi_a, phit_a)
        rb, _, Pb, _, _ = self._solid(vs, e_b, phi_b, phit_b)
        if self.gas is not None:
            Pa = Pa - self.gas_pressure(v, phi_a, eg_a, Y)
            Pb = Pb - self.gas_pressure(v, phi_b, eg_b, Y)
        ba, bb = self.beta(vs, phi_a, phit_a), self.beta(vs, phi_b, phit_b)
        return scheme.dissipation(Pa, Pb, ba, bb, ra, rb, phi_a, phi_b, phit_a, phit_b)

    def relax_cells(self, dt: float, kind: str = "trapezoid", grain: bool = False):
        """Relax the bed's own cells by dt in place (:meth:`relax`); returns the step's
        compaction dissipation per cell [J/kg] when ``grain`` (else 0.0)."""
        phi_a, phit_a, e_a, eg_a = self.phi, self.phit, self.e, self.eg
        self.phi, self.phit, self.e, self.eg = self.relax(dt, self.v, self.e, self.phi,
                                                          self.phit, kind, self.eg)
        if not grain:
            return 0.0
        return self.dissipation(self.v, e_a, phi_a, phit_a, self.e, self.phi, self.phit,
                                eg_a, self.eg)

    def _gas_start(self, v, e, phi_n, eg, Y):
        """What a relaxation from phi_n at fixed v needs of the gas (None without):
        (Y, v, phi_n, eg_n, Pg_n, e_n) per cell."""
        if self.gas is None:
            return None
        return (Y, v, phi_n, eg, self.gas_pressure(v, phi_n, eg, Y), e)

    def _moved(self, ctx, idx, p):
        """The relaxing cells ``idx`` at phi = p: the solid's energy e, the gas's eg and
        Pg, de/dphi and dPg/dphi (the gas compressed by the compaction,
        :func:`.gas.compaction_work`; the solid gives it the work)."""
        Y, v, phi_n, eg_n, Pg_n, e_n = (a[idx] for a in ctx)
        eos = self.gas.eos
        eg, Pg, deg = gp.compaction_work(eos, Y, v, phi_n, p, eg_n, Pg_n)
        r = Y / (1.0 - Y)
        dPg = gp.gas_pressure_slope(eos, Y, v, p, eg, deg)
        return e_n - r * (eg - eg_n), eg, Pg, -r * deg, dPg

    def _rate(self, p, phit, dphit, vs, e, gas=None):
        """g = dphi/dt = phi (1 - phi) (Ps - Pg - beta) / muc [1/s] and its derivative
        dg/dphi at the bed volume per solid mass ``vs``, with phit(phi) of slope
        ``dphit`` (vectorised); ``gas`` (Pg, de/dphi, dPg/dphi) or None for no gas."""
        s, c = self.s, self.c
        pe, dpe = scheme.elastic_fraction(p, phit, dphit, self.kap_cap)
        rhos = 1.0 / (vs * p)
        es = e - (c.sigma0 / s.rhos0) * cmp.h_integral(pe, c.kap)
        Ps = s.pressure_from_energy(rhos, es)
        dPr, dPe = s.pressure_derivatives(rhos, es)
        h, dh = cmp.h(pe, c.kap), cmp.dh(pe, c.kap)
        if gas is None:
            g, dg, _ = scheme.compaction_rate(p, Ps, dPr, dPe, rhos, vs, h, dh, dpe,
                                              c.sigma0, s.rhos0, c.muc)
            return g, dg
        Pg, de, dPg = gas
        g, dg, _ = scheme.compaction_rate(p, Ps - Pg, dPr, dPe, rhos, vs, h, dh, dpe,
                                          c.sigma0, s.rhos0, c.muc)
        return g, dg + p * (1.0 - p) * (dPe * de - dPg) / c.muc

    def _phit_end(self, dt, p, p_n, phit_n, E, kind):
        """phit at the end of the step and d phit / d phi (end value), vectorised
        (:func:`.scheme.yield_end`; ``kind`` "trapezoid" or "euler")."""
        c = self.c
        return scheme.yield_end(c.fp, c.cf, self.mut, dt, p, p_n, phit_n, E,
                                kind != "euler")

    def relax(self, dt: float, v, e, phi_n, phit_n, kind: str = "trapezoid", eg=None):
        """(phi, phit, e, eg) of the bed's cells at the end of a relaxation step of dt
        at fixed v (:meth:`_relax`; burnt cells, gas alone, do not relax)."""
        k = self._solid_cells()
        if k is None:
            return self._relax(dt, v, e, phi_n, phit_n, kind, eg, self.Y)
        outs = (phi_n.copy(), phit_n.copy(), e.copy(), eg.copy())
        for o, x in zip(outs, self._relax(dt, v[k], e[k], phi_n[k], phit_n[k], kind, eg[k],
                                          self.Y[k])):
            o[k] = x
        return outs

    def _relax(self, dt: float, v, e, phi_n, phit_n, kind, eg, Y):
        """(phi, phit, e, eg) at the end of a relaxation step of dt at fixed v.

        ``"trapezoid"``: phi by the trapezoidal rule (second order, A-stable; phi's own
        relaxation is only mildly stiff: dt |dg/dphi| = 0.035-0.089 measured in the wave at
        the default resolution), phit
        exactly for phi linear over the step.  ``"euler"``: backward Euler for phi,
        phit exactly for phi held at its end value (first order, L-stable).  Newton runs
        only on the cells that have not converged.  Without a gas phase e is fixed (and
        returned as given, with eg None); with one, the compaction's work on the gas
        moves energy from the solid's e to the gas's eg (:meth:`_moved`).
        """
        E = math.exp(-dt / self.mut) if self.mut > 0 else 0.0
        trap = kind == "trapezoid"
        ctx = self._gas_start(v, e, phi_n, eg, Y)
        vs = self.solid_volume(v, Y)
        everyone = np.arange(phi_n.size)
        if trap:
            gas = None if ctx is None else self._moved(ctx, everyone, phi_n)[2:]
            g_n, _ = self._rate(phi_n, phit_n, np.zeros_like(phi_n), vs, e, gas)
        phi = phi_n.copy()
        idx = everyone
        gas = None
        for _ in range(60):
            p, pn, pt, vv, ee = phi[idx], phi_n[idx], phit_n[idx], vs[idx], e[idx]
            phit, dphit = self._phit_end(dt, p, pn, pt, E, kind)
            if ctx is not None:
                ee, _, Pg, de, dPg = self._moved(ctx, idx, p)
                gas = Pg, de, dPg
            g, dg = self._rate(p, phit, dphit, vv, ee, gas)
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
        if ctx is not None:
            e, eg = self._moved(ctx, everyone, phi)[:2]
        phi, e, eg = self.separate(v, e, phi, phit, eg, Y)
        return phi, phit, e, eg

    def separate(self, v, e, phi, phit, eg=None, Y=None):
        """The tension cut-off: cells whose solid stress phi Ps is below -tension [Pa]
        separate at fixed v, phi falling (below phit: the grains part, phie = 0) until
        it is -tension (:mod:`._contact`; ``_kernel._separate`` runs the same iteration
        cell by cell).  Returns (phi, e, eg): with a gas phase the gas takes the work of
        the change as in :meth:`relax`; without, e and eg are returned as given.  ``Y``
        the cells' gas fractions (with a gas phase)."""
        ten = self.tension
        vs = self.solid_volume(v, Y)
        ctx = self._gas_start(v, e, phi, eg, Y)

        def f(p, i):
            ei = e[i] if ctx is None else self._moved(ctx, i, p)[0]
            return p * self._solid(vs[i], ei, p, phit[i])[2] + ten

        P = self._solid(vs, e, phi, phit)[4]
        bad = np.nonzero(P < -ten)[0]
        if bad.size == 0:
            return phi, e, eg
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
        if ctx is not None:
            e, eg = e.copy(), eg.copy()
            e[bad], eg[bad] = self._moved(ctx, bad, lo)[:2]
        return out, e, eg
