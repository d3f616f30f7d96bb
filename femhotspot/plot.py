"""Matplotlib figures of the thesis (imported lazily; no physics module imports this).

Every function takes results and a path, draws with the non-interactive Agg
backend, and writes the figure atomically (PNG, or PDF if the suffix says so).
"""

from __future__ import annotations

import io as _io
from pathlib import Path

import numpy as np

from .io import atomic_write_bytes

__all__ = ["save_figure", "hugoniot_figure", "convergence_figure"]


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: str | Path) -> None:
    """Save a figure whole or not at all; the format follows the suffix."""
    path = Path(path)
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


def convergence_figure(rows, path: str | Path, title: str = "") -> None:
    """Grid convergence of the peak grain temperature: FE P1, FE P2 and FD."""
    from .compare import observed_orders

    plt = _plt()
    orders = observed_orders(rows)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    marks = {"FE P1": "o-", "FE P2": "s-", "FD": "^-"}
    for label, lst in orders.items():
        rs = sorted((r for r in rows if r.label == label), key=lambda r: r.nr)
        a.plot([r.nr for r in rs], [r.T_peak for r in rs], marks.get(label, "o-"), label=label)
        pts = [(n, e) for n, e, _ in lst if e > 0]
        ps = [p for _, _, p in lst if np.isfinite(p)]
        if pts:
            txt = f"{label} (order {np.median(ps):.2f})" if ps else label
            b.loglog(*zip(*pts), marks.get(label, "o-"), label=txt)
    nrs = sorted({r.nr for r in rows})
    for ax in (a, b):
        ax.set_xscale("log")
        ax.set_xticks(nrs)
        ax.set_xticks([], minor=True)
        ax.set_xticklabels([str(n) for n in nrs])
    a.set_xlabel("radial cells nr")
    a.set_ylabel("peak grain temperature [K]")
    a.set_title("(a) peak temperature")
    b.set_xlabel("radial cells nr")
    b.set_ylabel("|T_peak - T_peak(finest)| [K]")
    b.set_title("(b) error against the finest grid")
    for ax in (a, b):
        ax.grid(alpha=0.3, which="both")
        ax.legend()
    if title:
        fig.suptitle(title)
    save_figure(fig, path)
