"""Figures of a sweep: each output against the swept axis, one curve per value of the
others (steady waves and piston runs)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import _common
from ._common import XI_LABEL, pyplot, xi_mm


def _groups(rows, axis, axes):
    others = [a for a in axes if a != axis]
    groups: dict = {}
    for r in rows:
        groups.setdefault(tuple(r.get(o) for o in others), []).append(r)
    return others, groups


def label_of(others, key, units=None):
    return ", ".join(_value_text(o, v, units) for o, v in zip(others, key)) or None


#: Axis names a figure spells out (a sweep's column -> what it is).
_AXIS_NAMES = {"R0": "grain radius R0", "d50": "grain diameter d50",
               "up": "piston speed up", "D": "wave speed D", "phi0": "phi0",
               "omega": "Omega", "muc": "compaction viscosity muc"}


def _axis_scale(axis: str, units: dict | None) -> tuple[float, str]:
    """``(factor, unit)`` in which a figure gives an axis' values: grain sizes and
    other lengths in um (as the field quotes them; 0.0001 m runs together on a tick
    line), the column's own unit otherwise ('-' for a dimensionless or unknown one)."""
    unit = (units or {}).get(axis) or "-"
    if unit == "m" and axis.split(".")[-1] in ("R0", "d50", "R", "r0", "rc"):
        return 1e6, "um"
    return 1.0, unit


def _value_text(name: str, value, units: dict | None = None) -> str:
    """``name = value unit`` for a legend (``up = 60 m/s``, ``R0 = 100 um``); a
    grain size in um as the field says it, a dimensionless value bare."""
    short = name.split(".")[-1]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if units is None and short in ("R0", "d50"):
            return f"{name} = {1e6 * value:g} um"
        scale, unit = _axis_scale(name, units)
        return f"{name} = {scale * value:g}" + ("" if unit == "-" else f" {unit}")
    return f"{name} = {value}"


def _axis_label(axis: str, units: dict) -> str:
    """``axis [unit]``, in the unit :func:`_axis_scale` gives (``[-]`` for a
    dimensionless or unknown axis)."""
    _, unit = _axis_scale(axis, units)
    return f"{_AXIS_NAMES.get(axis, axis)} [{unit}]"


def _xs(rows, axis, units) -> list[float]:
    """The ``axis`` values of ``rows`` in the figure's unit (:func:`_axis_scale`)."""
    scale, _ = _axis_scale(axis, units)
    return [scale * r[axis] for r in rows]


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _piston_sweep_figures(ok, axes, folder: Path, units: dict) -> list[str]:
    """A sweep of piston cases: wave speeds, plateau state and peak grain temperature
    against every numeric axis with several values."""
    plt = pyplot()
    written = []
    panels = [("wave_speed", "compaction-wave speed [m/s]", 1.0),
              ("precursor_speed", "precursor speed [m/s]", 1.0),
              ("phi_plateau", "plateau phi [-]", 1.0),
              ("Ps_plateau", "plateau Ps [MPa]", 1e-6),
              ("T_peak", "peak grain temperature [K]", 1.0)]
    panels = [p for p in panels
              if any(np.isfinite(r.get(p[0], np.nan)) for r in ok)]
    for axis in axes:
        vals = [r[axis] for r in ok if isinstance(r.get(axis), (int, float))]
        if len(set(vals)) < 2 or not panels:
            continue
        others, groups = _groups(ok, axis, axes)
        fig, ax = plt.subplots(1, len(panels), figsize=(3.6 * len(panels), 3.6),
                               squeeze=False)
        for a, (key, lab, scale) in zip(ax.ravel(), panels):
            for gkey, rs in groups.items():
                rs = sorted(rs, key=lambda r: r[axis])
                a.plot(_xs(rs, axis, units), [r[key] * scale for r in rs], "o-", ms=3,
                       label=label_of(others, gkey, units))
            a.set_xlabel(_axis_label(axis, units))
            a.set_ylabel(lab)
            a.grid(alpha=0.3)
        if any(label_of(others, g) for g in groups):
            ax.ravel()[0].legend(fontsize=7)
        fig.suptitle(f"piston runs against {_AXIS_NAMES.get(axis, axis)}")
        fig.tight_layout()
        name = f"sweep_piston_vs_{axis}.png"
        _common.save_figure(fig, folder / name)
        written.append(name)
    if "up" in axes and any(_finite(r.get("t_ignition")) for r in ok):
        written.append(_ignition_run_figure(ok, axes, folder, units))
    if "up" in axes and any(_finite(r.get("run_distance")) for r in ok):
        written.append(_pop_plot_figure(ok, axes, folder, units))
    return written


def _pop_plot_figure(ok, axes, folder: Path, units: dict | None = None) -> str:
    """Run distance and time to detonation against piston speed, log-log (the form of a
    Pop plot), one colour per group of the other axes (grain size, porosity); the
    cases that did not detonate within their run are left out (the table has them, with
    their ``detonation_note``)."""
    plt = pyplot()
    others, groups = _groups(ok, "up", axes)
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.8))
    for n, (gkey, rs) in enumerate(groups.items()):
        rr = sorted((r for r in rs if _finite(r.get("run_distance"))
                     and _finite(r.get("time_to_detonation"))), key=lambda r: r["up"])
        if not rr:
            continue
        up = [r["up"] for r in rr]
        lab = label_of(others, gkey, units) or None
        a.loglog(up, [1e3 * r["run_distance"] for r in rr], "o-", ms=4, color=f"C{n}",
                 label=lab)
        b.loglog(up, [1e6 * r["time_to_detonation"] for r in rr], "o-", ms=4,
                 color=f"C{n}")
    a.set_ylabel("run distance to detonation [mm]")
    b.set_ylabel("time to detonation [us]")
    _speed_loglog(a, b)
    if a.get_legend_handles_labels()[0]:
        a.legend(fontsize=7)
    fig.suptitle("run to detonation (gas phase, burning grains): a Pop plot's form")
    fig.tight_layout()
    name = "detonation_vs_up.png"
    _common.save_figure(fig, folder / name)
    return name


def _speed_loglog(*axes) -> None:
    """Log-log axes against the piston speed, ticked with plain numbers at 1, 2, 5 x
    10^k (the default 7x10^1 8x10^1 ... overlap)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    for ax in axes:
        ax.set_xlabel("piston speed up [m/s]")
        ax.grid(alpha=0.3, which="both")
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
            axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
            axis.set_minor_formatter(NullFormatter())


def _ignition_run_figure(ok, axes, folder: Path, units: dict | None = None) -> str:
    """Time and distance to ignition against piston speed, log-log (the form of
    run-to-detonation data): one colour per group of the other axes (e.g. R0); solid,
    the first ignition among the settled parcels (``t_ignition``, ``x_ignition``: those
    that started beyond the start-up's length, what the steady wave describes); dashed,
    the first anywhere (``t_ignition_all``, ``x_ignition_all``: from impact, as an
    experiment times it, the start-up's parcels too).  Cases that did not ignite within
    their run are left out (the table has them)."""
    plt = pyplot()
    others, groups = _groups(ok, "up", axes)
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.8))
    for n, (gkey, rs) in enumerate(groups.items()):
        lab = label_of(others, gkey, units)
        for tk, xk, style, what in (("t_ignition", "x_ignition", "o-", "settled parcels"),
                                    ("t_ignition_all", "x_ignition_all", "s--",
                                     "first anywhere")):
            rr = sorted((r for r in rs if _finite(r.get(tk)) and _finite(r.get(xk))),
                        key=lambda r: r["up"])
            if not rr:
                continue
            up = [r["up"] for r in rr]
            name = f"{lab}, {what}" if lab else what
            a.loglog(up, [1e6 * r[tk] for r in rr], style, ms=4, color=f"C{n}",
                     label=name)
            b.loglog(up, [1e3 * r[xk] for r in rr], style, ms=4, color=f"C{n}")
    a.set_ylabel("time to ignition [us]")
    b.set_ylabel("run distance to ignition [mm]")
    _speed_loglog(a, b)
    a.legend(fontsize=7)
    fig.suptitle("first ignition of a parcel (transient, reacting hot spots)")
    fig.tight_layout()
    name = "ignition_vs_up.png"
    _common.save_figure(fig, folder / name)
    return name


def _steady_ignition_figure(ok, axis, axes, folder: Path, units: dict, logx: bool) -> str:
    """A reacting steady sweep: the time to ignition against ``axis``, from the wave's
    1 % point (``t_ignition``, filled) and from the head (``t_ignition_from_head``,
    open: monotone through the single-wave limit, where the 1 % point moves from the
    plastic wave to the single wave); the cases that did not ignite in the zone (and
    dwell) are triangles along the top, so every case is on the figure."""
    plt = pyplot()
    others, groups = _groups(ok, axis, axes)
    fig, a = plt.subplots(figsize=(7, 4.2))
    def flag(r):
        v = r.get("ignited")
        return bool(v) if isinstance(v, (bool, np.bool_)) else None

    top = max([1e6 * r["t_ignition_from_head"] for r in ok
               if flag(r) and _finite(r.get("t_ignition_from_head"))]
              + [1e6 * r["t_ignition"] for r in ok
                 if flag(r) and _finite(r.get("t_ignition"))],
              default=1.0) * 1.3
    for n, (gkey, rs) in enumerate(groups.items()):
        rs = sorted(rs, key=lambda r: r[axis])
        lab = label_of(others, gkey, units)
        lit = [r for r in rs if flag(r) and _finite(r.get("t_ignition"))]
        dark = [r for r in rs if flag(r) is False]
        if lit:
            a.plot(_xs(lit, axis, units), [1e6 * r["t_ignition"] for r in lit], "o-",
                   color=f"C{n}", ms=4, label=(f"{lab}: " if lab else "")
                   + "from the 1 % point")
            head = [r for r in lit if _finite(r.get("t_ignition_from_head"))]
            if head:
                a.plot(_xs(head, axis, units),
                       [1e6 * r["t_ignition_from_head"] for r in head], "o--",
                       color=f"C{n}", ms=4, mfc="none",
                       label=(f"{lab}: " if lab else "") + "from the head")
        if dark:
            a.plot(_xs(dark, axis, units), [top] * len(dark), "v", color=f"C{n}",
                   ms=6, label=(f"{lab}: " if lab else "") + "not ignited")
    a.set_xlabel(_axis_label(axis, units))
    a.set_ylabel(r"time to ignition [$\mu$s]")
    if logx:
        a.set_xscale("log")
    a.set_yscale("log")
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    # plain numbers at 1, 2, 5 x 10^k (not 6x10^0)
    a.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    a.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    a.yaxis.set_minor_formatter(NullFormatter())
    a.grid(alpha=0.3, which="both")
    a.legend(fontsize=7)
    crit = next((r.get("ignition_criterion") for r in ok if r.get("ignition_criterion")),
                None)
    a.set_title("steady wave, reacting hot spots"
                + (f" (criterion {crit})" if isinstance(crit, str) else ""), fontsize=9)
    fig.tight_layout()
    name = f"ignition_vs_{axis}.png"
    _common.save_figure(fig, folder / name)
    return name


def _panels_figure(groups, others, axis, units, logx, panels, shape, figsize, title,
                   path) -> None:
    """One panel per (key, label, scale, log) of ``panels``: that output against the
    swept axis, a curve per group of the other axes.  The key ``"T_ratio"`` is
    T_peak / T_bulk_end."""
    fig, ax = pyplot().subplots(*shape, figsize=figsize)
    for a, (key, lab, scale, log) in zip(ax.ravel(), panels):
        for gkey, rs in groups.items():
            rs = sorted(rs, key=lambda r: r[axis])
            y = [(r["T_peak"] / r["T_bulk_end"]) if key == "T_ratio" else
                 r[key] if scale == 1.0 else r[key] * scale for r in rs]
            a.plot(_xs(rs, axis, units), y, "o-", ms=3,
                   label=label_of(others, gkey, units))
        a.set_xlabel(_axis_label(axis, units))
        a.set_ylabel(lab)
        if log:
            a.set_yscale("log")
        if logx:
            a.set_xscale("log")
        a.grid(alpha=0.3)
    for a in ax.ravel()[len(panels):]:
        a.axis("off")
    if any(label_of(others, g) for g in groups):
        ax.ravel()[0].legend(fontsize=7)
    fig.suptitle(title)
    _common.save_figure(fig, path)


def _omega_profiles(ok, axes, results, units, path) -> None:
    """Figure 4.17: the profiles along the wave of every Omega of the sweep."""
    fig, ax = pyplot().subplots(2, 2, figsize=(11, 8))
    for r in ok:
        res = results.get(r["case"])
        if res is None:
            continue
        # a 2-D sweep repeats each Omega: name the other axes too
        lab = rf"$\Omega$ = {r['omega']:g}" + "".join(
            f", {_value_text(k, r[k], units)}" for k in axes if k != "omega"
            and isinstance(r.get(k), (int, float)))
        x = xi_mm(res)
        ax[0, 0].plot(x, res.phi, label=lab)
        ax[0, 1].semilogy(x, np.maximum(res.S_compaction, 1.0), label=lab)
        ax[1, 0].plot(x, res.rc * 1e6, label=lab)
        if res.has_grain:
            ax[1, 1].plot(xi_mm(res, res.march_xi), res.march_T_max, label=lab)
    for a, lab in zip(ax.ravel(), (r"$\phi$ [-]", "compaction heating [W/m$^3$]",
                                    r"$r_c$ [$\mu$m]", "peak grain temperature [K]")):
        a.set_xlabel(XI_LABEL)
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle("effect of Omega (Figure 4.17)")
    _common.save_figure(fig, path)


def sweep_figures(rows, axes, folder: Path, results: dict | None = None,
                  units: dict | None = None) -> list[str]:
    """Figures 4.14-4.17 from a sweep's tidy rows; returns the file names written.

    For every numeric axis with several values: bulk end states and zone length
    (4.14, 4.16 for phi0) and hot-spot measures (4.15) against it; for an ``omega``
    axis with results at hand, the profiles along the wave (4.17).
    """
    written = []
    units = units or {}
    ok = [r for r in rows if r["status"] == "ok"]
    if ok and "D" not in ok[0]:
        return _piston_sweep_figures(ok, axes, folder, units)
    for axis in axes:
        vals = [r[axis] for r in ok if isinstance(r.get(axis), (int, float))]
        if len(set(vals)) < 2:
            continue
        others, groups = _groups(ok, axis, axes)
        # an axis spanning decades (omega 1 .. 1e4) on a log scale; pressures in the
        # unit their size asks for (a 60 m/s bed's 0.06 GPa reads better as 61 MPa)
        logx = min(vals) > 0 and max(vals) / min(vals) > 100
        gpa = max((abs(r.get("Ps_end") or 0.0) for r in ok), default=0.0) >= 1e9
        bulk = [("D", "wave speed $D$ [m/s]", 1.0, False),
                ("phi_end", r"final $\phi$ [-]", 1.0, False),
                ("Ps_end", "final $P_s$ [GPa]" if gpa else "final $P_s$ [MPa]",
                 1e-9 if gpa else 1e-6, False),
                ("rhos_end", r"final $\rho_s$ [kg/m$^3$]", 1.0, False),
                ("zone_length", "zone length [mm]", 1e3, True)]
        name = f"sweep_bulk_vs_{axis}.png"
        _panels_figure(groups, others, axis, units, logx, bulk, (2, 3), (13, 7),
                       f"bulk model against {_AXIS_NAMES.get(axis, axis)} "
                       "(Figures 4.14, 4.16)", folder / name)
        written.append(name)
        hot = [("S_compaction_max", "peak compaction heating [W/m$^3$]", 1.0, True),
               ("plastic_strain_end", "$(r_c/r_0)^3$ at the end [-]", 1.0, False),
               ("liquid_fraction_max", "liquid volume fraction [-]", 1.0, False),
               ("T_ratio", "T_peak / T_bulk_end [-]", 1.0, False)]
        name = f"sweep_hotspot_vs_{axis}.png"
        _panels_figure(groups, others, axis, units, logx, hot, (2, 2), (10, 7),
                       f"localization against {_AXIS_NAMES.get(axis, axis)} "
                       "(Figure 4.15)", folder / name)
        written.append(name)
        if any(isinstance(r.get("ignited"), (bool, np.bool_)) for r in ok):
            written.append(_steady_ignition_figure(ok, axis, axes, folder, units, logx))
    if results and "omega" in axes:
        _omega_profiles(ok, axes, results, units, folder / "sweep_omega_profiles.png")
        written.append("sweep_omega_profiles.png")
    return written
