"""Figure 4.19: against mesoscale simulations
==========================================

Figure 4.19: plastic strain and pressure through the compaction zone, up = 200, 500,
1000 m/s, for comparison with mesoscale simulations (Menikoff & Kober).

Plots (rc/r0)^3 both as femhotspot defines it (compaction dissipation only) and with
the listing's compression-work variant that reproduces the thesis' 0.034 at 200 m/s.
``--overlay FILE.csv`` adds a user's data: columns ``up`` [m/s], ``xi`` [m] (distance
behind the wave head, negative) and ``plastic_strain`` and/or ``pressure`` [Pa].

    python examples/mesoscale_comparison.py [--out DIR] [--small] [--overlay FILE.csv]
"""

import argparse
from pathlib import Path

import numpy as np

import femhotspot as fh
from femhotspot.material.localization import geometry
from femhotspot.plot import pyplot as _plt
from femhotspot.plot import save_figure
from femhotspot.studies.quasistatic import read_csv_columns


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").partition("\n")[0])
    ap.add_argument("--out", default="figures-mesoscale")
    ap.add_argument("--small", action="store_true", help="quick version (for the tests)")
    ap.add_argument("--overlay", help="CSV with up, xi, plastic_strain and/or pressure")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    speeds = (200.0, 1000.0) if args.small else (200.0, 500.0, 1000.0)
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5))
    for up in speeds:
        w = fh.solve_wave(up=up)
        x = w.xi * 1e3
        line = a.plot(x, w.plastic_strain, "-", label=f"up = {up:g} m/s")[0]
        variant = geometry(w.phi0, w.D, w.rhos, w.u, w.E_compaction + w.E_compression_work,
                           fh.HMX)["plastic_strain"]
        a.plot(x, variant, "--", color=line.get_color(), lw=0.8)
        b.plot(x, w.P * 1e-9, "-", color=line.get_color(), label=f"up = {up:g} m/s "
               f"(D = {w.D:.0f} m/s)")
        print(f"up = {up:g} m/s: D = {w.D:.1f} m/s, (rc/r0)^3 = {w.plastic_strain[-1]:.4f} "
              f"(with compressive work {variant[-1]:.4f}), P = {w.P[-1] * 1e-6:.1f} MPa")
    if args.overlay:
        d = read_csv_columns(args.overlay)
        for up in np.unique(d["up"]):
            m = d["up"] == up
            if "plastic_strain" in d:
                a.plot(d["xi"][m] * 1e3, d["plastic_strain"][m], "o", ms=3,
                       label=f"overlay, up = {up:g} m/s")
            if "pressure" in d:
                b.plot(d["xi"][m] * 1e3, d["pressure"][m] * 1e-9, "o", ms=3,
                       label=f"overlay, up = {up:g} m/s")
    a.set_xlabel("xi [mm]")
    a.set_ylabel("plastic strain (rc/r0)$^3$ [-]  (dashed: with compressive work)")
    b.set_xlabel("xi [mm]")
    b.set_ylabel("granular pressure P [GPa]")
    for ax in (a, b):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    save_figure(fig, out / "figure_4_19_mesoscale.png")


if __name__ == "__main__":
    main()
