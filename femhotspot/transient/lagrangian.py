"""The piston-driven transient compaction solver (bulk), in the Lagrangian coordinate.

TRANSIENT.md restated: per cell (mass dm) the bed's specific volume v = 1/rho, specific
internal energy e = es + B, phi and phit; per node position x and velocity u.

Scheme (one step of size dt):

1. **Hydro, compatible predictor-corrector.**  The pressure P + q is predicted at the
   half step (x moved by dt/2 u^n, e by -(P + q) dv); the corrector uses that one
   half-step pressure both in the node forces, u^{n+1} = u^n + dt F / m, and in the work
   on each cell, de = -(P + q)^{n+1/2} (v^{n+1} - v^n), with v^{n+1} - v^n = dt (u_bar_R
   - u_bar_L) / dm and u_bar = (u^n + u^{n+1}) / 2.  The sum of internal and kinetic
   energy then changes by exactly the piston's work (to round-off): the telescoping sum
   of the module's derivation in tests/test_transient.py.  q is a von Neumann-Richtmyer
   artificial viscosity, quadratic plus a small linear term, on compressing cells only,
   scaled by a monotonic limiter (Christensen 1990) that removes it where the velocity
   is smooth on the grid and keeps it whole at a shock.
2. **Relaxations, implicit at fixed (v, e)** (no work is done, so e is unchanged and the
   energy ledger is untouched), Strang-split around the hydro step (relax dt/2, hydro
   dt, relax dt/2; the halves of consecutive steps merged into one relaxation, kept
   apart at snapshots): phi by the trapezoidal rule, solved by a vectorised Newton
   iteration per cell, with phit eliminated by its exact solution over the step for phi
   linear in time while the cell yields (f(phi) > phit).  Neither relaxation limits dt
   (mut ~ 1e-11 s at Omega = 1e4).  With the limiter this is second order (observed
   1.7-2.0 on a smooth start); ``relaxation="euler"`` is the first-order scheme of
   before (backward Euler after the hydro step; with ``q_limiter=False`` its numbers
   are, bit for bit, those of the scheme before the change, checked then).
3. **Time step** from the CFL condition on the solid sound speed (plus q).

Omega needs a speed (TRANSIENT.md): the material constant of a transient run is the
relaxation time ``mut`` [s]; ``omega`` is converted with mut = muc / (rhos0 D^2 omega)
and the steady wave speed D of the (constant) piston, or an explicit ``omega_speed``.

Unloading and tension: phit never decreases (compaction is irreversible) and phi
relaxes back elastically.  A granular bed carries (almost) no tension: ``tension``
[Pa] (default 0) is the largest tensile mixture stress -phi Ps it holds.  A cell that
the relaxation leaves below it separates at once, at fixed (v, e): phi falls (below
phit: the grains part, phie = 0, no intergranular stress and no stored energy, whose
share of e the solid takes over) until phi Ps = -tension (``_Bed.separate``).  phit
keeps its value (compaction is irreversible).  A separated cell compressed again
closes its gaps by the compaction law, phi (1 - phi) Ps / muc, its solid loaded
meanwhile: the model has no contact-free closing, so such a cell is stiffer than the
grains would be until phi is back at phit.  The relaxation itself has no floor at
phit either: where the solid is in tension it relaxes below phit by the same law.

Backends: the step runs compiled (:mod:`._kernel`, numba, when installed; the Hayes
solid) or on whole arrays (``backend="numpy"``), the same operations in the same order
on the same formulas (:mod:`.scheme`, written once), so the two agree to round-off
(tests/test_kernel.py).  The
compiled step computes only the cells the disturbance has reached (a step carries it
one node further); the cells beyond stay exactly at rest.

Boundaries (:mod:`.boundary`): the piston on the left, a unilateral contact
(:func:`.boundary.piston_face`: it pushes with its velocity history but cannot pull;
where the bed's face would be in tension against it, or ahead of it, the face is a free
surface, until the piston catches it up); on the right a boundary object: a rigid wall
(``"wall"``), a free surface (``"free"``), ``"open"`` (default: a wall far enough away
that nothing reaches it, which the result checks, ``reached_right``), a pressure or a
velocity history (``Traction(p)``, ``Velocity(u)``), a dashpot (``Impedance(Z)``) or
a :class:`.boundary.Boundary` of one's own.  Both backends run the same end-node
formula, and the work through the right end is in the energy account
(``info["work_right"]``).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from .._fields import as_int, as_real
from ..checks import check_omega, check_phi0, check_positive
from ..errors import FemhotspotError, InputError, NumericalError
from ..material import compaction as cmp
from ..material.kinetics import resolve_kinetics
from ..material.params import HMX, Material, resolve_material
from ..material.scaling import relaxation_time
from ..steady.endstate import end_state, yield_state
from . import scheme
from ._contact import SEPARATION_ITERATIONS, SEPARATION_RESIDUAL, SEPARATION_ULPS
from .boundary import (
    VELOCITY,
    Boundary,
    check_end_value,
    end_node,
    end_work,
    piston_face,
    resolve_boundary,
)
from .piston import peak_speed, piston_history
from .result import PISTON_UNITS, PistonResult

__all__ = ["PistonResult", "solve_piston", "solve_piston_config", "relaxation_time",
           "PISTON_UNITS"]

#: Largest CFL number accepted [-]: the step is explicit, beyond 1 it fails (tests
#: raise it to see the failure reported).
CFL_MAX = 1.0


def _illinois_steps(lo, flo, hi, fhi):
    """:func:`._contact.illinois_step` on arrays (the same operations)."""
    m = (lo * fhi - hi * flo) / (fhi - flo)
    return np.where((lo < m) & (m < hi), m, 0.5 * (lo + hi))


class _Bed:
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
            m = _illinois_steps(lo[go], flo[go], hi[go], fhi[go])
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


class _NumpyStepper:
    """One step of the scheme (module docstring) on whole arrays: the reference path."""

    def __init__(self, bed: _Bed, strang: bool, relaxation: str, right: Boundary,
                 cfl: float, grain: bool):
        self.bed, self.strang, self.relaxation, self.right = bed, strang, relaxation, right
        self.cfl, self.grain = cfl, grain
        self.energy = 0.0
        self.work_right = 0.0       # work done on the bed through its right end [J/m2]
        self.cell_steps = 0
        self.piston = np.zeros(2)   # the piston's position [m] and speed [m/s] (contact)

    def cfl_dt(self) -> float:
        """The CFL time step [s] of the current state (kept for :meth:`step`)."""
        bed = self.bed
        rhos, es, Ps, T, P = bed.thermo(bed.v, bed.e, bed.phi, bed.phit)
        du = np.diff(bed.u)
        q = bed.viscosity(bed.v, du, rhos, T)
        cs = bed.s.sound_speed(rhos, np.maximum(T, 1.0))
        dx = np.diff(bed.x)
        self._start = P, q, du
        return self.cfl * float(np.min(scheme.cfl_bound(dx, cs, bed.q_quad, du)))

    def step(self, dt: float, pending: float, relax_after: bool, u_piston: float,
             right_value: float):
        """Advance by dt; returns (piston work [J/m2], dEc [J/kg], rhos, T_bulk) with the
        last three per cell after the step (None without grains).  ``right_value`` is
        the right end's :meth:`.Boundary.value` for this step."""
        bed, strang = self.bed, self.strang
        P, q, du = self._start
        dEc = 0.0       # compaction dissipation of this step [J/kg], for the grains
        if strang:
            # Strang: relax dt/2, hydro dt, relax dt/2; the second half of the last step
            # and the first half of this one are one relaxation (as in FSAL schemes),
            # so a step costs one relaxation; the halves are kept apart at snapshots
            phi_a, phit_a = bed.phi, bed.phit
            bed.phi, bed.phit = bed.relax(pending + 0.5 * dt, bed.v, bed.e, bed.phi,
                                          bed.phit)
            if self.grain:
                dEc = bed.dissipation(bed.v, bed.e, phi_a, phit_a, bed.phi, bed.phit)
            rhos, es, Ps, T, P = bed.thermo(bed.v, bed.e, bed.phi, bed.phit)
            q = bed.viscosity(bed.v, du, rhos, T)
        # predictor: the half-step pressure
        xh = bed.x + 0.5 * dt * bed.u
        vh = np.diff(xh) / bed.dm
        eh = bed.e - (P + q) * (vh - bed.v)
        rh, _, _, Th, Ph = bed.thermo(vh, eh, bed.phi, bed.phit)
        qh = bed.viscosity(vh, du, rh, Th)
        Pi = Ph + qh
        # corrector: forces and work with the same Pi
        u_new = bed.u.copy()
        u_new[1:-1] = bed.u[1:-1] + dt * (Pi[:-1] - Pi[1:]) / bed.mnode[1:-1]
        r = self.right
        kind, Z = r.kind, float(r.impedance)
        u_new[-1], ub_end = end_node(kind, float(bed.u[-1]), float(Pi[-1]),
                                     float(bed.mnode[-1]), dt, right_value, Z)
        u_new[0], ub0, x0, xp = piston_face(float(bed.u[0]), float(bed.x[0]), float(Pi[0]),
                                            float(bed.mnode[0]), dt, float(self.piston[0]),
                                            float(self.piston[1]), float(u_piston))
        self.piston[:] = xp, u_piston
        ubar = 0.5 * (bed.u + u_new)
        ubar[0], ubar[-1] = ub0, ub_end
        x_new = bed.x + dt * ubar
        x_new[0] = x0
        v_new = np.diff(x_new) / bed.dm
        e_new = bed.e - dt * Pi * np.diff(ubar) / bed.dm
        if np.any(v_new <= 0.0):
            raise NumericalError("a cell inverted: lower cfl or refine")
        work = dt * Pi[0] * ub0 + 0.5 * bed.mnode[0] * (u_new[0] ** 2 - bed.u[0] ** 2)
        self.work_right += end_work(kind, float(bed.u[-1]), float(u_new[-1]), ub_end,
                                    float(Pi[-1]), float(bed.mnode[-1]), dt, right_value, Z)
        bed.x, bed.u, bed.v, bed.e = x_new, u_new, v_new, e_new
        if relax_after:
            phi_a, phit_a = bed.phi, bed.phit
            bed.phi, bed.phit = bed.relax(0.5 * dt if strang else dt, bed.v, bed.e,
                                          bed.phi, bed.phit, self.relaxation)
            if self.grain:
                dEc = dEc + bed.dissipation(bed.v, bed.e, phi_a, phit_a, bed.phi, bed.phit)
        self.energy = float(bed.dm @ bed.e + 0.5 * bed.mnode @ (bed.u ** 2))
        self.cell_steps += bed.v.size
        if not self.grain:
            return work, None, None, None
        rb, _, _, Tb, _ = bed.thermo(bed.v, bed.e, bed.phi, bed.phit)
        return work, dEc, rb, Tb


class _JitStepper:
    """The same step compiled (:mod:`._kernel`, numba), in place on the bed's arrays."""

    def __init__(self, bed: _Bed, strang: bool, relaxation: str, right: Boundary,
                 cfl: float, grain: bool):
        from .._jit import ThreadTuner
        from . import _kernel

        self.tuner = ThreadTuner()          # the kernel deals its blocks to the threads
        self.k, self.bed, self.strang, self.cfl, self.grain = _kernel, bed, strang, cfl, grain
        c = bed.c
        self.eos = bed.s.kernel_params()
        self.cmp = (float(c.sigma0), float(c.kap), float(bed.kap_cap), float(c.muc),
                    float(c.fp), float(c.cf), math.log(c.kap), float(bed.tension))
        self.visc = (float(bed.q_quad), float(bed.q_lin), 1.0 if bed.q_limiter else 0.0)
        self.right = right
        self.work_right = 0.0       # work done on the bed through its right end [J/m2]
        self.trap_after = relaxation == "trapezoid"
        n = bed.v.size
        for name in ("x", "u", "v", "e", "phi", "phit"):
            setattr(bed, name, np.ascontiguousarray(getattr(bed, name), dtype=float).copy())
        self.du, self.lim = np.empty(n), np.empty(n)
        self.Pq, self.Pi = np.empty(n), np.empty(n)
        self.ubar = np.empty(n + 1)
        self.dEc, self.rb, self.Tb = np.zeros(n), np.empty(n), np.empty(n)
        self.cache = np.empty((4, n))   # each cell's (Pc, dPc/drhos, ec, es), for the relax
        self.next_dt = None             # the CFL bound the last step left [s], or None
        self.esum = np.empty((2, -(-n // _kernel.BLOCK)))   # per-block energy sums
        self.energy = 0.0
        # a free surface is pushed by the (round-off) pressure of the bed at rest, and
        # any end but a wall may move from the start: then every cell computes from
        # the first step; else only the moving cells do
        self.act = np.array([n if right.moves else 0], dtype=np.int64)
        self.piston = np.zeros(2)   # the piston's position [m] and speed [m/s] (contact)
        self.cell_steps = 0         # cells computed, summed over the steps
        self.Prest, self.rest_cfl = np.empty(n), np.empty(n + 1)
        _kernel.rest_state(self.eos, self.cmp, bed.x, bed.v, bed.e, bed.phi, bed.phit,
                           self.Prest, self.rest_cfl, self.rb, self.Tb)

    def cfl_dt(self) -> float:
        # the step computes the next step's bound on its end state; only the first
        # step (or one after a failed step) evaluates it here
        if self.next_dt is None:
            b = self.bed
            self.next_dt = self.k.cfl_dt(self.eos, self.cmp, self.visc, self.act, b.x, b.u,
                                         b.v, b.e, b.phi, b.phit, self.du, self.lim,
                                         self.Pq, self.rest_cfl, self.cache)
        return self.cfl * self.next_dt

    def step(self, dt: float, pending: float, relax_after: bool, u_piston: float,
             right_value: float):
        b, k, r = self.bed, self.k, self.right
        self.next_dt = None
        nt = self.tuner.start()
        try:
            code, work, work_right, self.energy, next_dt = k.step(
                self.eos, self.cmp, self.visc, float(b.mut), float(dt), float(pending),
                self.strang, bool(relax_after), self.trap_after, float(u_piston),
                (float(r.kind), float(right_value), float(r.impedance)), self.grain,
                self.act, b.x, b.u, b.v, b.e, b.phi, b.phit, b.dm,
                b.mnode, self.du, self.lim, self.Pq, self.Pi, self.ubar, self.dEc, self.rb,
                self.Tb, self.cache, self.Prest, self.rest_cfl, self.esum, nt, self.piston)
        finally:
            self.tuner.stop()
        if code == k.NO_CONVERGENCE:
            raise NumericalError("the compaction relaxation did not converge in 60 Newton "
                                 "iterations (a time step far above the relaxation time "
                                 "of a cell near the elastic limit?)")
        if code == k.INVERTED:
            raise NumericalError("a cell inverted: lower cfl or refine")
        self.next_dt = next_dt
        self.work_right += work_right
        self.cell_steps += int(self.act[0])
        if not self.grain:
            return work, None, None, None
        return work, self.dEc.copy(), self.rb.copy(), self.Tb.copy()


def _check_budget(history, t_end: float, phi0: float, length: float, ncells: int,
                  right: Boundary, snapshots: int, cfl: float, grains: bool,
                  material: Material, es_max: Any = None) -> None:
    """Refuse, before any step, a run that cannot finish: a piston that would travel
    through its bed against a wall, snapshots that do not fit in memory, or more steps
    than the run allows (from bounds: the ambient sound speed over the initial cell,
    and the end state's sound speed over its compressed cell)."""
    import os

    t = np.linspace(0.0, t_end, 4097)
    up = np.array([history(x) for x in t])
    travel = float(np.sum(0.5 * (up[1:] + up[:-1]) * np.diff(t)))
    # closing every pore and compressing the solid fourfold takes (1 - phi0 / 4) of
    # the bed: beyond that no equation of state of a molecular solid has a state
    if right.closed and travel > (1.0 - 0.25 * phi0) * length:
        raise InputError(
            f"the piston would travel {travel:.3g} m into a bed of {length:.3g} m closed "
            f"at its far end (right = {right.name!r}): more than closing its pores and "
            f"compressing its solid fourfold can give ({(1.0 - 0.25 * phi0) * length:.3g} "
            "m); lengthen the bed, shorten t_end, or use right = 'free'")
    arrays = 8 + (3 if grains else 0)
    need = float(snapshots) * (ncells + 1) * 8.0 * arrays
    try:
        mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        mem = 16e9
    if need > 0.5 * mem:
        fit = max(2, int(0.5 * mem / ((ncells + 1) * 8.0 * arrays)))
        raise InputError(f"snapshots = {snapshots} of {ncells} cells need {need / 1e9:.3g} "
                         f"GB, more than half this machine's memory ({mem / 1e9:.3g} GB); "
                         f"use snapshots <= {fit}")
    # the CFL step is at most cfl dx / cs with cs at least the solid's ambient sound
    # speed and dx at most the initial cell: a lower bound of the step count
    cs0 = material.solid.ambient_sound_speed()
    steps_min = t_end * cs0 / (cfl * length / ncells)
    max_steps = _max_steps(ncells)
    if steps_min > max_steps:
        raise InputError(f"the run needs at least {steps_min:.3g} steps ({ncells} cells of "
                         f"{length / ncells:.3g} m, CFL on the sound speed {cs0:.4g} m/s), "
                         f"more than the {max_steps} allowed; shorten t_end or use fewer, "
                         "larger cells")
    if es_max is None:
        return
    # behind the wave the cells are compressed and the solid stiffer: the step follows
    # the end state's sound speed over its compressed cell (185x the ambient bound at
    # 1e5 m/s, 1.8x at 500 m/s)
    try:
        c_end = float(material.solid.sound_speed(es_max.rhos, es_max.T_bulk))
    except (ValueError, FloatingPointError):
        return
    comp = es_max.phi * es_max.rhos / (phi0 * material.solid.rhos0)
    steps_est = steps_min * max(c_end * comp / cs0, 1.0)
    if not math.isfinite(steps_est):
        return
    if steps_est > max_steps:
        raise InputError(f"the run needs about {steps_est:.3g} steps (the end state's sound "
                         f"speed {c_end:.4g} m/s over cells compressed {comp:.3g}x), more "
                         f"than the {max_steps} allowed; shorten t_end, use fewer cells, or "
                         "a slower piston")


def _max_steps(ncells: int) -> int:
    """The step budget of a run of ``ncells`` cells (a bound on its cost)."""
    return 50_000_000 // max(1, ncells // 100)


def _start_length(es, phi0: float, mut: float, material: Material) -> float | None:
    """How far from the piston the impulsive start marks the parcels [m]: the steady
    wave's zone at the piston's largest speed, from its reference point (1 % of the phi
    rise, ``BulkNumerics.reference_fraction``) to 99.9 % of it (``zone_fraction``); for
    a two-wave structure the plastic wave's (its rise from the yield state), the wave
    that heats the grains; None if it cannot be solved.

    Measured from the reference point, not from the head: the head is where the
    integration's perturbation put it (1e-4 / 1e-5 / 1e-6 gave 1.082 / 1.213 / 1.343
    mm at 500 m/s), the reference point is physical (0.917 mm at 500 m/s for all
    three).

    The rule behind the piston run's headline hot-spot numbers (PistonResult.summary):
    a parcel that starts within one zone length of the piston is compacted before the
    wave has its steady structure (at 500 m/s, 2617 K at 0.2 mm against the steady
    2537 K, within 0.4 % from 0.8 mm on; at 60 m/s, two waves, 923 K at 0.5 mm, 574 K
    at 10 mm and 565 K at 20 mm against the steady 562.5 K, FE P1 nr 20), so it is left
    out of ``T_peak`` and ``t_ignition`` (kept as ``T_peak_all``, ``t_ignition_all``).
    """
    from ..config import BulkNumerics
    from ..material.scaling import plastic_omega
    from ..steady.bulk import integrate_bulk

    frac = BulkNumerics().zone_fraction
    omega = plastic_omega(mut, es.D, material)
    try:
        if es.regime == "two-wave" and es.precursor is not None:
            from ..steady.twowave import integrate_two_wave

            sol = integrate_two_wave(end=es, phi0=phi0, material=material, omega=omega)
            sol = sol.plastic
        else:
            sol = integrate_bulk(phi0=phi0, material=material, omega=omega, end=es)
        length = float(sol.zone_length(frac) + sol.xi_reference)
    except FemhotspotError:
        return None
    return length if math.isfinite(length) and length > 0.0 else None


def _use_kernel(backend: str, material: Material) -> bool:
    """Whether the compiled step runs: ``backend`` "auto", "numba" or "numpy"."""
    from .._jit import use_numba

    return use_numba(backend, hasattr(material.solid, "kernel_params"),
                     f"supports the Hayes solid only, not {type(material.solid).__name__}")


def _relaxation(mut, omega, omega_speed, u_max, phi0, material):
    """The relaxation time mut [s] of a piston run and the wave speed D_ref [m/s] that
    Omega refers to (None when mut is given)."""
    D_ref = None
    if mut is None:
        omega = check_omega(omega)
        if omega_speed is None:
            # the wave a history drives is set by its largest speed: a piston that
            # stops ends at rest, and the final speed's wave (a 1 mm/s viscoelastic
            # one) would give a relaxation time ~10x too long and cells ~3x too coarse
            try:
                es = end_state(up=u_max, phi0=phi0, material=material)
                D_ref = es.D if es.regime in ("single", "elastic") else None
            except InputError:
                D_ref = None
            if D_ref is None:
                raise InputError(f"omega needs a wave speed to become a relaxation time "
                                 f"(mut = muc / (rhos0 D^2 omega)), and the piston's largest "
                                 f"speed {u_max:.6g} m/s drives no single steady wave to take "
                                 "it from (it lies in the two-wave regime); give "
                                 "omega_speed [m/s] or mut [s]")
        else:
            D_ref = check_positive("omega_speed", omega_speed, "m/s")
        mut = relaxation_time(omega, D_ref, material)
    else:
        mut = check_positive("mut", mut, "s")
    return mut, D_ref


def _bed_size(u_max, phi0, material, t_end, length, ncells):
    """The end state at the largest piston speed, the bed length [m], its cells and
    the compaction length L [m] (defaults: the fastest wave's reach, ten cells per L)."""
    # the default bed and cells follow the fastest wave the piston drives (the
    # precursor of a two-wave structure), not the speed omega refers to
    es_max = end_state(up=u_max, phi0=phi0, material=material)
    D_est = es_max.precursor.D if es_max.regime == "two-wave" else es_max.D
    L = material.compaction.muc / (material.solid.rhos0 * D_est)
    if length is None:
        length = 2.0 * 1.2 * D_est * t_end
    length = check_positive("length", length, "m")
    if length < 1e-9:
        raise InputError(f"length = {length:g} m: a bed shorter than 1 nm holds no grains; "
                         "give the bed length in metres (e.g. 3e-3)")
    if ncells is None:
        # ten cells per compaction length, and never fewer than the ten the scheme needs
        ncells = max(10, int(math.ceil(10.0 * length / L)))
    ncells = as_int("ncells", ncells)
    if ncells < 10:
        raise InputError(f"ncells = {ncells}: give at least 10 cells")
    if length / ncells > 0.5 * L:
        raise InputError(f"ncells = {ncells} gives cells of {length / ncells:.3g} m, more "
                         f"than half the compaction length L = muc/(rhos0 D) = {L:.3g} m: "
                         f"the wave would not be resolved; use ncells >= "
                         f"{math.ceil(2.0 * length / L)}")
    if ncells > 2_000_000:
        raise InputError(f"ncells = {ncells} is too many; shorten the bed or t_end")
    return es_max, length, ncells, L


def solve_piston(up: Any, t_end: float, phi0: float = 0.81, material: Material | str = HMX,
                 omega: float = 1e4, omega_speed: float | None = None,
                 mut: float | None = None, length: float | None = None,
                 ncells: int | None = None, right: str | Boundary = "open",
                 snapshots: int = 200,
                 cfl: float = 0.4, q_quad: float = 1.0, q_lin: float = 0.3,
                 q_limiter: bool = True, relaxation: str = "trapezoid",
                 grain: str | None = None, element: str = "P1", nr: int = 50,
                 melting: bool = True, grain_dT: float = 5.0, grain_dtau: float = 0.1,
                 kinetics: Any = None, progress: bool = False,
                 backend: str = "auto", ignition: str = "local",
                 ignition_threshold: float | None = None,
                 tension: float = 0.0, heat_capacity: str = "constant",
                 stop_at_ignition: bool = False, rate_law: Any = None) -> PistonResult:
    """Drive a granular bed with a piston and follow the compaction in time (bulk only).

    Parameters
    ----------
    up : float, callable or (n, 2) array
        Piston speed [m/s]: constant, ``up(t)``, or (t [s], up [m/s]) pairs.
    t_end : float
        End time [s].
    phi0 : float
        Initial solid volume fraction [-].
    material : Material or str
    omega : float
        Omega of the steady model [-], converted to mut with ``omega_speed``.
    omega_speed : float, optional
        The wave speed D [m/s] that ``omega`` refers to; default the steady wave speed
        of the piston's largest speed (single-wave or elastic regime only; a piston that
        stops is referred to the wave it drove, not to rest).
    mut : float, optional
        No-load relaxation time [s]; overrides ``omega``.
    length : float, optional
        Bed length [m]; default: twice the distance a wave at 1.2 x the steady speed
        runs in t_end.
    ncells : int, optional
        Cells; default: 10 per compaction length L = muc / (rhos0 D).
    right : {"open", "wall", "free"} or Boundary
        The right end (:mod:`.boundary`): "open" (default) a wall that nothing must
        reach (``reached_right`` says if it was), "wall" a rigid wall, "free" a free
        surface, or a boundary object: ``Traction(p)``, ``Velocity(u)``,
        ``Impedance(Z)`` or a :class:`~.boundary.Boundary` subclass of one's own.
    snapshots : int
        Stored snapshots (evenly spaced in time, both ends included).
    cfl : float
        CFL number [-] in (0, 1]: ``dt = cfl min(dx / (cs + 4 q_quad abs(du)))``, the solid
        sound speed plus the quadratic viscosity's signal speed.  The linear term
        (q_lin) is not in the bound; it is stable with it at q_lin <= 0.3 and the
        default 0.4 (every test runs there), not proven for larger q_lin.
    q_quad, q_lin : float
        Quadratic and linear artificial-viscosity coefficients [-].  With q_lin = 0.3
        the solid shock at the head of a supersonic wave rises monotonically over ~4
        cells (0.05 left +-20 % post-shock oscillations in Ps that would feed the hot
        spots); the subsonic 500 m/s structure is unchanged by it (tests).
    q_limiter : bool
        Scale q by the monotonic limiter of :meth:`_Bed.viscosity`: q vanishes where the
        velocity is smooth on the grid (second order in a dispersed wave) and stays
        whole at a shock.
    relaxation : {"trapezoid", "euler"}
        ``"trapezoid"`` (default): the relaxations by the trapezoidal rule, Strang-split
        around the hydro step (relax dt/2, hydro dt, relax dt/2): second order in space
        and time with the limiter.  ``"euler"``: backward Euler after the hydro step,
        first order (the scheme before; kept for comparison).
    grain : {None, "none", "fem", "fd"} or RadialModel
        A localization sphere in every cell (:mod:`.hotspots`), batched; None or
        "none" (the configuration's spelling): bulk only; a radial model object is
        used as given (``nr``, ``element`` ignored).
    element, nr, melting :
        Grain-model settings, as in :func:`femhotspot.solve_wave`.
    heat_capacity : str
        The grains' Cv(T), as ``hotspot.heat_capacity`` ("constant": solid.Cv;
        "hmx-eoslib").  The bulk keeps its EOS's constant Cv.
    grain_dT : float
        Largest hot-spot temperature rise per (sub-cycled) grain step [K].
    grain_dtau : float
        Largest grain step as a fraction of the hot spot's conduction time [-].
    kinetics : Kinetics or str, optional
        Decomposition kinetics of the grains (default the material's, inert for HMX);
        with reacting kinetics each cell records its ignition time
        (``PistonResult.t_ignition``, ``summary()["ignited"]``).
    rate_law : RateLaw, optional
        A decomposition law of one's own (:class:`femhotspot.grain.reaction.RateLaw`,
        one progress variable or several) in place of the kinetics' Arrhenius law, with
        their heat of reaction (reacting kinetics and a grain model needed).
    progress : bool
        A tqdm bar over time.
    backend : {"auto", "numba", "numpy"}
        The bulk step: ``"numba"`` compiles it (:mod:`._kernel`; Hayes solid; numba is
        a dependency), ``"numpy"`` runs it on whole arrays; ``"auto"`` (default)
        takes numba when it is installed and supports the solid.  The two agree to
        round-off (tests); numba is ~10x faster at thousands of cells.  The grains are
        the same batched models either way.
    ignition, ignition_threshold : str, float, optional
        Ignition criterion of reacting grains and its threshold, as ``hotspot.ignition``
        and ``hotspot.ignition_threshold`` (default "local": a node reacted >= 0.5);
        the result's ``info`` names them.
    tension : float
        Tension cut-off [Pa]: the largest tensile mixture stress the bed carries before
        its grains separate (module docstring); default 0.
    stop_at_ignition : bool
        With reacting grains: end the run at the first snapshot after a parcel ignites
        (``t`` then ends there, ``info["stopped_at_ignition"]`` is True); a parcel that
        summary() counts, one that started beyond ``start_length`` (the start-up's
        parcels, heated by the piston's start, run on).  The inert bed
        no longer describes the bed after ignition, and a sweep for the time and
        distance to ignition need not pay for the rest of the window; ``t_ignition`` is
        the grain's own, not the snapshot's.

    Returns
    -------
    PistonResult
    """
    t0_wall = time.perf_counter()
    material = resolve_material(material)
    if kinetics is not None:
        material = material.replace(kinetics=kinetics)
    phi0 = check_phi0(phi0, material)
    t_end = check_positive("t_end", t_end, "s", "give the end time of the run")
    if t_end < 1e-15:
        raise InputError(f"t_end = {t_end:g} s is below 1 fs, shorter than any step the bed "
                         "can take; give the end time of the run in seconds (e.g. 1e-6)")
    # the CLI and the configuration check these ranges; the API must too
    for name, value, lo, hi, hint in (
            ("cfl", cfl, 0.0, CFL_MAX, f"a CFL number in (0, {CFL_MAX:g}]; default 0.4"),
            ("q_quad", q_quad, 0.0, 100.0, "a viscosity coefficient in [0, 100]; default 1"),
            ("q_lin", q_lin, 0.0, 100.0, "a viscosity coefficient in [0, 100]; default 0.3")):
        x = as_real(name, value, "-")
        if not (math.isfinite(x) and (lo < x if name == "cfl" else lo <= x) and x <= hi):
            raise InputError(f"{name} = {value!r} is out of range: {hint}")
    history = piston_history(up)
    right = resolve_boundary(right)
    snapshots = as_int("snapshots", snapshots)
    if snapshots < 2:
        raise InputError("snapshots must be >= 2")
    u_max = peak_speed(history, t_end)
    if u_max <= 0.0:
        raise InputError("the piston never moves (up = 0 throughout)")
    mut, D_ref = _relaxation(mut, omega, omega_speed, u_max, phi0, material)
    es_max, length, ncells, L = _bed_size(u_max, phi0, material, t_end, length, ncells)
    _check_budget(history, t_end, phi0, length, ncells, right, snapshots, cfl,
                  grain is not None, material, es_max)
    if relaxation not in ("trapezoid", "euler"):
        raise InputError(f"relaxation = {relaxation!r}; use 'trapezoid' (second order, "
                         "the default) or 'euler' (first order)")
    strang = relaxation == "trapezoid"
    use_jit = _use_kernel(backend, material)
    if isinstance(grain, str) and grain.lower() == "none":
        grain = None        # the configuration's and the CLI's spelling
    if grain is None and kinetics is not None and not resolve_kinetics(kinetics).inert:
        raise InputError("kinetics react in the grains, and this run has none: give "
                         "grain='fem' or 'fd' (CLI: --grain fem), or leave kinetics out")
    tension = as_real("tension", tension, "Pa")
    if not (math.isfinite(tension) and tension >= 0.0):
        raise InputError(f"tension = {tension!r} [Pa] must be a finite number >= 0 (the "
                         "tensile stress the bed carries before its grains separate; 0, "
                         "the default, for a granular bed)")
    if not isinstance(stop_at_ignition, (bool, np.bool_)):
        raise InputError(f"stop_at_ignition = {stop_at_ignition!r} must be True or False")
    bed = _Bed(material, phi0, ncells, length, mut, q_quad, q_lin, q_limiter, tension)
    hs = None
    start_length = None
    if grain is not None:
        start_length = _start_length(es_max, phi0, mut, material)
        from ..grain import RadialModel
        from .hotspots import CellHotspots, ClassHotspots

        if not isinstance(grain, RadialModel) and grain not in ("fem", "fd"):
            raise InputError(f"grain = {grain!r}; use None, 'fem', 'fd' or a radial model "
                             "object (femhotspot.grain.RadialModel)")
        # a bed of several grain sizes: one sphere per class in every cell
        kind = CellHotspots if material.grain.sizes is None else ClassHotspots
        hs = kind(ncells, material, grain, element, as_int("nr", nr), bool(melting),
                          check_positive("grain_dT", grain_dT, "K"),
                          dtau_step=check_positive("grain_dtau", grain_dtau, "-"),
                          ignition=ignition, ignition_threshold=ignition_threshold,
                          heat_capacity=heat_capacity, rate_law=rate_law)
    if rate_law is not None and hs is None:
        raise InputError("rate_law acts in the grains, and this run has none: give "
                         "grain='fem' or 'fd' (and reacting kinetics)")
    if stop_at_ignition and (hs is None or not hs.reacting):
        raise InputError("stop_at_ignition = True needs reacting grains to stop at: give "
                         "kinetics (e.g. 'henson') and grain='fem' or 'fd' (CLI: "
                         "--kinetics henson --grain fem), or leave stop_at_ignition out")
    watch = None
    if stop_at_ignition:
        # the parcels whose ignition summary() reports (PistonResult._formed): a start-up
        # parcel's ignition is the impulsive start's, not the wave's, and does not stop it
        # (every parcel when start_length is unknown; none when the bed is shorter than
        # it: then no ignition summary() reports can happen, and the run goes on)
        x0 = (np.cumsum(bed.dm) - 0.5 * bed.dm) / (phi0 * material.solid.rhos0)
        watch = x0 >= start_length if start_length is not None else np.ones(x0.size, bool)
    stepper = (_JitStepper if use_jit else _NumpyStepper)
    ctrl = _Controller(bed, hs, history, t_end, snapshots, progress, stop_at_ignition, watch,
                       right)
    ctrl.run(lambda: stepper(bed, strang, relaxation, right, cfl, hs is not None), strang)
    return _piston_result(ctrl, material, phi0, mut, u_max, t_end, length, L, D_ref,
                          relaxation, q_limiter, tension, use_jit, start_length,
                          heat_capacity, time.perf_counter() - t0_wall)


class _Controller:
    """The time loop of a piston run: output times, snapshots, the progress bar, the
    energy account and the stops (PyClaw's controller).

    :func:`solve_piston` checks the input and sets up the state (``_Bed``, the
    grains) and the solver (a stepper: ``step(dt, ...)`` and ``cfl_dt()``); the
    controller advances them to ``t_end`` and keeps what the result needs.
    """

    KEYS = ("x", "u", "phi", "phit", "rhos", "Ps", "P", "T_bulk", "T_grain_max",
            "T_peak_history", "reacted_max")

    def __init__(self, bed, hs, history, t_end, snapshots, progress, stop_at_ignition,
                 watch, right):
        self.bed, self.hs, self.history, self.right = bed, hs, history, right
        self.t_end = t_end
        self.out_t = np.linspace(0.0, t_end, snapshots)
        self.store: dict[str, list] = {k: [] for k in self.KEYS}
        self.progress = progress
        self.stop_at_ignition, self.watch = stop_at_ignition, watch
        self.mass0 = float(bed.dm.sum())
        self.work = self.E0 = self.err = self.t = 0.0
        self.steps = 0
        self.stopped = False
        self.stepper = None

    def snapshot(self) -> None:
        """Store the bed's state (and its grains') at the present time."""
        bed, hs, store = self.bed, self.hs, self.store
        rhos, _, Ps, T, P = bed.thermo(bed.v, bed.e, bed.phi, bed.phit)
        store["x"].append(0.5 * (bed.x[1:] + bed.x[:-1]))
        store["u"].append(0.5 * (bed.u[1:] + bed.u[:-1]))
        store["phi"].append(bed.phi.copy())
        store["phit"].append(bed.phit.copy())
        store["rhos"].append(rhos)
        store["Ps"].append(Ps)
        store["P"].append(P)
        store["T_bulk"].append(T)
        if hs is not None:
            store["T_grain_max"].append(hs.T_max.copy())
            store["T_peak_history"].append(hs.T_peak.copy())
            if hs.reacting:
                store["reacted_max"].append(hs.reacted_max())

    def run(self, make_stepper, strang: bool) -> None:
        """Advance from rest at t = 0 to the last output time (or to the ignition that
        stops a ``stop_at_ignition`` run)."""
        bed, hs, history, out_t = self.bed, self.hs, self.history, self.out_t
        t_end, ncells = self.t_end, bed.phi.size
        bar = None
        if self.progress:
            from tqdm import tqdm

            bar = tqdm(total=round(t_end * 1e9), desc="piston", unit="ns", leave=False,
                       delay=1.0)
        bed.u[0] = history(0.0)
        if self.right.kind == VELOCITY:
            # a prescribed end starts impulsively, as the piston does
            bed.u[-1] = self._right_value(0.0, 0.0)
        T_prev = np.full(ncells, bed.s.Ts0)
        # an impulsive start moves the end nodes
        self.E0 = float(0.5 * bed.mnode[0] * bed.u[0] ** 2
                        + 0.5 * bed.mnode[-1] * bed.u[-1] ** 2)
        self.snapshot()
        k_out = 1
        max_steps = _max_steps(ncells)
        pending = 0.0       # relaxation time [s] owed to the bed (merged Strang halves)
        stepper = self.stepper = make_stepper()
        stepper.piston[1] = bed.u[0]    # the piston's speed at t = 0, in contact with the face
        t_loop, t_first = time.perf_counter(), 0.0
        warned_long = slow_before = False
        t = 0.0
        while k_out < out_t.size:
            dt = min(stepper.cfl_dt(), out_t[k_out] - t)
            if not (dt > 0.0 and math.isfinite(dt)):
                raise NumericalError(f"the time step collapsed at t = {t:.6g} s (step "
                                     f"{self.steps})")
            due = t + dt >= out_t[k_out] * (1 - 1e-14)
            relax_after = not strang or due
            rv = self._right_value(t, dt)
            try:
                dwork, dEc, rb, Tb = stepper.step(dt, pending, relax_after, history(t + dt),
                                                  rv)
            except NumericalError as exc:
                raise NumericalError(f"{exc} (at t = {t:.6g} s, step {self.steps})") from None
            self.work += dwork
            pending = 0.0 if relax_after else 0.5 * dt
            t += dt
            self.t = t
            self.steps += 1
            if self.steps == 1:
                # the pace is measured from the end of the first step: that one may
                # include compiling the kernel (~20 s when its cache was dropped)
                t_loop, t_first = time.perf_counter(), t
            if hs is not None:
                hs.add(dt, dEc, Tb - T_prev, rb, force=due, t_now=t)
                T_prev = Tb
            if bar is not None:
                bar.update(round(t * 1e9) - bar.n)
            E = stepper.energy
            wr = stepper.work_right
            scale = abs(self.work) + abs(wr) + abs(self.E0)
            if scale > 0.0:
                self.err = max(self.err, abs(E - self.E0 - self.work - wr) / scale)
            if due:
                self.snapshot()
                k_out += 1
                if self.stop_at_ignition and bool(np.isfinite(
                        hs.t_ignition[self.watch]).any()):
                    # the grains are synchronised at a snapshot (force=due): the stop
                    # leaves a whole, consistent state, the relaxation's half-steps paid
                    self.stopped = True
                    self.out_t = out_t[:k_out]
                    break
            if self.steps > max_steps:
                raise NumericalError(f"the run needs more than {max_steps} steps; shorten "
                                     "t_end or coarsen")
            if not warned_long and self.steps % 64 == 0:
                now = time.perf_counter()
                if now - t_loop > 5.0:
                    # the pace of the last window of at least 5 s; a warning needs two
                    # windows in a row that project a long run, so that a one-off
                    # stall (the grain or reacting kernel compiling at its first call,
                    # ~20 s) does not project 27 min for a run of 45 s
                    total = self._projected(now - t_loop, t, t_first)
                    if total > 120.0 and slow_before:
                        warned_long = self._warn_long(total, t, dt)
                    slow_before = total > 120.0
                    t_loop, t_first = now, t
        if bar is not None:
            bar.close()

    def _right_value(self, t: float, dt: float) -> float:
        """The right end's value for the step from t (:meth:`.Boundary.value`), checked."""
        bed, r = self.bed, self.right
        if r.constant is not None:
            return r.constant
        try:
            v = float(r.value(t, dt, float(bed.x[-1]), float(bed.u[-1])))
        except NumericalError:
            raise
        except Exception as exc:     # a user's boundary: say where it failed
            raise InputError(f"the right boundary {r!r} failed at t = {t:.6g} s "
                             f"({type(exc).__name__}: {exc})") from exc
        return check_end_value(r, v, t)

    def _projected(self, elapsed: float, t: float, t_first: float) -> float:
        """The run's remaining wall time [s] at the pace of a window (``elapsed`` [s]
        from t_first to t [s]); 0 when the window made no progress."""
        if not t > t_first:
            return 0.0
        return elapsed * (self.t_end - t) / (t - t_first)

    def _warn_long(self, total: float, t: float, dt: float) -> bool:
        """Warn (once) that the run projects ``total`` [s] more of wall time; a bound
        would be loose: the step follows the hottest, most compressed cell."""
        t_end = self.t_end
        import warnings

        warnings.warn(RuntimeWarning(
            f"this piston run will take about {total / 60:.3g} min "
            f"at its present pace ({self.steps} steps to t = {t:.3g} s of {t_end:.3g} "
            f"s, step {dt:.3g} s, {self.bed.phi.size} cells)"
            + (", less if a parcel ignites first (stop_at_ignition)"
               if self.stop_at_ignition else "")
            + "; interrupt it (Ctrl-C) and shorten t_end or use fewer cells if "
            "that is not what you meant"),
            stacklevel=4)
        return True


def _piston_result(ctrl: _Controller, material, phi0, mut, u_max, t_end, length, L,
                   D_ref, relaxation, q_limiter, tension, use_jit, start_length,
                   heat_capacity, seconds) -> PistonResult:
    """The :class:`PistonResult` of a finished run."""
    bed, hs, history = ctrl.bed, ctrl.hs, ctrl.history
    ncells = bed.phi.size
    far = slice(int(0.95 * ncells), ncells)
    # relative to the run's own amplitudes: the frozen (no-compaction) sound front of
    # an impulsive start outruns every wave and reaches any finite bed with an
    # exponentially small foot (1e-8 of up at 60 m/s in 24 mm) that changes nothing
    reach_u, reach_phi = 1e-4 * u_max, 1e-4 * max(float(bed.phi.max()) - phi0, 1e-12)
    u_far = float(np.max(np.abs(bed.u[far])))
    phi_far = float(np.max(np.abs(bed.phi[far] - phi0)))
    reached = bool(u_far > reach_u or phi_far > reach_phi)
    mass_err = abs(float(bed.dm.sum()) - ctrl.mass0) / ctrl.mass0
    arrays = {k: (np.array(v) if v else None) for k, v in ctrl.store.items()}
    if hs is not None and hs.reacting:
        arrays["t_ignition"] = hs.t_ignition.copy()
    if hs is not None and material.grain.sizes is not None:
        arrays["class_R0"] = np.array(material.grain.sizes.radii)
        arrays["class_mass_fraction"] = np.array(material.grain.sizes.mass_fractions)
        arrays["class_T_peak"] = np.array([p.T_peak for p in hs.parts])
        if hs.reacting:
            arrays["class_t_ignition"] = hs.class_t_ignition
    info_extra = {}
    if hs is not None:
        _, _, _, Tfin, _ = bed.thermo(bed.v, bed.e, bed.phi, bed.phit)
        info_extra = {"grain_steps": hs.steps, "grain_ledger_error": hs.ledger_error(Tfin),
                      "grain_model": hs.model.name, "nr": hs.model.ncells,
                      "start_length": start_length, "heat_capacity": heat_capacity}
        if hs.reacting:
            info_extra.update({"ignition_criterion": hs.rx.criterion,
                               "ignition_threshold": hs.rx.threshold})
    m = np.cumsum(bed.dm) - 0.5 * bed.dm
    from ..checks import warn_extrapolated

    warn_extrapolated(f"the piston run (largest piston speed {u_max:.6g} m/s)",
                      T=float(np.nanmax(arrays["T_bulk"])),
                      P=float(np.nanmax(arrays["Ps"])))
    return PistonResult(t=ctrl.out_t, m=m, energy_error=ctrl.err, mass_error=mass_err,
                        steps=ctrl.steps, seconds=seconds, mut=mut,
                        reached_right=reached, phi0=phi0,
                        info={"work": ctrl.work, "work_right": ctrl.stepper.work_right,
                              "right": ctrl.right.name, "length": length, "L": L,
                              "D_ref": D_ref,
                              "up_max": float(u_max), "up_end": float(history(t_end)),
                              "relaxation": relaxation, "q_limiter": bool(q_limiter),
                              "tension": tension,
                              "backend": "numba" if use_jit else "numpy",
                              "rhos0": float(material.solid.rhos0),
                              "cell_steps": ctrl.stepper.cell_steps,
                              "u_far": u_far, "phi_far": phi_far,
                              "phi_yield": _phi_yield(phi0, material),
                              "t_end": float(t_end), "stopped_at_ignition": ctrl.stopped,
                              **info_extra},
                        **arrays)


def _phi_yield(phi0: float, material: Material) -> float | None:
    """phi of the yield state (the two-wave precursor's end state), or None."""
    try:
        return float(yield_state(phi0=phi0, material=material).phi)
    except FemhotspotError:
        return None


def solve_piston_config(config: Any, up: Any = None, progress: bool = False) -> PistonResult:
    """Run the piston case that a :class:`~femhotspot.config.RunConfig` describes.

    The configuration is transient when ``config.piston.t_end`` is set (see
    :class:`~femhotspot.config.PistonSettings`); ``femhotspot piston --config/--set`` and a
    sweep's piston cases run through here.

    Parameters
    ----------
    config : RunConfig
    up : float, callable or (n, 2) array, optional
        A piston history that replaces ``config.wave.up`` [m/s] (a table or a callable
        cannot be written in TOML).
    progress : bool
        A tqdm bar over time.
    """
    from ..config import HotspotNumerics, RunConfig

    if not isinstance(config, RunConfig):
        raise InputError(f"config must be a RunConfig, got {type(config).__name__}")
    pc, w = config.piston, config.wave
    if not pc.transient:
        raise InputError("this configuration is steady: set piston.t_end [s] to run it as "
                         "a piston (e.g. --set piston.t_end=2e-5)")
    if not config.material.kinetics.inert and pc.grain == "none":
        raise InputError(f"kinetics {config.material.kinetics.name!r} react in the grains, "
                         "and this piston run has none: set piston.grain = 'fem' (CLI: "
                         "--grain fem), or leave the kinetics out")
    if config.hotspot.melting_law != "constant" and pc.grain != "none":
        raise InputError(f"hotspot.melting_law = {config.hotspot.melting_law!r} is not in "
                         "the piston solver yet (its grains melt at grain.Tm); use it with "
                         "the steady wave, or set hotspot.melting_law = 'constant'")
    if config.hotspot.nr != HotspotNumerics().nr and pc.grain != "none":
        raise InputError(f"hotspot.nr = {config.hotspot.nr} is the steady wave's radial "
                         f"grid; a piston run's grains use piston.nr (now {pc.nr}): set "
                         f"piston.nr={config.hotspot.nr} (CLI: --nr) instead")
    if up is None:
        if pc.up_table is not None:
            up = np.array(pc.up_table, dtype=float)
        elif w.up is None:
            raise InputError(f"a piston run needs the piston speed wave.up [m/s] (or a "
                             f"history piston.up_table), not the wave speed wave.D = "
                             f"{w.D!r} (set wave.up=...)")
        else:
            up = w.up
    if pc.rise is not None and pc.rise > 0.0:
        if pc.up_table is not None:
            raise InputError(f"piston.rise = {pc.rise:g} s and piston.up_table both shape "
                             "the piston's start; give one (a table carries its own rise)")
        if not isinstance(up, (int, float, np.floating, np.integer)):
            raise InputError(f"piston.rise = {pc.rise:g} s ramps a constant piston speed "
                             "(wave.up); a given history carries its own rise")
        from .piston import ramp

        up = ramp(float(up), pc.rise, smooth=True)
    # wave.omega_speed / wave.mut are the relaxation time of both solvers;
    # piston.omega_speed / piston.mut are their older spelling, still read
    omega_speed, mut = w.omega_speed, w.mut
    for name, old in (("omega_speed", pc.omega_speed), ("mut", pc.mut)):
        new = getattr(w, name)
        if old is not None and new is not None and old != new:
            raise InputError(f"piston.{name} = {old!r} and wave.{name} = {new!r} disagree; "
                             f"give wave.{name} only (piston.{name} is its older name)")
    omega_speed = omega_speed if omega_speed is not None else pc.omega_speed
    mut = mut if mut is not None else pc.mut
    if mut is not None and (omega_speed is not None or w.omega != 1e4):
        raise InputError(f"mut = {mut:g} s contradicts omega = {w.omega:g}"
                         + (f" at omega_speed = {omega_speed:g} m/s" if omega_speed else "")
                         + "; give the relaxation time one way: wave.mut [s], or "
                         "wave.omega [-] with wave.omega_speed [m/s]")
    return solve_piston(up, pc.t_end, phi0=w.phi0, material=config.material, omega=w.omega,
                        omega_speed=omega_speed, mut=mut, length=pc.length,
                        ncells=pc.ncells, right=pc.right, snapshots=pc.snapshots,
                        cfl=pc.cfl, q_quad=pc.q_quad, q_lin=pc.q_lin,
                        grain=None if pc.grain == "none" else pc.grain,
                        element=config.hotspot.element, nr=pc.nr,
                        melting=config.hotspot.melting, grain_dT=pc.grain_dT,
                        grain_dtau=pc.grain_dtau, relaxation=pc.relaxation,
                        q_limiter=pc.q_limiter, ignition=config.hotspot.ignition,
                        tension=pc.tension, heat_capacity=config.hotspot.heat_capacity,
                        stop_at_ignition=bool(pc.stop_at_ignition),
                        ignition_threshold=config.hotspot.ignition_threshold,
                        progress=progress)
