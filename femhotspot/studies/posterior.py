"""The Bayesian posterior of a calibration (:func:`femhotspot.studies.calibrate.calibrate`
with ``posterior=N``): emcee's affine-invariant ensemble in the fitted variables, with
a flat prior within the bounds and the Gaussian likelihood of the weighted residuals
(the scatter marginalised with Jeffreys' prior when the rows give no sigma)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["MIN_CHAIN", "check_posterior_args", "sample_posterior"]

#: Fewest kept steps of a posterior chain that can be called a posterior [-].
MIN_CHAIN = 20


def check_posterior_args(posterior: Any, walkers: Any, burn: Any, p: int,
                          seed: Any = 0) -> None:
    """Refuse a bad posterior request before any run: counts, the walkers' size for
    ``p`` fitted parameters, and emcee for a posterior at all."""
    for name, v, least in (("posterior", posterior, 0), ("burn", burn, 0),
                           ("seed", seed, 0)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < least:
            raise InputError(f"{name} = {v!r} must be an integer >= {least}")
    if walkers is not None and (isinstance(walkers, bool) or
                                not isinstance(walkers, (int, np.integer)) or
                                walkers < 2 * p):
        raise InputError(f"walkers = {walkers!r} must be an integer >= {2 * p} (twice the "
                         "fitted parameters: emcee's ensemble needs it)")
    if posterior:
        try:
            import emcee  # noqa: F401
        except ImportError:
            raise InputError("posterior sampling needs emcee: pip install "
                             "'femhotspot[uq]' (or pip install emcee)") from None


def sample_posterior(model, x_best, cov_x, xlo, xhi, y, s, scale, n, walkers, burn,
                      seed, names, values):
    """emcee samples of the posterior in the fitted variables -> (n, p) values, info
    (:func:`femhotspot.studies.calibrate.calibrate`'s ``posterior``: its docstring says
    the prior, the likelihood and the start).

    ``model(xs, tolerate=True)`` gives the model's values at a list of variable
    vectors (NaN where it fails), ``values(x)`` the parameters of one; ``scale`` is
    1 when the rows give sigmas, None when the scatter is marginalised.
    """
    import emcee

    p = x_best.size
    nw = walkers if walkers is not None else max(8, 4 * p)
    nw += nw % 2
    rng = np.random.default_rng(seed)
    if cov_x is not None and np.all(np.isfinite(cov_x)) and np.all(np.diag(cov_x) > 0):
        # a ball a tenth of the error bars wide: inside the posterior's bulk
        L = np.linalg.cholesky(cov_x + 1e-300 * np.eye(p))
        start = x_best + 0.1 * rng.standard_normal((nw, p)) @ L.T
    else:
        start = x_best + 1e-3 * np.maximum(1.0, np.abs(x_best)) * rng.standard_normal((nw, p))
    start = np.clip(start, xlo, xhi)
    failures = [0]
    stopped: list[BaseException] = []

    def log_prob(X):
        X = np.atleast_2d(X)
        inside = np.all((X >= xlo) & (X <= xhi), axis=1)
        out = np.full(X.shape[0], -np.inf)
        idx = np.nonzero(inside)[0]
        if idx.size and not stopped:
            try:
                ms = model([X[i].copy() for i in idx], tolerate=True)
            except BaseException as exc:   # noqa: BLE001 - re-raised after the step
                # an exception through emcee's wrapper prints its traceback (60 lines
                # before our one line on Ctrl-C): keep it, end the chain, raise it then
                stopped.append(exc)
                return out
            for i, m in zip(idx, ms):
                r = (m - y) / s
                if not np.all(np.isfinite(r)):
                    failures[0] += 1
                elif scale is None:
                    # the scatter marginalised under Jeffreys' prior 1/sigma_s:
                    # int sigma_s^-(n+1) exp(-RSS / (2 sigma_s^2)) d sigma_s ~ RSS^(-n/2)
                    out[i] = -0.5 * y.size * math.log(max(float(r @ r), 1e-300))
                else:
                    out[i] = -0.5 * float(r @ r) / scale
        return out

    import logging
    import warnings

    sampler = emcee.EnsembleSampler(nw, p, log_prob, vectorize=True)
    sampler.random_state = np.random.RandomState(seed).get_state()
    steps = burn + math.ceil(n / nw)
    log = logging.getLogger("emcee")
    level = log.level
    # emcee logs the traceback of an exception in the likelihood (Ctrl-C, SIGTERM's
    # exception) before re-raising it, and warns of a short chain; the caller says both
    # in one line (the interruption) or info["note"] (the chain)
    log.setLevel(logging.CRITICAL)
    try:
        # -inf - (-inf) in emcee's acceptance where a walker and its proposal both lie
        # outside the bounds (or the chain is being stopped): a rejection, not an error
        with np.errstate(invalid="ignore"):
            for _ in sampler.sample(start, iterations=steps, progress=False):
                if stopped:
                    break
        if stopped:
            raise stopped[0]
        chain = sampler.get_chain(discard=burn, flat=True)[:n]
        try:
            with warnings.catch_warnings(), np.errstate(all="ignore"):
                warnings.simplefilter("ignore", RuntimeWarning)   # a chain of one step
                tau = [float(t) for t in sampler.get_autocorr_time(discard=burn,
                                                                   quiet=True)]
        except Exception:  # noqa: BLE001 - a short chain: no estimate, said as None
            tau = None
    finally:
        log.setLevel(level)
    vals = np.where(np.isfinite(chain), chain, np.nan)
    vals = np.array([values(row) for row in vals])
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        tau = None if tau is None or not all(math.isfinite(t) for t in tau) else tau
        info = {"samples": int(vals.shape[0]), "walkers": nw, "steps": steps, "burn": burn,
                "acceptance": float(np.mean(sampler.acceptance_fraction)),
                "autocorr_steps": tau, "model_failures": failures[0], "seed": seed,
                "scatter": ("marginalised (Jeffreys prior 1/sigma_s; the rows give no "
                            "sigma)" if scale is None else "the rows' sigmas"),
                "mean": {nm: float(np.mean(vals[:, j])) for j, nm in enumerate(names)},
                "sd": {nm: float(np.std(vals[:, j], ddof=1)) if vals.shape[0] > 1
                       else None for j, nm in enumerate(names)},
                "q025": {nm: float(np.quantile(vals[:, j], 0.025))
                         for j, nm in enumerate(names)},
                "q975": {nm: float(np.quantile(vals[:, j], 0.975))
                         for j, nm in enumerate(names)}}
    kept = steps - burn
    if kept < MIN_CHAIN or tau is None:
        info["note"] = (f"the kept chain ({kept} step(s) of {nw} walkers) is too short to "
                        "estimate its autocorrelation, and so to be a posterior: ask for "
                        f"more samples (posterior >= {MIN_CHAIN * nw}) and a burn-in")
    elif kept < 10 * max(tau):
        info["note"] = (f"the kept chain ({kept} steps) is shorter than 10 "
                        f"autocorrelation times ({max(tau):.3g} steps): the samples are "
                        "correlated; ask for more (posterior=...) or a longer burn")
    return vals, info
