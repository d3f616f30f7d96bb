"""Operator-split march of the grain model along the wave, and the energy ledger.

The bulk wave is one-way coupled to the grains (nothing reaches back upstream), so it
is integrated first with SciPy and each xi step of the march *advances the bulk* by
evaluating SciPy's continuous extension (dense output) at the step's end.  Over the
step [xi_k, xi_k+1] the bulk deposits, per unit mass,

    dE_c = E_c(xi_k+1) - E_c(xi_k)                         compaction dissipation
    dE_p = Cv (T_bulk(xi_k+1) - T_bulk(xi_k)) - dE_c        thermal compression heating

(dE_p is the isentropic compression heat: the bulk-wave tests check it against its own
quadrature Cv T Gamma drhos/rhos to the ODE tolerance; taking it as the difference makes
the grain receive exactly the bulk's thermal energy).  The compaction heat goes
uniformly into s < s_h, s_h^3 = (rc/r0(xi))^3 taken at the step midpoint in E_c (rc^3
is linear in E_c; ``hotspot.mapping = "head"`` uses the listing's rc/r0(0) instead, see
:func:`heated_fraction`), with density 1 / s_h^3; the compression heat goes uniformly into the
whole sphere.  Then the grain conducts over the material time of the step,
dt = dxi / v, i.e. dtau = alpha dt / r0^2 with alpha = k / (rho_g Cv):

* ``lie``:    source (whole step), then conduction over dtau;
* ``strang``: half the source, conduction over dtau, the other half (second order).

Step sizes adapt to the source: starting from the bulk solver's own steps, a step is
split until the compaction heat it adds at the hot spot, dE_c / (Cv s_h^3), is below
``dT_step`` kelvin, its diffusion time is below 0.1 s_h^2 (a tenth of the hot spot's
own conduction time) and s_h^3 grows by less than 5 %; ``HotspotNumerics.refine``
then splits every step uniformly (for time-convergence studies).

The energy ledger compares, after every step, the sphere-averaged grain enthalpy
(3 / r0^3) integral r^2 H dr with the bulk thermal energy Cv (T_bulk - Ts0), both per
unit mass; its largest relative error is kept and an
:class:`~femhotspot.errors.EnergyLedgerWarning` is raised above
``HotspotNumerics.ledger_warn``.

Choices: the localization sphere keeps its head radius r0 and the solid density of the
head (rho_g, the post-shock density of a supersonic wave), as in the thesis; the grains
start at the bulk temperature of the head (post-shock for a supersonic wave).
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..config import HotspotNumerics
from ..errors import EnergyLedgerWarning, InputError, NumericalError, RefinementWarning
from ..grain import Enthalpy, RadialModel, build
from ..grain.enthalpy import lindemann_tm
from ..grain.reaction import (
    RateLaw,
    Reaction,
    march_threshold,
    progress_axis,
    react,
    react_backend,
    with_rate_law,
)
from ..material.localization import geometry
from .bulk import BulkSolution

__all__ = ["march", "GrainMarch", "march_grid", "heated_fraction"]

CHUNK = 256


@dataclass
class GrainMarch:
    """What :func:`march` returns: result arrays (for WaveResult) and diagnostics."""

    arrays: dict[str, np.ndarray]
    info: dict[str, Any] = field(default_factory=dict)


def _quantities(sol: BulkSolution, xi: np.ndarray, rc0: float | None = None
                ) -> dict[str, np.ndarray]:
    th = sol.thermal(xi)
    geo = geometry(sol.scales.phi0, sol.scales.D, th["rhos"], th["u"], th["E_c"],
                   sol.material, rc0=rc0)
    th["strain"] = geo["plastic_strain"]
    th["r0"] = geo["r0"]
    th["rc"] = geo["rc"]
    return th


def heated_fraction(q: dict[str, np.ndarray], r0_head: float, mapping: str) -> np.ndarray:
    """(s_h)^3 at the march stations: the heated share of the grain model's sphere.

    ``"mass"``: (rc / r0(xi))^3, the hot spot's share of the sphere's mass (the model's
    sphere keeps the head radius and density, so mass fractions are what it can
    represent).  ``"head"``: (rc / r0(0))^3, the listing's ``rnotgran = rnot(i)``.
    Both are capped at 1.
    """
    if mapping == "mass":
        return q["strain"]
    if mapping == "head":
        return np.minimum((q["rc"] / r0_head) ** 3, 1.0)
    raise InputError(f"hotspot.mapping = {mapping!r}; use 'mass' or 'head'")


def _split(xi: np.ndarray, nsub: np.ndarray) -> np.ndarray:
    """``xi`` with step k split into nsub[k] equal parts: a + (b - a) j / m for
    j = 1..m, the points of the loop it replaces to the bit, without a Python loop."""
    seg = np.repeat(np.arange(nsub.size), nsub)
    j = np.arange(seg.size) - np.repeat(np.cumsum(nsub) - nsub, nsub) + 1
    a = xi[seg]
    return np.concatenate([xi[:1], a + (xi[seg + 1] - a) * j / nsub[seg]])


def march_grid(sol: BulkSolution, hs: HotspotNumerics, tau_scale: float,
               r0_head: float, rc0: float) -> tuple[np.ndarray, dict[str, np.ndarray], bool]:
    """The xi stations of the march [m], the bulk quantities there, and whether every
    step met the criteria.

    Starts from the bulk solver's output points and splits steps until every step meets
    the three criteria of the module docstring (at most ``hs.refine_passes`` passes).
    """
    Cv = sol.material.solid.Cv
    mapping = hs.heated_fraction
    xi = sol.xi.copy()
    xi[0] = 0.0
    met = False
    for _ in range(hs.refine_passes):
        q = _quantities(sol, xi, rc0)
        p = heated_fraction(q, r0_head, mapping)
        q["s_h3"] = p
        pmid = 0.5 * (p[1:] + p[:-1])
        dT_hot = np.diff(q["E_c"]) / (Cv * pmid)
        dtau = np.diff(q["t"]) * tau_scale
        growth = np.abs(np.diff(p)) / pmid
        need = np.maximum.reduce([
            dT_hot / hs.dT_step,
            dtau / (hs.diffusion_fraction * pmid ** (2.0 / 3.0)),
            growth / hs.growth_limit,
            np.ones_like(pmid)])
        nsub = np.ceil(need - 1e-9).astype(int)
        if np.all(nsub <= 1):
            met = True
            break
        if nsub.sum() > hs.max_steps:
            raise InputError(f"the grain march would need {nsub.sum()} steps (> "
                             f"hotspot.max_steps = {hs.max_steps});"
                             " raise hotspot.dT_step")
        xi = _split(xi, nsub)
    else:
        q = _quantities(sol, xi, rc0)
        q["s_h3"] = heated_fraction(q, r0_head, mapping)
    if hs.refine > 1:
        xi = _split(xi, np.full(xi.size - 1, int(hs.refine)))
        q = _quantities(sol, xi, rc0)
        q["s_h3"] = heated_fraction(q, r0_head, mapping)
    return xi, q, met


def march(sol: BulkSolution, hs: HotspotNumerics, progress: bool = False,
          model: RadialModel | None = None, stacklevel: int = 2,
          backend: str = "auto", keep: tuple = (),
          rate_law: RateLaw | None = None) -> GrainMarch:
    """March the grain model along the bulk wave.

    Parameters
    ----------
    sol : BulkSolution
        The integrated bulk wave.
    hs : HotspotNumerics
        Grain-model settings (model, element, nr, mesh, melting, splitting, scheme, ...).
    progress : bool
        Show a tqdm progress bar.
    model : RadialModel, optional
        A prebuilt radial discretization (default: built from ``hs``).
    stacklevel : int
        Stack level of the ledger warning (to point at the caller's code).
    backend : {"auto", "numba", "numpy"}
        ``"auto"`` runs the inert march (FE P1/P2, finite differences) in the compiled
        kernel of :mod:`femhotspot.grain._kernel` when numba is installed, and each
        reacting step in the compiled reacting kernel (:func:`~femhotspot.grain.reaction.
        react`); a Lindemann Tm or a Cv(T) march runs the inert steps with numpy.  The
        paths agree to round-off (tests/test_grain_kernel.py).
    keep : tuple of float
        Positions [m] whose grain profile is stored whatever ``hotspot.n_store`` (the
        station of the march nearest each): the junction of a two-wave structure.
    rate_law : RateLaw, optional
        A decomposition law of one's own (:class:`femhotspot.grain.reaction.RateLaw`,
        one progress variable or several) in place of the kinetics' Arrhenius law; the
        heat of reaction stays the kinetics' Q, which must not be inert.  Its steps
        run on numpy; ``reacted`` and ``reacted_max`` are the law's ``reacted``, the
        ledger counts its ``released`` heat.

    Returns
    -------
    GrainMarch
    """
    t0 = time.perf_counter()
    mat = sol.material
    s, g = mat.solid, mat.grain
    if model is None:
        model = build(hs.model, hs.nr, hs.element, hs.mesh, hs.grading, hs.variant)
    law = Enthalpy(Ts0=s.Ts0, Cv=s.Cv, Tm=g.Tm, qm=g.qm, melting=hs.melting,
                   heat_capacity=hs.heat_capacity)
    head = _quantities(sol, np.array([0.0]))
    rho_g = float(head["rhos"][0])
    r0_g = float(head["r0"][0])
    rc0 = float(head["rc"][0])
    alpha = g.k / (rho_g * s.Cv)
    tau_scale = alpha / r0_g ** 2
    xi, q, met = march_grid(sol, hs, tau_scale, r0_g, rc0)
    retries0 = model.retries
    if not met:
        warnings.warn(RefinementWarning(
            f"the grain march stopped refining after {hs.refine_passes} passes with some "
            f"steps above its criteria (hotspot.dT_step = {hs.dT_step:g} K, diffusion "
            f"fraction {hs.diffusion_fraction}, growth {hs.growth_limit}); lower dT_step or "
            "raise hotspot.refine_passes"), stacklevel=stacklevel)
    src = _sources(sol, hs, q, rho_g, tau_scale)
    kin = mat.kinetics
    rx = None
    if not kin.inert:
        # the reacting solve needs a lumped mass (see RadialModel.lumped); the inert
        # march keeps the consistent one, so inert results are unchanged
        model = model.lumped()
        rx = Reaction.from_kinetics(kin, s.Cv, hs.chem_dlnk, hs.chem_dreacted, hs.ignition,
                                    march_threshold(hs.ignition, hs.ignition_threshold))
    if rate_law is not None:
        rx = with_rate_law(rx, rate_law)
    # the melting law of each step (its mean solid density) and of each station
    Tm_st = None
    if hs.melting and hs.melting_law == "lindemann":
        Tm_st = lindemann_tm(g.Tm, q["rhos"], s.rhos0, s.gov)
    chem = _ChemLog(rx is not None, sol.t_reference, sol.xi_reference)
    run = _March(model, law, rx, hs, xi, q, src, keep, Tm_st, backend, progress)
    run.steps(chem, tau_scale, r0_g)
    law = run.law
    dwell = None
    if rx is not None and hs.dwell > 0 and not chem.ignited:
        if Tm_st is not None:
            law = dataclasses.replace(law, Tm=float(Tm_st[-1]))      # the end state's
        run.theta, run.lam, dwell = _dwell(model, run.theta, run.lam, hs, law, rx, tau_scale,
                                           float(q["t"][-1]), float(run.xi[-1]), chem, r0_g,
                                           src["E_bulk"][-1], backend,
                                           pressure=float(q["Ps"][-1]))
    errmax = float(run.err.max()) if dwell is None else max(
        float(run.err.max()), float(dwell["dwell_energy_error"].max()))
    _ledger_warning(model, hs, errmax, stacklevel)
    arrays = run.arrays(law, Tm_st, r0_g, dwell)
    info = {"grain_model": hs.model, "element": hs.element if hs.model == "fem" else "FD",
            "nr": int(model.ncells),
            "mesh": hs.mesh, "melting": hs.melting, "splitting": hs.splitting,
            "scheme": hs.scheme, "steps": int(run.nsteps), "nonlinear_iterations": int(run.iters),
            "r0_grain": r0_g, "rho_grain": rho_g, "alpha": alpha,
            "tau_total": float(src["dtau"].sum()), "grain_seconds": time.perf_counter() - t0,
            "ndofs": int(model.s.size), "mapping": hs.heated_fraction,
            "refinement_met": bool(met), "step_retries": int(model.retries - retries0),
            "ledger_error_max": errmax, "kinetics": kin.name,
            "melting_law": hs.melting_law if hs.melting else "none",
            "heat_capacity": hs.heat_capacity,
            "Tm_max": float(g.Tm if Tm_st is None else Tm_st.max()),
            "grain_backend": (react_backend(model, law, hs.scheme, backend, rx.law)
                              if rx is not None
                              else "numpy" if run.kern is None else "numba")}
    if rx is not None:
        info.update(chem.summary(run.lam_max, dwell))
        info.update({"dwell": hs.dwell, "lumped_mass": True,
                     "ignition_criterion": rx.criterion, "ignition_threshold": rx.threshold,
                     # the law an object gave, as it prints (the kinetics' own: None)
                     "rate_law": None if rx.law is None else repr(rx.law)})
    if not math.isfinite(errmax):
        raise NumericalError("the energy ledger is not finite")
    return GrainMarch(arrays=arrays, info=info)


def _sources(sol: BulkSolution, hs: HotspotNumerics, q: dict, rho_g: float,
             tau_scale: float) -> dict[str, np.ndarray]:
    """The grain march's per-step sources, in kelvin units: ``dEc`` (compaction
    dissipation, deposited in the hot spot), ``dEp`` (the rest of the thermal energy,
    uniform), ``dtau`` (diffusion time), ``s_h`` (heated radius over r0, mid-step) and
    per station ``E_bulk`` (the bulk thermal energy over Cv, the ledger's reference)."""
    s = sol.material.solid
    Cv = s.Cv
    dEc = np.diff(q["E_c"]) / Cv                       # [K]
    dEp = np.diff(q["T_bulk"]) - dEc                   # [K], the rest of the thermal energy
    if hs.variant == "listing":
        # The listing's sources: the whole compressive work Ps drhos/rhos^2 (trapezoidal
        # in rhos) instead of its thermal part, and for a supersonic wave both sources
        # divided by the post-shock density ratio (coeff2 = 1/rhos_init).
        f = q["Ps"] / q["rhos"] ** 2
        dEp = 0.5 * (f[1:] + f[:-1]) * np.diff(q["rhos"]) / Cv
        ratio = s.rhos0 / rho_g
        dEc, dEp = dEc * ratio, dEp * ratio
    return {"dEc": dEc, "dEp": dEp, "dtau": np.diff(q["t"]) * tau_scale,
            "s_h": np.cbrt(0.5 * (q["s_h3"][1:] + q["s_h3"][:-1])),
            "E_bulk": q["T_bulk"] - s.Ts0}


def _ledger_warning(model: RadialModel, hs: HotspotNumerics, errmax: float,
                    stacklevel: int) -> None:
    """Warn when the grain energy departs from the bulk thermal energy (``stacklevel``
    as :func:`march`'s, which calls this)."""
    limit, key = ((hs.ledger_warn_fd, "ledger_warn_fd") if hs.model == "fd"
                  else (hs.ledger_warn, "ledger_warn"))
    if errmax > limit:
        why = (" (finite differences: their Laplacian conserves a different weighting than "
               "the sphere integral, an O(h^2) drift; refine nr; see grain/fd.py)"
               if hs.model == "fd" and hs.variant == "corrected" else "")
        warnings.warn(EnergyLedgerWarning(
            f"{model.name}: the grain energy departs from the bulk thermal energy by up to "
            f"{errmax:.3e} (relative) > hotspot.{key} = {limit:g}{why}"),
            stacklevel=stacklevel + 1)


class _March:
    """The step loop of :func:`march` and what it records (per station, truncated at
    ignition when the march stops there).

    Steps run in stretches of the compiled inert kernel where it applies, else one at
    a time (the reacting grain, a Lindemann Tm, a Cv(T), a stage the kernel returned);
    the records per station: the hottest node ``T_max``, the liquid fraction
    ``lam_avg``, the ledger error ``err``, the largest reacted fraction ``lam_max``,
    and the fields at the stored stations (``stored``, ``stored_l``) and at the
    hottest state.
    """

    def __init__(self, model, law, rx, hs, xi, q, src, keep, Tm_st, backend, progress):
        self.model, self.law, self.rx, self.hs = model, law, rx, hs
        self.xi, self.q, self.src = xi, q, src
        self.nsteps = xi.size - 1
        self.backend, self.progress = backend, progress
        self.Tm_st = Tm_st
        self.step_laws = None
        if Tm_st is not None:
            self.step_laws = [dataclasses.replace(law, Tm=float(0.5 * (a + b)))
                              for a, b in zip(Tm_st[:-1], Tm_st[1:])]
        # the grain starts with the bulk's thermal *energy* (theta = H / Cv in the bulk's Cv),
        # not its temperature: with a Cv(T) the two differ and the ledger is in energy
        self.theta = np.full(model.s.size, float(q["T_bulk"][0] - law.Ts0))
        self.lam = np.zeros(self.theta.shape + progress_axis(rx))
        n = self.nsteps
        n_store = min(hs.n_store, n + 1)
        self.store_at = np.unique(np.concatenate([
            np.linspace(0, n, n_store).round().astype(int),
            np.array([int(np.argmin(np.abs(xi - x))) for x in keep], int)]))
        self.store_set = set(self.store_at.tolist())
        self.stored = {0: self.theta.copy()}
        self.stored_l = {0: self._reacted(self.lam)}
        self.T_max = np.empty(n + 1)
        self.lam_avg = np.empty(n + 1)
        self.err = np.empty(n + 1)
        self.T_max[0] = float(law.temperature(self.theta).max())
        self.lam_avg[0] = model.average(law.liquid_fraction(self.theta))
        self.err[0] = 0.0
        self.lam_max = np.zeros(n + 1)
        self.best_T = np.array([self.T_max[0]])
        self.best_theta, self.best_lam, self.best_k = (self.theta.copy(),
                                                       self._reacted(self.lam), 0)
        self.iters = 0
        self.kern = _march_kernel(model, rx is not None, backend, Tm_st is not None,
                                  law.heat_capacity is not None)

    def steps(self, chem: _ChemLog, tau_scale: float, r0_g: float) -> None:
        """Run the march (to the end, or to the reacting grain's ignition)."""
        hs, model, src, xi = self.hs, self.model, self.src, self.xi
        nsteps = self.nsteps
        bar = None
        if self.progress:
            from tqdm import tqdm

            # shown only if the march takes longer than a second
            bar = tqdm(total=nsteps, desc=f"grain {model.name}", unit="step", leave=False,
                       delay=1.0)
        kern = self.kern
        if kern is not None:
            # rows of k_stored receive the stored fields the kernel computes
            slot = np.full(nsteps + 1, -1, np.int64)
            slot[self.store_at] = np.arange(self.store_at.size)
            k_stored = np.zeros((self.store_at.size, self.theta.size))
            k_filled = np.zeros(self.store_at.size, bool)
            args = (src["dEc"], src["dEp"], src["dtau"], src["E_bulk"], model.M.ab,
                    model.K.ab, model.weights, hs.splitting == "strang",
                    hs.scheme == "trbdf2", self.law.melting, self.law.Ts0,
                    self.law.theta_melt, self.law.latent, hs.nonlinear_tol, slot, k_stored,
                    self.T_max, self.lam_avg, self.err, self.best_T, self.best_theta)
        # deposit profiles in batched chunks (one vectorised call per CHUNK steps, bounded
        # memory CHUNK x ndofs)
        chunk, chunk_at = None, -CHUNK
        h0 = None
        deadline = time.monotonic() + hs.max_seconds
        k = 0
        while k < nsteps:
            if (kern is not None or k % 64 == 0) and time.monotonic() > deadline:
                raise NumericalError(
                    f"the grain march stopped at its wall-time budget (hotspot.max_seconds = "
                    f"{hs.max_seconds:g} s) at xi = {xi[k]:.6g} m, step {k} of {nsteps}; "
                    "raise it, or use a coarser hotspot.nr")
            if k >= chunk_at + CHUNK:
                chunk_at = k
                chunk = model.deposit_profile(np.minimum(src["s_h"][k:k + CHUNK], 1.0))
            if kern is not None:
                stop = min(chunk_at + CHUNK, nsteps)
                code, kk, it, bk = kern.march_inert(self.theta, k, stop, chunk, chunk_at, *args)
                self.iters += it
                k_filled |= (self.store_at > k) & (self.store_at <= kk)
                if bk >= 0:
                    self.best_k = bk
                if bar is not None:
                    bar.update(kk - k)
                k = kk
                if code == kern.OK:
                    continue
                # a stage that did not converge: the numpy step below retries it
            h0 = self._step(k, chunk[k - chunk_at], chem, h0, tau_scale, r0_g)
            if kern is not None and self.best_k == k + 1:
                args[-1][:] = self.theta
            if bar is not None:
                bar.update(1)
            k += 1
            if chem.ignited:
                # after ignition the inert bulk no longer describes the bed: stop here
                self.stored[k], self.stored_l[k] = self.theta.copy(), self._reacted(self.lam)
                self.nsteps_done = k
                break
        else:
            self.nsteps_done = nsteps
        if bar is not None:
            bar.close()
        if kern is not None:
            for i, row in zip(self.store_at, range(self.store_at.size)):
                if k_filled[row] and i not in self.stored:
                    self.stored[i] = k_stored[row].copy()
                    self.stored_l[i] = np.zeros_like(self.theta)
            self.best_theta = args[-1]
        if not np.all(np.isfinite(self.theta)):
            raise NumericalError("the grain temperature became non-finite during the march")
        self.stored[self.best_k] = self.best_theta
        self.stored_l[self.best_k] = self.best_lam
        n1 = self.nsteps_done + 1
        self.xi, self.T_max, self.lam_avg, self.err, self.lam_max = (a[:n1] for a in (
            self.xi, self.T_max, self.lam_avg, self.err, self.lam_max))

    def _reacted(self, lam: np.ndarray) -> np.ndarray:
        """The reacted-fraction profile recorded for ``lam`` (a copy)."""
        if self.rx is None or self.rx.law is None:
            return lam.copy()
        return np.array(self.rx.law.reacted(lam), dtype=float)

    def _step(self, k, profile, chem, h0, tau_scale, r0_g):
        """One numpy step k -> k + 1 (sources, conduction and melting, the reaction);
        returns the reaction's next first sub-step."""
        hs, model, src, q, rx = self.hs, self.model, self.src, self.q, self.rx
        xi, nsteps = self.xi, self.nsteps
        strang = hs.splitting == "strang"
        s = src["dEc"][k] * profile + src["dEp"][k]
        where = f" at xi = {xi[k + 1]:.6g} m (step {k + 1} of {nsteps})"
        if self.step_laws is not None:
            self.law = self.step_laws[k]
        law = self.law
        theta = self.theta + (0.5 * s if strang else s)
        if rx is not None:
            theta, self.lam, rinfo = react(model, theta, self.lam, src["dtau"][k], 1.0 / tau_scale,
                                           law, rx, hs.scheme, hs.nonlinear_tol, where, h0,
                                           stop=True, backend=self.backend,
                                           pressure=0.5 * (q["Ps"][k] + q["Ps"][k + 1]))
            h0 = rinfo.h_last
            it = rinfo.iterations
            chem.add(rinfo, q["t"][k], q["t"][k + 1], xi[k], xi[k + 1], model.s * r0_g)
        else:
            theta, it = model.step(theta, src["dtau"][k], law, hs.scheme, hs.nonlinear_tol, where)
        if strang:
            theta = theta + 0.5 * s
        self.theta = theta
        self.iters += it
        tm = float(law.temperature(theta).max())
        self.T_max[k + 1] = tm
        self.lam_avg[k + 1] = model.average(law.liquid_fraction(theta))
        eb = src["E_bulk"][k + 1]
        released = chem.q_energy(model, self.lam, rx) if rx is not None else 0.0
        self.err[k + 1] = abs(model.energy(theta) - released - eb) / max(abs(eb), 1e-300)
        self.lam_max[k + 1] = float(self._reacted(self.lam).max())
        if tm > self.best_T[0]:
            self.best_T[0] = tm
            self.best_k = k + 1
            self.best_theta, self.best_lam = theta.copy(), self._reacted(self.lam)
        if k + 1 in self.store_set:
            self.stored[k + 1] = theta.copy()
            self.stored_l[k + 1] = self._reacted(self.lam)
        return h0

    def arrays(self, law, Tm_st, r0_g, dwell) -> dict[str, np.ndarray]:
        """The march's output arrays (GrainMarch.arrays)."""
        model = self.model
        xi, T_max, lam_avg, err, lam_max = (self.xi, self.T_max, self.lam_avg, self.err,
                                            self.lam_max)
        idx = np.array(sorted(self.stored))
        U = np.array([self.stored[i] for i in idx])
        L = np.array([self.stored_l[i] for i in idx])
        if Tm_st is not None:
            law = dataclasses.replace(law, Tm=Tm_st[idx][:, None])      # per stored station
        arrays = {
            "grain_xi": xi[idx], "grain_r": model.s * r0_g,
            "T": law.temperature(U), "H": law.H(U), "liquid_fraction": law.liquid_fraction(U),
            "grain_energy_error": err[idx],
            "march_xi": xi, "march_T_max": T_max, "march_liquid_fraction": lam_avg,
            "march_energy_error": err,
        }
        if self.rx is not None:
            arrays["reacted"] = L
            arrays["march_reacted_max"] = lam_max
            if dwell is not None:
                arrays.update(dwell)
        return arrays


def _march_kernel(model: RadialModel, reacting: bool, backend: str,
                  lindemann: bool = False, cv_of_t: bool = False):
    """The compiled march module if ``backend`` asks for it and it applies, else None.

    The kernel covers the thesis' enthalpy law (constant Cv and Tm); a Lindemann Tm or
    a Cv(T) march runs on numpy.
    """
    from .._jit import use_numba

    if reacting:
        # the reacting step is compiled inside react() (grain/reaction.py), which
        # applies ``backend`` itself; the step loop stays in Python
        return None
    fits = model.M.bw == model.K.bw <= 2 and not lindemann and not cv_of_t
    extra = (" with a Lindemann melting law" if lindemann
             else " with a Cv(T) (hotspot.heat_capacity)" if cv_of_t else "")
    if not use_numba(backend, fits, f"runs only the inert march of a banded grain model "
                     f"(FE P1/P2, FD) with constant Cv and Tm, not {model.name}{extra}"):
        return None
    from ..grain import _kernel

    return _kernel


class _ChemLog:
    """Where and when the march first met the ignition criterion (``hotspot.ignition``).

    Times and positions are kept since the head; :meth:`summary` reports them from the
    wave's reference point (``t_ref`` [s], ``xi_ref`` [m] after the head), which does not
    depend on the head perturbation, and since the head as ``*_from_head``.
    """

    def __init__(self, reacting: bool, t_ref: float = 0.0, xi_ref: float = 0.0):
        self.reacting = reacting
        self.t_ref, self.xi_ref = float(t_ref), float(xi_ref)
        self.ignited = False
        self.t = self.xi = self.r = None
        self.substeps = self.rejected = self.forced = self.burnt = 0
        self.where = "zone"

    def add(self, info, t0, t1, xi0, xi1, r, where="zone"):
        self.substeps += info.substeps
        self.rejected += info.rejected
        self.forced += info.forced
        self.burnt += info.burnt
        c = float(np.atleast_1d(info.cross)[0])
        if not self.ignited and np.isfinite(c):
            self.ignited = True
            self.t = float(t0 + c * (t1 - t0))
            self.xi = float(xi0 + c * (xi1 - xi0))
            self.r = float(r[int(np.atleast_1d(info.cross_node)[0])])
            self.where = where

    @staticmethod
    def q_energy(model, lam, rx) -> float:
        """Heat released so far, sphere average, in kelvin units [K]."""
        return rx.q * model.energy(rx.rate_law.released(lam))

    def summary(self, lam_max, dwell) -> dict:
        rmax = float(np.max(lam_max))
        if dwell is not None:
            rmax = max(rmax, float(np.max(dwell["dwell_reacted_max"])))
        t = None if self.t is None else self.t - self.t_ref
        xi = None if self.xi is None else self.xi - self.xi_ref
        return {"ignited": self.ignited, "t_ignition": t, "xi_ignition": xi,
                "t_ignition_from_head": self.t, "xi_ignition_from_head": self.xi,
                "r_ignition": self.r, "ignition_in": self.where if self.ignited else None,
                "reacted_max": rmax, "chem_substeps": self.substeps,
                "chem_rejected": self.rejected, "chem_forced": self.forced,
                "chem_burnt_nodes": self.burnt}


def _dwell(model, theta, lam, hs, law, rx, tau_scale, t_end, xi_end, chem, r0_g, e_bulk,
           backend="auto", pressure=None):
    """Continue the reacting grain at the end state, without sources, for hs.dwell [s].

    Returns the final (theta, lam) and arrays on 100 log-spaced times after the zone:
    ``dwell_t`` [s, since the head], ``dwell_T_max`` [K], ``dwell_reacted_max`` [-],
    ``dwell_energy_error`` [-] (ledger against the end state's bulk thermal energy).
    ``pressure``: the end state's solid pressure [Pa] (for a pressure-dependent law).
    """
    times = np.concatenate([[0.0], np.geomspace(1e-6 * hs.dwell, hs.dwell, 99)])
    rl = rx.rate_law
    Tm, Lm, Em = [float(law.temperature(theta).max())], [float(rl.reacted(lam).max())], [0.0]
    h0 = None
    for k in range(1, times.size):
        dt = times[k] - times[k - 1]
        theta, lam, info = react(model, theta, lam, dt * tau_scale, 1.0 / tau_scale, law, rx,
                                 hs.scheme, hs.nonlinear_tol,
                                 f" in the dwell at t = {t_end + times[k]:.4g} s", h0, stop=True,
                                 backend=backend, pressure=pressure)
        h0 = info.h_last
        chem.add(info, t_end + times[k - 1], t_end + times[k], xi_end, xi_end,
                 model.s * r0_g, where="dwell")
        Tm.append(float(law.temperature(theta).max()))
        Lm.append(float(rl.reacted(lam).max()))
        Em.append(abs(model.energy(theta) - rx.q * model.energy(rl.released(lam)) - e_bulk)
                  / max(abs(e_bulk), 1e-300))
        if chem.ignited:
            break
    n = len(Tm)
    return theta, lam, {"dwell_t": t_end + times[:n], "dwell_T_max": np.array(Tm),
                        "dwell_reacted_max": np.array(Lm), "dwell_energy_error": np.array(Em)}
