"""The far end of the bed: boundary objects
=========================================

A weak piston (0.5 m/s, the elastic regime) drives a wave through a 5 mm bed; what
comes back from the far end depends on what lies beyond it.  A rigid wall doubles the
stress, a free surface releases it (the grains separate instead of carrying tension),
a dashpot matched to the wave's impedance rho0 D lets it leave without reflection, and
a boundary written by the user (a spring behind the end, ``Boundary.value``) does
something in between.

    python examples/piston_boundaries.py [--out DIR] [--small]

Left: the stress at mid-bed over time (the incident wave arrives, then whatever the
end sent back).  Right: the stress profiles at the end of the run.
"""


import femhotspot as fh
from femhotspot.plot import _plt, save_figure
from femhotspot.transient import Boundary, Free, Impedance, Wall, solve_piston

from _common import parse


class Spring(Boundary):
    """A spring behind the end: the outside pressure k (x - x0) [Pa]."""

    name = "spring"

    def __init__(self, k: float, x0: float) -> None:
        self.k, self.x0 = k, x0

    def value(self, t, dt, x, u):
        return self.k * (x - self.x0)


def main() -> None:
    args = parse(__doc__, "figures-boundaries")
    L, up = 5e-3, 0.5
    D = fh.end_state(up=up).D
    rho0 = 0.81 * fh.HMX.solid.rhos0
    ncells = 200 if args.small else 400
    ends = {"wall": Wall(), "free surface": Free(), "impedance rho0 D": Impedance(rho0 * D),
            "spring (user's)": Spring(2e12, L)}
    runs = {name: solve_piston(up, 1.8 * L / D, length=L, ncells=ncells, right=end,
                               snapshots=37, omega_speed=484.5)
            for name, end in ends.items()}

    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    P_inc = rho0 * D * up
    for name, r in runs.items():
        P = r.phi * r.Ps
        mid = P.shape[1] // 2
        ax[0].plot(r.t * D / L, P[:, mid] / P_inc, label=name)
        ax[1].plot(r.x[-1] * 1e3, P[-1] / P_inc, label=name)
    ax[0].set_xlabel("t D / L [-]")
    ax[0].set_ylabel("stress at mid-bed / rho0 D up [-]")
    ax[1].set_xlabel("x [mm]")
    ax[1].set_ylabel("stress / rho0 D up [-]")
    ax[1].set_title(f"t = 1.8 L / D = {1.8 * L / D * 1e6:.1f} us")
    for a in ax:
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, args.out / "piston_boundaries.png")

    for name, r in runs.items():
        P = r.phi * r.Ps
        print(f"{name}: stress at mid-bed at the end {P[-1][P.shape[1] // 2] / P_inc:.3f} "
              f"rho0 D up; work through the end {r.info['work_right']:.4g} J/m2; energy "
              f"error {r.energy_error:.1e}")
    w = runs["wall"]
    print(f"wall: stress at the wall {float((w.phi * w.Ps)[-1][-1]) / P_inc:.3f} rho0 D up")


if __name__ == "__main__":
    main()
