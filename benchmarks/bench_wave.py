"""Time the coupled waves (bulk + grain) at D = 748.2 and 3500 m/s, Nr = 100, melting on.

D = 748.2 and 3500 m/s are the piston speeds 106 and 1053 m/s.  Target (issue 9): at
most 0.1 s per wave on the 2-core development machine (issue 4 asked for 0.3 s; a
monolithic stiff solve of the same system with solve_ivp's BDF takes about 1.7 s).
With numba the bulk right-hand side and the grain march run compiled; without it (or
with FEMHOTSPOT_NUMBA=0) the same solve runs in Python, ~0.3 s per wave.  Measured
2026-12-22 on today's development machine: 0.10-0.17 s compiled (the bulk's SciPy BDF
stepping 0.07-0.14 s of it), 0.40-0.55 s in Python; the commit that first met the target
(95d2899) takes 0.19 s here, so the machine, not the code, moved.
Issue 32 asked for 30 ms (10 ms the aim after it).  2026-12-24, another machine (AMD
EPYC, 2 cores): 0.064 s before the compiled BDF (bulk 0.050 s), 0.017-0.019 s with it
(bulk 0.002-0.003 s), 0.012-0.013 s with the grain model's assembly cached and the
march grid split without a loop (the compiled grain march ~5 ms, the bulk ~2.7 ms,
the rest Python: the dense output's density solves ~2 ms); SciPy's BDF with the
compiled right-hand side is kept as the reference (femhotspot.steady.bulk
.BDF_BACKEND = "scipy").
2026-12-25, the inert grain step written once (femhotspot/grain/stage.py, batched and
compiled on a batch of one sphere in place of the kernel's per-node copy): ~15 % slower
in 10 paired runs against the commit before (FE P1, best of 25, medians: 21.3 -> 25.0
ms at D = 748.2, 18.9 -> 21.9 ms at 3500, on a noisier day than the lines above; this
table's grain column 12-14 -> 15-16 ms), the small-array allocations of the batched
form.
The target printed is issue 32's, 30 ms.  2026-12-25, best of 15: 17-20 ms (bulk 3-5 ms,
grain 13-14 ms; the compiled inert march itself 7.2 ms of a wave at 748.2 m/s, 938
steps of 7.6 us, by cProfile); best of 5 on the same machine minutes before: 27-29 ms.

Run:  python benchmarks/bench_wave.py [--repeat 5] [--profile]
Prints the best wall time of each case and where the time goes (bulk vs grain).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

import femhotspot as fh

CASES = [(748.2, "fem", "P1"), (748.2, "fd", "P1"), (3500.0, "fem", "P1"), (3500.0, "fd", "P1")]
TARGET = 0.030   # [s], issue 32 (issue 9 asked for 0.1 s)


def run(D: float, grain: str, element: str) -> fh.WaveResult:
    return fh.solve_wave(D=D, grain=grain, element=element, nr=100, melting=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--profile", action="store_true", help="cProfile the first case")
    args = ap.parse_args()
    from femhotspot._jit import numba_status

    print(numba_status())
    for case in CASES:  # import, compilation and first-call costs are not what we measure
        run(*case)
    print(f"{'case':28s} {'best [s]':>9s} {'bulk [s]':>9s} {'grain [s]':>9s} {'steps':>6s}  "
          f"backends  target")
    worst = 0.0
    for case in CASES:
        best, res = float("inf"), None
        for _ in range(args.repeat):
            t = time.perf_counter()
            r = run(*case)
            dt = time.perf_counter() - t
            if dt < best:
                best, res = dt, r
        worst = max(worst, best)
        name = f"D={case[0]:g} {case[1]} {case[2]}"
        print(f"{name:28s} {best:9.3f} {res.info['bulk_seconds']:9.3f} "
              f"{res.info['grain_seconds']:9.3f} {res.info['steps']:6d}  "
              f"{res.info['bulk_backend']}/{res.info['grain_backend']}  "
              f"{'ok' if best <= TARGET else 'MISSED'} (<= {TARGET} s)")
    if args.profile:
        cProfile.runctx("run(*CASES[0])", globals(), locals(), "/tmp/bench_wave.prof")
        pstats.Stats("/tmp/bench_wave.prof").sort_stats("cumtime").print_stats(25)
    print(f"slowest case: {worst:.3f} s")


if __name__ == "__main__":
    main()
