"""The run to detonation under grid refinement: run distance, time to detonation and
detonation speed of one burning bed on successively halved cells, with the observed
order of convergence (the verification ladder's rung (e); docs/gas_phase.md).

Two cases (``--case``), each a piston smoothly ramped over ``--rise`` (the impulsive
start's one-cell shock would ignite the piston face's parcel at a time set by the grid,
not by the physics) into HMX at 81 % of 1900 kg/m3 with Henson's kinetics in FE P1 hot
spots (nr 10), with a snapshot every ``t_end / (snapshots - 1)`` (the run distance and
the time are known to that spacing):

* ``prompt``: 1000 m/s, a fast surface burn (100 m/s at 1 GPa, n = 1), a 1.5 mm bed to
  0.22 us (cells 225, 450, 900);
* ``runup``: 500 m/s, a slower burn (10 m/s at 1 GPa), a 12 mm bed to 2 us (cells 1000,
  2000, 4000: 2 to 8 per compaction length of the 500 m/s wave, 25 um), 81 snapshots.

Each grid halves the last one's cell size.  The observed order is
p = log2(|q1 - q2| / |q2 - q3|) of the three finest; the Chapman-Jouguet speed of the
products (7462 m/s) is printed beside the detonation speed.

Run:  python benchmarks/bench_run_distance.py [--case prompt|runup] [--cells ...]
      [--snapshots N]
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

CASES = {"prompt": dict(up=1000.0, rate=100.0, length=1.5e-3, t_end=0.22e-6),
         "runup": dict(up=500.0, rate=10.0, length=12e-3, t_end=2e-6)}


def run(case: str, ncells: int, snapshots: int, rise: float) -> dict:
    """One grid's run to detonation (the module docstring's cases)."""
    c = CASES[case]
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = solve_piston(ramp(c["up"], rise, smooth=True) if rise > 0 else c["up"],
                         t_end=c["t_end"], length=c["length"], ncells=ncells, grain="fem",
                         nr=10, snapshots=snapshots, kinetics="henson", backend="numpy",
                         gas=GasPhase(burn=SurfaceBurn(rate=c["rate"], pressure=1e9,
                                                       n=1.0)))
    s = r.summary()
    return {"ncells": ncells, "seconds": time.perf_counter() - t0, "steps": r.steps,
            "run_distance": s["run_distance"], "time_to_detonation": s["time_to_detonation"],
            "detonation_speed": s["detonation_speed"], "note": s["detonation_note"],
            "first_ignition": float(min(r.t_ignition)), "energy_error": r.energy_error}


def order(q):
    """Observed order of the last three values of q, or why there is none (a str):
    undefined, or no trend (the differences change sign: the grid's error is below
    the measurement's resolution, and a ratio of the differences means nothing)."""
    if len(q) < 3 or any(v is None for v in q[-3:]):
        return "undefined"
    a, b, c = q[-3:]
    if b == c or a == b:
        return "undefined"
    if (a - b) * (b - c) < 0.0:
        return f"no trend (spread {max(q[-3:]) / min(q[-3:]) - 1.0:.2%})"
    return math.log2(abs(a - b) / abs(b - c))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", choices=tuple(CASES), default="prompt")
    ap.add_argument("--cells", help="cells of each grid (default: the case's)")
    ap.add_argument("--snapshots", type=int, help="default 111 (prompt), 81 (runup)")
    ap.add_argument("--rise", type=float, default=20e-9, help="ramp time [s] (0: impulsive)")
    args = ap.parse_args()
    cj = chapman_jouguet(HMX_JWL, 0.81 * 1900.0)
    cells = args.cells or ("225,450,900" if args.case == "prompt" else "1000,2000,4000")
    snapshots = args.snapshots or (111 if args.case == "prompt" else 81)
    rows = []
    for n in (int(c) for c in cells.split(",")):
        row = run(args.case, n, snapshots, args.rise)
        rows.append(row)
        D = row["detonation_speed"]
        print(f"ncells {n:5d}: run distance {row['run_distance']}, time "
              f"{row['time_to_detonation']}, D {D} ({'-' if D is None else f'{D / cj.D - 1:+.4f}'}"
              f" from CJ {cj.D:.1f}), first ignition {row['first_ignition']:.4g} s, "
              f"{row['steps']} steps, {row['seconds']:.1f} s {row['note']}", flush=True)
    for key in ("run_distance", "time_to_detonation", "detonation_speed", "first_ignition"):
        p = order([r[key] for r in rows])
        print(f"observed order of {key}: {p if isinstance(p, str) else f'{p:.2f}'}")


if __name__ == "__main__":
    main()
