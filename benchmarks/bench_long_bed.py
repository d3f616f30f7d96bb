"""A 100 mm bed run to detonation: the wall time of the gas phase's target run.

The run-up case of bench_run_distance.py (HMX at 81 % of 1900 kg/m3, a 500 m/s piston
ramped smoothly over 20 ns, Henson's kinetics in FE P1 hot spots, nr 10, a surface burn
of 10 m/s at 1 GPa, n = 1) in a 100 mm bed, to 14 us (the detonation reaches the far
end at ~13.7 us), on that case's coarsest grid: cells of 12 um (8300 cells, 2 per
compaction length of the 500 m/s wave), where its run distance is within 1 % of the
finest grid's (docs/gas_phase.md section 1.5: 2.4303, 2.4101, 2.4068 mm on 12, 6 and
3 um). Prints the wall time, the steps, the run distance, the time to detonation and
the detonation speed against the products' Chapman-Jouguet speed (7462 m/s).

Run:  python benchmarks/bench_long_bed.py [--backend auto|numba|numpy] [--ncells N]
      [--t-end S]
The target: under 5 minutes on 2 cores.  Measured on 2026-12-25 (2 cores, idle): 8300
cells 237.4 s, 56,078 steps, run distance 2.527 mm, 0.605 us, 7462.7 m/s; the grid
check on 16,600 cells 613.0 s, 100,454 steps, 2.499 mm, 0.6004 us, 7462.7 m/s
(docs/gas_phase.md, section 1.7).
"""

from __future__ import annotations

import argparse
import time
import warnings

from femhotspot.eos.products import HMX_JWL, chapman_jouguet
from femhotspot.transient import ramp, solve_piston
from femhotspot.transient.gas import GasPhase, SurfaceBurn


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--backend", default="auto", choices=("auto", "numba", "numpy"))
    ap.add_argument("--ncells", type=int, default=8300)
    ap.add_argument("--t-end", type=float, default=14e-6)
    ap.add_argument("--length", type=float, default=100e-3)
    args = ap.parse_args()
    # a short run first: the kernels compile (or load from numba's cache) outside the
    # timing
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        kw = dict(grain="fem", nr=10, kinetics="henson", backend=args.backend,
                  gas=GasPhase(burn=SurfaceBurn(rate=10.0, pressure=1e9, n=1.0)))
        solve_piston(ramp(500.0, 20e-9, smooth=True), t_end=0.05e-6, length=1e-3,
                     ncells=100, snapshots=2, **kw)
        t0 = time.perf_counter()
        r = solve_piston(ramp(500.0, 20e-9, smooth=True), t_end=args.t_end,
                         length=args.length, ncells=args.ncells, snapshots=141, **kw)
        wall = time.perf_counter() - t0
    s = r.summary()
    cj = chapman_jouguet(HMX_JWL, 0.81 * 1900.0)
    D = s["detonation_speed"]
    print(f"{args.length * 1e3:.0f} mm, {args.ncells} cells, backend {r.info['backend']}: "
          f"{wall:.1f} s ({wall / 60:.2f} min), {r.steps} steps "
          f"({wall / r.steps * 1e3:.2f} ms a step)")
    print(f"run distance {s['run_distance']}, time to detonation "
          f"{s['time_to_detonation']}, detonation speed {D}"
          + ("" if D is None else f" ({D / cj.D - 1:+.4f} from CJ {cj.D:.1f})")
          + f", peak pressure {s['peak_pressure']}; energy error {r.energy_error:.2g}")


if __name__ == "__main__":
    main()
