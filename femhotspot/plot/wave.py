"""Figures of one steady wave run: the Hugoniot loci, the grid convergence, the bulk
profiles, the heating, the radii, the grain temperature field, melting's effect and the
coupled hot spot's ignition; :func:`run_figures` draws a run's set."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import _common
from ._common import (
    T_LABEL,
    XI_LABEL,
    case_title,
    mark_waves,
    pyplot,
    sci_scale,
    t_ref,
    t_us,
    upstream,
    xi_mm,
)


def hugoniot_figure(h, path: str | Path) -> None:
    """Figure 4.4: Hugoniot loci in the (a) P-V and (b) D-up planes."""
    plt = pyplot()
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
    _common.save_figure(fig, path)


def convergence_figure(conv, path: str | Path, title: str = "") -> None:
    """Grid convergence of the peak grain temperature: FE P1, FE P2 and FD.

    ``conv`` is :func:`femhotspot.studies.compare.convergence` of the comparison rows.
    (a) the peak against nr; (b) the successive differences |T(2n) - T(n)| against nr,
    labelled with the three-grid order where the sequence is asymptotic.
    """
    plt = pyplot()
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
    _common.save_figure(fig, path)


def bulk_figure(r, path: str | Path) -> None:
    """Figures 4.7 / 4.10: (a) phi and phit, (b) Ps, (c) rhos, (d) u, (e) nc, (f) T_bulk.

    A supersonic wave starts with a shock: the ambient bed ahead of it is drawn to the
    right of the head and the jump is marked (the profile behind is the relaxation)."""
    plt = pyplot()
    fig, ax = plt.subplots(3, 2, figsize=(10, 10), sharex=True)
    x = xi_mm(r)
    a = ax.ravel()
    up = upstream(r)
    head = float(xi_mm(r, 0.0))
    ahead = head + np.array([0.0, 0.06 * max(float(head - x.min()), 1e-12)])
    sc, sc_text = sci_scale(r.nc)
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
    mark_waves(a, r)
    # the compacted end (left) is high in both fractions, the bed ahead (right) low:
    # the lower left is clear of the curves
    a[0].legend(fontsize=8, loc="lower left")
    fig.suptitle(f"bulk wave structure: {case_title(r)}"
                 + (" (supersonic: a shock, then relaxation)" if up is not None else ""))
    fig.align_ylabels(ax)
    fig.tight_layout()
    _common.save_figure(fig, path)


def heating_figure(r, path: str | Path) -> None:
    """Figures 4.8 / 4.12: compaction and compressive heating rates per unit volume.

    The third curve is the Appendix 3 listing's ``S_compression``: the whole
    compressive work rate, its cold (elastic) part included."""
    plt = pyplot()
    fig, a = plt.subplots(figsize=(9.5, 4.5))
    x = xi_mm(r)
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
    mark_waves(a, r)
    # outside the axes: inside, it sat on the curves
    a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    a.set_title(case_title(r), fontsize=9)
    fig.tight_layout()
    _common.save_figure(fig, path)


def radii_figure(r, path: str | Path) -> None:
    """Figures 4.9a / 4.11a: grain radius R, localization-sphere r0 and hot-spot rc."""
    plt = pyplot()
    fig, a = plt.subplots(figsize=(7, 4.5))
    x = xi_mm(r)
    a.plot(x, r.R * 1e6, "k-", label="grain radius R")
    a.plot(x, r.r0 * 1e6, "b--", label="localization sphere r0")
    a.plot(x, r.rc * 1e6, "r-", label="localization centre rc")
    a.set_xlabel(XI_LABEL)
    a.set_ylabel(r"radius [$\mu$m]")
    a.grid(alpha=0.3)
    mark_waves(a, r)
    # outside the axes: inside, it covered the R line
    a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    a.set_title(case_title(r), fontsize=9)
    fig.tight_layout()
    _common.save_figure(fig, path)


def grain_field_figure(r, path: str | Path, title: str = "") -> None:
    """Figures 4.9b / 4.11b: grain temperature over xi and radius."""
    plt = pyplot()
    fig, a = plt.subplots(figsize=(8, 4.5))
    grain_panel(a, r, fig)
    a.set_title(title or case_title(r), fontsize=9)
    _common.save_figure(fig, path)


#: Radial rows of a grain-field figure: finer grids are resampled to this many (the
#: figure has ~400 pixel rows; Gouraud shading of a 1500-node grid took 11 s of a 15 s run).
FIGURE_ROWS = 400


def grain_panel(a, r, fig, vmax=None):
    rr, T = r.grain_r, r.T
    if rr.size > FIGURE_ROWS:
        # linear resampling onto a uniform radius grid (the nodes' own interpolant); the
        # annotated peak below is the march's, not the resampled field's
        fine = np.linspace(rr[0], rr[-1], FIGURE_ROWS)
        T = np.array([np.interp(fine, rr, row) for row in T])
        rr = fine
    pc = a.pcolormesh(xi_mm(r, r.grain_xi), rr * 1e6, T.T, shading="gouraud",
                      cmap="inferno", vmin=min(r.T.min(), r.T_bulk[0]), vmax=vmax)
    fig.colorbar(pc, ax=a, label="grain temperature [K]")
    a.set_xlabel(XI_LABEL)
    a.set_ylabel(r"$r$ (0 = contact) [$\mu$m]")
    i = int(np.argmax(r.march_T_max))
    a.annotate(f"peak {r.march_T_max[i]:.1f} K", (float(xi_mm(r, r.march_xi[i])), 0),
               xytext=(0.02, 0.9), textcoords="axes fraction", color="w",
               arrowprops={"arrowstyle": "->", "color": "w"})
    if getattr(r, "regime", "single") == "two-wave":
        xy = float(xi_mm(r, r.xi_yield))
        a.axvline(xy, color="w", ls=":", lw=1.0)
        a.annotate("yield state", (xy, 0.5), xycoords=("data", "axes fraction"),
                   rotation=90, color="w", fontsize=7, ha="right", va="center")


def melting_figure(without, with_, path: str | Path) -> None:
    """Figure 4.13: grain temperature (a) without and (b) with melting, on one colour
    scale and one xi axis.  With reacting kinetics a march stops where its grain
    ignites, so the two may end at different xi: the title says where each stopped, and
    that an ignited grain's peak is its runaway's."""
    plt = pyplot()
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 8), sharex=True)
    vmax = max(without.T.max(), with_.T.max())
    grain_panel(a, without, fig, vmax)
    a.set_xlabel("")
    a.set_title("(a) without melting", loc="left")
    grain_panel(b, with_, fig, vmax)
    b.set_title(f"(b) with melting (Tm = {with_.config.grain.Tm:g} K)"
                if with_.config is not None else "(b) with melting", loc="left")
    lo = min(float(xi_mm(without).min()), float(xi_mm(with_).min()))
    b.set_xlim(lo, max(float(xi_mm(without, 0.0)), float(xi_mm(with_, 0.0))))
    title = f"{case_title(with_)}\npeak drop from melting " \
        f"{without.march_T_max.max() - with_.march_T_max.max():.1f} K"
    stops = [(n, r) for n, r in (("a", without), ("b", with_))
             if r.info.get("ignited")]
    if stops:
        where = ", ".join(f"({n}) at {float(xi_mm(r, r.march_xi[-1])):.3g} mm"
                          for n, r in stops)
        title = (f"{case_title(with_)}\nreacting: the march stops at ignition {where}; an "
                 "ignited grain's peak is its runaway's")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    _common.save_figure(fig, path)


def ignition_figure(r, path: str | Path) -> None:
    """The reacting grain: hottest node and largest reacted fraction against the time
    since the wave's 1 % point [us] (the origin of the summary's ``t_ignition``; the
    dwell after the zone included), and the radial profiles of T [K] and reacted [-] at
    the last stored station (the igniting one if it ignited).

    Temperature is red on the left axis, the reacted fraction blue on the right (each
    axis coloured as its curves); the criterion's level is drawn on the axis it belongs
    to, and one legend names every line.
    """
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    t = t_us(r, r.march_xi)
    dwell = None if r.dwell_t is None else (r.dwell_t - t_ref(r)) * 1e6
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
    b.set_title(f"last stored station, {float(xi_mm(r, r.grain_xi[-1])):.4g} mm from "
                "the 1 % point")
    fig.suptitle(f"{case_title(r)}; kinetics {r.info.get('kinetics', '?')}")
    fig.tight_layout()
    _common.save_figure(fig, path)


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
