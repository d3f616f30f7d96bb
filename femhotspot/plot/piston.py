"""Figures of a piston run: the x-t diagrams (with the steady wave's fronts and the
ignitions) and the profiles at a few times."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import _common
from ._common import pyplot

#: Colour of an ignited parcel's cells after its ignition in the x-t diagram of the
#: hottest grain node: the reaction is switched off there, so the field would show the
#: parcel cooling as if it had quenched.
IGNITED_COLOUR = "0.55"


def _steady_fronts(r, material, up_end) -> list:
    """The steady fronts ``[(D [m/s], label)]`` of a constant piston: the precursor at
    D_min and the plastic wave in the two-wave regime, else the one wave."""
    from ..steady.endstate import end_state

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


def _cell_edges(r) -> tuple[np.ndarray, np.ndarray]:
    """The x-t diagram's cell corners, (nt + 1, ncells + 1) each: x [m] midway between
    the cells' centres (the two ends half a cell out, the left one the piston face),
    t [s] midway between the snapshots (the first and last at the window's ends), x at
    a time edge the mean of the two snapshots'.  Given to pcolormesh as corners
    (shading "flat"), they draw what its "auto" shading guesses from the centres, but
    without its check that every column of x is monotonic in time, which a parcel at
    rest between two snapshots fails (matplotlib then warns that the edges may be
    wrong)."""
    x = r.x
    if x.shape[1] < 2:
        xe = np.concatenate([x - 0.5, x + 0.5], axis=1)
    else:
        mid = 0.5 * (x[:, 1:] + x[:, :-1])
        xe = np.concatenate([_piston_face(r)[:, None], mid,
                             (x[:, -1] + 0.5 * (x[:, -1] - x[:, -2]))[:, None]], axis=1)
    t = np.asarray(r.t, float)
    X = np.concatenate([xe[:1], 0.5 * (xe[1:] + xe[:-1]), xe[-1:]], axis=0)
    te = np.concatenate([t[:1], 0.5 * (t[1:] + t[:-1]), t[-1:]])
    return X, np.repeat(te[:, None], X.shape[1], axis=1)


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
    plt = pyplot()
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
    Xe, Te = _cell_edges(r)
    pc = ax.pcolormesh(Xe * 1e3, Te * 1e6, Z, shading="flat", cmap=cmap, vmax=vmax)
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


def _detonation_overlay(ax, r) -> None:
    """The run to detonation over an x-t diagram (:mod:`femhotspot.transient.detonation`):
    the lead (compaction or detonation) front, the burn front and the transition."""
    from ..transient.detonation import fronts, run_to_detonation

    _, xl, _, xb = fronts(r)
    t_us = r.t * 1e6
    ax.plot(xl * 1e3, t_us, color="w", ls="--", lw=1.2, label="lead front (1 % of up)")
    ax.plot(xb * 1e3, t_us, color="tab:red", lw=1.2, label="burn front (1 % burnt)")
    d = run_to_detonation(r)
    if d["detonated"]:
        ax.plot(d["run_distance"] * 1e3, d["time_to_detonation"] * 1e6, marker="*",
                color="tab:orange", ms=12, ls="none",
                label=f"detonation: {d['detonation_speed']:.0f} m/s, run "
                      f"{1e3 * d['run_distance']:.3g} mm")
    ax.legend(fontsize=7, loc="lower right", framealpha=0.8)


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
    there, and its cooling is not a quench).  With a gas phase, an x-t diagram of the
    mixture's pressure carries the lead front, the burn front and the transition to
    detonation (``xt_P.png``).
    """
    written = []
    gpa = float(np.nanmax(r.Ps)) >= 1e9
    p_lab, p_scale = ("GPa", 1e-9) if gpa else ("MPa", 1e-6)
    fields = [("phi", r.phi, r"solid volume fraction $\phi$ [-]", 1.0),
              ("Ps", r.Ps, f"solid pressure Ps [{p_lab}]", p_scale),
              ("T_bulk", r.T_bulk, "bulk temperature [K]", 1.0)]
    if r.T_peak_history is not None:
        fields.append(("T_grain", r.T_grain_max, "hottest grain node [K]", 1.0))
    if r.burnt is not None:
        scale = 1e-9 if float(np.nanmax(r.P)) >= 1e9 else 1e-6
        fields.append(("P", r.P, f"mixture pressure P [{'GPa' if scale == 1e-9 else 'MPa'}]",
                       scale))
    up_max, up_end = r.info.get("up_max"), r.info.get("up_end")
    constant = bool(up_max) and up_end is not None and np.isclose(up_max, up_end)
    speed = (f"up = {up_end:g} m/s" if constant else
             f"up up to {up_max:g} m/s" if up_max else "")
    fronts = _steady_fronts(r, material, up_end) if constant and material else []
    marks = _ignition_marks(r)
    for name, data, label, scale in fields:
        fig = _xt_diagram(r, name, data, label, scale, fronts, marks, speed)
        if name == "P":
            _detonation_overlay(fig.axes[0], r)
        fname = f"xt_{name}.png"
        _common.save_figure(fig, folder / fname)
        written.append(fname)
    written.append(_profiles_figure(r, folder, times, speed, p_lab, p_scale))
    return written


def _profiles_figure(r, folder, times, speed, p_lab, p_scale) -> str:
    """phi, Ps, T_bulk and (with hot spots) each parcel's running peak grain
    temperature against x [mm] at ``times`` snapshot times."""
    plt = pyplot()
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
    _common.save_figure(fig, folder / "profiles.png")
    return "profiles.png"
