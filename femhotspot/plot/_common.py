"""What every figure shares: the backend, the atomic save, the xi and time axes and
their labels, the case title, the wave markers."""

from __future__ import annotations

import io as _io
import math
from pathlib import Path

import numpy as np

from ..files import atomic_write_bytes


def pyplot():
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
    pyplot().close(fig)


#: The origin of every position and time in the wave figures: the wave's reference
#: point, where phi has completed 1 % of its rise (the plastic wave's, for two waves),
#: as the printed numbers and summary.json measure them; the head is where the
#: integration's perturbation placed it, a numerical choice (docs/validation.md).
XI_LABEL = r"$\xi$ from the wave's 1 % point [mm]"


T_LABEL = r"time since the wave's 1 % point [$\mu$s]"


def xi_ref(r) -> float:
    return float(getattr(r, "xi_reference", 0.0) or 0.0)


def t_ref(r) -> float:
    return float((getattr(r, "info", None) or {}).get("t_reference", 0.0) or 0.0)


def xi_mm(r, xi=None):
    """Positions [mm] from the reference point: the wave's, or ``xi`` [m] given."""
    return ((r.xi if xi is None else np.asarray(xi)) - xi_ref(r)) * 1e3


def t_us(r, xi):
    """The material time [us] at positions ``xi`` [m], from the reference point."""
    return (np.interp(-np.asarray(xi), -r.xi, r.t) - t_ref(r)) * 1e6


def case_title(r, grain: bool = True) -> str:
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


def mark_waves(axes, r, label: bool = True) -> None:
    """A two-wave structure: the yield state between the precursor (right, xi near 0)
    and the plastic wave, as a dotted line on every axis, named in the first axis'
    legend (a label box in the axes hid the curves under it: 10 mm of the grain
    radius at 60 m/s); draw that legend after this."""
    if getattr(r, "regime", "single") != "two-wave":
        return
    x = float(xi_mm(r, r.xi_yield))
    for k, a in enumerate(np.atleast_1d(axes).ravel()):
        a.axvline(x, color="0.4", ls=":", lw=1.0,
                  label=YIELD_LABEL if k == 0 and label else None)


#: The legend entry of the yield state's line in a two-wave structure.
YIELD_LABEL = "yield state (plastic wave left, precursor right)"


def upstream(r) -> dict | None:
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


def sci_scale(values) -> tuple[float, str]:
    """A power of ten for an axis whose values need one, and its label text (the
    offset text matplotlib would print collides with the panel title above)."""
    top = float(np.nanmax(np.abs(values)))
    if not np.isfinite(top) or top == 0.0 or 1e-2 <= top < 1e4:
        return 1.0, ""
    k = int(math.floor(math.log10(top)))
    return 10.0 ** -k, f"$10^{{{k}}}$ "
