"""The transient solver's steady limit
===================================

The transient solver against the steady one: a 500 m/s piston grows into the steady
wave of solve_wave, and a 60 m/s piston drives the two-wave structure of end_state.

    python examples/piston_steady_limit.py [--out DIR] [--small]

Left and middle: phi and Ps in the frame of the wave (distance behind the front, where
phi is halfway up), the last snapshot of solve_piston over solve_wave's profile.  Right:
the 60 m/s bed, with the yield state (the precursor's end state) and the plastic wave's
end state from the jump conditions.
"""

import numpy as np

import femhotspot as fh
from femhotspot.plot import pyplot as _plt
from femhotspot.plot import save_figure
from femhotspot.transient import solve_piston

from _common import parse


def wave_frame(w: fh.WaveResult) -> np.ndarray:
    """xi of the steady profile shifted so that phi is halfway up at 0 [m]."""
    half = w.phi[0] + 0.5 * (w.phi[-1] - w.phi[0])
    return w.xi - w.xi[int(np.argmax(w.phi >= half))]


def main() -> None:
    args = parse(__doc__, "figures-piston")
    t_fast, len_fast = (0.6e-6, 1.6e-3) if args.small else (1.2e-6, 3.2e-3)
    t_slow, len_slow, n_slow = (8e-6, 10e-3, 400) if args.small else (20e-6, 24e-3, 1000)
    # progress bars: the full-size runs take minutes (20 us of a 1000-cell bed)
    fast = solve_piston(500.0, t_end=t_fast, length=len_fast, snapshots=20, progress=True)
    w = fh.solve_wave(up=500.0)
    es = fh.end_state(up=60.0)
    slow = solve_piston(60.0, t_end=t_slow, length=len_slow, ncells=n_slow, snapshots=30,
                        omega_speed=es.plastic.D, progress=True)

    plt = _plt()
    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    k = fast.t.size - 1
    xi_t = (fast.x[k] - fast.front(k)) * 1e3
    xi_s = wave_frame(w) * 1e3
    for a, name, scale, unit in ((ax[0], "phi", 1.0, "-"), (ax[1], "Ps", 1e-9, "GPa")):
        a.plot(xi_s, getattr(w, name) * scale, "k-", lw=2.5, alpha=0.4, label="solve_wave")
        a.plot(xi_t, getattr(fast, name)[k] * scale, "C3.", ms=2,
               label=f"solve_piston, t = {fast.t[k] * 1e6:.2f} us")
        a.set_xlim(-0.8, 0.2)
        a.set_xlabel("distance from the front [mm]")
        a.set_ylabel(f"{name} [{unit}]")
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    ax[0].set_title("500 m/s: the steady limit")
    k = slow.t.size - 1
    ax[2].plot(slow.x[k] * 1e3, slow.phi[k], "C0-", label=f"t = {slow.t[k] * 1e6:.0f} us")
    ax[2].axhline(es.precursor.phi, color="C2", ls="--", label="yield state (precursor)")
    ax[2].axhline(es.plastic.phi, color="C1", ls="--", label="plastic wave's end state")
    ax[2].set_xlabel("x [mm]")
    ax[2].set_ylabel("phi [-]")
    ax[2].set_title("60 m/s: two waves")
    ax[2].grid(alpha=0.3)
    ax[2].legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, args.out / "piston_steady_limit.png")

    s, s2 = fast.summary(), slow.summary()
    print(f"500 m/s: wave speed {s['wave_speed']:.1f} m/s (steady D {w.D:.1f} m/s), "
          f"plateau phi {s['phi_plateau']:.5f} ({w.phi[-1]:.5f})")
    print(f"60 m/s: plastic wave {s2['wave_speed']:.1f} m/s (end state "
          f"{es.plastic.D:.1f} m/s), precursor {s2['precursor_speed']:.1f} m/s (D_min "
          f"{es.precursor.D:.1f} m/s)")


if __name__ == "__main__":
    main()
