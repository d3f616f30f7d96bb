"""The steady two-wave structure against the transient piston solver (issue 19).

At 60 and 90 m/s (phi0 = 0.81) a constant piston drives a precursor at D_min and a
slower plastic wave; after the waves have parted, their speeds, the plateau states and
the grain peak of the settled plateau parcels are compared with
``solve_wave(up, omega_speed=D_min)`` at the same mut and grain grid (FE P1).  With
``--reacting`` it also runs the ignition check of a threshold: a ramped piston at
1.25 and 0.8 times a given threshold, Henson kinetics, hot spots in every cell.

Run:  python benchmarks/validate_two_wave.py [--nr 20] [--reacting --R0 100e-6 --up 52.17]
Prints one table (docs/validation.md has its numbers).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import femhotspot as fh
from femhotspot.transient import ramp, solve_piston

DMIN = 748.17
#: (piston speed [m/s], end time [s], bed [m], cells): 2.4 cells per compaction length
CASES = [(60.0, 4e-5, 3.2e-2, 1100), (90.0, 8e-5, 6.4e-2, 2200)]


def compare(up: float, t_end: float, length: float, ncells: int, nr: int) -> None:
    t0 = time.perf_counter()
    r = solve_piston(up, t_end=t_end, omega_speed=DMIN, length=length, ncells=ncells,
                     grain="fem", nr=nr)
    wall = time.perf_counter() - t0
    st = fh.solve_wave(up=up, omega_speed=DMIN, grain="fem", nr=nr).summary()
    s = r.summary()
    phi = r.phi[-1]
    plateau = phi > 0.81 + 0.999 * (phi.max() - 0.81)
    rows = [("plastic wave speed [m/s]", s["wave_speed"], st["D"]),
            ("precursor speed [m/s]", s["precursor_speed"], st["D_precursor"]),
            ("phi between the waves", s["phi_between"], st["phi_yield"]),
            ("plateau phi", s["phi_plateau"], st["phi_end"]),
            ("plateau Ps [Pa]", s["Ps_plateau"], st["Ps_end"]),
            ("plateau rhos [kg/m3]", float(np.median(r.rhos[-1][plateau])), st["rhos_end"]),
            ("T_peak, settled plateau parcels [K]", s["T_peak"], st["T_peak"])]
    print(f"\nup = {up:g} m/s, {1e6 * t_end:g} us, {1e3 * length:g} mm, {ncells} cells, "
          f"FE P1 nr {nr}: {wall:.1f} s (start_length {1e3 * s['start_length']:.2f} mm, "
          f"T_peak_startup {s['T_peak_startup']:.1f} K)")
    print(f"  {'quantity':38s} {'transient':>14s} {'steady':>14s} {'difference':>11s}")
    for name, a, b in rows:
        print(f"  {name:38s} {a:14.6g} {b:14.6g} {100 * (a / b - 1):+10.3f} %")


def reacting(up_threshold: float, R0: float, nr: int, t_end: float, length: float) -> None:
    """Ramped pistons (0.5 us rise, smooth) at 1.25x and 0.8x the threshold."""
    mat = fh.HMX.replace(grain__R0=R0)
    for f in (1.25, 0.8):
        up = f * up_threshold
        t0 = time.perf_counter()
        r = solve_piston(ramp(up, 5e-7, smooth=True), t_end=t_end, omega_speed=DMIN,
                         length=length, ncells=round(1100 * length / 3.2e-2), grain="fem",
                         nr=nr, kinetics="henson", material=mat, stop_at_ignition=True)
        s = r.summary()
        if s["ignited"]:
            st = fh.solve_wave(up=up, omega_speed=DMIN, grain="fem", nr=nr,
                               kinetics="henson", material=mat).summary()
            what = (f"ignited: settled parcels at t = {1e6 * s['t_ignition']:.3f} us, "
                    f"x0 = {1e3 * s['x_ignition']:.2f} mm, delay after the plastic wave "
                    f"{1e6 * s['ignition_delay']:.2f} us (steady t_ignition "
                    f"{1e6 * st['t_ignition']:.2f} us); first anywhere at "
                    f"{1e6 * s['t_ignition_all']:.3f} us, x0 = "
                    f"{1e3 * s['x_ignition_all']:.2f} mm")
        elif s["t_ignition_all"] is not None:
            what = (f"settled parcels not ignited; a start-up parcel at "
                    f"{1e6 * s['t_ignition_all']:.3f} us, x0 = "
                    f"{1e3 * s['x_ignition_all']:.2f} mm")
        else:
            what = f"not ignited (reacted_max {s['reacted_max']:.3g})"
        print(f"  {f:4.2f} x {up_threshold:g} = {up:7.2f} m/s, window {1e6 * t_end:g} us, "
              f"start_length {1e3 * s['start_length']:.2f} mm: {what} "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nr", type=int, default=20)
    ap.add_argument("--reacting", action="store_true")
    ap.add_argument("--R0", type=float, default=100e-6)
    ap.add_argument("--up", type=float, default=52.17, help="the threshold [m/s]")
    ap.add_argument("--t-end", type=float, default=4e-5)
    ap.add_argument("--length", type=float, default=3.2e-2)
    ap.add_argument("--reacting-nr", type=int, default=16)
    args = ap.parse_args()
    if args.reacting:
        reacting(args.up, args.R0, args.reacting_nr, args.t_end, args.length)
        return
    for case in CASES:
        compare(*case, args.nr)


if __name__ == "__main__":
    main()
