"""Calibration: fit model parameters to a user's measurements, with error bars.

``calibrate(observations, fit)`` adjusts the named parameters of a base configuration
(dotted names, as ``--set`` spells them: ``compaction.sigma0``, ``compaction.muc``,
``compaction.kap``, ``wave.omega``, ``wave.mut``, ``grain.R0``, ...) so that the model
reproduces the observations in the weighted least-squares sense
(``scipy.optimize.least_squares``, trust-region reflective within the bounds).

Observations are rows.  A row holds its controlled inputs (``up`` [m/s], ``phi0`` [-]
or any setting by its dotted name) and one or more observed quantities:

* steady-wave rows: ``D`` [m/s] (the plastic wave's speed for two waves), ``phi_end``
  [-], ``Ps_end`` [Pa], ``zone_length`` [m] -- the model is :func:`femhotspot.solve`,
  bulk only (the grains do not change the bulk), or the end-state algebra alone when a
  row observes no zone length;
* quasi-static rows (thesis Chapter 2): ``phi`` [-] (the solid volume fraction on the
  loading curve) and the observed intergranular stress ``beta`` [Pa], modelled by
  ``beta = sigma0 phi h((1 - cf)(phi - fp); kap)`` with the configuration's compaction
  relations (:mod:`femhotspot.studies.quasistatic`);
* piston rows: the piston speed ``up`` [m/s] (and ``phi0`` or any setting) and the run
  to detonation, ``run_distance`` [m] and ``time_to_detonation`` [s] -- the model is
  the base configuration's piston run (:func:`femhotspot.transient.solve_piston_config`:
  ``piston.t_end`` set, a gas phase with its burn, reacting grains; e.g. ``--fit
  piston.burn_rate``), read as ``PistonResult.summary()`` reads it
  (:mod:`femhotspot.transient.detonation`).  A run that ends before its detonation
  settles is a model failure whose message gives the reason.

Each observed quantity may carry its standard deviation, ``sigma_<name>`` (same unit).

Choices, stated:

* *Weights.*  With every observation's sigma given, residuals are ``(model - obs) /
  sigma`` and the covariance is ``(J^T J)^-1`` (absolute: ``chi2`` and its degrees of
  freedom say whether the sigmas are believable).  Otherwise a missing sigma is
  replaced by ``|obs|`` (relative residuals, so that speeds and pressures mix) and the
  covariance is scaled by ``s^2 = RSS / (n - p)``, the residual variance: the error
  bars then come from the scatter of the data about the fit, and need n > p.  The 95 %
  intervals use the normal quantile 1.96 when every sigma is given, and Student's t
  with n - p degrees of freedom when the scatter is estimated (4.30 at 2 dof): the
  estimated scatter is itself uncertain.
* *Repeats.*  A row that repeats an earlier one exactly (controls, values, sigmas) is
  counted once, with a note (``info["repeated_rows"]``); a column given twice, or a
  unit in a header that is not the column's (``D [km/s]`` is converted, ``D [kg]``
  refused), is an InputError.
* *Variables.*  Positive parameters are fitted in ``log`` (their error bars are then
  relative, and a bound at 0 cannot be crossed); the standard errors are reported in
  the parameters' own units (first order: ``stderr = value x stderr(log value)``).
* *Jacobian.*  Central differences in the fitted variables (step 1e-4, :data:`JAC_STEP`),
  every model run of one Jacobian submitted at once to the executor (a process pool or
  a Dask client's executor, as in :func:`femhotspot.studies.sweep.sweep`).  With a
  piston row the step is 0.1 (:data:`PISTON_JAC_STEP`; ``jac_step`` sets another): the
  run distance is read off fronts that cross the cells one at a time, and it wiggles
  about its smooth trend by ~0.4 % (sd) with the phase of those crossings.  Measured on
  the prompt case of benchmarks/bench_run_distance.py on 225 cells, against the burn
  rate's log over 0.9-1.1 of 100 m/s: slope -143 um, wiggle sd 1.1 um (at most 1.9) about
  a quadratic trend, so that a secant over +-1e-2 read a slope 6 times too small and one
  over +-0.1 the trend's within 2 %; the time to detonation wiggles by 0.2 %.  The
  wiggle shrinks with the cells; it is the model's reading noise, which a sigma below
  it cannot beat (chi2 then says so).
* *Stopping.*  Relative changes of 1e-8 in the cost, the variables or the gradient
  (``least_squares``' ftol, xtol, gtol): the bulk ODE's own tolerances make tighter
  ones unreachable (the fit then wanders in the noise until it runs out of
  evaluations).  With a piston row, 1e-3 (:data:`PISTON_TOL`): the wiggle above sets
  the parameters to ~1 % from one row, and tighter tolerances only pay for runs in the
  noise.
* *Identifiability.*  At the optimum the forward and backward slopes are compared:
  where they differ (a kink, e.g. a wave on the single-wave limit, where the regime
  changes) there are no error bars, and the result says so.  Then from the singular
  values of the weighted Jacobian: a direction whose singular value is below
  ``1e-6`` of the largest is not determined by the data; its parameters get no
  standard error (None) and the result says which combination the data leave free,
  instead of printing a meaningless bar.
  A piston row's one-sided slopes carry its wiggle (above), up to ~20 % of the slope
  at the secant's step, and are not compared; its change of regime (no detonation in
  the window) is a model failure, not a kink.
* *Failure.*  A fit that does not converge raises :class:`~femhotspot.NumericalError`
  with its last parameters and cost; it is never returned as a result.
* *Warnings.*  Each distinct warning of the model's runs is passed on once per fit
  (the runs of a fit near one state all say the same: a piston run's range warning at
  its ZND spike, ten or twenty times); the caller's filters still apply.  Runs on a
  pool or a Dask cluster warn in their workers, where the fit cannot see them.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..config import RunConfig, apply_overrides, load_config
from ..errors import FemhotspotError, InputError, NumericalError
from .observations import (
    OBSERVABLES,
    PISTON_OBSERVABLES,
    Observation,
    field_of,
    merge_repeats,
    read_observations,
)
from .posterior import MIN_CHAIN, check_posterior_args, sample_posterior  # noqa: F401

__all__ = ["OBSERVABLES", "PISTON_OBSERVABLES", "Observation", "CalibrationResult",
           "calibrate", "read_observations", "JAC_STEP", "PISTON_JAC_STEP", "TOL",
           "PISTON_TOL"]

#: Relative step of the central-difference Jacobian in the fitted variables [-].
JAC_STEP = 1e-4
#: The step with a piston row (run distance, time to detonation), whose wiggle with the
#: fronts' cell crossings a smaller secant reads as slope (module docstring) [-].
PISTON_JAC_STEP = 0.1
#: The fit's relative stopping tolerances (ftol, xtol, gtol) without and with a piston
#: row [-].
TOL = 1e-8
PISTON_TOL = 1e-3
#: A singular value below this fraction of the largest marks an undetermined direction.
SINGULAR_RTOL = 1e-6


def _parameters(fit: Any, config: RunConfig) -> list[tuple[str, float, float, float]]:
    """[(name, start, lo, hi)] from a list of names or a mapping name -> (lo, hi)."""
    if isinstance(fit, str):
        fit = [s for s in (t.strip() for t in fit.split(",")) if s]
    items = list(fit.items()) if isinstance(fit, Mapping) else [(n, None) for n in fit]
    if not items:
        raise InputError("fit: name at least one parameter (e.g. compaction.sigma0)")
    out = []
    seen = set()
    for name, bounds in items:
        if name in seen:
            raise InputError(f"fit parameter {name!r} is named twice")
        seen.add(name)
        section, f = field_of(config, name)
        start = getattr(section, f.name)
        if isinstance(start, bool) or not isinstance(start, (int, float)):
            raise InputError(f"fit parameter {name!r} = {start!r} is not a number in the "
                             f"base configuration; set a starting value (--set "
                             f"{name}=VALUE) before fitting it")
        rng = f.metadata.get("range")
        lo, hi = (rng[0], rng[1]) if rng else (-math.inf, math.inf)
        if bounds is not None:
            try:
                blo, bhi = (float(b) for b in bounds)
            except (TypeError, ValueError):
                raise InputError(f"fit bounds of {name!r} = {bounds!r}: give (lo, hi)"
                                 ) from None
            if not blo < bhi:
                raise InputError(f"fit bounds of {name!r}: lo = {blo:g} must be < hi = "
                                 f"{bhi:g}")
            lo, hi = max(lo, blo), min(hi, bhi)
        if not lo < float(start) < hi:
            raise InputError(f"fit parameter {name!r}: the start {start:g} lies outside its "
                             f"bounds ({lo:g}, {hi:g}); move the start (--set "
                             f"{name}=VALUE) or widen the bounds")
        out.append((name, float(start), float(lo), float(hi)))
    return out


#: Settings that apply_overrides treats specially (one clears another, or selects a
#: class): never set by the direct path of _configure.
_SPECIAL = {"wave.D", "wave.up", "solid.eos", "kinetics.preset"}


def _configure(base: RunConfig, names: Sequence[str], values: Sequence[float],
               controls: Mapping[str, float]) -> RunConfig:
    sets = [(k, v) for k, v in controls.items() if k != "phi"]
    sets += [(n, float(v)) for n, v in zip(names, values)]
    if not any(k in _SPECIAL or "." not in k for k, _ in sets):
        # plain numbers: replace the sections directly (each re-validated by its own
        # dataclass), the same configuration as apply_overrides builds at a tenth of
        # its cost (a posterior evaluates this ~1e5 times)
        by_sec: dict[str, dict[str, float]] = {}
        for k, v in sets:
            sec, key = k.split(".", 1)
            by_sec.setdefault(sec, {})[key] = v
        try:
            return dataclasses.replace(base, **{
                sec: dataclasses.replace(getattr(base, sec), **kv)
                for sec, kv in by_sec.items()})
        except (TypeError, AttributeError):
            pass        # an unknown name: apply_overrides says which
    return apply_overrides(base, [f"{k}={v!r}" for k, v in sets])


def _evaluate(cfg: RunConfig, obs: Observation) -> dict[str, float]:
    """The model's values of what ``obs`` observes (a worker's task)."""
    if obs.quasistatic:
        from ..material import compaction as cmp

        c = cfg.material.compaction
        phi = obs.controls["phi"]
        pe = (1.0 - c.cf) * (phi - c.fp)
        if not 0 < pe < c.kap:
            raise InputError(f"row {obs.row}: phi = {phi:g} is outside the loading curve "
                             f"of fp = {c.fp:g}, kap = {c.kap:g}")
        return {"beta": float(c.sigma0 * phi * cmp.h(pe, c.kap))}
    if obs.piston:
        return _evaluate_piston(cfg, obs)
    w = cfg.wave
    if "zone_length" not in obs.observed:
        from ..steady.endstate import end_state

        es = end_state(D=w.D, up=w.up, phi0=w.phi0, material=cfg.material)
        return {"D": float(es.D), "phi_end": float(es.phi), "Ps_end": float(es.Ps)}
    from ..steady.solve import solve

    cfg = dataclasses.replace(cfg, hotspot=dataclasses.replace(cfg.hotspot, model="none"))
    s = solve(cfg, _stacklevel=3).summary()
    return {k: float(s[k]) for k in ("D", "phi_end", "Ps_end", "zone_length")}


def _evaluate_piston(cfg: RunConfig, obs: Observation) -> dict[str, float]:
    """A piston row's run to detonation: the configuration's piston run, read by
    ``PistonResult.summary()``."""
    import warnings

    from ..transient.lagrangian import solve_piston_config

    asked = ", ".join(q for q in obs.observed)
    if not cfg.piston.transient:
        raise InputError(f"row {obs.row} observes {asked}, a piston run's outputs, and the "
                         "base configuration is a steady wave: make it a piston run that "
                         "detonates (piston.t_end [s], piston.length [m], piston.gas, "
                         "piston.burn_rate [m/s], piston.grain, kinetics.preset; e.g. "
                         "--config piston.toml), then fit e.g. piston.burn_rate")
    if cfg.piston.gas is None:
        raise InputError(f"row {obs.row} observes {asked}, and the base piston run has no "
                         "gas phase, so it cannot detonate: set piston.gas (e.g. "
                         "'hmx-jwl') and piston.burn_rate [m/s]")
    with warnings.catch_warnings():
        # a run's projected wall time is no news inside a fit of many runs
        warnings.filterwarnings("ignore", message="this piston run will take about",
                                category=RuntimeWarning)
        s = solve_piston_config(cfg).summary()
    out = {}
    for q in obs.observed:
        if s[q] is None:
            raise NumericalError(f"row {obs.row}: the piston run (up = "
                                 f"{cfg.wave.up:g} m/s) gives no {q}: "
                                 f"{s['detonation_note']}")
        out[q] = float(s[q])
    return out


def _run(args):
    cfg, obs = args
    try:
        return _evaluate(cfg, obs), None
    except FemhotspotError as exc:
        return None, f"row {obs.row}: {exc}"


# ------------------------------------------------------------------ the result
@dataclass(frozen=True)
class CalibrationResult:
    """A weighted least-squares fit of model parameters to observations.

    Attributes
    ----------
    names : list of str
        The fitted parameters (dotted names).
    best : dict
        Name -> fitted value (the parameter's unit).
    stderr : dict
        Name -> standard error (the parameter's unit); None where the data do not
        determine the parameter (see ``undetermined``).
    correlation : numpy.ndarray or None
        Correlation matrix of the fitted parameters (in the fitted variables), shape
        (p, p); None when some direction is undetermined.
    residuals : list of dict
        Per observed value: row, quantity, observed, model, sigma (None if not given),
        the weighted residual and the model's 95 % band half-width (first order).
    chi2 : float
        Sum of the squared weighted residuals [-].
    dof : int
        n observations - p parameters.
    absolute : bool
        Whether every observation carried its sigma (absolute covariance) or the
        covariance is scaled by the residual variance.
    undetermined : list of str
        Messages naming each combination of parameters the data do not determine, and
        each parameter held at a bound.
    interval95 : dict
        Name -> [lo, hi], the first-order 95 % interval in the fitted variable (for a
        positive parameter the log: ``value x exp(+-q stderr(log))``, q = 1.96 with
        every sigma given and Student's t quantile of n - p dof otherwise
        (``info["interval_quantile"]``), which stays
        positive and is what a relative error bar of 100 % or more means); None where
        there is no error bar.
    config : RunConfig
        The base configuration with the fitted values (what ``femhotspot run --config``
        takes once saved).
    nfev : int
        Model evaluations (rows x parameter vectors).
    seconds : float
        Wall time [s].
    info : dict
        The optimizer's status and message, the start values and the bounds used, the
        units of the observed quantities.
    """

    names: list
    best: dict
    stderr: dict
    correlation: np.ndarray | None
    residuals: list
    chi2: float
    dof: int
    absolute: bool
    undetermined: list
    config: RunConfig
    nfev: int
    seconds: float
    interval95: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)
    posterior: np.ndarray | None = None

    def posterior_samples(self) -> dict[str, np.ndarray]:
        """Name -> the posterior samples of that parameter (its unit); empty without a
        posterior.  What :func:`femhotspot.sensitivity` takes as ``samples``."""
        if self.posterior is None:
            return {}
        return {n: self.posterior[:, j].copy() for j, n in enumerate(self.names)}

    def summary(self) -> dict[str, Any]:
        """Plain-JSON dict of the result (the calibrated configuration apart)."""
        return {"best": self.best, "stderr": self.stderr, "interval95": self.interval95,
                "correlation": (self.correlation.tolist() if self.correlation is not None
                                else None),
                "names": self.names, "chi2": self.chi2, "dof": self.dof,
                "absolute": self.absolute, "undetermined": self.undetermined,
                "residuals": self.residuals, "nfev": self.nfev, "seconds": self.seconds,
                **self.info}

    def __repr__(self) -> str:
        lines = [f"CalibrationResult: {len(self.residuals)} observed values, "
                 f"{len(self.names)} parameters, chi2 {self.chi2:.4g} ({self.dof} dof, "
                 f"{'absolute sigmas' if self.absolute else 'scaled by the residuals'})"]
        for n in self.names:
            se, iv = self.stderr[n], self.interval95.get(n)
            lines.append(f"  {n} = {self.best[n]:.6g}" + (
                f" +- {se:.3g} (95 %: {iv[0]:.4g} to {iv[1]:.4g})" if se is not None
                else " (no error bar)"))
        lines += [f"  note: {u}" for u in self.undetermined]
        for key in ("repeated_rows",):
            if self.info.get(key):
                lines.append(f"  note: {self.info[key]}")
        post = self.info.get("posterior") or {}
        if post.get("note"):
            lines.append(f"  note: {post['note']}")
        return "\n".join(lines)

    def save(self, folder: str | Path) -> list[str]:
        """Write ``calibrated.toml`` (the fitted configuration), ``calibration.json``
        (this result), ``residuals.csv`` and ``calibration.png`` (data against model
        with the 95 % band) into an existing folder; each file whole or not at all."""
        from ..config import save_config
        from ..files import atomic_write_text

        folder = Path(folder)
        save_config(self.config, folder / "calibrated.toml")
        atomic_write_text(folder / "calibration.json",
                          json.dumps(self.summary(), indent=2, default=str) + "\n")
        keys = ["row", "quantity", "observed", "model", "sigma", "weighted_residual",
                "band95"]
        lines = [",".join(keys)] + [",".join("" if r[k] is None else str(r[k])
                                             for k in keys) for r in self.residuals]
        atomic_write_text(folder / "residuals.csv", "\n".join(lines) + "\n")
        from ..plot import calibration_figure

        calibration_figure(self, folder / "calibration.png")
        names = ["calibrated.toml", "calibration.json", "residuals.csv", "calibration.png"]
        if self.posterior is not None:
            rows = [",".join(self.names)] + [",".join(repr(float(v)) for v in row)
                                             for row in self.posterior]
            atomic_write_text(folder / "posterior.csv", "\n".join(rows) + "\n")
            names.append("posterior.csv")
        return names


# ------------------------------------------------------------------ the fit
def calibrate(observations: Any, fit: Any, base: RunConfig | None = None,
              executor: Any = None, max_nfev: int = 100, progress: bool = False,
              posterior: int = 0, walkers: int | None = None, burn: int = 200,
              seed: int = 0, jac_step: float | None = None) -> CalibrationResult:
    """Fit parameters to observations by weighted nonlinear least squares.

    Parameters
    ----------
    observations : str, Path or iterable of dict
        A CSV file or rows (module docstring: controls, observed quantities,
        ``sigma_<name>``).
    fit : list of str, str or dict
        The parameters, by dotted name (``"compaction.sigma0,compaction.muc"`` or a
        list), or a mapping name -> (lo, hi) bounds in the parameter's unit; default
        bounds are the setting's allowed range.  The start is the base value.
    base : RunConfig, optional
        The configuration the rows modify (default: the built-in HMX defaults).
    executor : None, int or concurrent.futures.Executor
        Where the model runs go (None: here; an int: a process pool of that size; an
        executor, e.g. a Dask client's ``get_executor()``).
    max_nfev : int
        Largest number of least-squares iterations' residual evaluations.
    progress : bool
        Print each iteration's cost to stderr.
    posterior : int
        With N > 0, also sample the Bayesian posterior with emcee's affine-invariant
        ensemble (the ``uq`` extra): N samples kept after ``burn`` steps, in the fitted
        variables (the log of a positive parameter) with a flat prior there within the
        bounds, the Gaussian likelihood of the weighted residuals; when the rows give
        no sigma the scatter is unknown and is marginalised with Jeffreys' prior
        (1 / sigma_s), which gives the likelihood RSS^(-n/2): the posterior then carries
        the scatter's uncertainty (a Student-t-like spread), not its fitted value.
        The walkers start in a ball from the least-squares covariance around the
        optimum; every step's model runs go to ``executor`` at once.  A parameter
        vector at which the model fails has zero posterior;
        :attr:`CalibrationResult.posterior` holds the samples.
    walkers : int, optional
        Ensemble size (default max(8, 4 p), made even).
    burn : int
        Steps discarded before the kept ones.
    seed : int
        Seed of the walkers' start and moves.
    jac_step : float, optional
        Relative step of the central-difference Jacobian in the fitted variables [-]
        (default :data:`JAC_STEP`, 1e-4; :data:`PISTON_JAC_STEP`, 0.1, with a piston row:
        module docstring).

    Returns
    -------
    CalibrationResult

    Raises
    ------
    InputError
        Bad observations, names or bounds (nothing is run).
    NumericalError
        A model run failed at some parameters, or the fit did not converge (the
        message holds the last parameters and cost).
    """
    from .workers import make_executor, shutdown_executor

    t0 = time.perf_counter()
    base = base if base is not None else load_config(None)
    if not isinstance(base, RunConfig):
        raise InputError(f"base must be a RunConfig, got {type(base).__name__}")
    obs, repeat_note = merge_repeats(read_observations(observations))
    params = _parameters(fit, base)
    _check_fit(obs, params, max_nfev, jac_step)
    check_posterior_args(posterior, walkers, burn, len(params), seed)
    pb = _Problem(base, obs, params, jac_step)
    names, y, s = pb.names, pb.y, pb.s
    pb.ex, owned = make_executor(executor)
    clean = False
    try:
        res, J = _least_squares(pb, max_nfev, progress)
        clean = True
    finally:
        if owned:
            shutdown_executor(pb.ex, kill=not clean)
    r = res.fun
    chi2 = float(r @ r)
    bars = _error_bars(pb, res, J, chi2)
    cov_x = bars["cov_x"]
    residuals = _residual_rows(pb, r, J, bars)
    post, post_info = None, None
    if posterior:
        clean = False
        pb.ex, owned = make_executor(executor)
        try:
            post, post_info = sample_posterior(
                pb.model, res.x, cov_x, pb.xlo, pb.xhi, y, s,
                1.0 if pb.absolute else None, posterior, walkers, burn, seed, names,
                pb.values)
            clean = True
        finally:
            if owned:
                shutdown_executor(pb.ex, kill=not clean)
    best_v = pb.values(res.x)
    config = apply_overrides(base, [f"{nm}={float(v)!r}" for nm, v in zip(names, best_v)])
    if post_info is not None:
        post_info = {"posterior": post_info}
    return CalibrationResult(
        names=names, best={nm: float(v) for nm, v in zip(names, best_v)},
        stderr=bars["stderr"], correlation=bars["corr"], residuals=residuals, chi2=chi2,
        dof=y.size - len(names), absolute=pb.absolute, undetermined=bars["undetermined"],
        config=config, nfev=pb.nfev, seconds=time.perf_counter() - t0,
        interval95=bars["interval"],
        info={"status": int(res.status), "message": str(res.message),
              "singular_values": [float(v) for v in bars["sv"]],
              "start": {nm: float(v) for nm, v in zip(names, pb.start)},
              "bounds": {nm: [float(a), float(b)] for nm, a, b in zip(names, pb.lo, pb.hi)},
              "units": {q: OBSERVABLES[q] for q in {q for _, q in pb.items}},
              "interval_quantile": bars["quantile"],
              "jac_step": pb.step, "tolerance": pb.tol,
              "interval_distribution": ("normal (sigmas given)" if pb.absolute else
                                        f"Student t, {y.size - len(names)} dof (scatter "
                                        "estimated from the residuals)"),
              **({"repeated_rows": repeat_note} if repeat_note else {}),
              **(post_info or {})},
        posterior=post)


class _Problem:
    """The least-squares problem of :func:`calibrate`: the fitted variables (the log
    of a positive parameter, the value otherwise) and their bounds, the observed values
    in a fixed order and their sigmas, and the model at parameter vectors (cached,
    every run of a call at once on ``ex``).

    Every row is checked, and run once at the start, before any pool is made: a bad
    control or a row the model cannot take (a two-wave speed without omega_speed)
    fails here, as the InputError it is.
    """

    def __init__(self, base: RunConfig, obs: list, params: list,
                 jac_step: float | None = None) -> None:
        self.base, self.obs = base, obs
        piston = any(o.piston for o in obs)
        self.step = float(jac_step if jac_step is not None
                          else PISTON_JAC_STEP if piston else JAC_STEP)
        self.tol = PISTON_TOL if piston else TOL
        self.names = [p[0] for p in params]
        self.start = np.array([p[1] for p in params])
        self.lo = np.array([p[2] for p in params])
        self.hi = np.array([p[3] for p in params])
        start, lo, hi = self.start, self.lo, self.hi
        logs = start > 0
        logs &= lo >= 0
        self.logs = logs
        self.x0 = np.where(logs, np.log(np.where(logs, start, 1.0)), start)
        with np.errstate(divide="ignore"):
            xlo = np.where(logs, np.log(np.where(lo > 0, lo, 1.0)), lo)
            self.xlo = np.where(logs & (lo <= 0), -np.inf, xlo)
            xhi = np.where(logs, np.log(np.where(hi > 0, hi, 1.0)), hi)
            self.xhi = np.where(logs & ~np.isfinite(hi), np.inf, xhi)
        self.items = [(o, q) for o in obs for q in o.observed]
        # a piston row's one-sided slopes differ by its wiggle: not compared for kinks
        self.smooth = np.array([not o.piston for o, _ in self.items])
        self.y = np.array([o.observed[q] for o, q in self.items])
        self.absolute = all(q in o.sigma for o, q in self.items)
        self.s = np.array([o.sigma.get(q, abs(o.observed[q]) or 1.0) for o, q in self.items])
        self.warned: set[tuple[type, str]] = set()
        first = {}
        for o in obs:
            first[o.row] = self._once(_evaluate, _configure(base, self.names,
                                                            self.values(self.x0),
                                                            o.controls), o)
        self.cache: dict[bytes, np.ndarray] = {
            self.x0.tobytes(): np.array([first[o.row][q] for o, q in self.items])}
        self.nfev = len(obs)
        self.ex = None
        self.kinks: list[str] = []

    def _once(self, f, *args):
        """f(*args), its warnings passed on the first time each is seen in this fit:
        every run of a fit near the same state says the same thing (a piston run's
        range warning at the ZND spike), and once is news, twenty times noise.  The
        caller's filters still apply (they see the warning passed on)."""
        import warnings

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            out = f(*args)
        for w in caught:
            key = (w.category, str(w.message))
            if key not in self.warned:
                self.warned.add(key)
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        return out

    def values(self, x: np.ndarray) -> np.ndarray:
        """The parameters at the fitted variables x."""
        return np.where(self.logs, np.exp(x), x)

    def describe(self, x: np.ndarray) -> str:
        return ", ".join(f"{n} = {v:.6g}" for n, v in zip(self.names, self.values(x)))

    def model(self, xs: list[np.ndarray], tolerate: bool = False) -> list[np.ndarray]:
        """The model's observed values at each parameter vector, all runs at once
        (``tolerate``: NaN where the model fails, instead of raising)."""
        cache, obs, names, items = self.cache, self.obs, self.names, self.items
        todo = [x for x in xs if x.tobytes() not in cache]
        tasks = [(_configure(self.base, names, self.values(x), o.controls), o)
                 for x in todo for o in obs]
        ex = self.ex
        outs = (list(ex.map(_run, tasks)) if ex is not None else
                [self._once(_run, t) for t in tasks])
        self.nfev += len(tasks)
        k = 0
        failed = {}
        for x in todo:
            got = {}
            for o in obs:
                res, err = outs[k]
                k += 1
                if err is not None:
                    if not tolerate:
                        raise NumericalError(f"calibrate: the model failed at "
                                             f"{self.describe(x)}: {err}")
                    failed[x.tobytes()] = np.full(self.y.size, math.nan)
                    break
                got[o.row] = res
            else:
                cache[x.tobytes()] = np.array([got[o.row][q] for o, q in items])
        return [cache.get(x.tobytes(), failed.get(x.tobytes())) for x in xs]

    def resid(self, x: np.ndarray) -> np.ndarray:
        return (self.model([x])[0] - self.y) / self.s

    def jac(self, x: np.ndarray, check: bool = False) -> np.ndarray:
        """Central-difference Jacobian of the weighted residuals; with ``check``, also
        one-sided slopes, and a note in :attr:`kinks` where they disagree."""
        y, s, xlo, xhi = self.y, self.s, self.xlo, self.xhi
        h = self.step * np.maximum(1.0, np.abs(x))
        pts = []
        for j in range(x.size):
            for sgn in (1.0, -1.0):
                xp = x.copy()
                xp[j] = np.clip(x[j] + sgn * h[j], xlo[j], xhi[j])
                pts.append(xp)
        ms = self.model(pts + ([x] if check else []))
        J = np.empty((y.size, x.size))
        for j in range(x.size):
            dx = pts[2 * j][j] - pts[2 * j + 1][j]
            J[:, j] = (ms[2 * j] - ms[2 * j + 1]) / (dx * s)
            # (not where a bound clips the step: at a bound one side is missing)
            if check and min(pts[2 * j][j] - x[j], x[j] - pts[2 * j + 1][j]) > 0.5 * h[j]:
                # one-sided slopes that disagree: the model has a kink within the step
                # (a wave crossing between the two-wave and single-wave regimes)
                m0 = ms[-1]
                fwd = (ms[2 * j] - m0) / ((pts[2 * j][j] - x[j]) * s)
                bwd = (m0 - ms[2 * j + 1]) / ((x[j] - pts[2 * j + 1][j]) * s)
                bad = np.abs(fwd - bwd) > 0.1 * np.maximum(np.abs(fwd), np.abs(bwd)) + 1e-3
                bad &= self.smooth
                if bad.any():
                    which = ", ".join(f"row {self.items[i][0].row} {self.items[i][1]}"
                                      for i in np.nonzero(bad)[0][:3])
                    self.kinks.append(
                        f"the model is not smooth in {self.names[j]} at the fit "
                        f"({which}: one-sided slopes differ, e.g. a wave on the "
                        "single-wave limit): the optimum sits on a kink, where "
                        "linear error bars mean nothing")
        return J



def _check_fit(obs: list, params: list, max_nfev: Any, jac_step: Any) -> None:
    """Refuse a fit that cannot run, before any run."""
    if isinstance(max_nfev, bool) or not isinstance(max_nfev, (int, np.integer)) \
            or max_nfev < 1:
        raise InputError(f"max_nfev = {max_nfev!r} must be an integer >= 1 (the largest "
                         "number of residual evaluations of the fit)")
    if jac_step is not None and (isinstance(jac_step, bool)
                                 or not isinstance(jac_step, (int, float, np.floating))
                                 or not 0.0 < jac_step <= 0.5):
        raise InputError(f"jac_step = {jac_step!r} must be a number in (0, 0.5], the "
                         "Jacobian's relative step in the fitted variables (unset: 1e-4, "
                         "or 0.1 with a piston row)")
    n_values = sum(len(o.observed) for o in obs)
    if n_values < len(params):
        raise InputError(f"{n_values} observed value(s) cannot determine {len(params)} "
                         f"parameters ({', '.join(p[0] for p in params)}): give at least "
                         "as many observed values as fitted parameters (more, for error "
                         "bars without sigmas), or fit fewer")


def _least_squares(pb: _Problem, max_nfev: int, progress: bool):
    """SciPy's trust-region least squares on the problem: (result, Jacobian at the
    optimum, checked for kinks); a fit that does not converge is an error."""
    from scipy.optimize import least_squares

    it = [0]

    def resid_logged(x):
        r = pb.resid(x)
        it[0] += 1
        if progress:
            import sys

            print(f"calibrate: evaluation {it[0]}: cost {0.5 * float(r @ r):.6g} at "
                  f"{pb.describe(x)}", file=sys.stderr)
        return r

    res = least_squares(resid_logged, pb.x0, jac=pb.jac, bounds=(pb.xlo, pb.xhi),
                        method="trf", x_scale="jac", xtol=pb.tol, ftol=pb.tol,
                        gtol=pb.tol, max_nfev=max_nfev)
    if res.status <= 0:
        raise NumericalError(f"calibrate: the fit did not converge ({res.message}); "
                             f"last state {pb.describe(res.x)}, cost {res.cost:.6g}; "
                             "not a result: try other starting values, bounds, or "
                             "more data")
    return res, pb.jac(res.x, check=True)


def _residual_rows(pb: _Problem, r: np.ndarray, J: np.ndarray, bars: dict) -> list[dict]:
    """Each observed value against the model, with the model's first-order 95 % band."""
    y, s, cov_x = pb.y, pb.s, bars["cov_x"]
    band = (np.sqrt(np.einsum("ij,jk,ik->i", J * s[:, None], cov_x, J * s[:, None]))
            * bars["quantile"] if cov_x is not None else np.full(y.size, math.nan))
    fitted = y + r * s
    return [{"row": o.row, "quantity": q, "observed": float(y[i]),
             "model": float(fitted[i]), "sigma": o.sigma.get(q),
             "weighted_residual": float(r[i]),
             "band95": float(band[i]) if math.isfinite(band[i]) else None,
             "controls": dict(o.controls)}
            for i, (o, q) in enumerate(pb.items)]

def _error_bars(pb: _Problem, res: Any, J: np.ndarray, chi2: float) -> dict[str, Any]:
    """Standard errors, 95 % intervals, correlation and covariance of the fit, and the
    notes on what the data do not determine (singular directions, parameters at a
    bound, kinks, no degrees of freedom)."""
    names, logs, kinks = pb.names, pb.logs, pb.kinks
    n, p = pb.y.size, len(names)
    dof = n - p
    best_v = pb.values(res.x)
    U, sv, Vt = np.linalg.svd(J, full_matrices=False)
    tiny = sv <= SINGULAR_RTOL * (sv[0] if sv.size and sv[0] > 0 else 1.0)
    undetermined = []
    # at a kink the central slopes straddle two branches: their singular values say
    # nothing about what the data determine, so only the kink is reported
    for k in np.nonzero(tiny)[0] if not kinks else ():
        v = Vt[k]
        big = np.abs(v) > 0.1
        combo = " and ".join(names[j] for j in np.nonzero(big)[0])
        undetermined.append(f"the data do not determine {combo} (a direction with "
                            f"singular value {sv[k]:.2g} against {sv[0]:.2g}): add "
                            "observations that depend on it, or fix it")
    scale = 1.0 if pb.absolute else (chi2 / dof if dof > 0 else math.nan)
    quantile = _quantile95(pb.absolute, dof)
    if not pb.absolute and dof <= 0:
        undetermined.append(f"{n} observed values for {p} parameters: no degrees of freedom "
                            "left to estimate the scatter; give sigma_<name> columns or "
                            "more observations for error bars")
    # a parameter held at a bound is not estimated by the data (they push past it):
    # it gets no error bar, and the others' are conditional on it
    at_bound = np.asarray(res.active_mask) != 0
    for j in np.nonzero(at_bound)[0]:
        side = "upper" if res.active_mask[j] > 0 else "lower"
        undetermined.append(f"{names[j]} = {best_v[j]:.6g} sits at its {side} bound: the "
                            "data push past it (no error bar; the others' are conditional "
                            "on it); widen the bound if the model allows, or fix it")
    undetermined += kinks
    stderr: dict[str, float | None] = {nm: None for nm in names}
    interval: dict[str, list | None] = {nm: None for nm in names}
    corr = None
    cov_x = None
    free_cols = ~at_bound
    if not tiny.any() and not kinks and math.isfinite(scale) and free_cols.any():
        Jf = J[:, free_cols]
        _, svf, Vtf = np.linalg.svd(Jf, full_matrices=False)
        cov_x = np.zeros((p, p))
        cov_x[np.ix_(free_cols, free_cols)] = (Vtf.T / svf ** 2) @ Vtf * scale
        sd = np.sqrt(np.diag(cov_x))
        if not at_bound.any():
            corr = cov_x / np.outer(sd, sd)
        for j, name in enumerate(names):
            if at_bound[j]:
                continue
            stderr[name] = float(sd[j] * (best_v[j] if logs[j] else 1.0))
            lo95, hi95 = res.x[j] - quantile * sd[j], res.x[j] + quantile * sd[j]
            interval[name] = ([float(np.exp(lo95)), float(np.exp(hi95))] if logs[j]
                              else [float(lo95), float(hi95)])
    return {"sv": sv, "undetermined": undetermined, "scale": scale, "stderr": stderr,
            "interval": interval, "corr": corr, "cov_x": cov_x, "quantile": quantile}


def _quantile95(absolute: bool, dof: int) -> float:
    """The two-sided 95 % quantile of the error bars: the normal's 1.96 when every sigma
    is given (the covariance is known), Student's t with n - p degrees of freedom when
    the scatter is estimated from the residuals (12.71 at 1 dof, 4.30 at 2, 2.78 at 4,
    2.23 at 10): with 1.96 there, 150 seeded fits covered the truth 79 % of the time at 2
    degrees of freedom and 86 % at 3."""
    from scipy.stats import norm, t

    if absolute:
        return float(norm.ppf(0.975))
    return float(t.ppf(0.975, dof)) if dof > 0 else math.nan
