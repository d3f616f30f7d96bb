"""The transient command: ``piston``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

from ..errors import (
    InputError,
)
from ._common import (
    EXIT_OK,
    parse_speed,
    print_json,
)

#: The piston command's flags and the settings they set.
_PISTON_FLAGS = {"up": "wave.up", "phi0": "wave.phi0", "omega": "wave.omega",
                 "t_end": "piston.t_end", "omega_speed": "wave.omega_speed",
                 "mut": "wave.mut", "length": "piston.length", "ncells": "piston.ncells",
                 "right": "piston.right", "snapshots": "piston.snapshots",
                 "grain": "piston.grain", "nr": "piston.nr", "element": "hotspot.element",
                 "kinetics": "kinetics.preset", "rise": "piston.rise",
                 "gas": "piston.gas", "gas_density": "piston.gas_density",
                 "gas_pressure": "piston.gas_pressure", "burn_rate": "piston.burn_rate",
                 "burn_pressure": "piston.burn_pressure", "burn_n": "piston.burn_n"}


def _piston_config(args: argparse.Namespace):
    """Defaults -> --config file -> the piston flags given -> --set overrides."""
    from ..config import load_config

    flags = _PISTON_FLAGS
    extra = [f"{key}={getattr(args, name)!r}" for name, key in flags.items()
             if getattr(args, name) is not None]
    if args.no_melting:
        extra.append("hotspot.melting=false")
    if args.stop_at_ignition:
        extra.append("piston.stop_at_ignition=true")
    cfg = load_config(args.config, extra + list(args.overrides))
    if not cfg.piston.transient:
        raise InputError("piston: give the end time, --t-end SECONDS (or piston.t_end in "
                         "--config/--set)")
    return cfg


def _cmd_piston(args: argparse.Namespace) -> int:
    from ..files import OutputFolder, atomic_write_text
    from ..io import export_piston
    from ..transient import solve_piston_config

    if args.up is not None and args.up_table is not None:
        raise InputError("piston: give one of --up SPEED [m/s] and --up-table FILE.csv "
                         "(columns t [s], up [m/s]), not both")
    cfg = _piston_config(args)
    up = None
    if args.up_table is not None:
        from ..studies.quasistatic import read_csv_columns

        cols = read_csv_columns(args.up_table)
        columns = list(cols)
        if len(columns) != 2:
            raise InputError(f"{args.up_table!r} has {len(columns)} column(s) "
                             f"({', '.join(columns)}); an up table has exactly two, t [s] "
                             "and up [m/s]")
        import numpy as np

        # the header names the columns: "up, t" is read as such, not by position
        if set(columns) == {"t", "up"}:
            columns = ["t", "up"]
        up = np.column_stack([cols[columns[0]], cols[columns[1]]])
        # the table goes into the configuration, so that config.toml reruns this run
        cfg = dataclasses.replace(cfg, piston=dataclasses.replace(
            cfg.piston, up_table=tuple(map(tuple, up.tolist()))))
    elif cfg.wave.up is None and cfg.piston.up_table is None:
        raise InputError("piston: give exactly one of --up SPEED [m/s] and --up-table "
                         "FILE.csv (columns t [s], up [m/s]), or wave.up (or "
                         "piston.up_table) in --config/--set")
    out = OutputFolder(args.out, force=args.force)
    out.check()
    r = solve_piston_config(cfg, up=up, progress=not args.quiet)
    s = r.summary()
    settings = {k: v for k, v in vars(args).items() if k not in ("func",)}
    # the flags as they ran: a --set or --config that overrides a flag wins in the run,
    # and piston.json must not contradict config.toml (it kept --right wall while free
    # ran); what was typed is kept apart
    settings["given"] = {k: settings[k] for k in _PISTON_FLAGS if settings.get(k) is not None}
    for name, key in _PISTON_FLAGS.items():
        sec, field_name = key.split(".")
        section = getattr(cfg, sec, None)
        if key == "kinetics.preset":
            settings[name] = cfg.kinetics.name
        elif section is not None and hasattr(section, field_name):
            settings[name] = getattr(section, field_name)
    with out as tmp:
        names = export_piston(r, tmp, cfg, netcdf=args.netcdf)
        atomic_write_text(tmp / "piston.json", json.dumps(settings, indent=2,
                                                          default=str) + "\n")
    if args.json:
        from ..transient.result import PISTON_UNITS

        print_json(s, PISTON_UNITS)
    elif not args.quiet:
        tp = f", T_peak {s['T_peak']:.1f} K" if s["T_peak"] is not None else ""
        if s.get("T_peak_note"):
            tp = ", no settled hot spot yet (see T_peak_note)"
        ws = (f"wave speed {s['wave_speed']:.2f} m/s" if s["wave_speed"] is not None
              else "no driven wave (the piston is at rest at the end)")
        if s["precursor_speed"] is not None:
            ws += f", precursor {s['precursor_speed']:.2f} m/s"
        print(f"femhotspot piston: {ws}, plateau phi "
              f"{s['phi_plateau']:.5f}, Ps {s['Ps_plateau'] * 1e-6:.2f} MPa{tp}; energy "
              f"error {s['energy_error']:.1e}; {s['ncells']} cells, {s['steps']} steps")
        if "ignited" in s:
            if s["ignited"]:
                print(f"  ignited at t = {1e6 * s['t_ignition']:.4g} us, in the parcel that "
                      f"started {1e3 * s['x_ignition']:.4g} mm from the piston"
                      + ("; the run stopped there (--stop-at-ignition)"
                         if r.info.get("stopped_at_ignition") else ""))
            elif s["ignited"] is None:
                print(f"  ignition unknown: {s['ignition_note']}")
            else:
                print(f"  not ignited by t = {1e6 * r.t[-1]:.4g} us (reacted_max "
                      f"{s['reacted_max']:.3g})")
            for key in ("T_peak_note", "ignition_delay_note"):
                if s.get(key):
                    print(f"  note: {s[key]}")
        if "detonated" in s:
            if s["detonated"]:
                print(f"  detonation at {s['detonation_speed']:.5g} m/s: run distance "
                      f"{1e3 * s['run_distance']:.4g} mm, time to detonation "
                      f"{1e6 * s['time_to_detonation']:.4g} us; peak pressure "
                      f"{1e-9 * s['peak_pressure']:.4g} GPa")
            else:
                print(f"  no detonation: {s['detonation_note']}")
        if s["reached_right"]:
            print("  note: the disturbance reached the right end of the bed (use a longer "
                  "--length for an open bed)")
        for note in r.steady_check(cfg.material):
            print(f"  note: {note}")
        print(f"  wrote {Path(args.out)}/: {', '.join(names + ['piston.json'])}")
    return EXIT_OK


def add_piston_command(sub) -> None:
    """The ``femhotspot piston`` command's options."""
    pp = sub.add_parser("piston", help="transient: a piston history driven into the bed "
                                       "(any speed, incl. below the steady limit, where "
                                       "Omega needs --omega-speed, or give --mut)")
    pp.add_argument("--up", type=parse_speed, metavar="SPEED", help="constant piston speed [m/s]")
    pp.add_argument("--up-table", metavar="FILE.csv",
                    help="piston history: CSV with columns t [s], up [m/s]")
    pp.add_argument("--t-end", type=float, metavar="SECONDS",
                    help="end time [s] (piston.t_end)")
    pp.add_argument("--phi0", type=float, help="initial solid volume fraction (0.81)")
    pp.add_argument("--omega", type=float, help="Omega [-] (1e4; with --omega-speed)")
    pp.add_argument("--omega-speed", type=float, metavar="D",
                    help="the wave speed [m/s] Omega refers to (default: the steady wave's)")
    pp.add_argument("--mut", type=float, help="no-load relaxation time [s] (instead of Omega)")
    pp.add_argument("--length", type=float, help="bed length [m]")
    pp.add_argument("--ncells", type=int, help="cells (default 10 per compaction length)")
    pp.add_argument("--right", help="right end: open (default), wall, free, traction:P [Pa], "
                    "velocity:U [m/s] or impedance:Z [Pa s/m]")
    pp.add_argument("--snapshots", type=int, help="stored snapshots (200)")
    pp.add_argument("--netcdf", action="store_true",
                    help="also write the history as piston.nc (NetCDF-4 with h5netcdf, "
                         "else NetCDF-3; needs xarray)")
    pp.add_argument("--grain", choices=("none", "fem", "fd"),
                    help="a hot spot in every cell (none)")
    pp.add_argument("--nr", type=int, help="radial cells of each sphere (50)")
    pp.add_argument("--element", choices=("P1", "P2"), help="element (P1)")
    pp.add_argument("--no-melting", action="store_true", help="no melting in the grains")
    pp.add_argument("--kinetics", metavar="PRESET",
                    help="reacting grains (a preset of femhotspot.KINETICS, e.g. henson)")
    pp.add_argument("--rise", type=float, metavar="SECONDS",
                    help="smooth rise time of the piston to --up [s] (default 0: impulsive; "
                         "its wall heating can ignite the first parcels early)")
    pp.add_argument("--stop-at-ignition", action="store_true",
                    help="end a reacting run at the first snapshot after a developed "
                         "parcel ignites (one that started beyond start_length, the "
                         "start-up region); the piston-face cells, which the impulsive "
                         "start ignites earlier (t_ignition_all), do not stop it")
    pp.add_argument("--gas", choices=("air", "hmx-jwl"),
                    help="a gas in the pores, by its EOS (default: none, the gas-free bed); "
                         "a vacuum unless --gas-density is given")
    pp.add_argument("--gas-density", type=float, metavar="KG_M3",
                    help="initial pore gas density [kg/m3] (0: a vacuum)")
    pp.add_argument("--gas-pressure", type=float, metavar="PA",
                    help="initial pore gas pressure [Pa]")
    pp.add_argument("--burn-rate", type=float, metavar="M_S",
                    help="surface burn of ignited parcels: rate [m/s] at --burn-pressure "
                         "(no sourced HMX value is shipped)")
    pp.add_argument("--burn-pressure", type=float, metavar="PA",
                    help="the burn rate's reference pressure [Pa] (1e9)")
    pp.add_argument("--burn-n", type=float, metavar="N",
                    help="the burn rate's pressure exponent [-] (1)")
    pp.add_argument("--config", metavar="FILE.toml",
                    help="configuration (TOML; [piston], [wave], material sections)")
    pp.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    dest="overrides", help="override one setting (repeatable), applied last")
    pp.add_argument("--out", default="femhotspot-piston", metavar="DIR", help="output folder")
    pp.add_argument("--force", action="store_true", help="replace an existing output folder")
    pp.add_argument("--json", action="store_true", help="print the summary as JSON")
    pp.add_argument("--quiet", action="store_true", help="no progress bar, no messages")
    pp.set_defaults(func=_cmd_piston)
