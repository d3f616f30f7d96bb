"""Hot spots in every parcel of the transient solver: one localization sphere per cell.

Each Lagrangian cell carries a localization sphere of the batched radial grain model
(:class:`femhotspot.grain.base.RadialModel`: all cells advance in one banded solve),
heated exactly as the steady coupling heats it (:mod:`femhotspot.steady.coupling`):

* the compaction dissipation of the cell's relaxation, dE_c = ((Ps - beta) dphi +
  beta dphit) / (rhos phi) (trapezoidal over the step), into s < s_h;
* the rest of the cell's thermal energy change, dE_p = Cv dT_bulk - dE_c (the thermal
  part of compression, the heating by q in a captured shock, the cooling of an
  unloading), uniformly into the sphere;

with s_h^3 = (rc / r0)^3, rc^3 = rc0^3 + rhos r0^3 E_c / PY (MODEL.md section 6; the
"mass" mapping), rc0 the Hertz radius of the ambient grain.  The sphere keeps the ambient
radius r0 and density rhos0 (the head of a subsonic wave; for a supersonic wave the
steady coupling uses the post-shock radius instead).  Grain steps sub-cycle the hydro,
cell by cell: a cell's sources are accumulated until its hot spot would rise by
``dT_step`` K or its accumulated time reaches a tenth of its hot spot's conduction time;
then one Strang-split grain step (half source, conduction, half source) advances all the
cells that are due together, each with its own step, in one batched banded solve.  The heated
fraction of a step's deposit is the logarithmic mean of s_h^3 over the step's E_c,
(s1 - s0) / ln(s1 / s0): s_h^3 grows linearly with E_c from the Hertz contact's
(rc0 / r0)^3, so the hot spot's centre receives int dE_c / s_h^3, and that mean makes
it exact whatever the step; a cell whose s_h^3 would grow by more than
:data:`SH_GROWTH` in one step is advanced in sub-steps of equal ln s_h^3 (at most
:data:`MAX_SUBSTEPS`), so that the deposit's edge follows the growing hot spot.  No
grain step is shorter than a hydro step, and inside a captured shock one hydro step
starts a cell's compaction: before (one deposit into the s_h^3 of the step's
mid-point E_c), 1e5 J/kg deposited in one hydro step heated the hot spot to 856 K
against 2379 K in 2000 steps (now 2380.61 and 2380.59 K), and the developed parcels
of a 1053 m/s piston peaked 0.25 % lower at cfl 0.4 than at cfl 0.1, which
``grain_dT`` could not change.
By construction the sphere-averaged grain energy of every cell equals its bulk thermal
energy (the per-cell ledger), plus Q times its reacted mass with reacting kinetics.

With reacting kinetics (``material.kinetics`` not inert) the cells' spheres react as in
the steady coupling (:mod:`femhotspot.grain.reaction`, lumped mass, all due cells in one
batched call, each with its own sub-steps); each cell records the first time one of its
nodes reaches reacted >= 0.5 (``t_ignition``, NaN if never).  A cell's chemistry stops
at its ignition, as the steady march stops there: the bed's bulk stays inert, so the
burn that follows is outside the model; the cell's sphere then only conducts.
"""

from __future__ import annotations

import numpy as np

from .._deprecate import renamed_attribute
from ..grain import Enthalpy, RadialModel, build
from ..grain.reaction import RateLaw, Reaction, march_threshold, progress_axis, react, with_rate_law
from ..material.localization import flow_stress, hertz_radius
from ..material.params import Material

__all__ = ["CellHotspots", "ClassHotspots", "bed_ignition_times", "E_FLOOR",
           "MAX_SUBSTEPS", "SH_GROWTH"]

#: Compaction energy [J/kg] below which a cell counts as never compacted (1e-6 J/kg is
#: a temperature of 7e-10 K in HMX); its accumulated dissipation waits, in the ledger,
#: until it exceeds the floor and is deposited in the hot spot.
E_FLOOR = 1e-6

#: Largest number of sub-steps one hydro step's sources are split into (a bound on the
#: cost of a cell whose hot spot one hydro step raises by thousands of kelvin).
MAX_SUBSTEPS = 256

#: Largest growth factor of a cell's heated fraction s_h^3 over one grain sub-step [-]
#: (the hot spot's radius grows by at most 2^(1/3) = 1.26 per sub-step).  The centre's
#: deposit is exact whatever it is (the logarithmic mean); this bounds the error of
#: the deposit's edge: 1e5 J/kg in 11 sub-steps peaks 0.02 K from 2000 steps.
SH_GROWTH = 2.0


class CellHotspots:
    """The grain spheres of all cells and their sub-cycled march.

    Parameters
    ----------
    ncells : int
    material : Material
    model, element, nr, melting : grain-model settings (as in ``solve_wave``; ``model``
        may be a radial model object, used as given)
    dT_step : float
        Largest hot-spot rise per grain step [K].
    dtau_step : float
        Largest grain step as a fraction of the hot spot's conduction time
        (s_h^2 in units of r0^2 k / (rhos Cv)) [-].
    heat_capacity : str
        The grains' Cv(T) (:data:`femhotspot.grain.enthalpy.HEAT_CAPACITIES`).
    ignition, ignition_threshold : str, float
        Ignition criterion and its threshold, as ``hotspot.ignition`` (default "local",
        a node reacted >= 0.5; :func:`femhotspot.grain.reaction.march_threshold`).
    rate_law : RateLaw, optional
        A rate law object in place of the kinetics' Arrhenius law (as ``solve_piston``).

    Attributes
    ----------
    theta : numpy.ndarray
        The enthalpy fields H / Cv, (ncells, nodes) [K] (rows of never-compacted cells
        are written when first compacted: read them through :meth:`fields`).
    lam : numpy.ndarray
        The reacted fractions, (ncells, nodes) [-]; (ncells, nodes, p) for a rate law of
        p progress variables.
    """

    u = renamed_attribute("u", "theta", "the grain's enthalpy H / Cv is theta, u is the "
                          "bulk's velocity")

    def __init__(self, ncells: int, material: Material, model: str | RadialModel = "fem",
                 element: str = "P1", nr: int = 50, melting: bool = True,
                 dT_step: float = 5.0, scheme: str = "trbdf2", dtau_step: float = 0.1,
                 ignition: str = "local", ignition_threshold: float | None = None,
                 heat_capacity: str = "constant", rate_law: RateLaw | None = None):
        s, g = material.solid, material.grain
        self.s, self.g = s, g
        self.model = model if isinstance(model, RadialModel) else build(model, nr, element)
        self.reacting = not material.kinetics.inert
        if self.reacting:
            self.model = self.model.lumped()
            self.rx = Reaction.from_kinetics(material.kinetics, s.Cv, criterion=ignition,
                                             threshold=march_threshold(ignition,
                                                                       ignition_threshold))
        if rate_law is not None:
            self.rx = with_rate_law(self.rx if self.reacting else None, rate_law)
        self.law = Enthalpy(Ts0=s.Ts0, Cv=s.Cv, Tm=g.Tm, qm=g.qm, melting=melting,
                            heat_capacity=heat_capacity)
        self.scheme = scheme
        self.r0 = g.R0 * (0.5 * g.gamma) ** (-1.0 / 3.0)          # ambient sphere
        self.rc0 = float(hertz_radius(g.R0, g))
        self.PY = flow_stress(g)
        self.tau_scale = g.k / (s.rhos0 * s.Cv) / self.r0 ** 2
        self.theta = np.zeros((ncells, self.model.s.size))
        # a never-compacted cell's field is uniform: its value is kept here (the same
        # additions, so bit for bit the field's) and written into its row of theta when
        # the cell is first compacted; `flat` marks the cells whose row is not written
        self.theta_flat = np.zeros(ncells)
        self.flat = np.ones(ncells, dtype=bool)
        self.lam = np.zeros(self.theta.shape + progress_axis(self.rx if self.reacting
                                                             else None))
        self.t_ignition = np.full(ncells, np.nan)
        self.h_chem = np.full(ncells, np.nan)
        self.E_c = np.zeros(ncells)
        self.acc_c = np.zeros(ncells)
        self.acc_p = np.zeros(ncells)
        self.acc_t = np.zeros(ncells)
        self.dT_step = dT_step
        self.dtau_step = dtau_step
        self.T_max = np.full(ncells, s.Ts0)
        self.T_peak = np.full(ncells, s.Ts0)
        self.steps = 0
        self.ledger = 0.0

    def heated_fraction(self, rhos: np.ndarray, E_c: np.ndarray,
                        cap: bool = True) -> np.ndarray:
        """s_h^3 = (rc / r0(rhos))^3, capped at 1 unless ``cap`` is False (the 'mass'
        mapping)."""
        r0 = self.g.R0 * (self.s.rhos0 / rhos) ** (1.0 / 3.0) * (0.5 * self.g.gamma) ** (
            -1.0 / 3.0)
        sh3 = (self.rc0 ** 3 + rhos * r0 ** 3 * E_c / self.PY) / r0 ** 3
        return np.minimum(sh3, 1.0) if cap else sh3

    def add(self, dt: float, dEc: np.ndarray, dTb: np.ndarray, rhos: np.ndarray,
            force: bool = False, t_now: float = 0.0) -> None:
        """Accumulate one hydro step's sources [J/kg, K]; step the cells that are due.

        Each cell sub-cycles on its own: it is stepped when its hot spot would rise by
        more than ``dT_step``, when its accumulated time reaches a tenth of its hot
        spot's conduction time, or when ``force`` (a snapshot).  A cell that has never
        been compacted holds a uniform field, which conduction leaves alone: its
        uniform source is added exactly, without a solve.
        """
        Cv = self.s.Cv
        self.acc_c += dEc / Cv
        self.acc_p += dTb - dEc / Cv
        self.acc_t += dt
        # "never compacted": no compaction energy above E_FLOOR has reached the cell (a
        # floor, not an exact zero, so that round-off dissipation in a bed at rest,
        # ~1e-13 J/kg, does not start a cell's hot-spot sub-cycling early)
        uniform = (self.E_c == 0.0) & (np.abs(self.acc_c) * Cv <= E_FLOOR)
        flat = uniform & self.flat
        if flat.any():
            self.theta_flat[flat] += self.acc_p[flat]
        rows = uniform & ~self.flat         # (a compacted cell whose E_c came back to 0)
        if rows.any():
            self.theta[rows] += self.acc_p[rows, None]
        self.acc_p[uniform] = 0.0
        self.acc_t[uniform] = 0.0
        leaving = self.flat & ~uniform
        if leaving.any():
            self.theta[leaving] = self.theta_flat[leaving, None]
            self.flat[leaving] = False
        nu = np.nonzero(~uniform)[0]
        if nu.size:
            sh3 = self.heated_fraction(rhos[nu], self.E_c[nu] + 0.5 * (self.acc_c[nu] * Cv))
            rise = self.acc_c[nu] / sh3
            tau = self.acc_t[nu] * self.tau_scale
            due = force | (rise > self.dT_step) | (tau > self.dtau_step * sh3 ** (2.0 / 3.0))
            if due.any():
                self._substeps(nu[due], rhos[nu[due]], t_now)
        if force:
            T = self.law.temperature(self.theta).max(axis=1)
            self.T_max = np.where(self.flat, self.law.temperature(self.theta_flat), T)
            self.T_peak = np.maximum(self.T_peak, self.T_max)

    def reacted_max(self) -> np.ndarray:
        """Largest reacted fraction in each cell's sphere [-] (a rate law's ``reacted``)."""
        if not self.reacting:
            return self.lam.max(axis=1)
        return self.rx.rate_law.reacted(self.lam).max(axis=1)

    def reacted_mean(self) -> np.ndarray:
        """The mass-averaged reacted fraction of each cell's sphere [-] (zeros when
        inert): the part of the cell's solid its hot spot has reacted."""
        if not self.reacting:
            return np.zeros(self.T_max.shape)
        return self.model.average(self.rx.rate_law.reacted(self.lam))

    def fields(self) -> np.ndarray:
        """The enthalpy fields of all cells, (ncells, nodes) [K] (uniform rows written)."""
        theta = self.theta.copy()
        theta[self.flat] = self.theta_flat[self.flat, None]
        return theta

    def _substeps(self, idx: np.ndarray, rhos: np.ndarray, t_now: float) -> None:
        """Advance the due cells ``idx`` (solid density ``rhos`` [kg/m3]), each in the
        sub-steps the module docstring describes."""
        Cv = self.s.Cv
        E0 = self.E_c[idx]
        dE = self.acc_c[idx] * Cv
        a = self.heated_fraction(rhos, E0, cap=False)
        b = self.heated_fraction(rhos, E0 + dE, cap=False)
        grow = np.where((b > a) & (a > 0.0), b / np.where(a > 0.0, a, 1.0), 1.0)
        n_sh = np.ceil(np.log(grow) / np.log(SH_GROWTH) - 1e-9)
        n = np.clip(n_sh, 1, MAX_SUBSTEPS).astype(np.int64)
        # sub-step k covers the fractions x_k .. x_k+1 of the sources: equal steps of
        # ln s_h^3 (s_h^3 is linear in E_c), equal steps where it does not grow
        acc = [self.acc_c[idx].copy(), self.acc_p[idx].copy(), self.acc_t[idx].copy()]
        t_start = t_now - acc[2]
        geo = grow > 1.0

        def x(k):
            f = np.minimum(k / n, 1.0)
            g = (np.power(grow, f) - 1.0) / np.where(geo, grow - 1.0, 1.0)
            return np.where(geo, g, f)

        for k in range(int(n.max())):
            on = n > k
            j = idx[on]
            x0, x1 = x(k)[on], x(k + 1)[on]
            w = x1 - x0
            self.acc_c[j], self.acc_p[j], self.acc_t[j] = (v[on] * w for v in acc)
            # the logarithmic mean of s_h^3 over the sub-step: 1 / it is the mean of
            # 1 / s_h^3 over E_c (exact for the hot spot's centre, s_h^3 linear in E_c)
            s0 = self.heated_fraction(rhos[on], E0[on] + x0 * dE[on], cap=False)
            s1 = self.heated_fraction(rhos[on], E0[on] + x1 * dE[on], cap=False)
            lm = np.where(s1 > s0, (s1 - s0) / np.log(np.where(s1 > s0, s1 / s0, 2.0)), s0)
            sh = np.minimum(lm, 1.0)
            self._step(j, sh, t_start[on] + x1 * acc[2][on], rhos[on])

    def _step(self, idx: np.ndarray, sh3: np.ndarray, t_now: float | np.ndarray = 0.0,
              rhos: np.ndarray | None = None) -> None:
        """One grain step of the cells ``idx`` (heated fractions ``sh3``, theirs), which
        ends at ``t_now`` [s] (one time, or one per cell); ``rhos`` their solid density
        [kg/m3], from which a pressure-dependent rate law takes the solid pressure."""
        Cv = self.s.Cv
        prof = self.model.deposit_profile(np.cbrt(sh3))
        src = self.acc_c[idx, None] * prof + self.acc_p[idx, None]
        theta = self.theta[idx] + 0.5 * src
        dtau = self.acc_t[idx] * self.tau_scale
        burning = self.reacting & np.isnan(self.t_ignition[idx])
        if burning.any():
            # cells that have not ignited react; an ignited cell's chemistry stops at its
            # ignition (the inert bulk cannot follow the burn; its temperatures after
            # ignition are conduction only and mean nothing physical)
            b = np.nonzero(burning)[0]
            h0 = self.h_chem[idx[b]]
            P = None
            if self.rx.rate_law.pressure_dependent:
                # the cell's solid pressure at mid-step: the EOS at its density and its
                # bulk temperature, the sphere's mean less the heat its reaction set
                # free (the ledger)
                rel = self.rx.q * self.model.energy(self.rx.rate_law.released(
                    self.lam[idx[b]]))
                P = self.s.pressure(rhos[b], self.s.Ts0 + self.model.energy(theta[b]) - rel)
            theta_b, lam, info = react(self.model, theta[b], self.lam[idx[b]], dtau[b],
                                       1.0 / self.tau_scale, self.law, self.rx, self.scheme,
                                       where=f" at t = {np.max(t_now):.4g} s",
                                       h0=np.where(np.isfinite(h0), h0, dtau[b]), stop=True,
                                       pressure=P)
            self.lam[idx[b]] = lam
            self.h_chem[idx[b]] = info.h_last
            new = np.isfinite(info.cross)
            start = np.broadcast_to(t_now, idx.shape)[b] - self.acc_t[idx[b]]
            self.t_ignition[idx[b[new]]] = start[new] + info.cross[new] * \
                self.acc_t[idx[b[new]]]
            rest = dtau[b] * (1.0 - info.done)
            if new.any():
                theta_b[new], _ = self.model.step(theta_b[new], rest[new], self.law, self.scheme)
            theta[b] = theta_b
        if (~burning).any():
            i = np.nonzero(~burning)[0]
            theta[i], _ = self.model.step(theta[i], dtau[i], self.law, self.scheme)
        theta += 0.5 * src
        self.theta[idx] = theta
        self.E_c[idx] += self.acc_c[idx] * Cv
        self.acc_c[idx] = 0.0
        self.acc_p[idx] = 0.0
        self.acc_t[idx] = 0.0
        self.steps += 1
        Tmax = self.law.temperature(theta).max(axis=1)
        self.T_max[idx] = Tmax
        self.T_peak[idx] = np.maximum(self.T_peak[idx], Tmax)

    def ledger_error(self, T_bulk: np.ndarray) -> float:
        """Largest relative difference, over the cells, between the sphere-averaged grain
        enthalpy and the bulk thermal energy (both in kelvin units) [-].

        It closes by construction of the sources (each sphere is fed its cell's
        compaction and compression increments, which sum to the bulk's thermal energy),
        so it checks the grain solver's conservation (exact for the FE model), not the
        coupling; the independent check is that developed parcels peak at the steady
        wave's hot-spot temperature (tests/test_transient.py).
        """
        eb = T_bulk - self.s.Ts0
        eg = self.model.energy(self.fields()) + self.acc_c + self.acc_p
        if self.reacting:
            eg = eg - self.rx.q * self.model.energy(self.rx.rate_law.released(self.lam))
        scale = max(float(np.max(np.abs(eb))), 1e-300)
        return float(np.max(np.abs(eg - eb)) / scale)


def bed_ignition_times(t_class: np.ndarray, mass_fractions: np.ndarray,
                       fraction: float | None) -> np.ndarray:
    """Each parcel's ignition time [s] as a bed of size classes (NaN if it did not).

    ``t_class`` (classes, ncells): the classes' ignition times.  With ``fraction`` None
    the parcel ignites with its first class; else when the mass fraction of its ignited
    classes (in the order they ignite) first reaches ``fraction``.
    """
    if fraction is None:
        with np.errstate(all="ignore"):
            out = np.full(t_class.shape[1], np.nan)
            lit = np.isfinite(t_class).any(axis=0)
            out[lit] = np.nanmin(t_class[:, lit], axis=0)
        return out
    order = np.argsort(np.where(np.isfinite(t_class), t_class, np.inf), axis=0)
    ts = np.take_along_axis(t_class, order, axis=0)
    w = np.asarray(mass_fractions)[order]
    cum = np.cumsum(np.where(np.isfinite(ts), w, 0.0), axis=0)
    reach = cum >= fraction * (1.0 - 1e-12)
    first = np.argmax(reach, axis=0)
    out = np.take_along_axis(ts, first[None, :], axis=0)[0]
    return np.where(reach.any(axis=0), out, np.nan)


class ClassHotspots:
    """The grain spheres of a bed of several grain sizes: one :class:`CellHotspots` per
    size class (``material.grain.R0`` a :class:`~femhotspot.material.sizes.GrainSizes`).

    Every class sees its parcel's history; class i receives f_i times the parcel's
    compaction dissipation (the partition's factors,
    :meth:`GrainSizes.energy_factors`; the rest of the parcel's thermal energy change
    is shared equally), so a class with f_i = 1 is bit for bit the single-size run of
    its radius.  The bed's view of a parcel: ``T_max`` and ``T_peak`` of its hottest
    class, ``t_ignition`` by the distribution's ignition rule
    (:func:`bed_ignition_times`).
    """

    def __init__(self, ncells: int, material: Material, *args, **kwargs):
        sizes = material.grain.sizes
        self.sizes = sizes
        self.factors = sizes.energy_factors()
        self.parts = [CellHotspots(ncells, material.replace(grain=material.grain.size_class(i)),
                                   *args, **kwargs) for i in range(sizes.classes)]
        first = self.parts[0]
        self.model, self.reacting, self.s = first.model, first.reacting, first.s
        if self.reacting:
            self.rx = first.rx

    def add(self, dt: float, dEc: np.ndarray, dTb: np.ndarray, rhos: np.ndarray,
            force: bool = False, t_now: float = 0.0) -> None:
        """:meth:`CellHotspots.add` for every class, with its share of dEc [J/kg]."""
        Cv = self.s.Cv
        for f, part in zip(self.factors, self.parts):
            if f == 1.0:
                part.add(dt, dEc, dTb, rhos, force, t_now)
            else:
                part.add(dt, f * dEc, dTb + (f - 1.0) * dEc / Cv, rhos, force, t_now)

    @property
    def T_max(self) -> np.ndarray:
        return np.max([p.T_max for p in self.parts], axis=0)

    @property
    def T_peak(self) -> np.ndarray:
        return np.max([p.T_peak for p in self.parts], axis=0)

    @property
    def steps(self) -> int:
        return sum(p.steps for p in self.parts)

    @property
    def class_t_ignition(self) -> np.ndarray:
        return np.array([p.t_ignition for p in self.parts])

    @property
    def t_ignition(self) -> np.ndarray:
        return bed_ignition_times(self.class_t_ignition, np.asarray(self.sizes.mass_fractions),
                                  self.sizes.ignition_fraction)

    def reacted_mean(self) -> np.ndarray:
        """The reacted part of each parcel's solid [-]: the classes' mass-averaged
        reacted fractions weighted by their mass fractions."""
        return sum(f * p.reacted_mean() for f, p in zip(self.sizes.mass_fractions,
                                                        self.parts))

    def reacted_max(self) -> np.ndarray:
        """Largest reacted fraction in each parcel's spheres, over the classes [-]."""
        return np.max([p.reacted_max() for p in self.parts], axis=0)

    def ledger_error(self, T_bulk: np.ndarray) -> float:
        """The largest class ledger (:meth:`CellHotspots.ledger_error`), each against
        its own thermal energy (the bulk's plus (f_i - 1) times the parcel's compaction
        dissipation)."""
        Cv = self.s.Cv
        errs = []
        for f, p in zip(self.factors, self.parts):
            extra = 0.0 if f == 1.0 else (f - 1.0) / f * (p.E_c / Cv + p.acc_c)
            errs.append(p.ledger_error(T_bulk + extra))
        return max(errs)
