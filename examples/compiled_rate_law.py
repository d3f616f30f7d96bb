"""A rate law of one's own, compiled and named in a configuration
===================================================================

A law of one's own written as three scalar functions of (T, lam, params), the rate and
its two derivatives, runs in the compiled grain kernel at the shipped laws' speed
(``femhotspot.grain.compiled.CompiledRate``); ``register_law`` names it, so that a
configuration (a TOML file, ``--set``, a sweep axis) can ask for it with
``kinetics.law`` and give its numbers in ``kinetics.law_params``.

The law here is a modified Arrhenius law, k = Z (T / 300 K)^b exp(-T_a / T), first
order, the form combustion mechanisms use: b = 0 is Henson's law itself (the run
confirms it to the bit), and b != 0 bends its temperature dependence (illustrative
values, not measured HMX data).

    python examples/compiled_rate_law.py [--out DIR] [--small]

A 2 um hot spot at 1100 K in a 20 um sphere at 300 K (adiabatic surface): the hottest
node's temperature against time for b = -1, 0 and 1.
"""

import math
import time

import femhotspot as fh
from femhotspot.config import RunConfig
from femhotspot.grain.compiled import CompiledRate
from femhotspot.grain.rates import register_law
from femhotspot.plot import pyplot, save_figure

from _common import parse


# the law: params = (ln Z [ln 1/s], b [-], T_a [K]); each function stands alone
def rate(T, lam, p):
    T = max(T, 1.0)
    return math.exp(p[0] + p[1] * math.log(T / 300.0) - p[2] / T) * max(1.0 - lam, 0.0)


def rate_dT(T, lam, p):
    T = max(T, 1.0)
    k = math.exp(p[0] + p[1] * math.log(T / 300.0) - p[2] / T)
    return k * max(1.0 - lam, 0.0) * (p[1] / T + p[2] / (T * T))


def rate_dlam(T, lam, p):
    T = max(T, 1.0)
    return -math.exp(p[0] + p[1] * math.log(T / 300.0) - p[2] / T) if lam < 1.0 else 0.0


def build(kinetics):
    """kinetics.law_params = [ln Z, b, T_a]."""
    return CompiledRate(rate, rate_dT, rate_dlam, params=kinetics.law_params,
                        name="modified Arrhenius")


# at the top level: a process pool's workers re-run it and know the law too
register_law("modified-arrhenius", build, "k = Z (T/300 K)^b exp(-Ta/T), first order")


def kinetics_with(b: float):
    """The kinetics a TOML file would give: [kinetics] preset = "henson",
    law = "modified-arrhenius", law_params = [29.35, b, Ta]."""
    henson = fh.KINETICS["henson"]
    cfg = RunConfig.from_dict({"kinetics": {
        "preset": "henson", "law": "modified-arrhenius",
        "law_params": [henson.lnZ, b, henson.T_activation]}})
    return cfg.kinetics


def run(kinetics, nr: int) -> fh.HotspotIgnition:
    return fh.hotspot_ignition(1100.0, 2e-6, 20e-6, T_ambient=300.0, kinetics=kinetics,
                               nr=nr, n_out=120)


def main() -> None:
    args = parse(__doc__, "figures-compiled-law")
    nr = 32 if args.small else 96
    shipped = run("henson", nr)
    t0 = time.perf_counter()
    shipped = run("henson", nr)
    t_shipped = time.perf_counter() - t0
    runs = {}
    for b in (-1.0, 0.0, 1.0):
        kin = kinetics_with(b)
        run(kin, nr)                  # compile once (the C-callable; the kernel is cached)
        t0 = time.perf_counter()
        runs[b] = run(kin, nr)
        runs[b].info["wall"] = time.perf_counter() - t0

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for b, r in runs.items():
        ax.semilogx(r.t[1:] * 1e6, r.T_max[1:], label=f"b = {b:g}")
    ax.axhline(shipped.threshold, color="0.5", lw=0.8, ls="--", label="runaway threshold")
    ax.set_xlabel("t [us]")
    ax.set_ylabel("hottest node [K]")
    ax.set_title("modified Arrhenius, k = Z (T / 300 K)^b exp(-Ta / T)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save_figure(fig, args.out / "compiled_rate_law.png")

    print(f"Henson (shipped): ignites at {shipped.t_ignition * 1e6:.4f} us "
          f"({t_shipped * 1e3:.0f} ms)")
    for b, r in runs.items():
        when = (f"ignites at {r.t_ignition * 1e6:.4f} us" if r.ignited
                else f"does not ignite within {r.info['t_end'] * 1e6:.3g} us")
        print(f"b = {b:g}: {when} ({r.info['wall'] * 1e3:.0f} ms)")
    same = runs[0.0].ignited and runs[0.0].t_ignition == shipped.t_ignition
    print("b = 0 is Henson's law " + ("to the bit" if same else "to round-off") + ": "
          f"ignition times {runs[0.0].t_ignition:.12g} and {shipped.t_ignition:.12g} s")


if __name__ == "__main__":
    main()
