"""Matplotlib figures of the thesis (imported lazily; no physics module imports this).

Every function takes results and a path, draws with the non-interactive Agg
backend, and writes the figure atomically (PNG, or PDF if the suffix says so).
"""

from __future__ import annotations

import io as _io
import math
from pathlib import Path

import numpy as np

from .files import atomic_write_bytes

__all__ = ["save_figure", "hugoniot_figure", "convergence_figure", "bulk_figure",
           "heating_figure", "radii_figure", "grain_field_figure", "melting_figure",
           "run_figures", "sweep_figures", "quasistatic_figure", "calibration_figure",
           "sensitivity_figure", "bed_figure"]


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: str | Path) -> None:
    """Save a figure whole or not at all; the format follows the suffix."""
    import warnings

    path = Path(path)
    # every figure gets a layout pass: without it a panel's y-label runs into its
    # neighbour's ticks (2 x 3 sweep panels, the x-t diagrams)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        fig.tight_layout()
    buf = _io.BytesIO()
    fig.savefig(buf, format=path.suffix.lstrip(".") or "png", dpi=150, bbox_inches="tight")
    atomic_write_bytes(path, buf.getvalue())
    _plt().close(fig)


def hugoniot_figure(h, path: str | Path) -> None:
    """Figure 4.4: Hugoniot loci in the (a) P-V and (b) D-up planes."""
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    a.plot(h.V * 1e3, h.P * 1e-9, "k-", label=f"granular HMX, phi0 = {h.phi0:g}")
    a.plot(h.solid_V * 1e3, h.solid_P * 1e-9, "r--", label="solid HMX")
    a.set_xlabel("specific volume V [cm$^3$/g]")
    a.set_ylabel("pressure P [GPa]")
    a.set_title("(a) P-V plane")
    a.legend()
    b.plot(h.up, h.D, "k-", label=f"granular HMX, phi0 = {h.phi0:g}")
    b.plot(h.solid_up, h.solid_D, "r--", label="solid HMX")
    b.axhline(h.D_min, color="0.5", lw=0.8, ls=":")
    b.annotate(f"D_min = {h.D_min:.2f} m/s", (0.02, h.D_min), xycoords=("axes fraction", "data"),
               va="bottom", fontsize=8)
    b.set_xlabel("piston speed up [m/s]")
    b.set_ylabel("wave speed D [m/s]")
    b.set_title("(b) D-up plane")
    b.legend()
    for ax in (a, b):
        ax.grid(alpha=0.3)
    save_figure(fig, path)


def convergence_figure(conv, path: str | Path, title: str = "") -> None:
    """Grid convergence of the peak grain temperature: FE P1, FE P2 and FD.

    ``conv`` is :func:`femhotspot.studies.compare.convergence` of the comparison rows.
    (a) the peak against nr; (b) the successive differences |T(2n) - T(n)| against nr,
    labelled with the three-grid order where the sequence is asymptotic.
    """
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    marks = {"FE P1": "o-", "FE P2": "s-", "FD": "^-"}
    for label, c in conv.items():
        a.plot(c.nr, c.T_peak, marks.get(label, "o-"), label=label)
        pts = [(n, abs(d)) for n, d in zip(c.nr[1:], c.differences) if d != 0]
        if pts:
            txt = (f"{label} (order {c.orders[-1]:.2f})" if c.asymptotic
                   else f"{label} (not asymptotic)")
            b.loglog(*zip(*pts), marks.get(label, "o-"), label=txt)
    nrs = sorted({n for c in conv.values() for n in c.nr})
    for ax in (a, b):
        ax.set_xscale("log")
        ax.set_xticks(nrs)
        ax.set_xticks([], minor=True)
        ax.set_xticklabels([str(n) for n in nrs])
    a.set_xlabel("radial cells nr [-]")
    a.set_ylabel("peak grain temperature [K]")
    a.set_title("(a) peak temperature")
    b.set_xlabel("radial cells nr [-] (finer grid of each pair)")
    b.set_ylabel("|T_peak(nr) - T_peak(nr / 2)| [K]")
    b.set_title("(b) successive differences")
    for ax in (a, b):
        ax.grid(alpha=0.3, which="both")
        ax.legend()
    if title:
        fig.suptitle(title)
    save_figure(fig, path)


#: The origin of every position and time in the wave figures: the wave's reference
#: point, where phi has completed 1 % of its rise (the plastic wave's, for two waves),
#: as the printed numbers and summary.json measure them; the head is where the
#: integration's perturbation placed it, a numerical choice (docs/validation.md).
XI_LABEL = r"$\xi$ from the wave's 1 % point [mm]"
T_LABEL = r"time since the wave's 1 % point [$\mu$s]"


def _xi_ref(r) -> float:
    return float(getattr(r, "xi_reference", 0.0) or 0.0)


def _t_ref(r) -> float:
    return float((getattr(r, "info", None) or {}).get("t_reference", 0.0) or 0.0)


def _xi_mm(r, xi=None):
    """Positions [mm] from the reference point: the wave's, or ``xi`` [m] given."""
    return ((r.xi if xi is None else np.asarray(xi)) - _xi_ref(r)) * 1e3


def _t_us(r, xi):
    """The material time [us] at positions ``xi`` [m], from the reference point."""
    return (np.interp(-np.asarray(xi), -r.xi, r.t) - _t_ref(r)) * 1e6


def _case(r, grain: bool = True) -> str:
    """The wave of a figure's title; with ``grain`` and a grain model, its grain size
    (radius and diameter) and, for a size class of a bed, which class."""
    if getattr(r, "regime", "single") == "two-wave":
        text = (f"phi0 = {r.phi0:g}, up = {r.up:.1f} m/s: precursor {r.D_precursor:.1f} "
                f"m/s, plastic wave {r.D:.1f} m/s (Omega {r.omega:.3g})")
    else:
        text = (f"phi0 = {r.phi0:g}, D = {r.D:.1f} m/s, up = {r.up:.1f} m/s, "
                f"Omega = {r.omega:g}")
    R0 = getattr(getattr(getattr(r, "config", None), "grain", None), "R0", None)
    if grain and getattr(r, "has_grain", False) and isinstance(R0, float):
        text += f"\ngrain radius R0 = {1e6 * R0:.3g} um (diameter {2e6 * R0:.3g} um)"
        if r.info.get("size_class"):
            text += f", {r.info['size_class']}"
    return text


def _mark_waves(axes, r, label: bool = True) -> None:
    """A two-wave structure: the yield state between the precursor (right, xi near 0)
    and the plastic wave, as a dotted line on every axis, named in the first axis'
    legend (a label box in the axes hid the curves under it: 10 mm of the grain
    radius at 60 m/s); draw that legend after this."""
    if getattr(r, "regime", "single") != "two-wave":
        return
    x = float(_xi_mm(r, r.xi_yield))
    for k, a in enumerate(np.atleast_1d(axes).ravel()):
        a.axvline(x, color="0.4", ls=":", lw=1.0,
                  label=YIELD_LABEL if k == 0 and label else None)


#: The legend entry of the yield state's line in a two-wave structure.
YIELD_LABEL = "yield state (plastic wave left, precursor right)"


def _upstream(r) -> dict | None:
    """The ambient bed ahead of a supersonic wave's shock (the head is the post-shock
    state): phi0, no load, at rest; rhos0 and n0 from mass conservation through the
    head, phi rhos (D - u) and n (D - u) constant; Ts0 from the configuration (None
    without one)."""
    if not getattr(r, "supersonic", False):
        return None
    D, u0 = float(r.D), float(r.u[0])
    ratio = (D - u0) / D
    Ts0 = r.config.solid.Ts0 if getattr(r, "config", None) is not None else None
    return {"phi": r.phi0, "phit": r.phi0, "Ps": 0.0,
            "rhos": float(r.phi[0] * r.rhos[0] * ratio / r.phi0), "u": 0.0,
            "nc": float(r.nc[0] * ratio), "T_bulk": Ts0}


def _sci_scale(values) -> tuple[float, str]:
    """A power of ten for an axis whose values need one, and its label text (the
    offset text matplotlib would print collides with the panel title above)."""
    top = float(np.nanmax(np.abs(values)))
    if not np.isfinite(top) or top == 0.0 or 1e-2 <= top < 1e4:
        return 1.0, ""
    k = int(math.floor(math.log10(top)))
    return 10.0 ** -k, f"$10^{{{k}}}$ "


def bulk_figure(r, path: str | Path) -> None:
    """Figures 4.7 / 4.10: (a) phi and phit, (b) Ps, (c) rhos, (d) u, (e) nc, (f) T_bulk.

    A supersonic wave starts with a shock: the ambient bed ahead of it is drawn to the
    right of the head and the jump is marked (the profile behind is the relaxation)."""
    plt = _plt()
    fig, ax = plt.subplots(3, 2, figsize=(10, 10), sharex=True)
    x = _xi_mm(r)
    a = ax.ravel()
    up = _upstream(r)
    head = float(_xi_mm(r, 0.0))
    ahead = head + np.array([0.0, 0.06 * max(float(head - x.min()), 1e-12)])
    sc, sc_text = _sci_scale(r.nc)
    panels = [("phi", 1.0), ("Ps", 1e-6), ("rhos", 1.0), ("u", 1.0), ("nc", sc),
              ("T_bulk", 1.0)]
    a[0].plot(x, r.phi, "k-", label=r"$\phi$")
    a[0].plot(x, r.phit, "r--", label=r"$\phi_t$ (no-load)")
    for k, (name, f) in enumerate(panels):
        if k:
            a[k].plot(x, getattr(r, name) * f, "k-")
        if up is not None and up[name] is not None:
            # the shock: the ambient state ahead, a jump at the head
            a[k].plot(ahead, [up[name] * f] * 2, "k-")
            a[k].plot([head, head], [up[name] * f, getattr(r, name)[0] * f], "k:", lw=1.0)
            if name == "phi":
                a[k].plot(ahead, [up["phit"]] * 2, "r--")
    if up is not None:
        a[1].annotate("shock", (head, 0.5 * r.Ps[0] * 1e-6), xytext=(-40, 0),
                      textcoords="offset points", fontsize=8, va="center",
                      arrowprops={"arrowstyle": "->", "color": "0.3"})
    a[0].set_ylabel(r"volume fraction [-]")
    a[1].set_ylabel(r"solid pressure $P_s$ [MPa]")
    a[2].set_ylabel(r"solid density $\rho_s$ [kg/m$^3$]")
    a[3].set_ylabel(r"particle velocity $u$ [m/s]")
    a[4].set_ylabel(f"localization centres $n_c$ [{sc_text}1/m$^3$]")
    a[5].set_ylabel(r"bulk temperature $T$ [K]")
    for k, axk in enumerate(a):
        axk.set_title(f"({'abcdef'[k]})", loc="left")
        axk.grid(alpha=0.3)
    for axk in ax[-1]:
        axk.set_xlabel(XI_LABEL)
    _mark_waves(a, r)
    # the compacted end (left) is high in both fractions, the bed ahead (right) low:
    # the lower left is clear of the curves
    a[0].legend(fontsize=8, loc="lower left")
    fig.suptitle(f"bulk wave structure: {_case(r)}"
                 + (" (supersonic: a shock, then relaxation)" if up is not None else ""))
    fig.align_ylabels(ax)
    fig.tight_layout()
    save_figure(fig, path)


def heating_figure(r, path: str | Path) -> None:
    """Figures 4.8 / 4.12: compaction and compressive heating rates per unit volume.

    The third curve is the Appendix 3 listing's ``S_compression``: the whole
    compressive work rate, its cold (elastic) part included."""
    plt = _plt()
    fig, a = plt.subplots(figsize=(9.5, 4.5))
    x = _xi_mm(r)
    floor = 1e-12 * max(r.S_compaction.max(), 1.0)
    a.semilogy(x, np.maximum(r.S_compaction, floor), "k-", label="compaction dissipation")
    a.semilogy(x, np.maximum(np.abs(r.S_compression), floor), "r--",
               label="compression (thermal part)")
    a.semilogy(x, np.maximum(np.abs(r.S_compression_work), floor), "b:",
               label=r"whole compressive work $\rho P_s\,d(1/\rho_s)/dt$" "\n"
               "(cold elastic part included)")
    a.set_xlabel(XI_LABEL)
    a.set_ylabel("heating rate [W/m$^3$]")
    a.set_ylim(bottom=max(floor, 1e-6 * r.S_compaction.max()))
    a.grid(alpha=0.3, which="both")
    _mark_waves(a, r)
    # outside the axes: inside, it sat on the curves
    a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    a.set_title(_case(r), fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)


def radii_figure(r, path: str | Path) -> None:
    """Figures 4.9a / 4.11a: grain radius R, localization-sphere r0 and hot-spot rc."""
    plt = _plt()
    fig, a = plt.subplots(figsize=(7, 4.5))
    x = _xi_mm(r)
    a.plot(x, r.R * 1e6, "k-", label="grain radius R")
    a.plot(x, r.r0 * 1e6, "b--", label="localization sphere r0")
    a.plot(x, r.rc * 1e6, "r-", label="localization centre rc")
    a.set_xlabel(XI_LABEL)
    a.set_ylabel(r"radius [$\mu$m]")
    a.grid(alpha=0.3)
    _mark_waves(a, r)
    # outside the axes: inside, it covered the R line
    a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    a.set_title(_case(r), fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)


def grain_field_figure(r, path: str | Path, title: str = "") -> None:
    """Figures 4.9b / 4.11b: grain temperature over xi and radius."""
    plt = _plt()
    fig, a = plt.subplots(figsize=(8, 4.5))
    _grain_panel(a, r, fig)
    a.set_title(title or _case(r), fontsize=9)
    save_figure(fig, path)


#: Radial rows of a grain-field figure: finer grids are resampled to this many (the
#: figure has ~400 pixel rows; Gouraud shading of a 1500-node grid took 11 s of a 15 s run).
FIGURE_ROWS = 400


def _grain_panel(a, r, fig, vmax=None):
    rr, T = r.grain_r, r.T
    if rr.size > FIGURE_ROWS:
        # linear resampling onto a uniform radius grid (the nodes' own interpolant); the
        # annotated peak below is the march's, not the resampled field's
        fine = np.linspace(rr[0], rr[-1], FIGURE_ROWS)
        T = np.array([np.interp(fine, rr, row) for row in T])
        rr = fine
    pc = a.pcolormesh(_xi_mm(r, r.grain_xi), rr * 1e6, T.T, shading="gouraud",
                      cmap="inferno", vmin=min(r.T.min(), r.T_bulk[0]), vmax=vmax)
    fig.colorbar(pc, ax=a, label="grain temperature [K]")
    a.set_xlabel(XI_LABEL)
    a.set_ylabel(r"$r$ (0 = contact) [$\mu$m]")
    i = int(np.argmax(r.march_T_max))
    a.annotate(f"peak {r.march_T_max[i]:.1f} K", (float(_xi_mm(r, r.march_xi[i])), 0),
               xytext=(0.02, 0.9), textcoords="axes fraction", color="w",
               arrowprops={"arrowstyle": "->", "color": "w"})
    if getattr(r, "regime", "single") == "two-wave":
        xy = float(_xi_mm(r, r.xi_yield))
        a.axvline(xy, color="w", ls=":", lw=1.0)
        a.annotate("yield state", (xy, 0.5), xycoords=("data", "axes fraction"),
                   rotation=90, color="w", fontsize=7, ha="right", va="center")


def melting_figure(without, with_, path: str | Path) -> None:
    """Figure 4.13: grain temperature (a) without and (b) with melting, on one colour
    scale and one xi axis.  With reacting kinetics a march stops where its grain
    ignites, so the two may end at different xi: the title says where each stopped, and
    that an ignited grain's peak is its runaway's."""
    plt = _plt()
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 8), sharex=True)
    vmax = max(without.T.max(), with_.T.max())
    _grain_panel(a, without, fig, vmax)
    a.set_xlabel("")
    a.set_title("(a) without melting", loc="left")
    _grain_panel(b, with_, fig, vmax)
    b.set_title(f"(b) with melting (Tm = {with_.config.grain.Tm:g} K)"
                if with_.config is not None else "(b) with melting", loc="left")
    lo = min(float(_xi_mm(without).min()), float(_xi_mm(with_).min()))
    b.set_xlim(lo, max(float(_xi_mm(without, 0.0)), float(_xi_mm(with_, 0.0))))
    title = f"{_case(with_)}\npeak drop from melting " \
        f"{without.march_T_max.max() - with_.march_T_max.max():.1f} K"
    stops = [(n, r) for n, r in (("a", without), ("b", with_))
             if r.info.get("ignited")]
    if stops:
        where = ", ".join(f"({n}) at {float(_xi_mm(r, r.march_xi[-1])):.3g} mm"
                          for n, r in stops)
        title = (f"{_case(with_)}\nreacting: the march stops at ignition {where}; an "
                 "ignited grain's peak is its runaway's")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)


def run_figures(r, folder: Path, formats=("png",), companion=None) -> list[str]:
    """All figures of one run; returns the file names written."""
    written = []
    for fmt in formats:
        jobs = [(f"bulk.{fmt}", bulk_figure, (r,)), (f"heating.{fmt}", heating_figure, (r,)),
                (f"radii.{fmt}", radii_figure, (r,))]
        if r.has_grain:
            jobs.append((f"grain_temperature.{fmt}", grain_field_figure, (r,)))
            if getattr(r, "reacted", None) is not None:
                jobs.append((f"ignition.{fmt}", ignition_figure, (r,)))
            if companion is not None:
                pair = (companion, r) if r.config.hotspot.melting else (r, companion)
                jobs.append((f"melting.{fmt}", melting_figure, pair))
        for name, fn, a in jobs:
            fn(*a, folder / name)
            written.append(name)
    return written


def _groups(rows, axis, axes):
    others = [a for a in axes if a != axis]
    groups: dict = {}
    for r in rows:
        groups.setdefault(tuple(r.get(o) for o in others), []).append(r)
    return others, groups


def _label(others, key, units=None):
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


def _piston_sweep_figures(ok, axes, folder: Path, units: dict) -> list[str]:
    """A sweep of piston cases: wave speeds, plateau state and peak grain temperature
    against every numeric axis with several values."""
    plt = _plt()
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
                       label=_label(others, gkey, units))
            a.set_xlabel(_axis_label(axis, units))
            a.set_ylabel(lab)
            a.grid(alpha=0.3)
        if any(_label(others, g) for g in groups):
            ax.ravel()[0].legend(fontsize=7)
        fig.suptitle(f"piston runs against {_AXIS_NAMES.get(axis, axis)}")
        fig.tight_layout()
        name = f"sweep_piston_vs_{axis}.png"
        save_figure(fig, folder / name)
        written.append(name)
    if "up" in axes and any(_finite(r.get("t_ignition")) for r in ok):
        written.append(_ignition_run_figure(ok, axes, folder, units))
    return written


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _ignition_run_figure(ok, axes, folder: Path, units: dict | None = None) -> str:
    """Time and distance to ignition against piston speed, log-log (the form of
    run-to-detonation data): one colour per group of the other axes (e.g. R0); solid,
    the first ignition among the settled parcels (``t_ignition``, ``x_ignition``: those
    that started beyond the start-up's length, what the steady wave describes); dashed,
    the first anywhere (``t_ignition_all``, ``x_ignition_all``: from impact, as an
    experiment times it, the start-up's parcels too).  Cases that did not ignite within
    their run are left out (the table has them)."""
    plt = _plt()
    others, groups = _groups(ok, "up", axes)
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.8))
    for n, (gkey, rs) in enumerate(groups.items()):
        lab = _label(others, gkey, units)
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
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    for ax in (a, b):
        ax.set_xlabel("piston speed up [m/s]")
        ax.grid(alpha=0.3, which="both")
        for axis in (ax.xaxis, ax.yaxis):
            # plain numbers at 1, 2, 5 x 10^k: the default 7x10^1 8x10^1 ... overlap
            axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
            axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
            axis.set_minor_formatter(NullFormatter())
    a.legend(fontsize=7)
    fig.suptitle("first ignition of a parcel (transient, reacting hot spots)")
    fig.tight_layout()
    name = "ignition_vs_up.png"
    save_figure(fig, folder / name)
    return name


def _steady_ignition_figure(ok, axis, axes, folder: Path, units: dict, logx: bool) -> str:
    """A reacting steady sweep: the time to ignition against ``axis``, from the wave's
    1 % point (``t_ignition``, filled) and from the head (``t_ignition_from_head``,
    open: monotone through the single-wave limit, where the 1 % point moves from the
    plastic wave to the single wave); the cases that did not ignite in the zone (and
    dwell) are triangles along the top, so every case is on the figure."""
    plt = _plt()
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
        lab = _label(others, gkey, units)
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
    save_figure(fig, folder / name)
    return name


def sweep_figures(rows, axes, folder: Path, results: dict | None = None,
                  units: dict | None = None) -> list[str]:
    """Figures 4.14-4.17 from a sweep's tidy rows; returns the file names written.

    For every numeric axis with several values: bulk end states and zone length
    (4.14, 4.16 for phi0) and hot-spot measures (4.15) against it; for an ``omega``
    axis with results at hand, the profiles along the wave (4.17).
    """
    plt = _plt()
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
        panels = [("D", "wave speed $D$ [m/s]", 1.0, False),
                  ("phi_end", r"final $\phi$ [-]", 1.0, False),
                  ("Ps_end", "final $P_s$ [GPa]" if gpa else "final $P_s$ [MPa]",
                   1e-9 if gpa else 1e-6, False),
                  ("rhos_end", r"final $\rho_s$ [kg/m$^3$]", 1.0, False),
                  ("zone_length", "zone length [mm]", 1e3, True)]
        fig, ax = plt.subplots(2, 3, figsize=(13, 7))
        for k, (key, lab, scale, log) in enumerate(panels):
            a = ax.ravel()[k]
            for gkey, rs in groups.items():
                rs = sorted(rs, key=lambda r: r[axis])
                a.plot(_xs(rs, axis, units), [r[key] * scale for r in rs], "o-",
                       ms=3, label=_label(others, gkey, units))
            a.set_xlabel(_axis_label(axis, units))
            a.set_ylabel(lab)
            if log:
                a.set_yscale("log")
            if logx:
                a.set_xscale("log")
            a.grid(alpha=0.3)
        ax.ravel()[-1].axis("off")
        if any(_label(others, g) for g in groups):
            ax.ravel()[0].legend(fontsize=7)
        fig.suptitle(f"bulk model against {_AXIS_NAMES.get(axis, axis)} "
                     "(Figures 4.14, 4.16)")
        name = f"sweep_bulk_vs_{axis}.png"
        save_figure(fig, folder / name)
        written.append(name)
        hot = [("S_compaction_max", "peak compaction heating [W/m$^3$]", True),
               ("plastic_strain_end", "$(r_c/r_0)^3$ at the end [-]", False),
               ("liquid_fraction_max", "liquid volume fraction [-]", False),
               ("T_ratio", "T_peak / T_bulk_end [-]", False)]
        fig, ax = plt.subplots(2, 2, figsize=(10, 7))
        for a, (key, lab, log) in zip(ax.ravel(), hot):
            for gkey, rs in groups.items():
                rs = sorted(rs, key=lambda r: r[axis])
                y = [(r["T_peak"] / r["T_bulk_end"]) if key == "T_ratio" else r[key]
                     for r in rs]
                a.plot(_xs(rs, axis, units), y, "o-", ms=3,
                       label=_label(others, gkey, units))
            a.set_xlabel(_axis_label(axis, units))
            a.set_ylabel(lab)
            if log:
                a.set_yscale("log")
            if logx:
                a.set_xscale("log")
            a.grid(alpha=0.3)
        if any(_label(others, g) for g in groups):
            ax.ravel()[0].legend(fontsize=7)
        fig.suptitle(f"localization against {_AXIS_NAMES.get(axis, axis)} "
                     "(Figure 4.15)")
        name = f"sweep_hotspot_vs_{axis}.png"
        save_figure(fig, folder / name)
        written.append(name)
        if any(isinstance(r.get("ignited"), (bool, np.bool_)) for r in ok):
            written.append(_steady_ignition_figure(ok, axis, axes, folder, units, logx))
    if results and "omega" in axes:
        fig, ax = plt.subplots(2, 2, figsize=(11, 8))
        for r in ok:
            res = results.get(r["case"])
            if res is None:
                continue
            # a 2-D sweep repeats each Omega: name the other axes too
            lab = rf"$\Omega$ = {r['omega']:g}" + "".join(
                f", {_value_text(k, r[k], units)}" for k in axes if k != "omega"
                and isinstance(r.get(k), (int, float)))
            x = _xi_mm(res)
            ax[0, 0].plot(x, res.phi, label=lab)
            ax[0, 1].semilogy(x, np.maximum(res.S_compaction, 1.0), label=lab)
            ax[1, 0].plot(x, res.rc * 1e6, label=lab)
            if res.has_grain:
                ax[1, 1].plot(_xi_mm(res, res.march_xi), res.march_T_max, label=lab)
        for a, lab in zip(ax.ravel(), (r"$\phi$ [-]", "compaction heating [W/m$^3$]",
                                        r"$r_c$ [$\mu$m]", "peak grain temperature [K]")):
            a.set_xlabel(XI_LABEL)
            a.set_ylabel(lab)
            a.grid(alpha=0.3)
            a.legend(fontsize=7)
        fig.suptitle("effect of Omega (Figure 4.17)")
        save_figure(fig, folder / "sweep_omega_profiles.png")
        written.append("sweep_omega_profiles.png")
    return written


def quasistatic_figure(phi, beta, fit, path: str | Path, noload=None) -> None:
    """Figures 2.2/2.3-style: intergranular stress against %TMD with the fit (semilog),
    and the no-load fraction against phi (Figure 2.4) when given."""
    plt = _plt()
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
    save_figure(fig, path)


#: Colour of an ignited parcel's cells after its ignition in the x-t diagram of the
#: hottest grain node: the reaction is switched off there, so the field would show the
#: parcel cooling as if it had quenched.
IGNITED_COLOUR = "0.55"


def _steady_fronts(r, material, up_end) -> list:
    """The steady fronts ``[(D [m/s], label)]`` of a constant piston: the precursor at
    D_min and the plastic wave in the two-wave regime, else the one wave."""
    from .steady.endstate import end_state

    try:
        es = end_state(up=up_end, phi0=r.phi0, material=material)
    except Exception:  # noqa: BLE001 - a figure's overlay, not a result
        return []
    if es.precursor is not None:
        return [(es.precursor.D, "precursor D$_{min}$"), (es.D, "plastic wave")]
    return [(es.D, "steady wave D")]


def _piston_face(r) -> np.ndarray:
    """The piston face's position [m] at each snapshot: the first cell's left face."""
    if r.x.shape[1] < 2:
        return r.x[:, 0]
    return r.x[:, 0] - 0.5 * (r.x[:, 1] - r.x[:, 0])


def _ignition_marks(r) -> dict | None:
    """Where and when the parcels ignite on an x-t diagram: every ignited parcel's
    (x [mm], t [us]) at its ignition (x interpolated along its path), the first
    developed one (the summary's ``t_ignition``), and the path of the parcel that
    started at ``start_length`` (the developed parcels start to its right)."""
    if r.t_ignition is None:
        return None
    t_ign = np.asarray(r.t_ignition, float)
    lit = np.flatnonzero(np.isfinite(t_ign))
    x_ign = np.array([np.interp(t_ign[i], r.t, r.x[:, i]) for i in lit])
    s = r.summary()
    first = None
    if s.get("t_ignition") is not None:
        i = int(np.argmin(np.abs(r.m - s["m_ignition"])))
        first = (float(np.interp(s["t_ignition"], r.t, r.x[:, i])) * 1e3,
                 s["t_ignition"] * 1e6)
    L0 = r.info.get("start_length")
    path = None
    x0 = r._x0()
    if L0 is not None and x0[-1] > L0:
        j = int(np.searchsorted(x0, L0))
        path = r.x[:, j] * 1e3
    return {"x": x_ign * 1e3, "t": t_ign[lit] * 1e6, "first": first, "path": path,
            "criterion": s.get("ignition_criterion", "local"), "L0": L0}


def _draw_ignition(ax, marks, t_us) -> None:
    if marks is None:
        return
    if marks["path"] is not None:
        ax.plot(marks["path"], t_us, color="w", ls="-.", lw=0.8,
                label=f"parcel from start_length {1e3 * marks['L0']:.3g} mm "
                "(developed to its right)")
    if marks["x"].size:
        ax.plot(marks["x"], marks["t"], ".", color="C3", ms=2,
                label=f"a parcel ignites ({marks['criterion']})")
    if marks["first"] is not None:
        ax.plot(*marks["first"], "*", color="C3", mec="w", ms=12,
                label=rf"first developed ignition, t = {marks['first'][1]:.3g} $\mu$s")


def _xt_diagram(r, name, data, label, scale, fronts, marks, speed):
    """One x-t diagram: the field over Eulerian x [mm] and t [us], its colour scale
    ending at the 99.5th percentile (the start-up spike at the piston face would wash
    out the waves), the piston drawn as a grey region left of its face, the steady
    fronts and the ignitions over it."""
    plt = _plt()
    from matplotlib.patches import Patch

    t_us = r.t * 1e6
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    X = r.x * 1e3
    Tt = np.repeat(t_us[:, None], X.shape[1], axis=1)
    Z = np.ma.masked_invalid(data * scale)
    handles = []
    cmap = plt.get_cmap("viridis")
    if name == "T_grain" and marks is not None:
        after = Tt * 1e-6 > np.where(np.isfinite(r.t_ignition), r.t_ignition, np.inf)
        Z = np.ma.masked_where(after, Z)
        cmap = cmap.with_extremes(bad=IGNITED_COLOUR)
        if after.any():
            handles.append(Patch(color=IGNITED_COLOUR, label="ignited (its reaction "
                                 "stops there: not drawn)"))
    shown = Z.compressed()
    vmax = float(np.percentile(shown, 99.5)) if shown.size else None
    pc = ax.pcolormesh(X, Tt, Z, shading="auto", cmap=cmap, vmax=vmax)
    fig.colorbar(pc, ax=ax, label=label + " (scale to 99.5 %)", extend="max")
    face = _piston_face(r) * 1e3
    left = min(0.0, float(np.min(face)))
    ax.fill_betweenx(t_us, left, face, color="0.85", lw=0)
    ax.plot(face, t_us, color="k", lw=1.0)
    ax.annotate("piston", (0.5 * (left + face[-1]), 0.97 * t_us[-1]), ha="center",
                va="top", fontsize=8, rotation=90 if face[-1] - left < 0.15 *
                (float(np.max(X)) - left) else 0)
    x0 = float(face[0]) * 1e-3
    for k, (D, lab) in enumerate(fronts):
        ax.plot((x0 + D * r.t) * 1e3, t_us, color="w", ls=("--", ":")[k % 2], lw=1,
                label=f"{lab} {D:.1f} m/s")
    _draw_ignition(ax, marks, t_us)
    ax.set_xlim(left, float(np.max(X)))
    ax.set_ylim(0.0, float(t_us[-1]))
    h, _ = ax.get_legend_handles_labels()
    if h or handles:
        ax.legend(handles=h + handles, fontsize=7, loc="lower right", framealpha=0.8)
    ax.set_xlabel("x from the piston's start [mm]")
    ax.set_ylabel(r"t from impact [$\mu$s]")
    ax.set_title(f"x-t diagram: {label.split(' [')[0]}" + (f", {speed}" if speed
                                                             else ""), fontsize=10)
    return fig


def piston_figures(r, folder: Path, times: int = 4, material=None) -> list[str]:
    """x-t diagrams (Eulerian x from the piston's start [mm] against t from impact
    [us]) of phi, Ps, T_bulk and, with hot spots, each parcel's peak grain
    temperature; profiles at ``times`` snapshot times.

    The titles name the piston speed.  For a constant piston and a ``material``, the
    steady waves' fronts (x = D t from the piston's start, the precursor at D_min in the
    two-wave regime) are drawn over the diagrams.  Colour scales end at the 99.5th
    percentile (the colour bar says so), so that the start-up spike at the piston
    does not wash out the waves; pressures are in MPa below 1 GPa.  The piston is the
    grey region left of its face.  With reacting kinetics every parcel's ignition is a
    red dot, the first developed one (the summary's ``t_ignition``) a star, and the
    path of the parcel that started at ``start_length`` a dash-dotted line; in the grain
    diagram an ignited parcel is grey after its ignition (its reaction is switched off
    there, and its cooling is not a quench).
    """
    written = []
    gpa = float(np.nanmax(r.Ps)) >= 1e9
    p_lab, p_scale = ("GPa", 1e-9) if gpa else ("MPa", 1e-6)
    fields = [("phi", r.phi, r"solid volume fraction $\phi$ [-]", 1.0),
              ("Ps", r.Ps, f"solid pressure Ps [{p_lab}]", p_scale),
              ("T_bulk", r.T_bulk, "bulk temperature [K]", 1.0)]
    if r.T_peak_history is not None:
        fields.append(("T_grain", r.T_grain_max, "hottest grain node [K]", 1.0))
    up_max, up_end = r.info.get("up_max"), r.info.get("up_end")
    constant = bool(up_max) and up_end is not None and np.isclose(up_max, up_end)
    speed = (f"up = {up_end:g} m/s" if constant else
             f"up up to {up_max:g} m/s" if up_max else "")
    fronts = _steady_fronts(r, material, up_end) if constant and material else []
    marks = _ignition_marks(r)
    for name, data, label, scale in fields:
        fig = _xt_diagram(r, name, data, label, scale, fronts, marks, speed)
        fname = f"xt_{name}.png"
        save_figure(fig, folder / fname)
        written.append(fname)
    written.append(_profiles_figure(r, folder, times, speed, p_lab, p_scale))
    return written


def _profiles_figure(r, folder, times, speed, p_lab, p_scale) -> str:
    """phi, Ps, T_bulk and (with hot spots) each parcel's running peak grain
    temperature against x [mm] at ``times`` snapshot times."""
    plt = _plt()
    ks = np.unique(np.linspace(0, r.t.size - 1, times + 1).round().astype(int))[1:]
    n = 4 if r.T_peak_history is not None else 3
    fig, ax = plt.subplots(n, 1, figsize=(8, 2.6 * n), sharex=True)
    for k in ks:
        lab = rf"t = {r.t[k] * 1e6:.3g} $\mu$s"
        ax[0].plot(r.x[k] * 1e3, r.phi[k], label=lab)
        ax[1].plot(r.x[k] * 1e3, r.Ps[k] * p_scale, label=lab)
        ax[2].plot(r.x[k] * 1e3, r.T_bulk[k], label=lab)
        if n == 4:
            ax[3].plot(r.x[k] * 1e3, r.T_peak_history[k], label=lab)
    labels = [r"$\phi$ [-]", f"$P_s$ [{p_lab}]", "bulk $T$ [K]",
              "parcel's peak grain $T$ so far [K]"]
    for a, lab in zip(ax, labels):
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    ax[0].set_title(f"profiles, {speed}" if speed else "profiles", fontsize=10)
    ax[-1].set_xlabel("x from the piston's start [mm]")
    save_figure(fig, folder / "profiles.png")
    return "profiles.png"


def threshold_figure(rows, path: str | Path) -> None:
    """Threshold piston speed [m/s] against grain radius R0 [um] (and diameter, on the
    top axis), one colour per phi0, markers with the final bisection bracket (on the
    finest grain grid) as error bar.  The
    single-wave limit of each phi0 is a dashed line: thresholds below it come from the
    two-wave structure.  A bed whose weakest plastic wave already ignites has its
    threshold below the yield state's particle speed: a downward triangle there (its
    up_hi); one that does not ignite up to the top, an upward triangle there (its
    up_lo)."""
    from .steady.endstate import single_wave_limit

    plt = _plt()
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
    save_figure(fig, path)


def ignition_figure(r, path: str | Path) -> None:
    """The reacting grain: hottest node and largest reacted fraction against the time
    since the wave's 1 % point [us] (the origin of the summary's ``t_ignition``; the
    dwell after the zone included), and the radial profiles of T [K] and reacted [-] at
    the last stored station (the igniting one if it ignited).

    Temperature is red on the left axis, the reacted fraction blue on the right (each
    axis coloured as its curves); the criterion's level is drawn on the axis it belongs
    to, and one legend names every line.
    """
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    t = _t_us(r, r.march_xi)
    dwell = None if r.dwell_t is None else (r.dwell_t - _t_ref(r)) * 1e6
    s = r.summary()
    crit, thr = s.get("ignition_criterion", "local"), s.get("ignition_threshold", 0.5)
    lines = a.plot(t, r.march_T_max, color="C3", label="hottest node T")
    if dwell is not None:
        lines += a.plot(dwell, r.dwell_T_max, color="C3", ls="--",
                        label="T, dwell after the zone")
    # a linear axis from the reference point (the symlog one from the head spent most
    # of its width on the head's numerical approach)
    a.set_xlabel(T_LABEL)
    a.set_ylabel("T [K]", color="C3")
    a.tick_params(axis="y", colors="C3")
    a2 = a.twinx()
    lines += a2.plot(t, r.march_reacted_max, color="C0", label="largest reacted")
    if dwell is not None:
        lines += a2.plot(dwell, r.dwell_reacted_max, color="C0", ls="--",
                         label="reacted, dwell")
    if crit == "runaway":
        lines.append(a.axhline(thr, color="C3", lw=0.8, ls=":",
                               label=f"runaway level {thr:.0f} K"))
    else:
        what = "node" if crit == "local" else "mass"
        lines.append(a2.axhline(thr, color="C0", lw=0.8, ls=":",
                                label=f"ignition: {what} reacted {thr:g}"))
    a2.set_ylabel("reacted fraction [-]", color="C0")
    a2.tick_params(axis="y", colors="C0")
    a2.set_ylim(0, 1.02)
    a.legend(lines, [ln.get_label() for ln in lines], fontsize=8, loc="upper left")
    a.set_title("ignited {:.4g} us after the 1 % point ({})".format(
        1e6 * s["t_ignition"], crit) if s.get("ignited") else f"not ignited ({crit})")
    if s.get("ignited"):
        a.axvline(1e6 * s["t_ignition"], color="0.4", lw=0.8, ls="--")
    rr = r.grain_r * 1e6
    pl = b.plot(rr, r.T[-1], color="C3", label="T")
    b.set_xlabel(r"r from the contact [$\mu$m]")
    b.set_ylabel("T [K]", color="C3")
    b.tick_params(axis="y", colors="C3")
    b2 = b.twinx()
    pl += b2.plot(rr, r.reacted[-1], color="C0", label="reacted")
    b2.set_ylabel("reacted fraction [-]", color="C0")
    b2.tick_params(axis="y", colors="C0")
    b2.set_ylim(0, 1.02)
    b.legend(pl, [ln.get_label() for ln in pl], fontsize=8, loc="upper right")
    b.set_title(f"last stored station, {float(_xi_mm(r, r.grain_xi[-1])):.4g} mm from "
                "the 1 % point")
    fig.suptitle(f"{_case(r)}; kinetics {r.info.get('kinetics', '?')}")
    fig.tight_layout()
    save_figure(fig, path)


_CAL_LABELS = {"D": ("wave speed D", "m/s", 1.0), "phi_end": ("end phi", "-", 1.0),
               "Ps_end": ("end solid pressure Ps", "MPa", 1e-6),
               "zone_length": ("zone length", "mm", 1e3),
               "beta": ("intergranular stress beta", "MPa", 1e-6)}
_CONTROL_LABELS = {"wave.up": "piston speed up [m/s]", "wave.phi0": "phi0 [-]",
                   "phi": "phi on the loading curve [-]", "wave.D": "wave speed D [m/s]"}


def _param_text(result, n: str) -> str:
    """``name = value +- stderr unit`` for a fitted parameter (its unit from the
    setting's metadata)."""
    from .config import setting_unit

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
    plt = _plt()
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
    save_figure(fig, path)


def _output_unit(name: str) -> str:
    """The unit of a steady or piston summary key ('-' dimensionless; '' unknown: a
    user's output)."""
    from .steady.result import SUMMARY_UNITS
    from .transient.result import PISTON_UNITS

    return SUMMARY_UNITS.get(name) or PISTON_UNITS.get(name) or ""


def sensitivity_figure(result, path: str | Path) -> None:
    """Top row: per output, the indices of each parameter with their 95 % intervals
    (Sobol S1 and ST side by side, Morris mu_star, Monte Carlo Spearman rho); bottom
    row: each output's histogram over the runs."""
    plt = _plt()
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
    save_figure(fig, path)


def bed_figure(result, path: str | Path) -> None:
    """A bed of several grain sizes: each class's hottest grain node along the wave
    (left, against the time since the wave's 1 % point, one line per class, R0 in um)
    and, against
    R0 with the mass fractions as grey bars (right), the classes' peak grain
    temperature or, with reacting kinetics, their ignition times (a class that does not
    ignite is a triangle at the top; the peak temperature of an ignited grain is its
    runaway's, not a prediction)."""
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    rows = result.class_rows()
    for i, (r, row) in enumerate(zip(result.classes, rows)):
        if not r.has_grain:
            continue
        a.plot(_t_us(r, r.march_xi), r.march_T_max, color=f"C{i % 10}",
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
    title = (f"{_case(result.classes[0], grain=False)}; {result.sizes.label()}, "
             f"partition {s['partition']}")
    if "ignited_mass_fraction" in s:
        title += f"; ignited mass fraction {s['ignited_mass_fraction']:.3g}"
    fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path)
