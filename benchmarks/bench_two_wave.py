"""Benchmark the weak-impact answers (issue 19): not a test.

Targets (2 cores): a two-wave steady wave with FE hot spots (nr 100) <= 0.3 s warm;
``ignition_threshold`` for a 100 um bed to 1 %, through the two-wave regime, with its
grid check, < 60 s on 2 workers; a reacting transient run at 60 m/s long enough for
the ignition check < 3 min.

Run:  python benchmarks/bench_two_wave.py [--skip-threshold] [--skip-transient]
Prints each time, where it goes, and whether the target was met.
"""

from __future__ import annotations

import argparse
import time

import femhotspot as fh
from femhotspot.config import load_config
from femhotspot.studies.threshold import ignition_threshold

DMIN = 748.17


def steady(repeat: int) -> None:
    for up in (60.0, 90.0):
        fh.solve_wave(up=up, omega_speed=DMIN, grain="fem", nr=100)  # warm: compile, cache
        best, res = float("inf"), None
        for _ in range(repeat):
            t = time.perf_counter()
            r = fh.solve_wave(up=up, omega_speed=DMIN, grain="fem", nr=100)
            dt = time.perf_counter() - t
            if dt < best:
                best, res = dt, r
        i = res.info
        print(f"two-wave steady, up = {up:g} m/s, FE P1 nr 100: {best:.3f} s (bulk "
              f"{i['bulk_seconds']:.3f} s, {i['bulk_nfev']} right-hand sides; grain "
              f"{i['grain_seconds']:.3f} s, {i['steps']} steps); target 0.3 s: "
              f"{'met' if best <= 0.3 else 'NOT met'}")


def threshold() -> None:
    base = load_config(None, ["kinetics.preset=henson", "hotspot.model=fem",
                              "hotspot.nr=16", "grain.R0=100e-6"])
    t = time.perf_counter()
    res = ignition_threshold(base, rtol=0.01, up_hi=2000.0, executor=2)
    dt = time.perf_counter() - t
    grids = ", ".join(f"nr {g['nr']}: {g['up_lo']:.2f}-{g['up_hi']:.2f}" for g in res.grids)
    print(f"threshold, R0 = 100 um, Henson, 2 workers, {len(res.probes)} probes: {dt:.1f} s "
          f"-> {res.up_threshold:.2f} m/s ({res.regime}; {grids}; converged "
          f"{res.converged}); target 60 s: {'met' if dt < 60 else 'NOT met'}")


def transient() -> None:
    from femhotspot.transient import ramp, solve_piston

    mat = fh.HMX.replace(grain__R0=100e-6)
    t = time.perf_counter()
    r = solve_piston(ramp(65.0, 5e-7, smooth=True), t_end=4e-5, omega_speed=DMIN,
                     length=3.2e-2, ncells=1100, grain="fem", nr=16, kinetics="henson",
                     material=mat)
    dt = time.perf_counter() - t
    s = r.summary()
    print(f"reacting transient, 65 m/s ramped, 40 us, 1100 cells, FE P1 nr 16: {dt:.1f} s "
          f"({s['steps']} steps), ignited {s.get('ignited')}; target 180 s: "
          f"{'met' if dt < 180 else 'NOT met'}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--skip-threshold", action="store_true")
    ap.add_argument("--skip-transient", action="store_true")
    args = ap.parse_args()
    steady(args.repeat)
    if not args.skip_threshold:
        threshold()
    if not args.skip_transient:
        transient()


if __name__ == "__main__":
    main()
