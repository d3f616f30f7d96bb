"""Benchmark of the transient piston solver: bulk cell-steps per second, the run with a
hot spot in every cell, and batched grain solves against a per-cell Python loop.

    python benchmarks/bench_piston.py          # 500 m/s into 3.2 mm (seconds)
    python benchmarks/bench_piston.py --full   # issue 11's case: 200 m/s into 20 mm

Targets (issue 11): bulk >= 1e7 cell-steps/s; the full case (200 m/s into 20 mm at the
resolution of the steady-limit test, 10 cells per compaction length) with FE P1 nr = 50
hot spots in every cell under 30 s and 2 GiB.  A benchmark, not a test: it prints, it
asserts nothing.  Memory is the peak resident set of this process [MB].  The bulk runs
on the backend ``solve_piston`` picks (numba when installed: ``pip install
'femhotspot[fast]'``; ``FEMHOTSPOT_NUMBA=0`` for the numpy step); compilation is timed
apart, in a warm-up.  "computed" counts the cells the disturbance had reached.
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

from femhotspot import HMX
from femhotspot._jit import numba_status
from femhotspot.grain import build
from femhotspot.grain.enthalpy import Enthalpy
from femhotspot.transient import solve_piston


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def batched_against_loop(ncells: int, nr: int, repeats: int = 3) -> tuple[float, float]:
    """Seconds of one grain step for ``ncells`` spheres: batched, and one by one."""
    s, g = HMX.solid, HMX.grain
    model = build("fem", nr, "P1")
    law = Enthalpy(Ts0=s.Ts0, Cv=s.Cv, Tm=g.Tm, qm=g.qm, melting=True)
    rng = np.random.default_rng(0)
    # hot spots of every size and strength, some of them melting (as in a bed)
    sh = rng.uniform(0.05, 0.6, ncells)
    amp = rng.uniform(10.0, 600.0, ncells)
    u = amp[:, None] * model.deposit_profile(sh)
    dtau = rng.uniform(1e-4, 1e-2, ncells)
    model.step(u[:2], dtau[:2], law)            # factorisations, caches
    t0 = time.perf_counter()
    for _ in range(repeats):
        model.step(u, dtau, law)
    batched = (time.perf_counter() - t0) / repeats
    t0 = time.perf_counter()
    for i in range(ncells):
        model.step(u[i:i + 1], dtau[i:i + 1], law)
    loop = time.perf_counter() - t0
    return batched, loop


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="200 m/s into a 20 mm bed")
    args = ap.parse_args()
    if args.full:
        case = dict(up=200.0, t_end=7.5e-6, length=20e-3, snapshots=20)
    else:
        case = dict(up=500.0, t_end=1.2e-6, length=3.2e-3, snapshots=20)
    t0 = time.perf_counter()
    for grain in (None, "fem"):     # numba compiles (or loads its cache) on first use
        solve_piston(up=case["up"], t_end=2e-8, length=1e-3, snapshots=2, grain=grain)
    print(f"warm-up (compilation or cache load): {time.perf_counter() - t0:.1f} s")
    t0 = time.perf_counter()
    r = solve_piston(**case)
    bulk = time.perf_counter() - t0
    s = r.summary()
    rate = s["ncells"] * s["steps"] / bulk
    computed = r.info["cell_steps"] / bulk
    print(f"{numba_status()}; bulk backend {r.info['backend']}")
    # the targets are issue 11's, for its case: a smaller bed pays more per-step overhead
    verdict = (f"target 1e7: {'met' if rate >= 1e7 else 'MISSED'}" if args.full
               else "the 1e7 target is --full's")
    print(f"bulk: up = {case['up']:g} m/s, bed {case['length'] * 1e3:g} mm: {s['ncells']} "
          f"cells, {s['steps']} steps, {bulk:.2f} s, {rate:.3g} cell-steps/s ({verdict}); "
          f"wave speed {s['wave_speed']:.2f} m/s")
    print(f"  of which computed (cells the disturbance has reached): "
          f"{r.info['cell_steps'] / (s['ncells'] * s['steps']):.0%}, {computed:.3g} per s")
    t0 = time.perf_counter()
    rg = solve_piston(**case, grain="fem", element="P1", nr=50)
    full = time.perf_counter() - t0
    mem = _peak_mb()
    verdict = (f"targets 30 s, 2048 MB: {'met' if full < 30 and mem < 2048 else 'MISSED'}"
               if args.full else "the targets are --full's")
    print(f"with FE P1 nr = 50 in every cell: {full:.2f} s ({rg.info['grain_steps']} grain "
          f"steps), peak memory {mem:.0f} MB ({verdict}); T_peak "
          f"{rg.summary()['T_peak']:.1f} K")
    batched, loop = batched_against_loop(s["ncells"], 50)
    print(f"one grain step of {s['ncells']} spheres: batched {batched * 1e3:.1f} ms, per-cell "
          f"Python loop {loop * 1e3:.0f} ms: {loop / batched:.0f}x")


if __name__ == "__main__":
    main()
