"""A decomposition law of several steps: SequentialRate
=====================================================

The shipped HMX laws are one-step global fits; the real chemistry is a sequence (HMX
to a condensed intermediate, to gases, to final products, in McGuire and Tarver's
scheme), and its first step takes up heat before the later ones set it free.  A law
of several progress variables plugs into the implicit grain solver as one object:
here a two-step chain whose first step is Henson's rate, absorbing a tenth of the heat
of reaction, followed by an exothermic step (1.1 of it) with Henson's Z and 0.9 of its
activation energy.  The second step's constants are illustrative, not measured HMX
data: the point is the plumbing and what an endothermic first step does to a hot spot
(with the second step's Z e^-2 times smaller the same hot spot quenches).

    python examples/multistep_rate_law.py [--out DIR] [--small]

A 2 um hot spot at 1100 K in a 20 um sphere at 300 K (adiabatic surface): the hottest node's
temperature against time for the one-step law and the chain (left), and the chain's
species at the hot spot's centre (right).
"""

import femhotspot as fh
from femhotspot.grain.reaction import ArrheniusRate, SequentialRate
from femhotspot.material.kinetics import KINETICS, RGAS
from femhotspot.plot import _plt, save_figure

from _common import parse

KIN = KINETICS["henson"]
TA = KIN.E / RGAS

#: Henson's step, taking up 0.1 Q, then an illustrative step setting free 1.1 Q.
CHAIN = SequentialRate(lnZ=(KIN.lnZ, KIN.lnZ), Ta=(TA, 0.9 * TA), heat=(-0.1, 1.1))


def run(rate_law, nr: int) -> fh.HotspotIgnition:
    """The example's hot spot under ``rate_law`` (runaway criterion, the default)."""
    return fh.hotspot_ignition(1100.0, 2e-6, 20e-6, T_ambient=300.0, kinetics=KIN, nr=nr,
                               rate_law=rate_law, n_out=120)


def main() -> None:
    args = parse(__doc__, "figures-multistep")
    nr = 32 if args.small else 96
    one = run(ArrheniusRate(KIN.lnZ, TA), nr)
    two = run(CHAIN, nr)

    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for name, r in (("one step (Henson)", one), ("two steps (chain)", two)):
        ax[0].semilogx(r.t[1:] * 1e6, r.T_max[1:], label=name)
    ax[0].axhline(one.threshold, color="0.5", lw=0.8, ls="--", label="runaway threshold")
    ax[0].set_xlabel("t [us]")
    ax[0].set_ylabel("hottest node [K]")
    X = two.info["progress"][:, 0, :]          # the centre node, (t, step)
    ax[1].semilogx(two.t[1:] * 1e6, 1.0 - X[1:, 0], label="HMX (A0)")
    ax[1].semilogx(two.t[1:] * 1e6, X[1:, 0] - X[1:, 1], label="intermediate (A1)")
    ax[1].semilogx(two.t[1:] * 1e6, X[1:, 1], label="products (A2)")
    ax[1].set_xlabel("t [us]")
    ax[1].set_ylabel("mass fraction at the centre [-]")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, args.out / "multistep_rate_law.png")

    for name, r in (("one step", one), ("two steps", two)):
        when = (f"ignites at {r.t_ignition * 1e6:.4f} us" if r.ignited
                else f"does not ignite within {r.info['t_end'] * 1e6:.3g} us")
        print(f"{name}: {when} (runaway, {r.threshold:.1f} K); ledger H - Q released "
              f"drifts {abs(r.energy[-1] - r.energy[0]):.1e} J/kg")
    if one.ignited and two.ignited:
        print(f"the chain ignites {two.t_ignition / one.t_ignition:.3f} times later")


if __name__ == "__main__":
    main()
