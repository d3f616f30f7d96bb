"""The piston solver's steppers: one step of the scheme on the bed (:mod:`.bed`), on whole
arrays (:class:`NumpyStepper`) or compiled (:class:`JitStepper`, :mod:`._kernel`, and
with a gas in the pores :class:`GasJitStepper`, :mod:`._gaskernel`), the same
operations in the same order on the same formulas (:mod:`.scheme`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ..errors import InputError, NumericalError
from . import scheme
from .bed import Bed
from .boundary import (
    Boundary,
    end_node,
    end_work,
    piston_face,
)


class Sources(NamedTuple):
    """Source terms added to the scheme's equations, for verification by manufactured
    solutions (:mod:`.manufactured`): the rates of change [unit/s] of the nodes'
    velocity ``u`` [m/s2] and of the cells' solid energy ``e`` and gas energy ``eg``
    [J/(kg s)], solid fraction ``phi`` and yield fraction ``phit`` [1/s]; ``eg`` is None
    without a gas phase."""

    u: np.ndarray
    e: np.ndarray
    eg: np.ndarray | None
    phi: np.ndarray
    phit: np.ndarray


def _ledgers(stepper) -> None:
    """What a stepper of :class:`.Controller` keeps besides the bed: its energy, the
    work through the right end, the cells computed, the piston, the time, and the
    optional source and burn hooks (:class:`NumpyStepper`)."""
    stepper.energy = 0.0
    stepper.work_right = 0.0        # work done on the bed through its right end [J/m2]
    stepper.cell_steps = 0
    stepper.piston = np.zeros(2)    # the piston's position [m] and speed [m/s] (contact)
    stepper.t = 0.0                 # the time at the start of the next step [s]
    stepper.source: Callable[[float], Sources] | None = None
    stepper.burn: Callable[[float], None] | None = None


class NumpyStepper:
    """One step of the scheme (module docstring) on whole arrays: the reference path.

    ``source``, None by default, may be set to a callable of the time t [s] that
    returns :class:`Sources`: they act in the hydrodynamic part of the split step,
    evaluated at its midpoint (t + dt/2), in the predictor over dt/2 and in the
    corrector over dt, so that the step stays second order; the relaxations are left
    as they are.  The end nodes keep their boundary conditions (no source there).

    ``burn``, None by default, may be set to a callable of a duration tau [s] that
    burns the bed over tau (:meth:`.Bed.burn`): each relaxation of tau is then
    wrapped in the burn's halves, burn(tau / 2), relax(tau), burn(tau / 2), a
    symmetric (Strang) composition of the two cell-local operators, so that the
    Strang-split step stays second order with the burn (a burn after the step, as
    the first version had it, made it first order: :mod:`.manufactured`).
    """

    def __init__(self, bed: Bed, strang: bool, relaxation: str, right: Boundary,
                 cfl: float, grain: bool):
        self.bed, self.strang, self.relaxation, self.right = bed, strang, relaxation, right
        self.cfl, self.grain = cfl, grain
        _ledgers(self)

    def cfl_dt(self) -> float:
        """The CFL time step [s] of the current state (kept for :meth:`step`)."""
        bed = self.bed
        rhos, es, Ps, T, P = bed.thermo(bed.v, bed.e, bed.phi, bed.phit, bed.eg)
        du = np.diff(bed.u)
        q = bed.viscosity(bed.v, du, rhos, T, bed.phi, bed.eg)
        cs = bed.sound_speed(rhos, T, bed.v, bed.phi, bed.eg)
        dx = np.diff(bed.x)
        self._start = P, q, du, Ps
        return self.cfl * float(np.min(scheme.cfl_bound(dx, cs, bed.q_quad, du)))

    def step(self, dt: float, pending: float, relax_after: bool, u_piston: float,
             right_value: float):
        """Advance by dt; returns (piston work [J/m2], dEc [J/kg], rhos, T_bulk) with the
        last three per cell after the step (None without grains).  ``right_value`` is
        the right end's :meth:`.Boundary.value` for this step."""
        bed, strang = self.bed, self.strang
        P, q, du, Ps = self._start
        dEc = 0.0       # compaction dissipation of this step [J/kg], for the grains
        if strang:
            # Strang: relax dt/2, hydro dt, relax dt/2; the second half of the last step
            # and the first half of this one are one relaxation (as in FSAL schemes),
            # so a step costs one relaxation; the halves are kept apart at snapshots
            dEc = self._relax(pending + 0.5 * dt, "trapezoid")
            rhos, es, Ps, T, P = bed.thermo(bed.v, bed.e, bed.phi, bed.phit, bed.eg)
            q = bed.viscosity(bed.v, du, rhos, T, bed.phi, bed.eg)
        # predictor: the half-step pressure
        xh = bed.x + 0.5 * dt * bed.u
        vh = np.diff(xh) / bed.dm
        eg = bed.eg
        if bed.gas is None:
            eh = bed.e - (P + q) * (vh - bed.v)
            egh = None
        else:
            eh, egh = self._shares(P, Ps, q, 1.0, vh - bed.v, 1.0)
        phih, phith = bed.phi, bed.phit
        S = None if self.source is None else self.source(self.t + 0.5 * dt)
        if S is not None:
            eh, phih, phith = (eh + 0.5 * dt * S.e, phih + 0.5 * dt * S.phi,
                               phith + 0.5 * dt * S.phit)
            if egh is not None:
                egh = egh + 0.5 * dt * S.eg
        rh, _, Psh, Th, Ph = bed.thermo(vh, eh, phih, phith, egh)
        qh = bed.viscosity(vh, du, rh, Th, phih, egh)
        Pi = Ph + qh
        # corrector: forces and work with the same Pi
        u_new = bed.u.copy()
        u_new[1:-1] = bed.u[1:-1] + dt * (Pi[:-1] - Pi[1:]) / bed.mnode[1:-1]
        if S is not None:
            u_new[1:-1] += dt * S.u[1:-1]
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
        if bed.gas is None:
            e_new = bed.e - dt * Pi * np.diff(ubar) / bed.dm
        else:
            e_new, eg = self._shares(Ph, Psh, qh, dt, np.diff(ubar), bed.dm, phih)
        if S is not None:
            e_new = e_new + dt * S.e
            if eg is not None:
                eg = eg + dt * S.eg
            bed.phi, bed.phit = bed.phi + dt * S.phi, bed.phit + dt * S.phit
        if np.any(v_new <= 0.0):
            raise NumericalError("a cell inverted: lower cfl or refine")
        work = dt * Pi[0] * ub0 + 0.5 * bed.mnode[0] * (u_new[0] ** 2 - bed.u[0] ** 2)
        self.work_right += end_work(kind, float(bed.u[-1]), float(u_new[-1]), ub_end,
                                    float(Pi[-1]), float(bed.mnode[-1]), dt, right_value, Z)
        bed.x, bed.u, bed.v, bed.e, bed.eg = x_new, u_new, v_new, e_new, eg
        self.t += dt
        if relax_after:
            dEc = dEc + self._relax(0.5 * dt if strang else dt, self.relaxation)
        if bed.gas is None:
            self.energy = float(bed.dm @ bed.e + 0.5 * bed.mnode @ (bed.u ** 2))
        else:
            self.energy = bed.internal_energy() + float(0.5 * bed.mnode @ (bed.u ** 2))
        self.cell_steps += bed.v.size
        if not self.grain:
            return work, None, None, None
        rb, _, _, Tb, _ = bed.thermo(bed.v, bed.e, bed.phi, bed.phit, bed.eg)
        return work, dEc, rb, Tb

    def _relax(self, tau: float, kind: str):
        """Relax the bed by tau [s] (:meth:`.Bed.relax_cells`), inside the burn's halves
        when there is one; returns the relaxation's dissipation (as relax_cells)."""
        if self.burn is None:
            return self.bed.relax_cells(tau, kind, self.grain)
        self.burn(0.5 * tau)
        dEc = self.bed.relax_cells(tau, kind, self.grain)
        self.burn(0.5 * tau)
        return dEc

    def _shares(self, P, Ps, q, w, dx, dm, phi=None):
        """The solid's and the gas's energies after the mixture's volume changed by
        w dx / dm [m3/kg] under the mixture pressure P, the solid's Ps and the viscosity
        q [Pa]: the solid takes phi Ps and the gas (1 - phi) Pg of the work, q is
        shared by mass (:mod:`.gas`); a vacuum's energy stays as it is.  ``phi`` the
        solid fraction of the pressures (the bed's own by default).  The product is
        formed in the gas-free scheme's order, so that a vacuum gives its bits."""
        bed = self.bed
        Y = bed.Y
        Pss = (bed.phi if phi is None else phi) * Ps
        solid = Y < 1.0
        e = np.where(solid, bed.e - w * (Pss + (1.0 - Y) * q) * dx / dm
                     / np.where(solid, 1.0 - Y, 1.0), bed.e)
        has = Y > 0.0
        Ys = np.where(has, Y, 1.0)
        eg = np.where(has, bed.eg - w * ((P - Pss) + Y * q) * dx / dm / Ys, bed.eg)
        return e, eg


class JitStepper:
    """The same step compiled (:mod:`._kernel`, numba), in place on the bed's arrays."""

    def __init__(self, bed: Bed, strang: bool, relaxation: str, right: Boundary,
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


class GasJitStepper:
    """The numpy step of a bed with a gas phase, compiled (:mod:`._gaskernel`, numba):
    the same operations in the same order, in place on the bed's arrays, the surface
    burn (``burn``, as :class:`NumpyStepper`'s) around each relaxation on the numpy
    path.  Only the cells the disturbance has touched are computed (:mod:`._gaskernel`).
    Manufactured sources are the numpy stepper's only.

    Its parallel passes run on the thread count a :class:`~femhotspot._jit.ThreadTuner`
    chooses by timing the steps, as :class:`JitStepper`'s do: on a machine whose cores
    are busy (two test workers, a sweep beside it) all threads would wait for a
    descheduled one at every pass (a piston fit's runs took 3x longer)."""

    def __init__(self, bed: Bed, strang: bool, relaxation: str, right: Boundary,
                 cfl: float, grain: bool):
        from .._jit import ThreadTuner
        from . import _gaskernel

        self.tuner = ThreadTuner()
        self.k, self.bed, self.strang, self.cfl, self.grain = _gaskernel, bed, strang, cfl, grain
        self.relaxation, self.right = relaxation, right
        c = bed.c
        self.eos = bed.s.kernel_params()
        self.fl = bed.gas.eos.kernel_params()
        self.cmp = (float(c.sigma0), float(c.kap), float(bed.kap_cap), float(c.muc),
                    float(c.fp), float(c.cf), math.log(c.kap), float(bed.tension))
        self.visc = (float(bed.q_quad), float(bed.q_lin), 1.0 if bed.q_limiter else 0.0)
        n = bed.v.size
        for name in ("x", "u", "v", "e", "phi", "phit", "eg", "Y"):
            setattr(bed, name, np.ascontiguousarray(getattr(bed, name), dtype=float).copy())
        bed.ghost = tuple(np.ascontiguousarray(g, dtype=float).copy() for g in bed.ghost)
        self.du, self.lim, self.P, self.q, self.Ps = (np.empty(n) for _ in range(5))
        self.Pi, self.Ph, self.Psh, self.qh = (np.empty(n) for _ in range(4))
        self.rb, self.Tb, self.dEc = np.empty(n), np.empty(n), np.zeros(n)
        self.ubar = np.empty(n + 1)
        _ledgers(self)
        # the bed at rest, every cell (:mod:`._gaskernel`: the cells the disturbance has
        # not touched keep it); any end but a wall may move from the start, and then
        # every cell computes from the first step
        self.bound, self.rest_cfl = np.empty(n), np.full(n + 1, np.inf)
        self.act = np.array([n], dtype=np.int64)
        self._start()
        _gaskernel.rest_cfl_bounds(self.bound, self.rest_cfl)
        self.act[0] = n if right.moves else 0

    def _start(self) -> float:
        """The state's P, q, Ps (and rhos, T into rb, Tb); returns the CFL bound [s]."""
        b = self.bed
        bad, best = self.k.start(self.eos, self.cmp, self.fl, self.visc, self.act, b.x, b.u,
                                 b.v, b.e, b.phi, b.phit, b.eg, b.Y, b.ghost[0], b.ghost[1],
                                 self.du, self.lim, self.P, self.q, self.Ps, self.rb,
                                 self.Tb, self.bound, self.rest_cfl)
        if bad >= 0:
            self._outside(bad, b.v, b.phi, b.eg)
        return best

    def _outside(self, i: int, v, phi, eg) -> None:
        Y = self.bed.Y
        raise NumericalError(f"the pore gas is outside its equation of state in cell {i} "
                             f"(density {Y[i] / ((1.0 - phi[i]) * v[i]):.6g} kg/m3, energy "
                             f"{eg[i]:.6g} J/kg)")

    def cfl_dt(self) -> float:
        """The CFL time step [s] of the current state (kept for :meth:`step`), on the
        tuner's current thread count."""
        from .._jit import numba_threads

        with numba_threads(self.tuner.n):
            return self.cfl * self._start()

    def step(self, dt: float, pending: float, relax_after: bool, u_piston: float,
             right_value: float):
        """As :meth:`NumpyStepper.step`, every kernel of the step (its surface burn's
        included) on the thread count the tuner chose for it."""
        self.tuner.start()
        try:
            return self._step(dt, pending, relax_after, u_piston, right_value)
        finally:
            self.tuner.stop()

    def _step(self, dt: float, pending: float, relax_after: bool, u_piston: float,
              right_value: float):
        if self.source is not None:
            raise InputError("manufactured sources run on the numpy stepper only")
        b, k, r = self.bed, self.k, self.right
        dEc = None
        if self.strang:
            dEc = self._relax(pending + 0.5 * dt, True)
            self._start()
        code, cell, work, work_right = k.hydro(
            self.eos, self.cmp, self.fl, self.visc, float(dt), self.act, b.x, b.u, b.v, b.e,
            b.phi,
            b.phit, b.eg, b.Y, b.ghost[0], b.ghost[1], b.dm, b.mnode, self.du, self.lim,
            self.P, self.q, self.Ps, self.Pi, self.Ph, self.Psh, self.qh, self.ubar,
            self.piston, float(u_piston), (float(r.kind), float(right_value),
                                           float(r.impedance)))
        if code == k.OUTSIDE:
            self._outside(cell, b.v, b.phi, b.eg)
        if code == k.INVERTED:
            raise NumericalError("a cell inverted: lower cfl or refine")
        self.work_right += work_right
        self.t += dt
        if relax_after:
            d = self._relax(0.5 * dt if self.strang else dt, self.relaxation == "trapezoid")
            dEc = d if dEc is None else (None if d is None else dEc + d)
        self.energy = b.internal_energy() + float(0.5 * b.mnode @ (b.u ** 2))
        self.cell_steps += int(self.act[0])
        if not self.grain:
            return work, None, None, None
        k.solid_end(self.eos, self.cmp, int(self.act[0]), b.v, b.e, b.phi, b.phit, b.Y,
                    b.ghost[0], b.ghost[1], self.rb, self.Tb)
        return work, (np.zeros(b.v.size) if dEc is None else dEc), self.rb.copy(), \
            self.Tb.copy()

    def _relax(self, tau: float, trap: bool):
        """Relax the bed by tau [s] inside the burn's halves when there is one; returns
        the dissipation per cell [J/kg] with grains (else None)."""
        b = self.bed
        if self.burn is not None:
            self.burn(0.5 * tau)
        bad = self.k.relax(self.eos, self.cmp, self.fl, float(tau), float(b.mut), trap,
                           self.grain, int(self.act[0]), b.v, b.e, b.phi, b.phit, b.eg,
                           b.Y, self.dEc)
        if bad:
            raise NumericalError("the compaction relaxation did not converge in 60 Newton "
                                 "iterations (a time step far above the relaxation time "
                                 "of a cell near the elastic limit?)")
        if self.burn is not None:
            self.burn(0.5 * tau)
        return self.dEc.copy() if self.grain else None
