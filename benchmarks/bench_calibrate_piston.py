"""How smooth a piston run's run distance is in a parameter, and what a fit to it costs.

The prompt case of bench_run_distance.py (1000 m/s ramped over 20 ns into HMX at 81 %
TMD, Henson's kinetics in FE P1 hot spots of nr 10, products in the pores, a surface
burn at 1 GPa, n = 1) on its coarsest grid (1.5 mm, 225 cells of 6.7 um, to 0.22 us),
run at burn rates of 0.9-1.1 times 100 m/s.  Prints the run distance and the time to
detonation of each, the slope of a quadratic trend in ln(rate), the wiggle about it
(sd and largest), and the central secants over +-1e-2 and +-0.1 in ln(rate) at 100 m/s:
what sets the Jacobian step of a calibration with piston rows
(femhotspot.studies.calibrate.PISTON_JAC_STEP).  With --fit, also the time and the runs
of a fit of the burn rate to the run distance at 100 m/s (sigma 2 um) from 75 m/s.

Run:  python benchmarks/bench_calibrate_piston.py [--cells 225] [--fit]
Measured on 2026-12-25 (2 cores, beside other work): slope -143 um, wiggle sd 1.07 um
(largest 1.93 um, 0.4 % of 269 um); time: slope -34.5 ns, wiggle 0.14 ns; secants
-22 um over +-1e-2 (6 times too small) and -142 um over +-0.1.
"""

from __future__ import annotations

import argparse
import math
import time
import warnings

import numpy as np

from femhotspot.config import apply_overrides, load_config
from femhotspot.studies.calibrate import calibrate
from femhotspot.transient.lagrangian import solve_piston_config

FACTORS = (0.9, 0.95, 0.96, 0.97, 0.98, 0.99, 1.0, 1.01, 1.02, 1.03, 1.04, 1.05, 1.1)


def base(cells: int):
    return apply_overrides(load_config(None), [
        "wave.up=1000.0", "wave.phi0=0.81", "piston.t_end=2.2e-7", "piston.length=1.5e-3",
        f"piston.ncells={cells}", "piston.snapshots=111", "piston.grain='fem'",
        "piston.nr=10", "piston.rise=2e-8", "kinetics.preset='henson'",
        "piston.gas='hmx-jwl'", "piston.burn_rate=100.0"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=225)
    ap.add_argument("--fit", action="store_true")
    args = ap.parse_args()
    cfg = base(args.cells)
    warnings.simplefilter("ignore", RuntimeWarning)
    rd, td = {}, {}
    for f in FACTORS:
        t0 = time.perf_counter()
        s = solve_piston_config(apply_overrides(cfg, [f"piston.burn_rate={100.0 * f!r}"])
                                ).summary()
        rd[f], td[f] = s["run_distance"], s["time_to_detonation"]
        print(f"rate {100.0 * f:6.1f} m/s: run distance {rd[f] * 1e6:.3f} um, time "
              f"{td[f] * 1e9:.3f} ns ({time.perf_counter() - t0:.1f} s)", flush=True)
    x = np.log(np.array(FACTORS))
    for name, q, unit, sc in (("run distance", rd, "um", 1e6), ("time", td, "ns", 1e9)):
        y = np.array([q[f] for f in FACTORS]) * sc
        c = np.polyfit(x, y, 2)
        w = y - np.polyval(c, x)
        sec = {h: (q[round(math.exp(h), 2)] - q[round(math.exp(-h), 2)]) * sc
               / (math.log(round(math.exp(h), 2)) - math.log(round(math.exp(-h), 2)))
               for h in (0.01, 0.1)}
        print(f"{name}: trend slope {c[1]:.4g} {unit} per unit ln(rate), wiggle sd "
              f"{w.std():.3g} {unit} (largest {np.abs(w).max():.3g}, "
              f"{w.std() / y.mean():.2%}); secants {sec[0.01]:.4g} (+-1e-2), "
              f"{sec[0.1]:.4g} (+-0.1) {unit}")
    if args.fit:
        t0 = time.perf_counter()
        res = calibrate([{"up": 1000.0, "run_distance": rd[1.0],
                          "sigma_run_distance": 2e-6}], ["piston.burn_rate"],
                        base=apply_overrides(cfg, ["piston.burn_rate=75.0"]))
        print(f"fit from 75 m/s: {res.best['piston.burn_rate']:.4g} +- "
              f"{res.stderr['piston.burn_rate']:.3g} m/s, {res.nfev} runs, "
              f"{time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
