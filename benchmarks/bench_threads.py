"""The threaded piston kernel beside busy processes (issue 32 item 5): it must not be
slower than one thread when the cores are busy.

Case: 300 m/s into 6 mm, 1200 cells, 0.5 us (the issue's).  For 0, 1, 2 and 4 CPU hogs
(``python -c 'while True: pass'``, as many processes) it times the run with numba's
default thread count (the ThreadTuner choosing) and with NUMBA_NUM_THREADS=1, in
turn, each in a fresh process after a warm-up (compilation is cached on disk), and
prints the medians and the ratio threads / one thread (<= 1 is the target; the
noise of a busy machine is ~10 %).

``--case gas``: the compiled gas step instead (GasJitStepper; the prompt run to
detonation of tests/test_calibrate_piston.py: 1000 m/s into 81 % TMD, 1 mm, 130 cells,
products in the pores and a surface burn, FE P1 nr 10 Henson hot spots, 0.15 us).

Run:  python benchmarks/bench_threads.py [--repeat 5] [--hogs 0,1,2,4] [--case gas]

Measured 2026-12-22 on the 2-core development machine (ratio threads / one thread,
medians of 5-9): 0.94, 0.94-1.13, 0.82-1.14 and 0.99 for 0, 1, 2 and 4 hogs, within
the noise of the busy machine (the one-thread times themselves move by 15 % between
repeats); before (a941181's tuner): 0.90, 1.64, 1.87 and 1.65.  Two such runs at once
(what pytest-xdist's two workers do), the 200 m/s steady-limit case of
tests/test_transient.py: 8.3 s each, against 19.3 s before.
The gas step had no tuner until 2026-12-25.  Measured that day (``--case gas``,
medians of 3): without it, 1 hog: 13.0 s against 3.4 s on one thread (3.82x); with it,
0.92, 1.19 and 1.01 for 0, 1 and 2 hogs (3.8, 4.3, 5.4 s against 4.1, 3.6, 5.3 s);
medians of 5 a few minutes later: 1.04, 0.90 and 1.15 (the one-thread times moved
from 3.8 to 7.5 s with the hogs: the noise of the busy machine).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

CASE = ("import time, warnings; warnings.simplefilter('ignore');"
        "from femhotspot.transient import solve_piston;"
        "t = time.perf_counter();"
        "solve_piston(300.0, 0.5e-6, length=6e-3, ncells=1200);"
        "print(time.perf_counter() - t)")
GAS_CASE = ("import time, warnings; warnings.simplefilter('ignore');"
            "from femhotspot.config import apply_overrides, load_config;"
            "from femhotspot.transient.lagrangian import solve_piston_config;"
            "c = apply_overrides(load_config(None), ['wave.up=1000.0', 'wave.phi0=0.81',"
            " 'piston.t_end=1.5e-7', 'piston.length=1e-3', 'piston.ncells=130',"
            " 'piston.snapshots=61', \"piston.grain='fem'\", 'piston.nr=10',"
            " 'piston.rise=2e-8', \"kinetics.preset='henson'\", \"piston.gas='hmx-jwl'\","
            " 'piston.burn_rate=100.0']);"
            "t = time.perf_counter();"
            "solve_piston_config(c);"
            "print(time.perf_counter() - t)")
CASES = {"dry": CASE, "gas": GAS_CASE}


def timed(env: dict, case: str = CASE) -> float:
    out = subprocess.run([sys.executable, "-c", case], env=env, capture_output=True,
                         text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--hogs", default="0,1,2,4")
    ap.add_argument("--case", choices=sorted(CASES), default="dry")
    args = ap.parse_args()
    case = CASES[args.case]
    base = dict(os.environ)
    one = {**base, "NUMBA_NUM_THREADS": "1"}
    timed(base, case)                 # compile once (the cache serves the rest)
    print(f"{'hogs':>4s} {'threads [s]':>12s} {'1 thread [s]':>13s} {'ratio':>6s}")
    for h in (int(v) for v in args.hogs.split(",")):
        hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
                for _ in range(h)]
        try:
            time.sleep(0.5)
            many, single = [], []
            for _ in range(args.repeat):
                many.append(timed(base, case))
                single.append(timed(one, case))
        finally:
            for p in hogs:
                p.kill()
                p.wait()
        a, b = statistics.median(many), statistics.median(single)
        print(f"{h:4d} {a:12.3f} {b:13.3f} {a / b:6.2f}")


if __name__ == "__main__":
    main()
