"""Benchmark of the transient piston solver (bulk part): cell-steps per second.

    python benchmarks/bench_piston.py          # 500 m/s into 3.2 mm (seconds)
    python benchmarks/bench_piston.py --full   # issue 11's case: 200 m/s into 20 mm

Target (issue 11): bulk >= 1e7 cell-steps/s; the full case with FE P1 nr = 50 hot spots
in every cell under 30 s and 2 GiB.  The hot spots are not coupled yet; this measures
the bulk only.  A benchmark, not a test: it prints, it asserts nothing.
"""

from __future__ import annotations

import argparse
import resource
import time

from femhotspot.transient import solve_piston


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="200 m/s into a 20 mm bed")
    args = ap.parse_args()
    if args.full:
        case = dict(up=200.0, t_end=18e-6, length=20e-3, snapshots=20)
    else:
        case = dict(up=500.0, t_end=1.2e-6, length=3.2e-3, snapshots=20)
    t0 = time.perf_counter()
    r = solve_piston(**case)
    dt = time.perf_counter() - t0
    s = r.summary()
    rate = s["ncells"] * s["steps"] / dt
    mem = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"up = {case['up']:g} m/s, bed {case['length'] * 1e3:g} mm: {s['ncells']} cells, "
          f"{s['steps']} steps, {dt:.2f} s, {rate:.3g} cell-steps/s (target 1e7: "
          f"{'ok' if rate >= 1e7 else 'MISSED'}), peak memory {mem:.0f} MB")
    print(f"wave speed {s['wave_speed']:.2f} m/s, energy error {s['energy_error']:.1e}")


if __name__ == "__main__":
    main()
