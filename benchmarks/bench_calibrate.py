"""Benchmark calibration (issue 20 item 1): not a test.

Times two fits of synthetic data from known parameters, serially and on a process pool
of 2 (the model runs of one Jacobian go to the pool at once):

* sigma0 and kap to end states (D, phi_end) at 6 piston speeds (end-state algebra only);
* sigma0 and muc to D and zone_length at 6 speeds (the bulk ODE per row).

Run:  python benchmarks/bench_calibrate.py
Prints the wall time, the model evaluations and the recovered values of each.
"""

from __future__ import annotations

import time

from femhotspot.config import apply_overrides, load_config
from femhotspot.studies.calibrate import _evaluate, calibrate, read_observations

SPEEDS = (150.0, 200.0, 300.0, 400.0, 600.0, 800.0)


def rows(true, keys):
    out = []
    for up in SPEEDS:
        o = read_observations([{"up": up, **{k: 1.0 for k in keys}}])[0]
        m = _evaluate(apply_overrides(true, [f"wave.up={up!r}"]), o)
        out.append({"up": up, **{k: m[k] for k in keys}})
    return out


def main() -> None:
    base = load_config(None)
    cases = [
        ("end states", ["compaction.sigma0=4e6", "compaction.kap=0.027"], ("D", "phi_end"),
         {"compaction.sigma0": None, "compaction.kap": (0.02, 0.03001)}),
        ("zone lengths", ["compaction.sigma0=4e6", "compaction.muc=150.0"],
         ("D", "zone_length"), {"compaction.sigma0": None, "compaction.muc": None}),
    ]
    for label, truth, keys, fit in cases:
        data = rows(apply_overrides(base, truth), keys)
        for ex in (None, 2):
            t = time.perf_counter()
            res = calibrate(data, fit, base=base, executor=ex)
            dt = time.perf_counter() - t
            vals = ", ".join(f"{k} = {v:.6g}" for k, v in res.best.items())
            print(f"{label}, {len(data)} rows, {'serial' if ex is None else '2 workers'}: "
                  f"{dt:.1f} s, {res.nfev} model runs ({vals})")


if __name__ == "__main__":
    main()
