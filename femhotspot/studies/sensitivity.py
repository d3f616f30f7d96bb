"""Uncertainty and sensitivity: which parameter moves an output, and by how much.

``sensitivity(base, distributions, outputs, n, method)`` draws the parameters from their
distributions with SALib, runs the model at every sample and analyses the outputs:

* ``"sobol"``: Saltelli's scheme (``SALib.sample.sobol``, ``n (d + 2)`` runs for ``d``
  parameters, ``n`` a power of 2), first-order ``S1`` and total ``ST`` Sobol indices with
  their 95 % bootstrap confidence half-widths (``SALib.analyze.sobol``);
* ``"morris"``: elementary effects (``n`` trajectories, ``n (d + 1)`` runs, uniform
  parameters only), ``mu_star`` (the mean absolute effect, in the output's unit) with its
  95 % interval and ``sigma`` (non-linearity and interactions);
* ``"mc"``: plain Monte Carlo of ``n`` samples: the outputs' spread (mean, sd, 2.5 and
  97.5 % quantiles, histograms) and the Spearman rank correlation of each parameter
  with each output.

Each run is a case of :func:`femhotspot.studies.sweep.sweep` (the samples are its zipped
axes): on a process pool or Dask, resumable in a folder, a failed case recorded.  A
user's own function can stand in for the model (``model=``), which is how the analytic
Ishigami indices test the machinery.

Distributions, by dotted setting name: ``("uniform", lo, hi)``, ``("normal", mean, sd)``,
``("lognormal", median, sigma)`` (``sigma`` of the log; SALib's ``lognorm`` with
``log(median)``).  Outputs: any numeric key of the run's ``summary()`` (``T_peak``,
``zone_length``, ``D``, ``phi_end``, ``ignited`` as 0/1, ...).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..config import RunConfig, apply_overrides, load_config
from ..errors import InputError, NumericalError

__all__ = ["SensitivityResult", "sensitivity", "parse_distribution", "METHODS"]

METHODS = ("sobol", "morris", "mc")
_DISTS = {"uniform": "unif", "normal": "norm", "lognormal": "lognorm"}


def parse_distribution(name: str, spec: Any) -> tuple[str, float, float]:
    """``(kind, a, b)`` from a tuple/list or a ``"kind:a:b"`` string, checked."""
    if isinstance(spec, str):
        parts = spec.split(":")
        if len(parts) != 3:
            raise InputError(f"distribution of {name!r} = {spec!r}: write KIND:A:B, e.g. "
                             "uniform:3e6:8e6, normal:6e6:5e5, lognormal:6e6:0.2")
        spec = parts
    try:
        kind, a, b = spec
        a, b = float(a), float(b)
    except (TypeError, ValueError):
        raise InputError(f"distribution of {name!r} = {spec!r}: give (kind, a, b), e.g. "
                         "('uniform', 3e6, 8e6)") from None
    kind = str(kind).lower()
    if kind not in _DISTS:
        raise InputError(f"distribution of {name!r}: {kind!r} is not one of "
                         f"{', '.join(_DISTS)}")
    if not (math.isfinite(a) and math.isfinite(b)):
        raise InputError(f"distribution of {name!r}: {a!r}, {b!r} must be finite")
    if kind == "uniform" and not a < b:
        raise InputError(f"distribution of {name!r}: uniform needs lo < hi, got {a:g}, {b:g}")
    if kind == "normal" and not b > 0:
        raise InputError(f"distribution of {name!r}: normal needs sd > 0, got {b:g}")
    if kind == "lognormal" and not (a > 0 and b > 0):
        raise InputError(f"distribution of {name!r}: lognormal needs median > 0 and "
                         f"sigma > 0, got {a:g}, {b:g}")
    return kind, a, b


@dataclass(frozen=True)
class SensitivityResult:
    """Samples, outputs and indices of a sensitivity study.

    Attributes
    ----------
    names : list of str
        The parameters (dotted names).
    outputs : list of str
    method : str
    X : numpy.ndarray
        The samples, shape (runs, parameters), in the parameters' units.
    Y : dict
        Output -> values at the samples, shape (runs,) (NaN where a run failed).
    indices : dict
        Output -> index name -> parameter -> value: ``"S1"``, ``"S1_conf"``, ``"ST"``,
        ``"ST_conf"`` (sobol), ``"mu_star"``, ``"mu_star_conf"``, ``"sigma"`` (morris),
        ``"spearman"`` (mc); a ``_conf`` is the 95 % half-width.
    stats : dict
        Output -> mean, sd, q025, q975 over the runs.
    failed : list of str
        Messages of the runs that failed.
    seconds : float
        Wall time [s].
    notes : list of str
        What the estimates say about themselves (Sobol: an S1 above its ST beyond
        their intervals, so n is too small).
    """

    names: list
    outputs: list
    method: str
    X: np.ndarray
    Y: dict
    indices: dict
    stats: dict
    failed: list = field(default_factory=list)
    seconds: float = 0.0
    distributions: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """Plain-JSON dict (the samples apart)."""
        return {"method": self.method, "names": self.names, "outputs": self.outputs,
                "runs": int(self.X.shape[0]), "indices": self.indices, "stats": self.stats,
                "failed": self.failed, "seconds": self.seconds,
                "distributions": self.distributions, "notes": self.notes}

    def __repr__(self) -> str:
        lines = [f"SensitivityResult ({self.method}, {self.X.shape[0]} runs, "
                 f"{len(self.failed)} failed)"]
        for out in self.outputs:
            st = self.stats[out]
            lines.append(f"  {out}: mean {st['mean']:.5g}, sd {st['sd']:.3g}, 95 % "
                         f"{st['q025']:.5g} to {st['q975']:.5g}")
            for key in ("S1", "ST", "mu_star", "spearman"):
                if key in self.indices.get(out, {}):
                    conf = self.indices[out].get(f"{key}_conf", {})
                    vals = ", ".join(
                        f"{n} {v:.3g}" + (f" +- {conf[n]:.2g}" if n in conf else "")
                        for n, v in self.indices[out][key].items())
                    lines.append(f"    {key}: {vals}")
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)

    def save(self, folder: str | Path) -> list[str]:
        """Write ``sensitivity.json``, ``samples.csv`` (parameters and outputs per run)
        and ``sensitivity.png`` (indices with their intervals, output histograms) into
        an existing folder, each file whole or not at all."""
        from ..files import atomic_write_text
        from ..plot import sensitivity_figure

        folder = Path(folder)
        atomic_write_text(folder / "sensitivity.json",
                          json.dumps(self.summary(), indent=2, default=float) + "\n")
        head = ",".join(self.names + self.outputs)
        rows = [",".join([repr(float(v)) for v in self.X[i]]
                         + [repr(float(self.Y[o][i])) for o in self.outputs])
                for i in range(self.X.shape[0])]
        atomic_write_text(folder / "samples.csv", "\n".join([head] + rows) + "\n")
        sensitivity_figure(self, folder / "sensitivity.png")
        return ["sensitivity.json", "samples.csv", "sensitivity.png"]


def _salib(what: str):
    """A SALib module, or the error that says how to get it."""
    import importlib

    try:
        return importlib.import_module(f"SALib.{what}")
    except ImportError:
        raise InputError("methods 'sobol' and 'morris' need SALib: pip install "
                         "'femhotspot[uq]' (or use method 'mc')") from None


def _problem(dists: Mapping[str, tuple]) -> dict:
    names = list(dists)
    bounds, kinds = [], []
    for n in names:
        kind, a, b = dists[n]
        kinds.append(_DISTS[kind])
        bounds.append([math.log(a), b] if kind == "lognormal" else [a, b])
    return {"num_vars": len(names), "names": names, "bounds": bounds, "dists": kinds}


def _sample(problem: dict, dists: Mapping[str, tuple], n: int, method: str,
            seed: int) -> np.ndarray:
    if method == "sobol":
        sampler = _salib("sample.sobol")
        if n < 2 or n & (n - 1):
            raise InputError(f"n = {n}: Saltelli's scheme needs a power of 2 (e.g. 64, "
                             "256, 1024); it runs n (d + 2) cases")
        return sampler.sample(problem, n, calc_second_order=False, seed=seed)
    if method == "morris":
        sampler = _salib("sample.morris")
        if any(dists[k][0] != "uniform" for k in dists):
            raise InputError("method 'morris' moves each parameter between the ends of "
                             "its range: give uniform distributions, or use 'sobol'/'mc'")
        return sampler.sample(problem, n, num_levels=4, seed=seed)
    rng = np.random.default_rng(seed)
    cols = []
    for name in problem["names"]:
        kind, a, b = dists[name]
        if kind == "uniform":
            cols.append(rng.uniform(a, b, n))
        elif kind == "normal":
            cols.append(rng.normal(a, b, n))
        else:
            cols.append(a * np.exp(b * rng.standard_normal(n)))
    return np.column_stack(cols)


def _read_samples_csv(path: Path) -> dict[str, list]:
    """Columns of a samples CSV (a header of dotted names, as written; then numbers)."""
    import csv

    try:
        text = path.read_text()
    except FileNotFoundError:
        raise InputError(f"samples file {str(path)!r} does not exist") from None
    except (IsADirectoryError, UnicodeDecodeError) as exc:
        raise InputError(f"samples file {str(path)!r} is not a CSV text file "
                         f"({type(exc).__name__})") from None
    rows = [r for r in csv.reader(text.splitlines()) if r]
    if len(rows) < 3:
        raise InputError(f"samples file {str(path)!r} needs a header and at least 2 rows")
    head = [h.strip() for h in rows[0]]
    twice = sorted({h for h in head if head.count(h) > 1})
    if twice:
        raise InputError(f"samples file {str(path)!r}: the column {twice[0]!r} appears "
                         f"{head.count(twice[0])} times; give each parameter once (the "
                         "columns were merged into one before)")
    cols: dict[str, list] = {h: [] for h in head}
    for i, r in enumerate(rows[1:], 2):
        if len(r) != len(head):
            raise InputError(f"{str(path)!r} line {i}: {len(r)} values for {len(head)} "
                             "columns")
        for h, v in zip(head, r):
            try:
                cols[h].append(float(v))
            except ValueError:
                raise InputError(f"{str(path)!r} line {i}: {v!r} in column {h!r} is not "
                                 "a number") from None
    return cols


def _joint_samples(samples: Any) -> dict[str, np.ndarray]:
    """Name -> 1-D array of joint samples, from a CalibrationResult, a mapping or a CSV."""
    if hasattr(samples, "posterior_samples"):
        data = samples.posterior_samples()
        if not data:
            raise InputError("samples: this calibration has no posterior; run calibrate("
                             "..., posterior=N) (CLI: --posterior N)")
    elif isinstance(samples, (str, Path)):
        data = _read_samples_csv(Path(samples))
    elif isinstance(samples, Mapping):
        data = dict(samples)
    else:
        raise InputError(f"samples must be a CalibrationResult, a mapping name -> array or "
                         f"a CSV path, got {type(samples).__name__}")
    out: dict[str, np.ndarray] = {}
    for k, v in data.items():
        try:
            a = np.asarray(v, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InputError(f"samples[{k!r}] must be numbers") from None
        if a.size < 2 or not np.all(np.isfinite(a)):
            raise InputError(f"samples[{k!r}] must hold at least 2 finite numbers")
        out[str(k)] = a
    if not out:
        raise InputError("samples: no columns")
    sizes = {a.size for a in out.values()}
    if len(sizes) != 1:
        raise InputError(f"samples: the columns have different lengths {sorted(sizes)}; "
                         "joint samples come in rows")
    return out


def _as_float(v: Any) -> float:
    if isinstance(v, (bool, np.bool_)):
        return float(v)
    try:
        f = float(v)
    except (TypeError, ValueError):
        return math.nan
    return f


def _run_model(args):
    """One call of a user's model, checked: an exception of its own is an InputError
    naming the sample (the study was lost with a bare ZeroDivisionError), and what it
    returns must be a mapping output -> value."""
    fn, params = args
    try:
        out = fn(params)
    except Exception as exc:  # noqa: BLE001 - the model is the user's code
        raise InputError(f"the model raised {type(exc).__name__}: {exc} at the sample "
                         f"{params}") from exc
    if not isinstance(out, Mapping):
        raise InputError(f"the model returned {type(out).__name__} {out!r} at the sample "
                         f"{params}; it must return a mapping output -> value, e.g. "
                         "{'T_peak': 812.0}")
    return out


#: The output that is not a summary key: the critical piston speed of each sample.
THRESHOLD_OUTPUT = "up_threshold"


class ThresholdModel:
    """``model(params) -> {"up_threshold": ...}``: the ignition threshold [m/s] of the
    base configuration with ``params`` set (:func:`~femhotspot.studies.threshold.
    ignition_threshold`, serial in the worker that runs it, with ``options``); NaN when
    the search brackets no threshold (the bed ignites at its slowest plastic wave, or
    not up to ``up_hi``)."""

    def __init__(self, base: RunConfig, options: Mapping[str, Any] | None = None):
        self.base = base.to_dict()
        self.options = {"grid_check": False, **dict(options or {})}

    def __call__(self, params: Mapping[str, float]) -> dict[str, float]:
        from .threshold import ignition_threshold

        cfg = apply_overrides(RunConfig.from_dict(self.base),
                              [f"{k}={float(v)!r}" for k, v in params.items()])
        r = ignition_threshold(cfg, executor=None, progress=False, **self.options)
        return {THRESHOLD_OUTPUT: math.nan if r.up_threshold is None
                else float(r.up_threshold)}


def _check_solver_outputs(outputs: list, base: RunConfig) -> None:
    """Refuse an output the solver's runs do not have, before any run (the docstring's
    promise; it was found after the whole sweep): the sweep's table has the steady
    wave's or the piston's summary keys, the ignition keys with reacting kinetics, and
    :data:`THRESHOLD_OUTPUT`."""
    from .sweep import (
        DETONATION_KEYS,
        IGNITION_KEYS,
        PISTON_IGNITION_ONLY,
        PISTON_KEYS,
        STEADY_IGNITION_ONLY,
        SUMMARY_KEYS,
    )

    known = set(PISTON_KEYS if base.piston.transient else SUMMARY_KEYS)
    if not base.kinetics.inert:
        other = STEADY_IGNITION_ONLY if base.piston.transient else PISTON_IGNITION_ONLY
        known |= set(IGNITION_KEYS) - set(other)
    if base.piston.transient and base.piston.gas is not None:
        known |= {k for k in DETONATION_KEYS if k not in ("detonated", "detonation_note")}
    known.add(THRESHOLD_OUTPUT)
    bad = [o for o in outputs if o not in known]
    if bad:
        import difflib

        near = difflib.get_close_matches(bad[0], sorted(known), n=1)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise InputError(f"output {bad[0]!r} is not a summary key of these runs{hint} "
                         f"(they have {', '.join(sorted(known))})")


def _run_models(model, X, names, executor) -> list:
    from .workers import make_executor, shutdown_executor

    params = [dict(zip(names, map(float, row))) for row in X]
    ex, owned = make_executor(executor)
    try:
        return (list(ex.map(_run_model, [(model, p) for p in params], chunksize=64))
                if ex is not None else [_run_model((model, p)) for p in params])
    finally:
        if owned:
            shutdown_executor(ex, kill=False)


def sensitivity(base: RunConfig | None = None, distributions: Mapping[str, Any] | None = None,
                outputs: Sequence[str] | str = ("T_peak",), n: int = 64,
                method: str = "sobol", executor: Any = None,
                model: Callable[[dict], Mapping[str, Any]] | None = None, seed: int = 0,
                folder: str | Path | None = None, progress: bool = False,
                threshold: Mapping[str, Any] | None = None,
                samples: Any = None) -> SensitivityResult:
    """Sobol indices, Morris effects or Monte Carlo spreads of model outputs.

    Parameters
    ----------
    base : RunConfig, optional
        The configuration the samples modify (default: the HMX defaults).
    distributions : mapping
        Dotted setting name -> ``(kind, a, b)`` or ``"kind:a:b"`` (module docstring).
    outputs : sequence of str or str
        Keys of the run's ``summary()`` (comma-separated in a string), or
        ``"up_threshold"``: the critical piston speed [m/s] of each sample, a whole
        :func:`~femhotspot.studies.threshold.ignition_threshold` search per sample
        (reacting kinetics; one search per worker; NaN, and for Sobol/Morris a
        failure, where no threshold is bracketed).
    n : int
        Base sample size: Sobol ``n`` (a power of 2; ``n (d + 2)`` runs), Morris
        trajectories (``n (d + 1)`` runs), or Monte Carlo runs.
    method : {"sobol", "morris", "mc"}
    executor : None, int or concurrent.futures.Executor
        Where the runs go (as :func:`~femhotspot.studies.sweep.sweep`).
    model : callable, optional
        ``model(params) -> {output: value}`` instead of the solver (``params`` maps the
        dotted names to values): a user's own model, or a test function.
    seed : int
        Seed of the sampler and of the bootstrap (>= 0): the same seed gives the same
        samples, indices and confidence intervals.
    folder : str or Path, optional
        Run the cases as a resumable sweep in this folder (solver runs only).
    progress : bool
    threshold : mapping, optional
        Options of each sample's threshold search (``up_hi``, ``up_lo``, ``rtol``,
        ``grid_check``; default no grid check, as in
        :func:`~femhotspot.studies.threshold.ignition_threshold` otherwise).
    samples : CalibrationResult, mapping or str, optional
        Joint samples of some parameters: a calibration's posterior
        (:meth:`CalibrationResult.posterior_samples`, ``calibrate(..., posterior=N)``),
        a mapping name -> array, or the path of a CSV with one column per name (its
        ``posterior.csv``).  ``n`` of them (a seeded draw without replacement) are run,
        each with independent draws of ``distributions`` (which may then be empty).
        Method ``"mc"`` only: the samples are dependent (correlated posteriors), and
        Sobol and Morris indices assume independent inputs.

    Returns
    -------
    SensitivityResult

    Raises
    ------
    InputError
        Bad names, distributions, n or method (before any run).
    NumericalError
        When runs failed, for Sobol and Morris (their estimators need every run); the
        message counts them and quotes the first.
    """
    t0 = time.perf_counter()
    dists, joint, outputs, n = _check_sensitivity(distributions, samples, outputs, n,
                                                  method, seed)
    base = base if base is not None else load_config(None)
    if model is None:
        _check_solver_outputs(outputs, base)
    X, problem, names = _design(dists, joint, n, method, seed)
    failed: list[str] = []
    Y = {o: np.full(X.shape[0], math.nan) for o in outputs}
    solver_outputs = outputs
    if model is None and THRESHOLD_OUTPUT in outputs:
        # the critical piston speed: a threshold search per sample (each in one worker)
        if base.kinetics.inert:
            raise InputError("output up_threshold needs reacting kinetics: set "
                             "kinetics.preset (e.g. 'henson') in the base configuration")
        got = _run_models(ThresholdModel(base, threshold), X, names, executor)
        for i, g in enumerate(got):
            Y[THRESHOLD_OUTPUT][i] = _as_float(g.get(THRESHOLD_OUTPUT, math.nan))
            if not math.isfinite(Y[THRESHOLD_OUTPUT][i]):
                failed.append(f"sample {i}: no threshold bracketed")
        solver_outputs = [o for o in outputs if o != THRESHOLD_OUTPUT]
    if model is not None:
        _model_outputs(model, X, names, executor, outputs, Y)
    elif solver_outputs:
        _sweep_outputs(base, X, names, executor, folder, progress, solver_outputs, Y,
                       failed)
    indices: dict[str, dict] = {}
    stats: dict[str, dict] = {}
    for o in outputs:
        y = Y[o]
        ok = np.isfinite(y)
        stats[o] = _spread(y[ok])
        if method in ("sobol", "morris") and not ok.all():
            first = failed[0] if failed else f"output {o!r} is not a number in some runs"
            raise NumericalError(f"{int((~ok).sum())} of {y.size} runs have no {o}: the "
                                 f"{method} estimator needs every run; first: {first}")
        indices[o] = _analyse(problem, X, y, method, seed, names)
    notes = [note for o in outputs for note in _sobol_notes(o, indices[o], n)] \
        if method == "sobol" else []
    return SensitivityResult(names=names, outputs=outputs, method=method, X=X, Y=Y,
                             indices=indices, stats=stats, failed=failed, notes=notes,
                             seconds=time.perf_counter() - t0,
                             distributions={**{k: list(v) for k, v in dists.items()},
                                            **{k: ["samples", len(joint[k])] for k in joint}})


def _check_sensitivity(distributions, samples, outputs, n, method, seed):
    """sensitivity's inputs checked before any run: (distributions parsed, joint
    samples, output names, n)."""
    if method not in METHODS:
        raise InputError(f"method = {method!r}; use one of {', '.join(METHODS)}")
    joint = _joint_samples(samples) if samples is not None else {}
    if joint and method != "mc":
        raise InputError(f"samples (a posterior) are dependent draws: method {method!r} "
                         "assumes independent inputs; use method 'mc'")
    if not distributions and not joint:
        raise InputError("distributions: give at least one parameter, e.g. "
                         "{'compaction.sigma0': ('uniform', 3e6, 8e6)}")
    dists = {str(k): parse_distribution(str(k), v)
             for k, v in (distributions or {}).items()}
    both = sorted(set(dists) & set(joint))
    if both:
        raise InputError(f"{', '.join(both)}: given both a distribution and samples; "
                         "give one")
    if isinstance(outputs, str):
        outputs = [s.strip() for s in outputs.split(",") if s.strip()]
    outputs = list(outputs)
    if not outputs:
        raise InputError("outputs: name at least one summary key, e.g. T_peak")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise InputError(f"n = {n!r}: give an integer >= 2")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed = {seed!r} must be an integer >= 0")
    return dists, joint, outputs, int(n)


def _design(dists, joint, n, method, seed):
    """The sample matrix X (runs, parameters), SALib's problem and the parameter names
    (the joint samples' first, a seeded draw of n of them without replacement)."""
    problem = _problem(dists)
    X = _sample(problem, dists, n, method, seed) if dists else np.zeros((n, 0))
    if joint:
        m = len(next(iter(joint.values())))
        if n > m:
            raise InputError(f"n = {n} runs but only {m} samples: give n <= {m} (or "
                             "draw more posterior samples)")
        pick = np.random.default_rng(seed + 1).choice(m, size=n, replace=False)
        X = np.column_stack([np.column_stack([joint[k][pick] for k in joint]), X])
        problem = {**problem, "names": list(joint) + problem["names"],
                   "num_vars": len(joint) + problem["num_vars"]}
    return X, problem, list(joint) + list(dists)


def _model_outputs(model, X, names, executor, outputs, Y) -> None:
    """A user's model at every sample, into Y (output -> values)."""
    got = _run_models(model, X, names, executor)
    for o in outputs:
        if got and all(o not in g for g in got):
            raise InputError(f"the model returned no output {o!r} at any sample (it "
                             f"returns {', '.join(map(repr, got[0])) or 'nothing'})")
    for i, g in enumerate(got):
        for o in outputs:
            Y[o][i] = _as_float(g.get(o, math.nan))


def _sweep_outputs(base, X, names, executor, folder, progress, outputs, Y, failed) -> None:
    """The solver at every sample, as one sweep; its summaries into Y, its failures into
    ``failed``."""
    from .sweep import make_cases, sweep

    # Saltelli's matrices repeat samples (for one parameter AB = B): each distinct
    # sample is one case, mapped back to every row that holds it
    U, back = np.unique(X, axis=0, return_inverse=True)
    back = np.asarray(back).reshape(-1)
    axes = {name: [float(v) for v in U[:, j]] for j, name in enumerate(names)}
    make_cases(axes, base, True)        # every sample valid before any run
    res = sweep(axes, base, executor=executor, zip=True, folder=folder,
                progress=progress)
    unique_rows = res.rows()
    if len(unique_rows) != U.shape[0]:
        raise NumericalError(f"the sweep returned {len(unique_rows)} cases for "
                             f"{U.shape[0]} distinct samples")
    rows = [unique_rows[k] for k in back]
    known = set(rows[0]) if rows else set()
    keys = sorted(known - set(names) - {"case", "status", "error"})
    for o in outputs:
        if o not in known:
            raise InputError(f"output {o!r} is not a summary key of these runs "
                             f"(they have {', '.join(keys)}; and {THRESHOLD_OUTPUT}, "
                             "the critical piston speed)")
    for i, r in enumerate(rows):
        if r["status"] != "ok":
            failed.append(f"sample {i}: {r.get('error', r['status'])}")
        for o in outputs:
            Y[o][i] = _as_float(r.get(o, math.nan))


def _spread(y: np.ndarray) -> dict[str, float]:
    """Mean, standard deviation and 95 % range of an output's finite values."""
    if not y.size:
        return {"mean": math.nan, "sd": math.nan, "q025": math.nan, "q975": math.nan}
    return {"mean": float(np.mean(y)),
            "sd": float(np.std(y, ddof=1)) if y.size > 1 else math.nan,
            "q025": float(np.quantile(y, 0.025)), "q975": float(np.quantile(y, 0.975))}


def _sobol_notes(output: str, ind: dict, n: int) -> list[str]:
    """Say when the sample is too small for its Sobol estimates: a first-order index
    above the total one by more than half their two intervals (S1 <= ST always holds
    for the exact indices; the estimators cross by a little at any n, the Ishigami
    function's x2 at n = 1024 in 3 of 8 seeds, and by that much only when n is small:
    at n = 4 and 8 on it, never from 16 on)."""
    out = []
    for nm, s1 in ind.get("S1", {}).items():
        st = ind["ST"][nm]
        if s1 - st > 0.5 * (ind["S1_conf"][nm] + ind["ST_conf"][nm]):
            out.append(f"{output}: S1 of {nm} ({s1:.3g}) exceeds its ST ({st:.3g}) by "
                       "more than half their 95 % intervals: n = "
                       f"{n} is too small for these indices; double n until they agree")
    return out


def _analyse(problem, X, y, method, seed, names) -> dict:
    if method == "sobol":
        sobol = _salib("analyze.sobol")
        if np.ptp(y) == 0:
            zero = {nm: 0.0 for nm in names}
            return {"S1": zero, "S1_conf": dict(zero), "ST": dict(zero),
                    "ST_conf": dict(zero)}
        # SALib's sobol.analyze seeds its bootstrap only "if seed:", so seed 0 (our
        # default) would leave the intervals to the unseeded global RNG: a rerun gave
        # other confidence intervals.  seed + 1 is never 0.
        s = sobol.analyze(problem, y, calc_second_order=False, conf_level=0.95,
                          seed=seed + 1)
        return {k: {nm: float(v) for nm, v in zip(names, s[k])}
                for k in ("S1", "S1_conf", "ST", "ST_conf")}
    if method == "morris":
        morris = _salib("analyze.morris")
        s = morris.analyze(problem, X, y, conf_level=0.95, seed=seed)
        return {k: {nm: float(v) for nm, v in zip(names, s[k])}
                for k in ("mu_star", "mu_star_conf", "sigma")}
    from scipy.stats import spearmanr

    ok = np.isfinite(y)
    out = {}
    for j, nm in enumerate(names):
        rho = spearmanr(X[ok, j], y[ok]).statistic if ok.sum() > 2 else math.nan
        out[nm] = float(rho) if np.isfinite(rho) else 0.0
    return {"spearman": out}
