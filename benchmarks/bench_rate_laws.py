"""Rate laws compiled: each law against the shipped ArrheniusRate (issue 32 item 2: a
law of one's own within 1.5x of the compiled ArrheniusRate; it ran the numpy path,
4-24x slower).

Two cases, each law timed on both (the compilation warmed up first, medians of
``--repeat`` runs):

* a hot spot (``hotspot_ignition``: 1000 K, r_hot 3 um in R 20 um, FE P1 nr 100) to
  ignition;
* the issue's piston case (500 m/s, 0.08 us, 0.35 mm, FE P1 nr 8 hot spots in every
  cell), the one that took 9 s against 1.6 s.

Laws: "arrhenius" (the kinetics' own law, the yardstick); "activation-volume" (dV = 0:
the same physics through ActivationVolumeRate); "compiled-by-hand" (the same first-order
law written as three scalar functions, CompiledRate: Newton's local solve, called
through function pointers); "chain" (SequentialRate, a second step that follows the
first at once: the same physics with two progress variables); "mcguire-tarver"
(McGuire-Tarver's three steps: other physics, timed for what it costs); and
"subclass" (the same first-order law as a RateLaw subclass of one's own: the numpy
path, for the ratio it had).

``--batches`` prints instead what the compiled reacting march is called on in each case
(spheres per call, sub-steps per sphere, the slowest sphere's sub-steps over the
mean's): the numbers behind keeping its control flow per sphere (docs/architecture.md,
"Formulas written once"); measured 2026-12-25: the hot spot 79 calls on 1 sphere of
101 nodes, 2.9 sub-steps each; the piston case 392 calls on 10.0 spheres (22 at most)
of 9 nodes, 2.8 sub-steps each, the slowest 4.3x the mean.

Run:  python benchmarks/bench_rate_laws.py [--repeat 3] [--skip-piston] [--batches]
Measured 2026-12-24 on the 2-core machine (idle), ratios against "arrhenius" in the
same run: see the closing note of issue 32 and docs/validation.md.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

import femhotspot as fh
from femhotspot.grain.compiled import CompiledRate
from femhotspot.grain.rates import (
    MCGUIRE_TARVER_Q,
    ActivationVolumeRate,
    RateLaw,
    SequentialRate,
    rate_constant,
)
from femhotspot.material.kinetics import KINETICS

KIN = KINETICS["henson"]
TARGET = 1.5


def _rate(T, lam, p):
    return math.exp(p[0] - p[1] / max(T, 1.0)) * max(1.0 - lam, 0.0)


def _rate_dT(T, lam, p):
    return math.exp(p[0] - p[1] / max(T, 1.0)) * max(1.0 - lam, 0.0) * p[1] / max(T, 1.0) ** 2


def _rate_dlam(T, lam, p):
    return -math.exp(p[0] - p[1] / max(T, 1.0)) if lam < 1.0 else 0.0


class Subclass(RateLaw):
    """The first-order law as a RateLaw of one's own (the numpy path)."""

    def rate(self, T, lam):
        return rate_constant(T, KIN.lnZ, KIN.T_activation) * np.maximum(1.0 - lam, 0.0)

    def derivative(self, T, lam):
        k = rate_constant(T, KIN.lnZ, KIN.T_activation)
        return (k * np.maximum(1.0 - lam, 0.0) * KIN.T_activation / np.maximum(T, 1.0) ** 2,
                np.where(lam < 1.0, -k, 0.0))


def laws() -> dict:
    ta = KIN.T_activation
    return {
        "arrhenius": (None, KIN),
        "activation-volume": (ActivationVolumeRate(KIN.lnZ, ta, 0.0), KIN),
        "compiled-by-hand": (CompiledRate(_rate, _rate_dT, _rate_dlam, (KIN.lnZ, ta)), KIN),
        "chain": (SequentialRate((KIN.lnZ, 60.0), (ta, ta), (1.0, 0.0)), KIN),
        "mcguire-tarver": (SequentialRate.mcguire_tarver(), KIN.replace(Q=MCGUIRE_TARVER_Q)),
        "subclass": (Subclass(), KIN),
    }


def hot_spot(law, kin):
    return fh.hotspot_ignition(1000.0, 3e-6, 20e-6, nr=100, kinetics=kin, rate_law=law,
                               pressure=1e9)


def piston(law, kin):
    return fh.solve_piston(500.0, t_end=0.08e-6, length=0.35e-3, grain="fem", nr=8,
                           kinetics=kin, snapshots=5, rate_law=law)


def timed(run, law, kin, repeat: int) -> float:
    run(law, kin)                   # compile / warm up
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        run(law, kin)
        out.append(time.perf_counter() - t)
    return statistics.median(out)


def batches(run, kin) -> None:
    """Print the compiled reacting march's calls in one run of ``run``."""
    from femhotspot.grain import _react_kernel

    real = _react_kernel.react_batch
    calls = []

    def counted(*args):
        real(*args)
        U, counts = args[6], args[28]
        calls.append((U.shape[0], U.shape[1], counts[:, 0].copy()))

    run(None, kin)                  # compile / warm up
    _react_kernel.react_batch = counted
    try:
        run(None, kin)
    finally:
        _react_kernel.react_batch = real
    nb = np.array([c[0] for c in calls])
    subs = np.concatenate([c[2] for c in calls])
    spread = np.mean([c[2].max() / max(c[2].mean(), 1e-300) for c in calls])
    print(f"  {len(calls)} calls on {nb.mean():.1f} spheres (at most {nb.max()}) of "
          f"{calls[0][1]} nodes; {subs.mean():.1f} sub-steps per sphere, the slowest "
          f"{spread:.1f}x the mean")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-piston", action="store_true")
    ap.add_argument("--batches", action="store_true")
    args = ap.parse_args()
    cases = [("hot spot", hot_spot)] + ([] if args.skip_piston else [("piston", piston)])
    if args.batches:
        for title, run in cases:
            print(f"{title}:")
            batches(run, KIN)
        return
    for title, run in cases:
        print(f"{title}: median of {args.repeat} [s], ratio to arrhenius")
        base = None
        for name, (law, kin) in laws().items():
            t = timed(run, law, kin, args.repeat)
            base = t if base is None else base
            ok = "" if name in ("mcguire-tarver", "subclass") else (
                "  (within 1.5x)" if t / base <= TARGET else "  (OVER 1.5x)")
            print(f"  {name:18s} {t:8.3f} {t / base:6.2f}{ok}")


if __name__ == "__main__":
    main()
