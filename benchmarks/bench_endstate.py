"""Time ``end_state(up=...)`` for a new material: what calibration and sensitivity pay
per model run (issue 32 item 4: under 10 ms; it took 0.15-0.2 s).

Each timed call gets a material no earlier call has seen (muc and sigma0 moved), so no
cache keyed on the material helps; up = 300 m/s (a single wave) and 60 m/s (the
two-wave structure) in turn.  The compiled scan (numba, Hayes solid) is what runs by
default; ``--numpy`` times the array formulas, the reference path.

Run:  python benchmarks/bench_endstate.py [--n 40] [--numpy]
Against main, in one run (a ratio holds when the machine's speed drifts):
    farm-bench --vs 'git -C MAIN_CHECKOUT ... python benchmarks/bench_endstate.py' \\
        -- python benchmarks/bench_endstate.py
Measured 2026-12-22 on the idle 2-core machine: median 6.0 ms (fastest 5.5 ms) compiled,
36.6 ms on the numpy path, against 105 ms (fastest 84 ms) on a941181, the main before
this work, in the same session (with the test suite running beside it: 19.5 ms against
210-265 ms, before the warm-started scan).
"""

from __future__ import annotations

import argparse
import time

import femhotspot as fh
from femhotspot.steady import endstate

TARGET = 0.010


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=40, help="timed calls")
    ap.add_argument("--numpy", action="store_true", help="the array formulas")
    args = ap.parse_args()
    if args.numpy:
        endstate.SCAN_BACKEND = "numpy"
    fh.end_state(up=300.0)                 # imports and compilation are not measured
    times = []
    for k in range(args.n):
        m = fh.HMX.replace(compaction__muc=70.0 + 0.37 * k,
                           compaction__sigma0=1e6 + 1e4 * k)
        up = 300.0 if k % 2 else 60.0
        t = time.perf_counter()
        fh.end_state(up=up, material=m)
        times.append(time.perf_counter() - t)
    times.sort()
    med = times[len(times) // 2]
    print(f"end_state(up=...) for a new material ({'numpy' if args.numpy else 'auto'}): "
          f"median {1e3 * med:.1f} ms, fastest {1e3 * times[0]:.1f} ms, slowest "
          f"{1e3 * times[-1]:.1f} ms over {args.n}; target {1e3 * TARGET:.0f} ms: "
          + ("met" if med <= TARGET else "NOT met"))


if __name__ == "__main__":
    main()
