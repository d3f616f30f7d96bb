"""The run to detonation under grid refinement: run distance, time to detonation and
detonation speed of one burning bed on successively halved cells, with the observed
order of convergence (the verification ladder's rung (e); docs/gas_phase.md).

The case: a 1000 m/s piston, smoothly ramped over ``--rise`` (the impulsive start's
one-cell shock would ignite the piston face's parcel at a time set by the grid, not by
the physics), into HMX at 81 % of 1900 kg/m3 with Henson's kinetics in FE P1 hot spots
(nr 10) and a fast surface burn (100 m/s at 1 GPa, n = 1), in a 1.5 mm bed to 0.22 us,
with a snapshot every ``t_end / (snapshots - 1)`` (the run distance and the time are
known to that spacing).  Each grid halves the last one's cells.  The observed order is
p = log2(|q1 - q2| / |q2 - q3|) of the three finest; the Chapman-Jouguet speed of the
products (7462 m/s) is printed beside the detonation speed.

Run:  python benchmarks/bench_run_distance.py [--cells 225,450,900] [--snapshots 111]
The numbers of 2026-12-24 are in the closing note of the gas-phase issue.
"""

from __future__ import annotations

import argparse
import math
import time
import warnings

from femhotspot.eos.products import HMX_JWL, chapman_jouguet
from femhotspot.transient import ramp, solve_piston
from femhotspot.transient.gas import GasPhase, SurfaceBurn


def run(ncells: int, snapshots: int, rise: float) -> dict:
    """One grid's run to detonation (the module docstring's case)."""
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = solve_piston(ramp(1000.0, rise, smooth=True) if rise > 0 else 1000.0,
                         t_end=0.22e-6, length=1.5e-3, ncells=ncells, grain="fem", nr=10,
                         snapshots=snapshots, kinetics="henson", backend="numpy",
                         gas=GasPhase(burn=SurfaceBurn(rate=100.0, pressure=1e9, n=1.0)))
    s = r.summary()
    return {"ncells": ncells, "seconds": time.perf_counter() - t0, "steps": r.steps,
            "run_distance": s["run_distance"], "time_to_detonation": s["time_to_detonation"],
            "detonation_speed": s["detonation_speed"], "note": s["detonation_note"],
            "first_ignition": float(min(r.t_ignition)), "energy_error": r.energy_error}


def order(q):
    """Observed order of the last three values of q (None if undefined)."""
    if len(q) < 3 or any(v is None for v in q[-3:]):
        return None
    a, b, c = q[-3:]
    if b == c or a == b:
        return None
    return math.log2(abs(a - b) / abs(b - c))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", default="225,450,900")
    ap.add_argument("--snapshots", type=int, default=111)
    ap.add_argument("--rise", type=float, default=20e-9, help="ramp time [s] (0: impulsive)")
    args = ap.parse_args()
    cj = chapman_jouguet(HMX_JWL, 0.81 * 1900.0)
    rows = []
    for n in (int(c) for c in args.cells.split(",")):
        row = run(n, args.snapshots, args.rise)
        rows.append(row)
        D = row["detonation_speed"]
        print(f"ncells {n:5d}: run distance {row['run_distance']}, time "
              f"{row['time_to_detonation']}, D {D} ({'-' if D is None else f'{D / cj.D - 1:+.4f}'}"
              f" from CJ {cj.D:.1f}), first ignition {row['first_ignition']:.4g} s, "
              f"{row['steps']} steps, {row['seconds']:.1f} s {row['note']}", flush=True)
    for key in ("run_distance", "time_to_detonation", "detonation_speed", "first_ignition"):
        p = order([r[key] for r in rows])
        print(f"observed order of {key}: {'-' if p is None else f'{p:.2f}'}")


if __name__ == "__main__":
    main()
