"""The transient piston with hot spots
===================================

The transient piston problem with a reacting hot spot in every parcel, against the
steady wave at the same piston speed (Henson kinetics, 25 um grains).

A piston driven into the bed at t = 0 sets up the compaction wave; every Lagrangian
parcel carries its own localization sphere, heated by the parcel's compaction and
compression as the wave passes.  Parcels within one zone length of the piston
(``start_length``) are heated by the impulsive start, not by the steady wave, and the
headline numbers leave them out (``T_peak_all`` and ``t_ignition_all`` keep them).  The
settled parcels' peak temperature is the steady wave's, to the grid's accuracy.  The
start-up's heat shortens the ignition delay of the parcels beyond start_length too, and
fades over about a third of it: the summary's ``ignition_delay`` is the outermost
ignited parcels' once they agree within 1 % (else None, with a note), and that is the
steady wave's ``t_ignition`` to about 1 % (docs/validation.md).

    python examples/piston_hot_spots.py [--out DIR] [--small]
"""

import femhotspot as fh
from femhotspot.plot import piston_figures

from _common import parse


def main() -> None:
    args = parse(__doc__, "figures-piston-hot-spots")
    up = 500.0
    nr = 12 if args.small else 32
    length, t_end, ncells = (3e-3, 1.3e-6, 375) if args.small else (6e-3, 2.6e-6, 1500)
    kw = dict(t_end=t_end, length=length, ncells=ncells, grain="fem", nr=nr, snapshots=60)
    print(f"piston {up:g} m/s, {ncells} cells over {length * 1e3:g} mm, FE P1 nr {nr}:")
    # inert grains: the settled parcels' hot spot against the steady wave's
    inert = fh.solve_piston(up, **kw)
    s = inert.summary()
    w = fh.solve_wave(up=up, grain="fem", nr=nr).summary()
    print(f"  inert: wave speed {s['wave_speed']:.1f} m/s (steady D = {w['D']:.3f} m/s), "
          f"T_peak {s['T_peak']:.1f} K over {s['T_peak_parcels']} settled parcels (steady "
          f"{w['T_peak']:.2f} K); start-up region {s['start_length'] * 1e3:.3f} mm, its "
          f"hottest parcel {s['T_peak_startup']:.1f} K")
    piston_figures(inert, args.out)
    # reacting grains: run on after the first ignitions, so that parcels far enough
    # from the piston to have shed the start-up's heat ignite in the window
    r = fh.solve_piston(up, kinetics="henson", **kw)
    s = r.summary()
    w = fh.solve_wave(up=up, grain="fem", nr=nr, kinetics="henson").summary()
    delay = (f"developed parcels ignite {s['ignition_delay'] * 1e9:.2f} ns after the wave "
             f"reached them" if s["ignition_delay"] is not None
             else f"no developed delay yet ({s['ignition_delay_note']})")
    print(f"  reacting (Henson): {delay} (steady wave: t_ignition "
          f"{w['t_ignition'] * 1e9:.2f} ns); the first developed parcel to ignite started "
          f"at x = {s['x_ignition'] * 1e3:.3f} mm (t = {s['t_ignition'] * 1e6:.3f} us), the "
          f"piston-face cell, heated by the start, at {s['t_ignition_all'] * 1e9:.2f} ns")


if __name__ == "__main__":
    main()
