"""Ignition threshold and critical hot spot
========================================

From which impact does it ignite? The critical piston speed of a granular HMX bed and
the critical temperature of a single hot spot (Henson kinetics).

Two questions at two scales:

* the bed: the slowest piston whose steady compaction wave ignites the grains
  (``ignition_threshold``: a bisection on up, each probe a coupled reacting wave; the
  grid check repeats it on finer grain grids until two agree);
* the grain: the lowest temperature at which a hot spot of radius r_hot, held in a
  300 K sphere, runs away (``critical_hotspot``, Frank-Kamenetskii's question for one
  sphere).

    python examples/ignition_threshold.py [--out DIR] [--small]
"""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

import femhotspot as fh  # noqa: E402
from femhotspot.config import load_config  # noqa: E402
from femhotspot.plot import save_figure, threshold_figure  # noqa: E402
from femhotspot.studies.threshold import ignition_threshold  # noqa: E402

from _common import parse  # noqa: E402


def main() -> None:
    args = parse(__doc__, "figures-threshold")
    small = args.small
    # the bed: 100 um grains, phi0 0.81 (the threshold lies in the two-wave regime)
    radii = [25e-6, 100e-6]
    rows = []
    for R0 in radii:
        base = load_config(None, ["kinetics.preset=henson", f"grain.R0={R0!r}",
                                  "hotspot.nr=16"])
        res = ignition_threshold(base, rtol=0.02 if small else 0.01,
                                 grid_check=not small, executor=None if small else 2)
        rows.append(res)
        conv = ("converged" if res.converged else "NOT converged" if res.converged
                is not None else "no grid check (--small): not converged in the grid")
        print(f"R0 = {R0 * 1e6:g} um: threshold {res.up_threshold:.3f} m/s, bracket "
              f"[{res.up_lo:.3f}, {res.up_hi:.3f}] m/s ({res.regime}), grain grids nr "
              f"{', '.join(str(g['nr']) for g in res.grids)} ({conv}), "
              f"{len(res.probes)} probes")
    threshold_figure(rows, args.out / "threshold.png")

    # the grain: critical temperature of a hot spot against its radius
    r_hots = [0.5e-6, 2e-6] if small else [0.25e-6, 0.5e-6, 1e-6, 2e-6, 5e-6, 10e-6]
    crit = []
    for r in r_hots:
        c = fh.critical_hotspot(r, kinetics="henson", nr=16)
        crit.append(c)
        print(f"r_hot = {r * 1e6:g} um: T_crit {c.T_crit:.1f} K ({c.criterion} criterion, "
              f"bracket {c.T_lo:.1f}-{c.T_hi:.1f} K)")
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.semilogx([c.r_hot * 1e6 for c in crit], [c.T_crit for c in crit], "o-")
    ax.set_xlabel(r"hot-spot radius $r_{hot}$ [$\mu$m]")
    ax.set_ylabel(r"critical temperature $T_{crit}$ [K]")
    ax.set_title("Henson kinetics, 300 K surroundings")
    save_figure(fig, args.out / "critical_hotspot.png")


if __name__ == "__main__":
    main()
