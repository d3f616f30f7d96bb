"""Figures of the studies: the quasi-static compaction fit, the ignition threshold, the
calibration, the sensitivity and a size-distributed bed."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import _common
from ._common import T_LABEL, case_title, pyplot, t_us


def quasistatic_figure(phi, beta, fit, path: str | Path, noload=None) -> None:
    """Figures 2.2/2.3-style: intergranular stress against %TMD with the fit (semilog),
    and the no-load fraction against phi (Figure 2.4) when given."""
    plt = pyplot()
    n = 2 if noload is not None else 1
    fig, ax = plt.subplots(1, n, figsize=(6 * n, 4.5), squeeze=False)
    a = ax[0, 0]
    order = np.argsort(phi)
    a.semilogy(100 * np.asarray(phi)[order], np.asarray(beta)[order] * 1e-6, "k.",
               label="data")
    xs = np.linspace(min(phi), max(phi), 200)
    a.semilogy(100 * xs, fit.predict(xs) * 1e-6, "r-",
               label=f"fit: sigma0 = {fit.sigma0 * 1e-6:.3f} MPa, kappa = {fit.kappa:.5f}")
    a.set_xlabel("%TMD [%]")
    a.set_ylabel("intergranular stress [MPa]")
    a.grid(alpha=0.3, which="both")
    a.legend(fontsize=8)
    if noload is not None:
        (x, y), nl = noload
        b = ax[0, 1]
        b.plot(x, y, "k.", label="data")
        xs = np.linspace(min(x), max(x), 50)
        b.plot(xs, nl.fp + nl.cf * (xs - nl.fp), "r-",
               label=f"fp = {nl.fp:.4f}, cf = {nl.cf:.4f}")
        b.set_xlabel("solid volume fraction phi [-]")
        b.set_ylabel("no-load volume fraction phit [-]")
        b.grid(alpha=0.3)
        b.legend(fontsize=8)
    _common.save_figure(fig, path)


def threshold_figure(rows, path: str | Path) -> None:
    """Threshold piston speed [m/s] against grain radius R0 [um] (and diameter, on the
    top axis), one colour per phi0, markers with the final bisection bracket (on the
    finest grain grid) as error bar.  The
    single-wave limit of each phi0 is a dashed line: thresholds below it come from the
    two-wave structure.  A bed whose weakest plastic wave already ignites has its
    threshold below the yield state's particle speed: a downward triangle there (its
    up_hi); one that does not ignite up to the top, an upward triangle there (its
    up_lo)."""
    from ..steady.endstate import single_wave_limit

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for k, p in enumerate(sorted({r.phi0 for r in rows})):
        color = f"C{k}"
        sel = sorted((r for r in rows if r.phi0 == p), key=lambda r: r.R0)
        found = [r for r in sel if r.up_threshold is not None]
        x = [r.R0 * 1e6 for r in found]
        # markers, no line: a line between radii would read as an interpolation the
        # bisection never made
        thr = np.array([r.up_threshold for r in found])
        ax.errorbar(x, thr, yerr=[thr - [r.up_lo for r in found],
                                  [r.up_hi for r in found] - thr],
                    fmt="o", color=color, capsize=3,
                    label=rf"$\phi_0$ = {p:g} (bar: the final bracket)")
        ax.axhline(single_wave_limit(p), color=color, ls="--", lw=0.8,
                   label=rf"$\phi_0$ = {p:g}: single-wave limit (two waves below)")
        below = [r for r in sel if r.up_threshold is None and r.below_steady_range]
        if below:
            ax.plot([r.R0 * 1e6 for r in below], [r.up_hi for r in below], "v",
                    color=color, ms=8, label=rf"$\phi_0$ = {p:g}: below yield")
        none = [r for r in sel if r.up_threshold is None and not r.below_steady_range]
        if none:
            ax.plot([r.R0 * 1e6 for r in none], [r.up_lo for r in none], "^",
                    color=color, ms=8, label=rf"$\phi_0$ = {p:g}: none up to the top")
    ax.set_xlabel(r"grain radius $R_0$ [$\mu$m]")
    top = ax.secondary_xaxis("top", functions=(lambda v: 2.0 * v, lambda v: 0.5 * v))
    top.set_xlabel(r"grain diameter $d$ = 2 $R_0$ [$\mu$m]")
    ax.set_ylabel(r"threshold piston speed $u_p$ [m/s]")
    ax.set_title("slowest steady wave (or two-wave structure) that ignites", fontsize=10)
    ax.legend(fontsize=8)
    _common.save_figure(fig, path)


_CAL_LABELS = {"D": ("wave speed D", "m/s", 1.0), "phi_end": ("end phi", "-", 1.0),
               "Ps_end": ("end solid pressure Ps", "MPa", 1e-6),
               "zone_length": ("zone length", "mm", 1e3),
               "beta": ("intergranular stress beta", "MPa", 1e-6),
               "run_distance": ("run distance to detonation", "mm", 1e3),
               "time_to_detonation": ("time to detonation", "us", 1e6)}


_CONTROL_LABELS = {"wave.up": "piston speed up [m/s]", "wave.phi0": "phi0 [-]",
                   "phi": "phi on the loading curve [-]", "wave.D": "wave speed D [m/s]"}


def _param_text(result, n: str) -> str:
    """``name = value +- stderr unit`` for a fitted parameter (its unit from the
    setting's metadata)."""
    from ..config import setting_unit

    unit = setting_unit(n)
    unit = "" if unit in ("", "-") else f" {unit}"
    se = result.stderr[n]
    return (f"{n.split('.')[-1]} = {result.best[n]:.4g}"
            + (f" +- {se:.2g}{unit}" if se is not None else f"{unit} (no error bar)"))


def _residual_label(rs) -> str:
    """What a panel's weighted residual is: by the rows' sigmas when every row gives
    one, relative to the observation when none does (the fit's weights)."""
    given = [r["sigma"] is not None for r in rs]
    if all(given):
        return "(model - observed) / sigma [-]"
    if not any(given):
        return "(model - observed) / observed [-]"
    return "weighted residual [-]"


def calibration_figure(result, path: str | Path) -> None:
    """Data against the calibrated model, one column per observed quantity: top, the
    observations (error bars: the sigma the rows give, +- 1 sigma) and the model (error
    bars: its first-order 95 % band from the parameters' covariance); bottom, the
    weighted residuals the fit minimised (by sigma, or relative to the observation
    where no sigma is given).  The x axis is the control that varies most among that
    quantity's rows (the row number when none does).  The title gives each parameter
    with its standard error (1 sigma) and unit."""
    plt = pyplot()
    qs = list(dict.fromkeys(r["quantity"] for r in result.residuals))
    fig, axes = plt.subplots(2, len(qs), figsize=(max(6.0, 4.2 * len(qs)), 5.6), squeeze=False,
                             sharex="col", gridspec_kw={"height_ratios": [2.2, 1.0]})
    for k, q in enumerate(qs):
        ax, rx = axes[0, k], axes[1, k]
        rs = [r for r in result.residuals if r["quantity"] == q]
        keys = sorted({k for r in rs for k in r["controls"]})
        spread = {k: np.ptp([r["controls"].get(k, np.nan) for r in rs]) for k in keys}
        spread = {k: v for k, v in spread.items() if np.isfinite(v) and v > 0}
        xkey = max(spread, key=spread.get) if spread else None
        x = np.array([r["controls"][xkey] if xkey else r["row"] for r in rs], float)
        lab, unit, sc = _CAL_LABELS.get(q, (q, "", 1.0))
        obs = np.array([r["observed"] for r in rs]) * sc
        sig = np.array([r["sigma"] if r["sigma"] is not None else 0.0 for r in rs]) * sc
        mod = np.array([r["model"] for r in rs]) * sc
        band = np.array([r["band95"] if r["band95"] is not None else 0.0 for r in rs]) * sc
        ax.errorbar(x, obs, yerr=sig if sig.any() else None, fmt="o", color="k", ms=4,
                    capsize=2, label="observed" + (" +- 1 sigma (given)" if sig.any()
                                                   else " (no sigma given)"))
        order = np.argsort(x)
        ax.errorbar(x[order], mod[order], yerr=band[order] if band.any() else None,
                    fmt="s", color="C3", ms=3, capsize=2, alpha=0.8,
                    label="model" + (", 95 % band (first order)" if band.any() else ""))
        ax.set_ylabel(f"{lab} [{unit}]")
        if q == "beta" and np.all(obs > 0) and np.all(mod > 0):
            ax.set_yscale("log")    # quasi-static stresses span decades
        ax.grid(alpha=0.3, which="both")
        w = np.array([r["weighted_residual"] for r in rs])
        rx.plot(x, w, "o", color="C0", ms=4)
        rx.axhline(0.0, color="k", lw=0.8)
        rx.set_ylabel(_residual_label(rs), fontsize=8)
        rx.set_xlabel(_CONTROL_LABELS.get(xkey, xkey) if xkey else "row")
        rx.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    fit = ", ".join(_param_text(result, n) for n in result.names)
    fig.suptitle(f"calibration, chi2 {result.chi2:.3g} with {result.dof} dof "
                 f"(+- 1 standard error):\n{fit}", fontsize=9)
    fig.tight_layout()
    _common.save_figure(fig, path)


def _output_unit(name: str) -> str:
    """The unit of a steady or piston summary key ('-' dimensionless; '' unknown: a
    user's output)."""
    from ..steady.result import SUMMARY_UNITS
    from ..transient.result import PISTON_UNITS

    return SUMMARY_UNITS.get(name) or PISTON_UNITS.get(name) or ""


def sensitivity_figure(result, path: str | Path) -> None:
    """Top row: per output, the indices of each parameter with their 95 % intervals
    (Sobol S1 and ST side by side, Morris mu_star, Monte Carlo Spearman rho); bottom
    row: each output's histogram over the runs."""
    plt = pyplot()
    outs = result.outputs
    fig, axes = plt.subplots(2, len(outs), figsize=(max(4.0, 3.8 * len(outs)), 6.4),
                             squeeze=False)
    names = result.names
    short = [n.split(".")[-1] for n in names]
    x = np.arange(len(names))
    for k, o in enumerate(outs):
        ax, hx = axes[0, k], axes[1, k]
        ind = result.indices.get(o, {})
        pairs = [("S1", "first order S1"), ("ST", "total ST")] if "S1" in ind else (
            [("mu_star", "mu* (Morris)")] if "mu_star" in ind else
            [("spearman", "Spearman rho")])
        w = 0.8 / len(pairs)
        for i, (key, lab) in enumerate(pairs):
            vals = [ind[key][n] for n in names]
            conf = [ind.get(f"{key}_conf", {}).get(n, 0.0) for n in names]
            ax.bar(x + (i - (len(pairs) - 1) / 2) * w, vals, w, yerr=conf, capsize=3,
                   label=lab)
        ax.set_xticks(x)
        ax.set_xticklabels(short, rotation=30, ha="right", fontsize=8)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_title(o, fontsize=9)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3, axis="y")
        y = np.asarray(result.Y[o], float)
        y = y[np.isfinite(y)]
        if y.size:
            hx.hist(y, bins=min(40, max(5, y.size // 10)), color="C2", alpha=0.8)
        unit = _output_unit(o)
        hx.set_xlabel(f"{o} [{unit}]" if unit else f"{o} (unit not known)")
        hx.set_ylabel("runs")
        ax.set_ylabel(f"mu* [{unit or '?'}]" if pairs[0][0] == "mu_star" else
                      "index [-]", fontsize=8)
        hx.grid(alpha=0.3)
    fig.suptitle(f"sensitivity ({result.method}, {result.X.shape[0]} runs)", fontsize=9)
    fig.tight_layout()
    _common.save_figure(fig, path)


def bed_figure(result, path: str | Path) -> None:
    """A bed of several grain sizes: each class's hottest grain node along the wave
    (left, against the time since the wave's 1 % point, one line per class, R0 in um)
    and, against
    R0 with the mass fractions as grey bars (right), the classes' peak grain
    temperature or, with reacting kinetics, their ignition times (a class that does not
    ignite is a triangle at the top; the peak temperature of an ignited grain is its
    runaway's, not a prediction)."""
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    rows = result.class_rows()
    for i, (r, row) in enumerate(zip(result.classes, rows)):
        if not r.has_grain:
            continue
        a.plot(t_us(r, r.march_xi), r.march_T_max, color=f"C{i % 10}",
               label=f"R0 = {1e6 * row['R0']:.3g} um ({100 * row['mass_fraction']:.3g} %)")
    a.set_xlabel(T_LABEL)
    a.set_ylabel("hottest grain node T [K]")
    if result.has_grain:
        a.legend(fontsize=8)
    R = np.array([row["R0"] for row in rows]) * 1e6
    w = np.array([row["mass_fraction"] for row in rows])
    b2 = b.twinx()
    width = float(np.diff(np.log(R)).min()) * 0.6 if R.size > 1 else 0.3
    b2.bar(R, w, width=R * width, color="0.85", zorder=0)
    b2.set_ylabel("mass fraction [-] (bars)")
    b2.set_ylim(0, max(1.0, float(w.max()) * 1.1))
    b.set_zorder(b2.get_zorder() + 1)
    b.patch.set_visible(False)
    if result.reacting:
        lit = [i for i, row in enumerate(rows) if row["ignited"]]
        dark = [i for i, row in enumerate(rows) if not row["ignited"]]
        if lit:
            b.plot(R[lit], [rows[i]["t_ignition"] * 1e6 for i in lit], "o-", color="C1",
                   label="ignition time")
        top = max([rows[i]["t_ignition"] * 1e6 for i in lit], default=1.0) * 1.1
        if dark:
            b.plot(R[dark], [top] * len(dark), "^", color="0.3", label="not ignited")
        b.set_ylabel(r"ignition time after the 1 % point [$\mu$s]")
        b.legend(fontsize=8, loc="best")
    elif result.has_grain:
        b.plot(R, [row["T_peak"] for row in rows], "o-", color="C3", label="peak grain T")
        b.set_ylabel("peak grain T [K]")
        b.legend(fontsize=8, loc="best")
    b.set_xscale("log")
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    b.xaxis.set_major_formatter(ScalarFormatter())
    b.xaxis.set_minor_formatter(NullFormatter())
    b.set_xticks(R)
    b.set_xticklabels([f"{v:.3g}" for v in R])
    b.set_xlabel(r"grain radius R0 [$\mu$m]")
    s = result.summary()
    title = (f"{case_title(result.classes[0], grain=False)}; {result.sizes.label()}, "
             f"partition {s['partition']}")
    if "ignited_mass_fraction" in s:
        title += f"; ignited mass fraction {s['ignited_mass_fraction']:.3g}"
    fig.suptitle(title)
    fig.tight_layout()
    _common.save_figure(fig, path)
